"""The wind kernels against references that share no code with them (issue 17): SciPy's
``expm`` (Van Loan) for the shaping-filter discretisation, the OU closed-form moments, a
test-local transcription of the FAWG jet formula (docs/design.md §6 (3)); and batch row i ==
the same seed run alone, bit for bit, through the rows kernels."""

import math

import numpy as np
import pytest
import scipy.linalg

from stvtol_wind.dryden_wind import DrydenWind, DrydenWindParameters
from stvtol_wind.fawg_flow import FanJetFlow
from stvtol_wind.fawg_generator import FanArraySettings, FanArrayWindGenerator
from stvtol_wind.fawg_geometry import FanArrayGeometry
from stvtol_wind.fawg_profile import load_profile
from stvtol_wind.noise import RowNormals
from stvtol_wind.ou import OrnsteinUhlenbeck
from stvtol_wind.shaping_filters import FIRST_ORDER, SECOND_ORDER, NormalisedFilter

GUSTS = "gusts"  # shipped profile with per-fan OU turbulence


def van_loan(A, B, r):
    """(Φ, Q) over r by one expm of [[−A, BBᵀ], [0, Aᵀ]]·r (Van Loan 1978, Thm. 1)."""
    n = A.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n] = -A
    block[:n, n:] = B @ B.T
    block[n:, n:] = A.T
    e = scipy.linalg.expm(block * r)
    phi = e[n:, n:].T
    return phi, phi @ e[:n, n:]


@pytest.mark.parametrize("order", [FIRST_ORDER, SECOND_ORDER])
@pytest.mark.parametrize("r", [1e-3, 0.05, 0.7, 1.0, 1.3, 4.0])
def test_discretisation_matches_van_loan_expm(order, r):
    # Filters from scipy's to_ss (A, B) — not the kernel's hard-coded closed form.
    normalised = NormalisedFilter(order)
    phi_ref, q_ref = van_loan(normalised.A, normalised.B, r)
    phi, factor = normalised.discretise(np.array([r]))
    # The block exponential holds e^{+r} and e^{−r} parts: expm's own error on the small
    # ones is ~ε·e^{2r} (the reference's asymmetry shows it), hence the tolerance.
    atol = 2e-15 * math.exp(2.0 * r)
    np.testing.assert_allclose(phi[0], phi_ref, rtol=0, atol=atol)
    np.testing.assert_allclose(factor[0] @ factor[0].T, q_ref, rtol=1e-10, atol=atol)


def test_second_order_covariance_at_tiny_steps_follows_its_taylor_series():
    # Q(r) = ∫₀^r e^{As}BBᵀe^{Aᵀs} ds with e^{As}B = e^{−s}(1 − s, s): to leading orders
    # Q₁₁ = r − 2r² + …, Q₁₂ = r²/2 − …, Q₂₂ = r³/3 − r⁴/2 + … (hand expansion).
    r = 1e-5
    phi, factor = NormalisedFilter(SECOND_ORDER).discretise(np.array([r]))
    q = factor[0] @ factor[0].T
    assert q[0, 0] == pytest.approx(r - 2 * r**2 + 7 / 3 * r**3, rel=1e-9)
    assert q[0, 1] == pytest.approx(r**2 / 2 - r**3, rel=1e-6)
    assert np.linalg.det(q) > 0.0  # the tiny eigenvalue (~r⁴/12) is resolved, not lost


def test_ou_one_step_moments_match_the_closed_form():
    # z_{k+1} | z_k ~ N(a z_k, 1 − a²), a = exp(−Δt/T): E[z₁z₀] = a, Var z₁ = 1 (stationary).
    rows, T = 20000, np.array([0.3, 1.0, 4.0])
    process = OrnsteinUhlenbeck(1.0, T, RowNormals(np.arange(rows)), width=3)
    z0 = process.value.copy()
    dt = 0.2
    z1 = process.step(dt)
    a = np.exp(-dt / T)
    # std of a sample correlation ≈ 1/√N = 0.007: tolerance 0.03; of a variance ≈ 1 %: 5 %
    np.testing.assert_allclose(np.mean(z0 * z1, axis=0), a, atol=0.03)
    np.testing.assert_allclose(np.var(z1, axis=0), 1.0, rtol=0.05)


