"""Acceptance: the paper's orderings, as the pre-registered protocol decided them.

docs/reproduction.md §1 fixes the protocol and §4 holds its result: 30 evaluation seeds
(101–130) per configuration on the batch engine, paired differences with 95 % CIs. An ordering
is asserted here where that CI excluded zero in the paper's direction; where the CI excluded
zero against the paper, or did not exclude it, the ordering is a strict xfail naming the
measured change, so a change of the code that flips it shows up.

To stay within the test budget these tests rerun the first ten evaluation seeds (101–110; the
FAWG hover five) of the same campaigns, on the same engine the campaigns and their graph
replays use, and check the sign of the paired mean difference: for the asserted orderings the
30-seed CIs sit well away from zero and the seed-to-seed spread of the differences is small, so
ten seeds decide the sign. The graph itself is held to the engine by the campaigns' replay
check.
"""

from __future__ import annotations

import pytest

from stvtol_campaign.metrics import batch_metrics
from stvtol_campaign.parallel import BatchJob, run_batches
from stvtol_campaign.planning import setup_for
from stvtol_campaign.stats import paired

#: Whole-run fixtures: minutes of CPU each on a 2-core machine (the suite default is 300 s).
pytestmark = [pytest.mark.slow, pytest.mark.timeout(900)]
SEEDS = tuple(range(101, 111))
#: The FAWG hover's seed-to-seed spread is < 0.01 % of its differences: five seeds suffice.
FAWG_SEEDS = SEEDS[:5]


def _by_seed(scenario: str, configurations: dict[str, tuple[str, str]],
             seeds: tuple[int, ...] = SEEDS) -> dict[str, dict[int, dict[str, float]]]:
    """Per label, every seed's metrics of its (controller, observer); the configurations fly
    side by side (one process each)."""
    jobs = [BatchJob(setup_for(scenario, c, o, {}), seeds) for c, o in configurations.values()]
    runs = {}
    for label, traces in zip(configurations, run_batches(jobs), strict=True):
        assert all(reason is None for reason in traces.reason), traces.reason
        rows = batch_metrics(traces, t_start_s=0.0, window_s=1.0)
        runs[label] = dict(zip(seeds, rows, strict=True))
    return runs


def _change(runs: dict, candidate: str, baseline: str, metric: str) -> float:
    """Paired mean change of ``candidate`` against ``baseline`` [%] (negative: lower)."""
    result = paired({s: r[metric] for s, r in runs[candidate].items()},
                    {s: r[metric] for s, r in runs[baseline].items()})
    assert result.n == len(runs[candidate])
    print(f"{candidate} vs {baseline} {metric}: {result.percent:+.1f} % "
          f"[{result.percent_low:+.1f}, {result.percent_high:+.1f}]")
    return result.percent


@pytest.fixture(scope="module")
def observers():
    return _by_seed("paper_observers", {o: ("ssmc", o) for o in ("scfo", "lesof", "leso")})


@pytest.fixture(scope="module")
def fawg():
    return _by_seed("paper_fawg_hover", {c: (c, "scfo") for c in ("ssmc", "pid")}, FAWG_SEEDS)


# -- Table 2: state estimation, SCFO < LESOF < LESO -----------------------------------------
@pytest.mark.xfail(strict=True, reason="pre-registered result: SCFO's θ̂ RMSE +7.9 % [+7.0, "
                   "+8.8] and ẑ RMSE +4.1 % [+2.2, +6.0] above LESO's (ω_o = 30 rad/s)")
@pytest.mark.parametrize("metric", ["est_theta", "est_Z"])
def test_scfo_estimates_the_state_better_than_leso(observers, metric):
    assert _change(observers, "scfo", "leso", metric) < 0.0


@pytest.mark.parametrize("metric", ["est_theta", "est_Z"])
def test_scfo_estimates_the_state_better_than_lesof(observers, metric):
    assert _change(observers, "scfo", "lesof", metric) < 0.0


@pytest.mark.xfail(strict=True, reason="pre-registered result: LESOF's θ̂ RMSE +26.9 % [+25.8, "
                   "+28.0] above LESO's (its fal gain raises the noise it passes)")
def test_lesof_estimates_pitch_better_than_leso(observers):
    assert _change(observers, "lesof", "leso", "est_theta") < 0.0


@pytest.mark.xfail(strict=True, reason="pre-registered result: LESOF's ẑ RMSE +38.3 % [+36.0, "
                   "+40.6] above LESO's (its fal gain raises the noise it passes)")
def test_lesof_estimates_altitude_better_than_leso(observers):
    assert _change(observers, "lesof", "leso", "est_Z") < 0.0


@pytest.mark.xfail(strict=True, reason="pre-registered result: SCFO's sliding-window d̂ RMSE "
                   "+6.5 % [+6.1, +6.8] (d_q) and +87.7 % [+86.0, +89.4] (d_w) above LESO's")
@pytest.mark.parametrize("metric", ["swrmse_d_q", "swrmse_d_w"])
def test_scfo_estimates_the_disturbance_better_than_leso(observers, metric):
    assert _change(observers, "scfo", "leso", metric) < 0.0


# -- Table 3: tracking of the same ESMC --------------------------------------------------------
@pytest.mark.parametrize("metric", ["track_theta", "track_Z"])
def test_scfo_fed_esmc_tracks_better_than_leso_fed(observers, metric):
    assert _change(observers, "scfo", "leso", metric) < 0.0


# -- Table 4: FAWG hover, SSMC vs PID ----------------------------------------------------------
@pytest.mark.parametrize("metric", ["hover_total", "hover_rmse", "hover_max"])
def test_ssmc_hovers_closer_than_pid(fawg, metric):
    assert _change(fawg, "ssmc", "pid", metric) < 0.0


def test_ssmc_tracks_pitch_closer_than_pid(fawg):
    assert _change(fawg, "ssmc", "pid", "track_theta") < 0.0


@pytest.mark.xfail(strict=True, reason="pre-registered result: SSMC's Z tracking RMSE +62.6 % "
                   "[+62.5, +62.6] above the PID's (its d̂ low-pass at λ/4 against the PID's "
                   "derivative on the observer's ŵ)")
def test_ssmc_tracks_altitude_closer_than_pid(fawg):
    assert _change(fawg, "ssmc", "pid", "track_Z") < 0.0
