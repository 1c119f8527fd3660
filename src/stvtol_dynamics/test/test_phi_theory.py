"""φ-theory wing loads (Lustosa 2019): closed forms by hand, smoothness over 360° and V → 0,
3-DOF ≡ 6-DOF at the load level.

The hand computations use the values of ``config/vehicle.yaml`` written out as literals and the
classical wind-axis route (α, C_L, C_D, C_m → body X, Z, M), not the body-axis Φ products of
:mod:`stvtol_dynamics.kernels.aerodynamics` (whose scalar kernels are applied element-wise
over arrays here by ``numpy.vectorize``).
"""

import math

import numpy as np
import pytest

from stvtol_dynamics import kernels as K


def _elementwise(kernel, outputs):
    """``kernel(c, *values)`` over broadcast arrays, the parameters last (test adaptor)."""
    vectorized = np.vectorize(lambda c, *values: kernel(c, *values), otypes=[float] * outputs,
                              excluded={0})

    def call(*args):
        *values, params = args
        result = vectorized(K.vehicle_constants(params), *values)
        return result[()] if outputs == 1 else tuple(r[()] for r in result)
    return call


dynamic_speed = _elementwise(K.dynamic_speed, 1)
longitudinal_dynamic_speed = _elementwise(K.longitudinal_dynamic_speed, 1)
wash_forces = _elementwise(K.wash_forces, 2)
lateral_loads = _elementwise(K.lateral_loads, 3)
_loads = _elementwise(K.longitudinal_loads, 3)


def longitudinal_loads(u, w, q, thrust_l, thrust_r, defl_l, defl_r, params, eta=None):
    """X, Z, M with the longitudinal η unless the 6-DOF ``eta`` is given."""
    if eta is None:
        eta = longitudinal_dynamic_speed(u, w, q, params)
    return _loads(u, w, q, thrust_l, thrust_r, defl_l, defl_r, eta, params)

RHO, S, CHORD, SPAN = 1.225, 0.085, 0.16, 0.56
CD0, CD90, CY0, MARGIN = 0.03, 1.5, 0.1, 0.10
OFFSET = -MARGIN * CHORD  # Δr: aerodynamic centre 1.6 cm behind the CG
WASH = 0.5 * (0.2032 * 0.16) / (math.pi * 0.2032**2 / 4)  # ½ S_wet / S_p


def _by_hand(speed: float, alpha: float) -> tuple[float, float, float]:
    """Body X, Z [N], M [N·m] of the free stream at angle of attack α, by the wind-axis route:
    C_L = (C_dπ/2 − C_d0) sin α cos α, C_D = C_d0 cos²α + C_dπ/2 sin²α, C_m = (Δr/c̄) C_dπ/2 sin α;
    X = L sin α − D cos α, Z = −L cos α − D sin α, M = q̄ S c̄ C_m."""
    dynamic_pressure_area = 0.5 * RHO * speed**2 * S
    lift = dynamic_pressure_area * (CD90 - CD0) * math.sin(alpha) * math.cos(alpha)
    drag = dynamic_pressure_area * (CD0 * math.cos(alpha) ** 2 + CD90 * math.sin(alpha) ** 2)
    moment = dynamic_pressure_area * CHORD * (OFFSET / CHORD) * CD90 * math.sin(alpha)
    return (lift * math.sin(alpha) - drag * math.cos(alpha),
            -lift * math.cos(alpha) - drag * math.sin(alpha), moment)


@pytest.mark.parametrize("speed, alpha_deg", [(6.0, 45.0), (4.0, 90.0), (3.0, 150.0),
                                              (5.0, -30.0), (2.0, 0.0)])
def test_free_stream_loads_equal_the_hand_computation(params, speed, alpha_deg):
    alpha = math.radians(alpha_deg)
    u, w = speed * math.cos(alpha), speed * math.sin(alpha)
    loads = longitudinal_loads(u, w, 0.0, 0.0, 0.0, 0.0, 0.0, params)
    np.testing.assert_allclose(loads, _by_hand(speed, alpha), rtol=1e-12, atol=1e-15)


