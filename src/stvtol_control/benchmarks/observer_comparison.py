"""Report tables for the README (not a test): the fair observer comparison on seeds 201–208 at
three noise levels, closed-loop tracking with each observer driving the ESMC vs the PID, and a
wind sweep. Takes a few minutes. Usage:
    .venv/bin/python src/stvtol_control/benchmarks/observer_comparison.py [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np

from stvtol_control.comparison import (
    MASS_FACTOR,
    OMEGA,
    format_table,
    run_comparison,
    scaled_noise,
)
from stvtol_control.controller import ControllerConfig
from stvtol_control.observers import ObserverConfig
from stvtol_control.setpoints import Setpoint
from stvtol_control.simulation import Scenario, run
from stvtol_dynamics.parameters import load_vehicle_parameters


def closed_loop_table(params: object, seeds: tuple[int, ...]) -> str:
    """Sine tracking (z, 0.5 m, 10 s period, 12 s) with each observer driving the ESMC."""
    lines = ["| loop | X | u | θ | q | Z | w | d̂_q est. | d̂_w est. |",
             "|---|---|---|---|---|---|---|---|---|"]
    setpoint = Setpoint(kind="sine", sine_axis="z", sine_amplitude=0.5, sine_period=10.0)
    for name, law, kind in (("SSMC (SCFO+ESMC)", "esmc", "scfo"), ("LESO+ESMC", "esmc", "leso"),
                            ("LESOF+ESMC", "esmc", "lesof"), ("PID", "pid", "scfo")):
        scenario = Scenario(seeds=seeds, duration=12.0, controller=ControllerConfig(law=law),
                            observers={"o": (kind, ObserverConfig(omega=OMEGA,
                                                              actuator_model=True))},
                        driver="o",
                            setpoint=setpoint, noise=scaled_noise(0.1))
        r = run(scenario, params, params.scaled(mass=MASS_FACTOR))
        if r.diverged:
            lines.append(f"| {name} | diverged: {r.diverged} |")
            continue
        keep = r.time >= 2.0
        tr, ref = r.truth[keep], r.reference[keep]
        cols = [(0, 0), (2, 2), (4, 4), (5, 5), (1, 1), (3, 3)]
        cells = [np.sqrt(np.mean((tr[..., i] - ref[..., j]) ** 2, axis=0)) for i, j in cols]
        d = r.disturbance_estimates["o"][keep] - r.disturbance[keep]
        cells += [np.sqrt(np.mean(d[..., 0] ** 2, 0)), np.sqrt(np.mean(d[..., 1] ** 2, 0))]
        lines.append(f"| {name} | " + " | ".join(f"{c.mean():.4f} ± {c.std():.4f}"
                                                  for c in cells) + " |")
    lines.append(f"(RMSE against the controller's reference after 2 s; seeds {list(seeds)};"
                 " 0.1× mocap noise; vehicle mass ×1.1; lumped Dryden)")
    return "\n".join(lines)


def wind_table(params: object) -> str:
    """Hold the origin for 3 s, started at the trim of a constant belly wind (seeds 0, 1)."""
    lines = ["| wind [m/s] | law | outcome | max |x| [m] | max |z| [m] | final θ [deg] |",
             "|---|---|---|---|---|---|"]
    for speed in (0.0, 2.0, 3.5, 5.0, 6.0):
        for law in ("esmc", "pid"):
            scenario = Scenario(seeds=(0, 1), duration=3.0, controller=ControllerConfig(law=law),
                                wind=(-speed, 0.0, 0.0), start_at_wind_trim=True,
                                observers={"scfo": ("scfo", ObserverConfig(
                                    omega=OMEGA, actuator_model=True))})
            r = run(scenario, params, params.scaled(mass=MASS_FACTOR))
            outcome = "held" if r.diverged is None else r.diverged.split(":")[0]
            tr = r.truth
            lines.append(f"| {speed:g} | {law} | {outcome} | {np.abs(tr[..., 0]).max():.2f} | "
                         f"{np.abs(tr[..., 1]).max():.3f} | "
                         f"{', '.join(f'{v:.1f}' for v in np.degrees(tr[-1, :, 4]))} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 seeds, no closed loop/wind")
    args = parser.parse_args()
    params = load_vehicle_parameters()
    seeds = (201, 202, 203, 204) if args.quick else tuple(range(201, 209))
    for scale in (0.1, 1.0, 0.0):
        scores, refused = run_comparison(params, seeds, scale)
        print(f"\n### Observer estimation RMSE, noise {scale:g}× mocap\n")
        print(format_table(scores, seeds, refused))
        scfo, leso = scores["scfo"], scores["leso"]
        wins = {k: int(np.sum(scfo[k] < leso[k])) for k in ("d_q", "d_w", "q", "w")}
        print(f"SCFO < LESO per seed: {wins} of {len(seeds)}")
    scores, refused = run_comparison(params, seeds, 0.1, sweep=False, actuator_model=True)
    print("\n### Observer estimation RMSE, noise 0.1× mocap, actuator-aware observers\n")
    print(format_table(scores, seeds, refused))
    if not args.quick:
        print("\n### Closed loop, sine tracking (actuator-aware observers)\n")
        print(closed_loop_table(params, seeds[:4]))
        print("\n### Wind sweep (start at the wind trim; mocap-grade noise; 3 s; "
              "actuator-aware SCFO)\n")
        print(wind_table(params))


if __name__ == "__main__":
    main()
