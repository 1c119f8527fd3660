"""Global, singularity-free aerodynamics of the tail-sitter wing: φ-theory (kernels).

Lustosa, Defaÿ, Moschetta, "Global singularity-free aerodynamic model for algorithmic flight
control of tail sitters", JGCD 42(2) 303–316, 2019 (doi:10.2514/1.G003374; cited "Lustosa
2019"). Body axes FRD, air-relative velocity v = (u, v, w) [m/s], body rates ω = (p, q, r)
[rad/s], B = diag(b, c̄, b) [m]. The wing wrench (φ-theory force and moment equations) is

    η  = √(‖v‖² + μ‖Bω‖²)                                              [m/s]
    F  = −½ρSη (Φ^(fv) v + Φ^(fω) Bω)  − Σᵢ ½ (S_wet/S_p) Φ^(fv) Tᵢ       [N]
    M  = −½ρSη B (Φ^(mv) v + Φ^(mω) Bω) − Σᵢ ½ (S_wet/S_p) B Φ^(mv) Tᵢ + Σᵢ rᵢ × F_wash,ᵢ

with φ-theory's dimensionless matrices for a symmetric wing whose aerodynamic centre sits Δr
along body x from the CG (Δr = −h c̄ [m], h the static margin):

    Φ^(fv) = diag(C_d0, C_y0, C_dπ/2)
    Φ^(mv) = B⁻¹ [Δr e_x]ₓ Φ^(fv) = [[0, 0, 0], [0, 0, −Δr C_dπ/2 / c̄], [0, Δr C_y0 / b, 0]]
    Φ^(fω) = Φ^(mv)ᵀ      (taken here as the force of the velocity ω × r_ac at the centre)
    Φ^(mω) = diag(φ_p, φ_q, φ_r)

The wash term is φ-theory's propeller–wing interaction: the wing area S_wet behind propeller
i (disk area S_p) feels the momentum-theory slipstream, a force −½(S_wet/S_p)Φ^(fv)Tᵢ
proportional to the thrust vector. Our propellers tilt with their servo mounts, so Tᵢ =
Tᵢ(cos δᵢ, 0, −sin δᵢ) and the wash leaves along the tilted thrust axis; the vehicle has no
flaps, so the paper's flap terms are absent. The wash force acts at the washed section's
aerodynamic centre rᵢ = (Δr, ∓y_p, 0) (left at −y): its pitch moment is the Φ^(mv) term above,
its roll and yaw moments the lateral lever arm.

In the longitudinal plane (v = p = r = 0) the free-stream part is, with α the angle of attack
(never computed), the 360° coefficients C_L = (C_dπ/2 − C_d0) sin α cos α,
C_D = C_d0 cos²α + C_dπ/2 sin²α, C_m = (Δr/c̄) C_dπ/2 sin α (Φ^(fv) and Φ^(mv) written out for
u = V cos α, w = V sin α). Every term is a polynomial in (u, v, w, p, q, r) times η: smooth
over all attitudes, C¹ at V = 0 (homogeneous of degree two), with no angle, no atan2 and no
division by the airspeed; the pitch damping ½ρSηc̄²φ_q q vanishes as V → 0 (with μ > 0 a
quadratic rotational drag of a wing turning in still air remains).

Scalar kernels on one run; ``c`` is the :class:`~stvtol_dynamics.kernels.VehicleConstants`.
"""

from __future__ import annotations

import math

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.constants import VehicleConstants


@kernel
def dynamic_speed(
    c: VehicleConstants,
    axial_air_speed: float,
    side_air_speed: float,
    normal_air_speed: float,
    roll_rate: float,
    pitch_rate: float,
    yaw_rate: float,
) -> float:
    """φ-theory's η = √(u² + v² + w² + μ(b²p² + c̄²q² + b²r²)) [m/s] (Lustosa 2019)."""
    span, chord = c.wing_span, c.mean_chord
    rotation = (span * roll_rate) ** 2 + (chord * pitch_rate) ** 2 + (span * yaw_rate) ** 2
    return math.sqrt(
        axial_air_speed * axial_air_speed + side_air_speed * side_air_speed
        + normal_air_speed * normal_air_speed + c.rotational_speed_weight * rotation
    )


@kernel
def longitudinal_dynamic_speed(
    c: VehicleConstants,
    axial_air_speed: float,
    normal_air_speed: float,
    pitch_rate: float,
) -> float:
    """η of :func:`dynamic_speed` with v = p = r = 0 [m/s]."""
    return math.sqrt(
        axial_air_speed * axial_air_speed + normal_air_speed * normal_air_speed
        + c.rotational_speed_weight * (c.mean_chord * pitch_rate) ** 2
    )


