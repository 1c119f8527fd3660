"""3-DOF and 6-DOF plant physics (docs/design.md §5): free fall, hover, reduction, disturbance."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stvtol_dynamics import kernels as K
from stvtol_dynamics import layout as L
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
    """The still-air hover has no aerodynamic restoring force (φ-theory's loads are quadratic in
    the airspeed): its rigid-body modes are integrators, so holding 10 s to 1 mm needs a trim
    residual near machine precision."""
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


def test_loads_vanish_at_zero_airspeed_and_thrust(params):
    """No air motion, no rotation, no thrust: no load (and no 0/0)."""
    c = K.vehicle_constants(params)
    zero = 0.0
    eta = K.dynamic_speed(c, zero, zero, zero, zero, zero, zero)
    assert eta == 0.0
    assert K.longitudinal_loads(c, zero, zero, zero, zero, zero, 0.3, -0.2, eta) == (
        0.0, 0.0, 0.0)
    assert K.lateral_loads(c, zero, zero, zero, zero, zero, 0.3, -0.2, eta) == (0.0, 0.0, 0.0)


def test_pitch_damping_opposes_pitch_rate_and_vanishes_with_airspeed(params):
    """M(q) − M(−q) = −2·½ρSη c̄² φ_q q: linear in V, so the damping derivative → 0 as V → 0."""
    c = K.vehicle_constants(params)
    zero = 0.0
    for speed in (8.0, 1.0, 1e-3):
        eta_pos = K.longitudinal_dynamic_speed(c, speed, zero, 1e-3)
        eta_neg = K.longitudinal_dynamic_speed(c, speed, zero, -1e-3)
        _, _, m_pos = K.longitudinal_loads(c, speed, zero, 1e-3, zero, zero, zero, zero, eta_pos)
        _, _, m_neg = K.longitudinal_loads(c, speed, zero, -1e-3, zero, zero, zero, zero,
                                           eta_neg)
        eta = np.sqrt(speed**2 + 0.0039 * (0.16 * 1e-3) ** 2)
        expected = -0.5 * 1.225 * 0.085 * eta * 0.16**2 * 0.75 * 2e-3
        assert m_pos - m_neg == pytest.approx(expected, rel=1e-9)
        assert m_pos < 0.0 < m_neg


def test_six_dof_roll_and_yaw_authority(params, still_air_trim):
    """Opposite deflections roll (body x), differential thrust yaws (body z) (docs/design.md §8).

    The wing behind each propeller straightens the tilted wash (φ-theory's interaction term
    ½(S_wet/S_p)C_dπ/2 T sin δ at the same lateral arm), which takes that fraction of the roll
    moment; the wash drag ½(S_wet/S_p)C_d0 T takes its fraction of the yaw moment."""
    six = SixDofModel(params)
    lon = still_air_trim.longitudinal_state()
    thrust, defl = still_air_trim.actuator_state(params)[[0, 2]]
    roll_state = six.make_state(lon, [thrust, thrust, defl + 0.1, defl - 0.1])
    yaw_state = six.make_state(lon, [thrust + 0.2, thrust - 0.2, defl, defl])
    command = still_air_trim.command()
    zeros = np.zeros(3)
    roll_rates = six.derivative(roll_state, command, zeros, zeros)[L.SIX_RATES]
    yaw_rates = six.derivative(yaw_state, command, zeros, zeros)[L.SIX_RATES]
    wash = 0.5 * (0.2032 * 0.16) / (np.pi * 0.2032**2 / 4)  # ½ S_wet/S_p
    roll_thrust = 0.12 * thrust * (np.sin(defl + 0.1) - np.sin(defl - 0.1))
    expected_roll = roll_thrust * (1 - wash * 1.5) / params.inertia_xx
    assert roll_rates[0] == pytest.approx(expected_roll, rel=1e-9)
    assert roll_rates[0] > 1.0 and abs(roll_rates[1]) < 1e-9
    expected_yaw = 0.12 * 0.4 * np.cos(defl) * (1 - wash * 0.03) / params.inertia_zz
    assert yaw_rates[2] == pytest.approx(expected_yaw, rel=1e-9)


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
    assert np.array_equal(batch.state[3], single.state)  # the same rows kernel: bit for bit
