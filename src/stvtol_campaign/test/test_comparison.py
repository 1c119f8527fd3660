"""The fair observer comparison (README "Fair observer comparison", comparison.py).

Fixed seeds 101–104, simulation-grade noise (0.1× the graph's sensing), ω_o = 20 rad/s for all
observers. Asserted: every observer configuration flies the same trajectory on the same
measurements (the observers are scored on identical data), and SCFO's RMSE is below LESO's on
every seed for d̂_w, q̂, ŵ, and on the seed mean for d̂_q (README: the d̂_q floor). LESOF, its
δ_f sweep and the SCFO ablations are printed, not asserted.
"""

import numpy as np
import pytest

from stvtol_campaign.comparison import (
    ASSERTED_NOISE_SCALE,
    comparison_traces,
    estimation_rmse,
    format_table,
)

SEEDS = (101, 102, 103, 104)


@pytest.fixture(scope="module")
def comparison():
    runs, refused = comparison_traces(SEEDS, ASSERTED_NOISE_SCALE)
    return runs, {name: estimation_rmse(traces) for name, traces in runs.items()}, refused


def test_every_observer_is_scored_on_the_same_data(comparison):
    runs, _, _ = comparison
    scfo, leso = runs["scfo"], runs["leso"]
    # The PID flies on the measurement: the observer changes nothing the plant sees.
    for field in ("truth", "true_disturbance", "command", "position"):
        assert np.array_equal(getattr(scfo, field), getattr(leso, field)), field
    # … while the estimates really are different observers' (and different seeds differ).
    assert not np.array_equal(scfo.estimated_disturbance, leso.estimated_disturbance)
    assert not np.array_equal(scfo.truth[:, 0], scfo.truth[:, 1])


def test_scfo_estimates_better_than_leso(comparison, capsys):
    _, scores, refused = comparison
    with capsys.disabled():
        print("\n" + format_table(scores, SEEDS, refused))
    scfo, leso = scores["scfo"], scores["leso"]
    for key in ("d_w", "q", "w"):
        assert np.all(scfo[key] < leso[key]), (key, scfo[key], leso[key])

    assert np.mean(scfo["d_q"]) < np.mean(leso["d_q"])


def test_every_protocol_observer_was_scored(comparison):
    _, scores, refused = comparison
    # The three protocol observers are always stable at ω_o = 20 rad/s, 200 Hz; a δ_f variant
    # may be refused by the stability check, and then it is listed with the reason.
    assert {"scfo", "leso", "lesof"} <= set(scores)
    assert len(scores) + len(refused) == 3 + 6 + 3
    for score in scores.values():
        for values in score.values():
            assert values.shape == (len(SEEDS),) and np.all(np.isfinite(values))
    # The LESOF at the rule's δ_f is the same observer as the sweep's δ×1 (consistency).
    np.testing.assert_array_equal(scores["lesof"]["d_q"], scores["lesof δ×1"]["d_q"])