@kernel
def wash_forces(
    c: VehicleConstants,
    thrust: float,
    deflection: float,
) -> tuple[float, float]:
    """Body (X, Z) [N] of one propeller's slipstream on the wing behind it (Lustosa 2019).

    −½(S_wet/S_p)Φ^(fv)T with T = T(cos δ, 0, −sin δ): X = −½(S_wet/S_p) C_d0 T cos δ (wash
    drag), Z = +½(S_wet/S_p) C_dπ/2 T sin δ (the wing straightening the tilted wash). Zero in
    vacuum.
    """
    factor = c.wash_factor
    return ((-factor * c.drag_coefficient_zero) * thrust * math.cos(deflection),
            (factor * c.broadside_drag_coefficient) * thrust * math.sin(deflection))


@kernel
def longitudinal_loads(
    c: VehicleConstants,
    axial_air_speed: float,
    normal_air_speed: float,
    pitch_rate: float,
    thrust_left: float,
    thrust_right: float,
    deflection_left: float,
    deflection_right: float,
    eta: float,
) -> tuple[float, float, float]:
    """Body-axis aerodynamic X, Z [N] and pitch moment M_a [N·m] of the wing (φ-theory).

    ``axial_air_speed`` u and ``normal_air_speed`` w are the body-x and body-z components of
    the vehicle's velocity relative to the air [m/s], ``pitch_rate`` q [rad/s], thrust Tᵢ [N]
    and tilt δᵢ [rad] of each unit, ``eta`` the dynamic speed η [m/s] (the longitudinal one,
    or the 6-DOF one with its v, p, r). With k = ½ρS and Δr = −h c̄ (module docstring,
    Lustosa 2019 force and moment equations, x–z rows):

        X = −kη C_d0 u + Σ X_wash,ᵢ
        Z = −kη C_dπ/2 (w − Δr q) + Σ Z_wash,ᵢ
        M = kη (Δr C_dπ/2 w − c̄² φ_q q) − Δr Σ Z_wash,ᵢ
    """
    offset, broadside = c.aerodynamic_centre_offset, c.broadside_drag_coefficient
    k_eta = (0.5 * c.air_density * c.wing_area) * eta
    wash_x_left, wash_z_left = wash_forces(c, thrust_left, deflection_left)
    wash_x_right, wash_z_right = wash_forces(c, thrust_right, deflection_right)
    wash_z = wash_z_left + wash_z_right
    force_x = -k_eta * c.drag_coefficient_zero * axial_air_speed + (wash_x_left + wash_x_right)
    force_z = -k_eta * broadside * (normal_air_speed - offset * pitch_rate) + wash_z
    moment = k_eta * (
        offset * broadside * normal_air_speed
        - c.mean_chord**2 * c.pitch_damping_coefficient * pitch_rate
    ) - offset * wash_z
    return force_x, force_z, moment


@kernel
def lateral_loads(
    c: VehicleConstants,
    side_air_speed: float,
    roll_rate: float,
    yaw_rate: float,
    thrust_left: float,
    thrust_right: float,
    deflection_left: float,
    deflection_right: float,
    eta: float,
) -> tuple[float, float, float]:
    """Side force Y [N], roll moment L_a and yaw moment N_a [N·m] (6-DOF only, φ-theory).

    The y row of the force and the x, z rows of the moment equation (module docstring, Lustosa
    2019) for the side air speed v [m/s], roll and yaw rates p, r [rad/s] and the 6-DOF η
    [m/s] of :func:`dynamic_speed`, plus the lateral lever arms ∓y_p of the wash forces:

        Y = −kη C_y0 (v + Δr r)
        L = −kη b² φ_p p + y_p (Z_wash,R − Z_wash,L)
        N = −kη (Δr C_y0 v + b² φ_r r) + y_p (X_wash,L − X_wash,R)

    All vanish when v = p = r = 0 and the two units are equal.
    """
    offset, side, span = c.aerodynamic_centre_offset, c.side_force_coefficient, c.wing_span
    k_eta = (0.5 * c.air_density * c.wing_area) * eta
    wash_x_left, wash_z_left = wash_forces(c, thrust_left, deflection_left)
    wash_x_right, wash_z_right = wash_forces(c, thrust_right, deflection_right)
    arm = c.propeller_lateral_arm
    side_force = -k_eta * side * (side_air_speed + offset * yaw_rate)
    roll = -k_eta * span**2 * c.roll_damping_coefficient * roll_rate + arm * (
        wash_z_right - wash_z_left
    )
    yaw = -k_eta * (offset * side * side_air_speed
                    + span**2 * c.yaw_damping_coefficient * yaw_rate) + arm * (
        wash_x_left - wash_x_right
    )
    return side_force, roll, yaw