def test_broadside_and_45_degree_numbers(params):
    """Two attitudes in plain numbers: broadside at 4 m/s, 45° at 6 m/s."""
    x, z, m = longitudinal_loads(0.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0, params)
    assert x == 0.0
    assert z == pytest.approx(-0.5 * 1.225 * 16 * 0.085 * 1.5, rel=1e-12)  # −1.2495 N
    assert m == pytest.approx(0.016 * z, rel=1e-12)  # M = −Δr·Z: Z acts 1.6 cm behind the CG
    root_half = math.sqrt(0.5)
    x, z, m = longitudinal_loads(6 * root_half, 6 * root_half, 0.0, 0.0, 0.0, 0.0, 0.0, params)
    q_s = 0.5 * 1.225 * 36 * 0.085  # 1.87425 N
    assert x == pytest.approx(-q_s * 0.03 * root_half, rel=1e-12)
    assert z == pytest.approx(-q_s * 1.5 * root_half, rel=1e-12)
    assert m == pytest.approx(q_s * -0.016 * 1.5 * root_half, rel=1e-12)


def test_wash_of_a_tilted_propeller_by_hand(params):
    """Hover (no free stream): each unit's wash −½(S_wet/S_p)Φ^(fv)T along its tilted axis."""
    thrust, deflection = 1.4, math.radians(20.0)
    x, z, m = longitudinal_loads(0.0, 0.0, 0.0, thrust, 0.0, deflection, 0.0, params)
    assert WASH == pytest.approx(0.5 * 4 * 0.16 / (math.pi * 0.2032), rel=1e-12)  # 0.501
    assert x == pytest.approx(-WASH * CD0 * thrust * math.cos(deflection), rel=1e-12)
    assert z == pytest.approx(WASH * CD90 * thrust * math.sin(deflection), rel=1e-12)
    assert m == pytest.approx(-OFFSET * z, rel=1e-12)
    # The wing takes back ½(S_wet/S_p)C_dπ/2 = 75 % of the tilted thrust's normal component.
    assert z / (thrust * math.sin(deflection)) == pytest.approx(0.7519, abs=1e-4)
    assert wash_forces(thrust, deflection, params.scaled(air_density=0.0)) == (0.0, 0.0)


def test_sideslip_loads_by_hand(params):
    """Pure side flow at 4 m/s: Y = −q̄S C_y0; the yaw moment of Y acting at the aerodynamic
    centre, N = Δr·Y (weathercock: the nose turns into the relative wind); no roll."""
    eta = dynamic_speed(0.0, 4.0, 0.0, 0.0, 0.0, 0.0, params)
    y, roll, yaw = lateral_loads(4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, eta, params)
    assert y == pytest.approx(-0.5 * 1.225 * 16 * 0.085 * 0.1, rel=1e-12)
    assert yaw == pytest.approx(OFFSET * y, rel=1e-12) and yaw > 0.0
    assert roll == 0.0


def _loads_around_the_circle(params, speed, count, thrust=0.0, deflection=0.0, rate=0.0):
    alpha = np.linspace(-np.pi, np.pi, count)
    u, w = speed * np.cos(alpha), speed * np.sin(alpha)
    t, d, q = (np.full_like(alpha, v) for v in (thrust, deflection, rate))
    return alpha, np.stack(longitudinal_loads(u, w, q, t, t, d, d, params))


@pytest.mark.parametrize("thrust, deflection, rate", [(0.0, 0.0, 0.0), (1.5, 0.3, 0.8)])
def test_loads_are_smooth_over_360_degrees(params, thrust, deflection, rate):
    """At fixed airspeed every load is a first-degree trigonometric polynomial of α (η = V):
    periodic, and its second differences are bounded by the amplitude (|f''| ≤ |f − mean|),
    which a stall blend, an atan2 branch cut or a sign switch would break by orders."""
    count = 7201
    alpha, loads = _loads_around_the_circle(params, 4.0, count, thrust, deflection, rate)
    h = alpha[1] - alpha[0]
    np.testing.assert_allclose(loads[:, 0], loads[:, -1], rtol=0, atol=1e-14)
    assert np.all(np.isfinite(loads))
    for row in loads:
        amplitude = np.max(np.abs(row - row.mean())) + 1e-300
        assert np.max(np.abs(np.diff(row))) <= 1.01 * amplitude * h
        assert np.max(np.abs(np.diff(row, 2))) / h**2 <= 1.01 * amplitude


