# ST-VTOL vehicle parameters (docs/design.md §5). Every entry: value, unit, and whether it comes from
# the paper, from the φ-theory aerodynamic model (Lustosa 2019) or is assumed. The loader
# refuses unknown or missing keys, wrong units and values outside the ranges in
# stvtol_dynamics/parameters.py.
mass:                  {value: 0.359,  unit: kg,      source: paper}
inertia_xx:            {value: 2.2e-3, unit: kg*m^2,  source: assumed}
inertia_yy:            {value: 1.6e-3, unit: kg*m^2,  source: assumed}
inertia_zz:            {value: 3.4e-3, unit: kg*m^2,  source: assumed}
gravity:               {value: 9.81,   unit: m/s^2,   source: assumed}
air_density:           {value: 1.225,  unit: kg/m^3,  source: assumed}
# propulsion (two 8-inch propellers rated at 8 V: paper)
propeller_diameter:    {value: 0.2032, unit: m,       source: paper}
max_thrust_per_unit:   {value: 3.0,    unit: N,       source: assumed}
thrust_coefficient:    {value: 0.11,   unit: "1",     source: assumed}
torque_coefficient:    {value: 0.008,  unit: "1",     source: assumed}
motor_time_constant:   {value: 0.04,   unit: s,       source: assumed}
thrust_arm:            {value: 0.10,   unit: m,       source: assumed}
propeller_lateral_arm: {value: 0.12,   unit: m,       source: assumed}
# servos (tilting mounts)
servo_max_deflection:  {value: 0.5235987755982988, unit: rad,   source: assumed}
servo_max_rate:        {value: 6.0,    unit: rad/s,   source: assumed}
servo_time_constant:   {value: 0.02,   unit: s,       source: assumed}
# wing geometry
wing_area:             {value: 0.085,  unit: m^2,     source: assumed}
mean_chord:            {value: 0.16,   unit: m,       source: assumed}
wing_span:             {value: 0.56,   unit: m,       source: assumed}
# φ-theory aerodynamics (Lustosa 2019; stvtol_dynamics/aerodynamics.py, reasons in README.md)
drag_coefficient_zero:      {value: 0.03,   unit: "1", source: assumed}   # Φ^(fv)_xx = C_d0
broadside_drag_coefficient: {value: 1.5,    unit: "1", source: assumed}   # Φ^(fv)_zz = C_dπ/2
side_force_coefficient:     {value: 0.1,    unit: "1", source: assumed}   # Φ^(fv)_yy = C_y0
static_margin:              {value: 0.10,   unit: "1", source: assumed}   # Δr = −h c̄
pitch_damping_coefficient:  {value: 0.75,   unit: "1", source: assumed}   # Φ^(mω)_yy
roll_damping_coefficient:   {value: 0.2,    unit: "1", source: assumed}   # Φ^(mω)_xx
yaw_damping_coefficient:    {value: 0.025,  unit: "1", source: assumed}   # Φ^(mω)_zz
rotational_speed_weight:    {value: 0.0039, unit: "1", source: assumed}   # μ of η
