"""Gain design from ω_o and the discrete stability check (docs/design.md §7)."""

import numpy as np
import pytest
import scipy.linalg

from stvtol_control.gains import (
    ObserverStabilityError,
    check_discrete_stability,
    discrete_spectral_radius,
    error_matrix,
    leso_gains,
    scfo_channel_gains,
    scfo_channel_matrix,
    scfo_gains,
)
from stvtol_control.observers import LESO, LESOF, SCFO, ObserverConfig

DT = 0.005


def test_leso_and_zero_jacobian_scfo_gains_are_the_binomial_ones():
    w = 17.0
    np.testing.assert_allclose(leso_gains(w), [3 * w, 3 * w**2, w**3])
    np.testing.assert_allclose(scfo_channel_gains(w), [4 * w, 6 * w**2, 4 * w**3, w**4],
                               rtol=1e-12)


def test_hover_jacobian_design_places_every_pole_at_minus_omega(model):
    j1, j2 = model.hover_jacobians()
    w = 20.0
    gains = scfo_gains(w, j1, j2)
    for c in range(2):
        closed = scfo_channel_matrix(j1[c, c], j2[c, c])
        closed[:, 0] -= gains[c]
        # Repeated roots are ill-conditioned as eigenvalues: compare the polynomial instead.
        np.testing.assert_allclose(np.poly(closed), np.poly([-w] * 4), rtol=1e-9)
    # The design sees the Jacobians: a damping term j₂ moves the gains off the binomial ones
    # (still-air hover has j₂ ≈ 0 with the φ-theory aerodynamics, so use one explicitly).
    damped = scfo_channel_gains(w, j1=0.0, j2=-0.8)
    assert damped[0] != pytest.approx(4 * w, rel=1e-6)
    closed = scfo_channel_matrix(0.0, -0.8)
    closed[:, 0] -= damped
    np.testing.assert_allclose(np.poly(closed), np.poly([-w] * 4), rtol=1e-9)


def test_place_poles_route_agrees_with_ackermann_for_distinct_poles():
    w, ratios = 15.0, (1.0, 1.3, 1.7, 2.2)
    placed = scfo_channel_gains(w, j1=-0.4, j2=-0.8, pole_ratios=ratios)
    a = error_matrix(np.stack([placed, placed]), np.eye(2) * -0.4, np.eye(2) * -0.8)
    eigenvalues = np.sort(np.real(scipy.linalg.eigvals(a)))
    np.testing.assert_allclose(eigenvalues, np.sort(np.repeat(-w * np.array(ratios), 2)),
                               rtol=1e-8)


@pytest.mark.parametrize("cls", [LESO, SCFO, LESOF])
def test_default_observers_are_stable_and_a_too_high_bandwidth_is_refused(model, cls):
    observer = cls(model, ObserverConfig(omega=20.0, dt=DT))
    assert observer.spectral_radius < 0.999
    with pytest.raises(ObserverStabilityError, match=r"unstable at Δt = 0.005 s .*ρ\(Φ\)"):
        cls(model, ObserverConfig(omega=400.0, dt=DT))
    # The same bandwidth is fine at a higher rate: the check is about ω_o·Δt.
    assert cls(model, ObserverConfig(omega=100.0, dt=DT / 10)).spectral_radius < 1.0


def test_update_with_a_longer_period_rechecks_stability(model):
    observer = SCFO(model, ObserverConfig(omega=60.0, dt=DT))
    with pytest.raises(ObserverStabilityError, match="Δt = 0.02"):
        observer.update([1.5, 0.0], model.reference_input, 0.02)


def test_invalid_gain_inputs_are_refused():
    with pytest.raises(ObserverStabilityError, match="must be > 0"):
        leso_gains(0.0)
    with pytest.raises(ObserverStabilityError, match="pole_ratios"):
        scfo_channel_gains(10.0, pole_ratios=(1.0, -1.0, 1.0, 1.0))
    with pytest.raises(ObserverStabilityError, match="non-finite"):
        check_discrete_stability("x", np.full((2, 3), np.nan), DT)


def test_stability_bounds_at_200_hz(model, capsys):
    """Measures (and states) the largest stable ω_o·Δt of each design at 200 Hz."""
    j1, j2 = model.hover_jacobians()
    bounds = {}
    for name, design in {"leso": lambda w: np.tile(leso_gains(w), (2, 1)),
                         "scfo": lambda w: scfo_gains(w, j1, j2)}.items():
        omegas = np.arange(1.0, 400.0, 1.0)
        stable = [w for w in omegas if discrete_spectral_radius(
            design(w), DT, *((j1, j2) if name == "scfo" else (None, None))) < 0.999]
        bounds[name] = max(stable)
        assert stable == list(omegas[:len(stable)])  # one contiguous stable range
    with capsys.disabled():
        print(f"\nlargest stable ω_o at 200 Hz: LESO {bounds['leso']:.0f} rad/s "
              f"(ω_o·Δt={bounds['leso'] * DT:.2f}), SCFO {bounds['scfo']:.0f} rad/s "
              f"(ω_o·Δt={bounds['scfo'] * DT:.2f})")
    assert 20.0 < bounds["scfo"] < bounds["leso"]
