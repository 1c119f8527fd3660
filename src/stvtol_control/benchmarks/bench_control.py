"""Per-step cost [µs] of each observer and controller core (not a test; prints a table).

Single run (batch ()) and a Monte Carlo batch (1000 rows). Usage:
    .venv/bin/python src/stvtol_control/benchmarks/bench_control.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
from stvtol_control.model import ChannelModel
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_dynamics.parameters import load_vehicle_parameters


def per_call_us(function: Callable[[], object], repeats: int) -> float:
    """Median over 5 blocks of ``repeats`` calls, in µs per call."""
    function()
    blocks = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            function()
        blocks.append((time.perf_counter() - start) / repeats * 1e6)
    return float(np.median(blocks))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    model = ChannelModel(load_vehicle_parameters())
    rng = np.random.default_rng(0)
    print("| component | batch | µs per step | µs per row |")
    print("|---|---|---|---|")
    for batch in ((), (1000,)):
        rows = int(np.prod(batch)) if batch else 1
        y = model.hover_x1 + 0.001 * rng.standard_normal(batch + (2,))
        u = np.broadcast_to(model.reference_input, batch + (2,))
        for kind in ("leso", "lesof", "scfo"):
            observer = make_observer(kind, model, ObserverConfig(), batch)
            cost = per_call_us(lambda o=observer, y=y, u=u: o.update(y, u, 0.005),
                               args.repeats)
            print(f"| observer {kind} | {rows} | {cost:.0f} | {cost / rows:.2f} |")
        for law in ("esmc", "pid"):
            controller = FlightController(model, ControllerConfig(law=law), batch)
            zeros = np.zeros(batch + (2,))
            inputs = ControllerInputs(
                setpoint=zeros, position=zeros, velocity=zeros,
                pitch=np.full(batch, model.trim.pitch), pitch_rate=np.zeros(batch),
                estimate=np.broadcast_to(np.r_[model.hover_x1, 0.0, 0.0], batch + (4,)),
                disturbance=zeros)
            cost = per_call_us(lambda c=controller, i=inputs: c.step(i), args.repeats)
            print(f"| controller {law} | {rows} | {cost:.0f} | {cost / rows:.2f} |")
        controller = FlightController(model, ControllerConfig(law="pid"), batch)
        six = ControllerInputs(
            setpoint=zeros, position=zeros, velocity=zeros,
            pitch=np.full(batch, model.trim.pitch), pitch_rate=np.zeros(batch),
            estimate=np.broadcast_to(np.r_[model.hover_x1, 0.0, 0.0], batch + (4,)),
            quaternion=np.broadcast_to([0.0, np.sin(0.76), 0.0, np.cos(0.76)], batch + (4,)),
            body_rates=np.zeros(batch + (3,)))
        cost = per_call_us(lambda c=controller, i=six: c.step(i), args.repeats)
        print(f"| controller pid + roll/yaw (6-DOF) | {rows} | {cost:.0f} | {cost / rows:.2f} |")


if __name__ == "__main__":
    main()
