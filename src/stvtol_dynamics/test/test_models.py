"""3-DOF and 6-DOF plant physics (DESIGN.md §5): free fall, hover, reduction, disturbance truth."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stvtol_dynamics import layout as L
from stvtol_dynamics.aerodynamics import aero_coefficients, lateral_loads, longitudinal_loads
from stvtol_dynamics.longitudinal import LongitudinalModel
from stvtol_dynamics.simulator import PlantSimulator
from stvtol_dynamics.six_dof import SixDofModel, rotation_matrices

G = 9.81


@pytest.mark.parametrize("model", ["3dof", "6dof"])
def test_free_fall_gives_g(params, model, zeros3):
    """No thrust, no air: z(t) = ½ g t² exactly (RK4 is exact on a quadratic)."""
    vacuum = params.scaled(air_density=0.0)
    sim = PlantSimulator(vacuum, model, control_period=0.01, physics_substeps=2)
    sim.reset([0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0], [0.0, 0.0, 0.0, 0.0])
    off = np.array([0.0, 0.0, 0.0, 0.0])
    for _ in range(50):
        sim.step(off, zeros3, zeros3)
    lon = sim.ground_truth().longitudinal
    assert lon[L.LON_Z] == pytest.approx(0.5 * G * 0.5**2, rel=1e-12)
    assert lon[L.LON_W] == pytest.approx(G * 0.5, rel=1e-12)
    assert lon[L.LON_X] == pytest.approx(0.0, abs=1e-12)


def test_free_fall_in_air_starts_at_g_and_is_slowed_by_drag(params, zeros3):
    sim = PlantSimulator(params, "3dof")
    sim.reset([0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0], [0.0, 0.0, 0.0, 0.0])
    off = np.zeros(4)
    assert sim.actual_accelerations(off, zeros3, zeros3)[1] == pytest.approx(G, abs=1e-12)
    for _ in range(200):
        sim.step(off, zeros3, zeros3)
    w = sim.ground_truth().longitudinal[L.LON_W]
    assert 0.9 * G < w < G  # 1 s of fall: drag has taken something, but not most


@pytest.mark.parametrize("model", ["3dof", "6dof"])
def test_trimmed_hover_holds_position_for_10_s(params, still_air_trim, model, zeros3):
    """The hover is open-loop unstable (a real eigenvalue ≈ +3.3 /s), so holding 10 s to 1 mm
    needs a trim residual near machine precision."""
    sim = PlantSimulator(params, model)
    sim.reset(still_air_trim.longitudinal_state(), still_air_trim.actuator_state(params))
    command = still_air_trim.command()
    for _ in range(2000):
        sim.step(command, zeros3, zeros3)
    truth = sim.ground_truth()
    assert sim.time == pytest.approx(10.0)
    assert np.linalg.norm(truth.position) < 1e-3
    assert abs(truth.longitudinal[L.LON_PITCH] - still_air_trim.pitch) < 1e-4


def _random_symmetric_states(rng, n):
    lon = np.column_stack([
        rng.uniform(-2, 2, n), rng.uniform(-2, 0, n), rng.uniform(-4, 4, n),
        rng.uniform(-4, 4, n), rng.uniform(0.3, 2.8, n), rng.uniform(-3, 3, n),
    ])
    thrust = rng.uniform(0.0, 3.0, n)
    deflection = rng.uniform(-0.5, 0.5, n)
    actuators = np.column_stack([thrust, thrust, deflection, deflection])
    command = np.column_stack([rng.uniform(-0.6, 0.6, n)] * 2 + [rng.uniform(0, 1, n)] * 2)
    wind = np.column_stack([rng.uniform(-8, 8, n), np.zeros(n), rng.uniform(-2, 2, n)])
    lumped = rng.normal(0, 1, (n, 3))
    return lon, actuators, command, wind, lumped


def test_six_dof_derivative_reduces_to_three_dof(params):
    rng = np.random.default_rng(7)
    lon, actuators, command, wind, lumped = _random_symmetric_states(rng, 200)
    three, six = LongitudinalModel(params), SixDofModel(params)
    d3 = three.derivative(three.make_state(lon, actuators), command, wind, lumped)
    d6 = six.derivative(six.make_state(lon, actuators), command, wind, lumped)
    np.testing.assert_allclose(d6[:, [0, 2, 3, 5, 11]], d3[:, [0, 1, 2, 3, 5]], atol=1e-10,
                               rtol=1e-12)
    np.testing.assert_allclose(d6[:, L.SIX_RIGID_SIZE:], d3[:, L.LON_RIGID_SIZE:], atol=1e-12)
    # No lateral motion is created: ṗ_E = v̇_E = ṗ = ṙ = 0.
    np.testing.assert_allclose(d6[:, [1, 4, 10, 12]], 0.0, atol=1e-12)


def test_six_dof_trajectory_equals_three_dof_for_symmetric_inputs(params, still_air_trim):
    """1.5 s with a symmetric time-varying command and a longitudinal wind (open loop, so the
    unstable hover mode makes it a sensitive comparison)."""
    sims = {m: PlantSimulator(params, m) for m in ("3dof", "6dof")}
    for sim in sims.values():
        sim.reset(still_air_trim.longitudinal_state(), still_air_trim.actuator_state(params))
    base = still_air_trim.command()
    for k in range(300):
        t = k * 0.005
        command = base + np.array([0.01, 0.01, 0.02, 0.02]) * np.sin(2 * np.pi * 0.7 * t)
        wind = np.array([-1.0 * np.sin(0.5 * t), 0.0, 0.3])
        lumped = np.array([0.1, -0.2, 0.05 * np.cos(t)])
        for sim in sims.values():
            sim.step(command, wind, lumped)
    three, six = (sims[m].ground_truth() for m in ("3dof", "6dof"))
    difference = six.longitudinal - three.longitudinal
    difference[L.LON_PITCH] = np.angle(np.exp(1j * difference[L.LON_PITCH]))  # θ mod 2π
    np.testing.assert_allclose(difference, 0.0, atol=1e-9)
    assert np.max(np.abs(three.longitudinal[:4])) > 0.1  # it really moved
    assert abs(three.longitudinal[L.LON_PITCH] - still_air_trim.pitch) > 0.05


def test_true_disturbance_equals_injected_lumped_disturbance(params, still_air_trim, zeros3):
    """With the actuators settled on the command and no wind, d is exactly what was injected."""
    for model in ("3dof", "6dof"):
        sim = PlantSimulator(params, model)
        sim.reset(still_air_trim.longitudinal_state(), still_air_trim.actuator_state(params))
        injected = np.array([0.4, -0.7, 2.5])
        d = sim.true_disturbance(still_air_trim.command(), zeros3, injected)
        np.testing.assert_allclose(d, injected, atol=1e-12)
        # Wind shows up as disturbance: a 3 m/s belly wind pushes the vehicle toward −x.
        d_wind = sim.true_disturbance(still_air_trim.command(), np.array([-3.0, 0, 0]), zeros3)
        assert d_wind[L.D_U] < -0.5


def test_true_disturbance_includes_actuator_lag(params, still_air_trim, zeros3):
    sim = PlantSimulator(params, "3dof")
    sim.reset(still_air_trim.longitudinal_state(), still_air_trim.actuator_state(params))
    command = still_air_trim.command() + np.array([0.0, 0.0, 0.2, 0.2])
    d = sim.true_disturbance(command, zeros3, zeros3)
    # The thrust has not risen yet: the nominal model expects 2·0.2·3 N more upward force.
    expected_missing = -(2 * 0.2 * 3.0) * np.sin(still_air_trim.pitch) / params.mass
    assert d[L.D_W] == pytest.approx(-expected_missing, rel=0.05)


def test_aero_envelope_and_zero_airspeed(params):
    alpha = np.linspace(-np.pi, np.pi, 2001)
    lift, drag, moment = aero_coefficients(alpha, params)
    assert np.all(np.isfinite(lift + drag + moment))
    assert np.all(drag > 0)
    small = np.abs(alpha) < np.radians(5)
    np.testing.assert_allclose(lift[small], 0.05 + 3.5 * alpha[small], rtol=1e-3, atol=1e-4)
    at_90 = np.argmin(np.abs(alpha - np.pi / 2))
    assert drag[at_90] == pytest.approx(0.03 + 2.0, rel=1e-3)  # flat plate broadside
    assert abs(lift[at_90]) < 1e-2
    assert np.max(np.abs(np.diff(lift))) < 0.05  # blended: no jump at stall
    zero = np.float64(0.0)
    x, z, m = longitudinal_loads(zero, zero, np.float64(5.0), zero, zero, zero, zero, params)
    assert (x, z, m) == (0.0, 0.0, 0.0)  # damping vanishes (no 0/0) at V = 0
    y, roll, yaw = lateral_loads(zero, zero, zero, np.float64(3.0), np.float64(3.0), params)
    assert (y, roll, yaw) == (0.0, 0.0, 0.0)


def test_pitch_damping_opposes_pitch_rate(params):
    speed = np.float64(8.0)
    zero = np.float64(0.0)
    _, _, m_pos = longitudinal_loads(speed, zero, np.float64(1.0), zero, zero, zero, zero, params)
    _, _, m_neg = longitudinal_loads(speed, zero, np.float64(-1.0), zero, zero, zero, zero, params)
    expected = 0.25 * 1.225 * 8.0 * 0.085 * 0.16**2 * -1.5 * 2.0
    assert m_pos - m_neg == pytest.approx(expected, rel=1e-9)


def test_six_dof_roll_and_yaw_authority(params, still_air_trim):
    """Opposite deflections roll (body x), differential thrust yaws (body z), DESIGN §8 signs."""
    six = SixDofModel(params)
    lon = still_air_trim.longitudinal_state()
    thrust, defl = still_air_trim.actuator_state(params)[[0, 2]]
    roll_state = six.make_state(lon, [thrust, thrust, defl + 0.1, defl - 0.1])
    yaw_state = six.make_state(lon, [thrust + 0.2, thrust - 0.2, defl, defl])
    command = still_air_trim.command()
    zeros = np.zeros(3)
    roll_rates = six.derivative(roll_state, command, zeros, zeros)[L.SIX_RATES]
    yaw_rates = six.derivative(yaw_state, command, zeros, zeros)[L.SIX_RATES]
    assert roll_rates[0] > 1.0 and abs(roll_rates[0]) > 10 * abs(roll_rates[2])
    expected_yaw = 0.12 * 0.4 * np.cos(defl) / params.inertia_zz
    assert yaw_rates[2] == pytest.approx(expected_yaw, rel=0.02)


def test_rotation_matrices_match_scipy():
    quaternions = Rotation.random(50, random_state=3).as_quat()
    np.testing.assert_allclose(rotation_matrices(quaternions),
                               Rotation.from_quat(quaternions).as_matrix(), atol=1e-14)


def test_batch_row_equals_single_run(params, still_air_trim):
    rng = np.random.default_rng(11)
    lon, actuators, command, wind, lumped = _random_symmetric_states(rng, 8)
    batch = PlantSimulator(params, "6dof")
    batch.reset(lon, actuators)
    single = PlantSimulator(params, "6dof")
    single.reset(lon[3], actuators[3])
    for _ in range(20):
        batch.step(command, wind, lumped)
        single.step(command[3], wind[3], lumped[3])
    np.testing.assert_allclose(batch.state[3], single.state, rtol=0, atol=1e-13)
