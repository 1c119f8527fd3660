"""Report tables (not a test): the fair observer comparison on seeds 201–208 at three noise
levels, and closed-loop tracking with each observer driving the ESMC vs the PID, all on the
engine. Usage:
    .venv/bin/python src/stvtol_campaign/benchmarks/observer_comparison.py [--quick]
The hover in steady winds is ``stvtol-steady-wind`` (src/stvtol_campaign/README.md).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from stvtol_campaign.comparison import (
    OMEGA,
    format_table,
    protocol_observers,
    protocol_setup,
    run_comparison,
)
from stvtol_campaign.loop import STATES, run_batch
from stvtol_control.setpoints import Setpoint


def closed_loop_table(seeds: tuple[int, ...]) -> str:
    """Sine tracking (z, 0.5 m, 10 s period, 12 s) with each observer driving the ESMC, and
    the PID; 0.1× the graph's sensing noise, the protocol's lumped Dryden."""
    lines = ["| loop | X | u | θ | q | Z | w | d̂_q est. | d̂_w est. |",
             "|---|---|---|---|---|---|---|---|---|"]
    setpoint = Setpoint(kind="sine", sine_axis="z", sine_amplitude=0.5, sine_period=10.0)
    observers, _ = protocol_observers(sweep=False, actuator_model=True)
    for name, law, kind in (("SSMC (SCFO+ESMC)", "ssmc", "scfo"), ("LESO+ESMC", "ssmc", "leso"),
                            ("LESOF+ESMC", "ssmc", "lesof"), ("PID", "pid", "scfo")):
        config = replace(observers[kind][1], omega=OMEGA)
        r = run_batch(protocol_setup(kind, config, 0.1, law=law, duration_s=12.0,
                                     setpoint=setpoint), seeds)
        stopped = [reason for reason in r.reason if reason is not None]
        if stopped:
            lines.append(f"| {name} | stopped: {stopped[0]} |")
            continue
        keep = r.time >= 2.0
        tr, ref = r.truth[keep], r.reference[keep]
        cells = [np.sqrt(np.mean((tr[..., i] - ref[..., i]) ** 2, axis=0))
                 for i in (STATES.index(c) for c in ("X", "u", "theta", "q", "Z", "w"))]
        d = r.estimated_disturbance[keep] - r.true_disturbance[keep]
        cells += [np.sqrt(np.mean(d[..., 1] ** 2, 0)), np.sqrt(np.mean(d[..., 2] ** 2, 0))]
        lines.append(f"| {name} | " + " | ".join(f"{c.mean():.4f} ± {c.std():.4f}"
                                                  for c in cells) + " |")
    lines.append(f"(RMSE against the controller's reference after 2 s; seeds {list(seeds)};"
                 " 0.1× the graph's sensing noise; lumped Dryden of the protocol)")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 seeds, no closed loop")
    args = parser.parse_args()
    seeds = (201, 202, 203, 204) if args.quick else tuple(range(201, 209))
    for scale in (0.1, 1.0, 0.0):
        scores, refused = run_comparison(seeds, scale)
        print(f"\n### Observer estimation RMSE, noise {scale:g}× the graph's sensing\n")
        print(format_table(scores, seeds, refused))
        scfo, leso = scores["scfo"], scores["leso"]
        wins = {k: int(np.sum(scfo[k] < leso[k])) for k in ("d_q", "d_w", "q", "w")}
        print(f"SCFO < LESO per seed: {wins} of {len(seeds)}")
    scores, refused = run_comparison(seeds, 0.1, sweep=False, actuator_model=True)
    print("\n### Observer estimation RMSE, noise 0.1×, actuator-aware observers\n")
    print(format_table(scores, seeds, refused))
    if not args.quick:
        print("\n### Closed loop, sine tracking (actuator-aware observers)\n")
        print(closed_loop_table(seeds[:4]))


if __name__ == "__main__":
    main()
