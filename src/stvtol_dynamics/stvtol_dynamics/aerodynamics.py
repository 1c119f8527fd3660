"""Full-envelope aerodynamics (DESIGN.md §5; Beard & McLain, *Small Unmanned Aircraft*, §4.2).

Lift, drag and pitch-moment coefficients blend the linear (attached-flow) model with a flat
plate through the sigmoid σ(α) with stall angle α₀ and transition rate M, valid for the whole
α ∈ [−π, π] range:

    σ(α)  = 1 − s(−M(α−α₀))·s(M(α+α₀)),            s(x) = 1/(1 + e⁻ˣ)
    C_L   = (1−σ)(C_L0 + C_Lα α) + σ·2 sgn(α) sin²α cos α
    C_D   = C_D0 + (1−σ)(C_L0 + C_Lα α)²/(π e AR) + σ·2 sin²α
    C_m   = (1−σ)(C_m0 + C_mα α) + σ·C_mα sin α     (assumed flat-plate moment, continuous at α₀)

Forces are written with products of velocity components (q̄ cos α = ½ρV·u_a), so nothing is
divided by the airspeed and every term vanishes smoothly as V → 0; pitch damping
q̄ S c̄ C_mq (c̄ q / 2V) is computed as ¼ρ V S c̄² C_mq q for the same reason.

All functions take scalars (one run, evaluated with ``math``) or arrays broadcasting over any
leading batch shape (:mod:`stvtol_dynamics.xp`). Each picks its math namespace from its own
arguments unless the caller passes ``xp`` (a caller that has already picked it for all its
inputs: the helpers then skip the per-call type checks on the one-run hot path).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.xp import namespace

Array = NDArray[np.float64]


def stall_blend(alpha: Array, p: VehicleParameters, xp: SimpleNamespace | None = None) -> Array:
    """σ(α) ∈ [0, 1]: 0 for attached flow (|α| < α₀), 1 beyond stall."""
    xp = xp or namespace(alpha)
    half_rate, stall = 0.5 * p.stall_transition_rate, p.stall_angle
    # logistic s(x) = ½(1 + tanh(x/2)): never overflows, cheaper than two exponentials.
    return 1.0 - 0.25 * (1.0 - xp.tanh(half_rate * (alpha - stall))) * (
        1.0 + xp.tanh(half_rate * (alpha + stall))
    )


def aero_coefficients(
    alpha: Array, p: VehicleParameters, xp: SimpleNamespace | None = None
) -> tuple[Array, Array, Array]:
    """(C_L, C_D, C_m) at angle of attack α [rad] ∈ [−π, π] (module docstring formulas)."""
    xp = xp or namespace(alpha)
    blend = stall_blend(alpha, p, xp)
    attached = 1.0 - blend
    sin_alpha = xp.sin(alpha)
    sin_squared = sin_alpha * sin_alpha
    linear_lift = p.lift_coefficient_zero + p.lift_slope * alpha
    lift = attached * linear_lift + blend * 2.0 * xp.sign(alpha) * sin_squared * xp.cos(alpha)
    drag = (
        p.drag_coefficient_zero
        + attached * linear_lift * linear_lift / (np.pi * p.oswald_efficiency * p.aspect_ratio)
        + blend * 2.0 * sin_squared
    )
    moment = attached * (p.moment_coefficient_zero + p.moment_slope * alpha) + (
        blend * p.moment_slope * sin_alpha
    )
    return lift, drag, moment


def wing_section_loads(
    axial_air_speed: Array, normal_air_speed: Array, area: float, p: VehicleParameters,
    xp: SimpleNamespace | None = None,
) -> tuple[Array, Array, Array]:
    """Body-axis force (X, Z) [N] and static pitch moment M [N·m] of wing section(s).

    ``axial_air_speed`` u_a and ``normal_air_speed`` w_a are the body-x and body-z components
    of the vehicle's velocity relative to the air at the section [m/s]; α = atan2(w_a, u_a).
    X = ½ρA·V(−C_D u_a + C_L w_a), Z = ½ρA·V(−C_D w_a − C_L u_a), M = ½ρV²·A c̄ C_m(α).
    """
    xp = xp or namespace(axial_air_speed, normal_air_speed)
    speed = xp.hypot(axial_air_speed, normal_air_speed)
    alpha = xp.arctan2(normal_air_speed, axial_air_speed)
    lift, drag, moment = aero_coefficients(alpha, p, xp)
    half_rho_area_speed = (0.5 * p.air_density) * area * speed
    force_x = half_rho_area_speed * (lift * normal_air_speed - drag * axial_air_speed)
    force_z = half_rho_area_speed * (-drag * normal_air_speed - lift * axial_air_speed)
    return force_x, force_z, half_rho_area_speed * speed * p.mean_chord * moment


def longitudinal_loads(
    axial_air_speed: Array,
    normal_air_speed: Array,
    pitch_rate: Array,
    slipstream_left: Array,
    slipstream_right: Array,
    deflection_left: Array,
    deflection_right: Array,
    p: VehicleParameters,
    xp: SimpleNamespace | None = None,
) -> tuple[Array, Array, Array]:
    """Body-axis aerodynamic X, Z [N] and pitch moment M_a [N·m] of the whole wing.

    The part of the wing behind propeller i (area D·c̄) sees the free stream plus that
    propeller's slipstream increment Δu_i = 2 v_i (momentum theory, fully developed wake),
    which leaves the tilted propeller along its thrust axis (cos δ_i, −sin δ_i): the section's
    air-relative velocity is (u_a + Δu_i cos δ_i, w_a − Δu_i sin δ_i). The rest of the wing
    sees the free stream. Pitch damping uses the free stream only: M_q = ¼ρ V S c̄² C_mq q.
    """
    xp = xp or namespace(axial_air_speed, normal_air_speed, pitch_rate, slipstream_left,
                         slipstream_right, deflection_left, deflection_right)
    slip_area = p.slipstream_area_per_unit
    x_free, z_free, m_free = wing_section_loads(
        axial_air_speed, normal_air_speed, p.wing_area - 2.0 * slip_area, p, xp
    )
    x_left, z_left, m_left = wing_section_loads(
        axial_air_speed + slipstream_left * xp.cos(deflection_left),
        normal_air_speed - slipstream_left * xp.sin(deflection_left), slip_area, p, xp,
    )
    x_right, z_right, m_right = wing_section_loads(
        axial_air_speed + slipstream_right * xp.cos(deflection_right),
        normal_air_speed - slipstream_right * xp.sin(deflection_right), slip_area, p, xp,
    )
    speed = xp.hypot(axial_air_speed, normal_air_speed)
    damping = 0.25 * p.air_density * speed * p.wing_area * p.mean_chord**2 * p.pitch_damping
    return (
        x_free + x_left + x_right,
        z_free + z_left + z_right,
        m_free + m_left + m_right + damping * pitch_rate,
    )


def lateral_loads(
    axial_air_speed: Array, side_air_speed: Array, normal_air_speed: Array, roll_rate: Array,
    yaw_rate: Array, p: VehicleParameters,
) -> tuple[Array, Array, Array]:
    """Side force Y [N], roll moment L_a and yaw moment N_a [N·m] (6-DOF only).

    β = atan2(v, √(u²+w²)); Y = q̄ S C_Yβ β; L = q̄ S b C_lβ β + ¼ρ V S b² C_lp p;
    N = q̄ S b C_nβ β + ¼ρ V S b² C_nr r. All vanish when v = p = r = 0.
    """
    xp = namespace(axial_air_speed, side_air_speed, normal_air_speed)
    u, v, w = axial_air_speed, side_air_speed, normal_air_speed
    speed_squared = u * u + v * v + w * w
    speed = xp.sqrt(speed_squared)
    sideslip = xp.arctan2(v, xp.hypot(u, w))
    dynamic_pressure_area = 0.5 * p.air_density * speed_squared * p.wing_area
    damping = 0.25 * p.air_density * speed * p.wing_area * p.wing_span**2
    side_force = dynamic_pressure_area * p.side_force_slope * sideslip
    roll = dynamic_pressure_area * p.wing_span * p.roll_moment_slope * sideslip
    yaw = dynamic_pressure_area * p.wing_span * p.yaw_moment_slope * sideslip
    return side_force, roll + damping * p.roll_damping * roll_rate, yaw + (
        damping * p.yaw_damping * yaw_rate
    )