def test_loads_and_their_jacobian_vanish_continuously_as_the_airspeed_goes_to_zero(params):
    """C¹ at V = 0: |loads| ≤ c V² and the Jacobian ∂(X, Z, M)/∂(u, w, q) ≤ c V in every
    direction, down to V = 1e-6; exactly zero (no 0/0, no NaN) at V = 0."""
    directions = np.linspace(-np.pi, np.pi, 73)

    def jacobian(u, w, q, step):
        columns = []
        for k in range(3):
            plus, minus = [u, w, q], [u, w, q]
            plus[k] = plus[k] + step
            minus[k] = minus[k] - step
            difference = (np.stack(longitudinal_loads(*plus, 0, 0, 0, 0, params))
                          - np.stack(longitudinal_loads(*minus, 0, 0, 0, 0, params)))
            columns.append(difference / (2 * step))
        return np.stack(columns, axis=-1)

    for speed in (1.0, 1e-2, 1e-4, 1e-6):
        u, w = speed * np.cos(directions), speed * np.sin(directions)
        q = speed * np.sin(3 * directions)  # a pitch rate of the same order
        loads = np.stack(longitudinal_loads(u, w, q, 0, 0, 0, 0, params))
        assert np.max(np.abs(loads)) <= 0.2 * speed**2
        assert np.max(np.abs(jacobian(u, w, q, 1e-3 * speed))) <= 0.4 * speed
    zero = longitudinal_loads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, params)
    assert zero == (0.0, 0.0, 0.0)
    batch_zero = np.stack(longitudinal_loads(*(np.zeros(3),) * 7, params))
    np.testing.assert_array_equal(batch_zero, 0.0)


def test_six_dof_loads_equal_three_dof_loads_for_symmetric_motion(params):
    """v = p = r = 0 and equal units: the 6-DOF η is the longitudinal one bit for bit, the
    longitudinal loads are identical and the lateral ones exactly zero."""
    rng = np.random.default_rng(5)
    n = 500
    u, w, q = rng.uniform(-9, 9, n), rng.uniform(-9, 9, n), rng.uniform(-4, 4, n)
    thrust, deflection = rng.uniform(0, 3, n), rng.uniform(-0.5, 0.5, n)
    zeros = np.zeros(n)
    eta6 = dynamic_speed(u, zeros, w, zeros, q, zeros, params)
    np.testing.assert_array_equal(eta6, longitudinal_dynamic_speed(u, w, q, params))
    three = longitudinal_loads(u, w, q, thrust, thrust, deflection, deflection, params)
    six = longitudinal_loads(u, w, q, thrust, thrust, deflection, deflection, params, eta=eta6)
    np.testing.assert_array_equal(np.stack(six), np.stack(three))
    lateral = lateral_loads(zeros, zeros, zeros, thrust, thrust, deflection, deflection, eta6,
                            params)
    np.testing.assert_array_equal(np.stack(lateral), 0.0)


def test_lateral_damping_opposes_the_rates(params):
    """At 5 m/s axial flow: L = −kη b² φ_p p and N = −kη b² φ_r r (plus the side force of the
    yaw rate at the aerodynamic centre, Y = −kη C_y0 Δr r)."""
    for rate in (0.5, -0.5):
        eta = dynamic_speed(5.0, 0.0, 0.0, rate, 0.0, rate, params)
        y, roll, yaw = lateral_loads(0.0, rate, rate, 0.0, 0.0, 0.0, 0.0, eta, params)
        k_eta = 0.5 * 1.225 * 0.085 * eta
        assert roll == pytest.approx(-k_eta * 0.56**2 * 0.2 * rate, rel=1e-12)
        assert yaw == pytest.approx(-k_eta * 0.56**2 * 0.025 * rate, rel=1e-12)
        assert y == pytest.approx(-k_eta * 0.1 * OFFSET * rate, rel=1e-12)
        assert roll * rate < 0 and yaw * rate < 0