def jet_reference(geometry, k, position, speeds):
    """docs/design.md §6 (3) transcribed on plain floats: Gaussian jets adding momentum."""
    beta = math.radians(geometry.azimuth_deg)
    x = math.cos(beta) * position[0] + math.sin(beta) * position[1]
    y = -math.sin(beta) * position[0] + math.cos(beta) * position[1]
    z = position[2]
    p, (x_w, y_c, z_c) = geometry.fan_pitch, geometry.wall_center_ned
    rows, cols = geometry.rows, geometry.cols
    d = x_w - x
    if d < 0.0:
        return np.zeros(3)
    b0 = p * math.sqrt(2.0 / math.pi)
    b = b0 + k * d
    total = 0.0
    for j in range(rows):
        for c in range(cols):
            y_i = y_c + (c - (cols - 1) / 2) * p
            z_i = z_c - (j - (rows - 1) / 2) * p
            r = math.hypot(y - y_i, z - z_i)
            if r <= 3.0 * b:
                total += speeds[j][c] ** 2 * (b0 / b) ** 2 * math.exp(-2.0 * r**2 / b**2)
    magnitude = math.sqrt(total)
    return np.array([-magnitude * math.cos(beta), -magnitude * math.sin(beta), 0.0])


@pytest.mark.parametrize("azimuth", [0.0, 30.0])
def test_jet_flow_at_a_point_matches_the_documented_formula(azimuth):
    geometry = FanArrayGeometry(module_rows=2, module_cols=3, azimuth_deg=azimuth)
    flow = FanJetFlow(geometry, spread_rate=0.13)
    rng = np.random.default_rng(8)
    speeds = rng.uniform(0.0, 9.0, (geometry.rows, geometry.cols))
    beta = math.radians(azimuth)
    turn = np.array([[math.cos(beta), -math.sin(beta), 0], [math.sin(beta), math.cos(beta), 0],
                     [0, 0, 1]])
    wall_points = np.column_stack([rng.uniform(-1.5, 1.6, 40), rng.uniform(-0.5, 0.5, 40),
                                   rng.uniform(-1.4, -0.6, 40)])
    for point in wall_points @ turn.T:  # points around the (turned) wall, some behind it
        expected = jet_reference(geometry, 0.13, point, speeds)
        np.testing.assert_allclose(flow.wind_at(point, speeds), expected, rtol=1e-12,
                                   atol=1e-13)


def test_dryden_step_at_batch_row_equals_the_same_seed_alone():
    parameters = DrydenWindParameters(wind_speed_20ft=7.0, mean_wind_speed=1.5,
                                      mean_wind_from_direction=0.4, altitude_offset=0.5)
    rng = np.random.default_rng(12)
    batch = DrydenWind(parameters, np.array([2, 9, 4]), altitude_m=0.5)
    alone = DrydenWind(parameters, 9, altitude_m=0.5)
    for k in range(300):
        position, velocity = rng.normal(0, 1, (3, 3)), rng.normal(0, 3, (3, 3))
        dt = 0.0 if k == 0 else 0.005
        np.testing.assert_array_equal(batch.step_at(dt, position, velocity)[1],
                                      alone.step_at(dt, position[1], velocity[1]))
    np.testing.assert_array_equal(batch.turbulence[1], alone.turbulence)


def test_fawg_batch_row_equals_the_same_seed_alone_with_turbulence():
    geometry = FanArrayGeometry(azimuth_deg=15.0)
    profile = load_profile(GUSTS)
    assert profile.turbulence.intensity > 0.0
    batch = FanArrayWindGenerator(geometry, profile, FanArraySettings(), seeds=np.array([5, 6]))
    alone = FanArrayWindGenerator(geometry, profile, FanArraySettings(), seeds=6)
    rng = np.random.default_rng(2)
    for t_ns in range(0, 3_000_000_000, 5_000_000):
        batch.advance(t_ns)
        alone.advance(t_ns)
        position = np.array([rng.uniform(0.0, 1.0), rng.uniform(-0.3, 0.3), -1.0])
        np.testing.assert_array_equal(batch.duty[1], alone.duty)
        np.testing.assert_array_equal(batch.wind_at(np.stack([position, position]))[1],
                                      alone.wind_at(position))
    assert np.any(alone.outlet_speeds > 0.0)
