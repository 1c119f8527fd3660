"""Message ↔ array conversions for the control nodes (topic contract, docs/design.md §3).

Only the nodes import this module. Odometry from the bridge (or ground truth) is
``map_ned``/``base_link_frd``: pose in NED, twist in body FRD; the observer's state uses
``child_frame_id = map_ned`` with inertial velocities and the pitch rate in twist.angular.y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from nav_msgs.msg import Odometry
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState

from stvtol_common import wire
from stvtol_common.frames import MAP_NED, pitch_to_quaternion, quaternion_to_pitch
from stvtol_dynamics import layout as L

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Measurement:
    """One odometry sample in the controller's terms (NED, SI)."""

    stamp_ns: int
    position: Array  # (3,) NED
    quaternion: Array  # (4,) x, y, z, w
    pitch: float
    velocity_ned: Array  # (3,)
    body_rates: Array  # (3,)


def measurement_from_odometry(message: Odometry, stamp_ns: int) -> Measurement:
    """Convert; raises ValueError naming the field when a value is non-finite or invalid."""
    p = message.pose.pose.position
    o = message.pose.pose.orientation
    v = message.twist.twist.linear
    w = message.twist.twist.angular
    values = np.array([p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z, w.x, w.y, w.z],
                      dtype=float)
    position, quaternion, velocity, rates = values[0:3], values[3:7], values[7:10], values[10:]
    if not np.isfinite(values).all():
        for name, value in (("pose.position", position), ("pose.orientation", quaternion),
                            ("twist.linear", velocity), ("twist.angular", rates)):
            if not np.isfinite(value).all():
                raise ValueError(f"odometry {name} is not finite: {value.tolist()}")
    norm = math.sqrt(float(quaternion @ quaternion))
    if abs(norm - 1.0) > 0.01:
        raise ValueError(f"odometry orientation has norm {norm:.4f}, not a unit quaternion")
    quaternion = quaternion / norm
    velocity_ned = (velocity if message.child_frame_id == MAP_NED
                    else Rotation.from_quat(quaternion).apply(velocity))
    return Measurement(stamp_ns, position, quaternion, float(quaternion_to_pitch(quaternion)),
                       velocity_ned, rates)


def command_from_joint_state(message: JointState) -> Array:
    """[δ_L, δ_R, σ_L, σ_R] by joint name; ValueError when a joint is missing or non-finite."""
    positions = dict(zip(message.name, message.position, strict=False))
    missing = [name for name in L.JOINT_NAMES if name not in positions]
    if missing or len(message.name) != len(message.position):
        raise ValueError(f"command lacks joints {missing or 'positions'}")
    command = np.array([positions[name] for name in L.JOINT_NAMES], dtype=float)
    if not np.all(np.isfinite(command)):
        raise ValueError(f"command is not finite: {command.tolist()}")
    return command


def joint_state(stamp: object, command: Array) -> object:
    """The actuator command message (sensor_msgs/JointState as a :mod:`stvtol_common.wire`
    object), names in the contract's order: deflections [rad], throttles [0..1]."""
    return wire.joint_state(stamp, list(L.JOINT_NAMES), command)


def state_odometry(stamp: object, x: float, z: float, u: float, w: float, pitch: float,
                   pitch_rate: float) -> object:
    """Observer state / controller reference as Odometry (``map_ned``/``map_ned``; a
    :mod:`stvtol_common.wire` object): x, z [m], u, w [m/s], pitch as the quaternion, pitch
    rate [rad/s] in angular.y."""
    return wire.odometry(stamp, MAP_NED, MAP_NED, (x, 0.0, z), pitch_to_quaternion(pitch),
                         (u, 0.0, w), (0.0, pitch_rate, 0.0))


def estimate_from_state(message: Odometry) -> tuple[Array, Array]:
    """(θ̂, ẑ, q̂, ŵ) and horizontal (x̂, û) from an observer state message."""
    o = message.pose.pose.orientation
    pitch = float(quaternion_to_pitch([o.x, o.y, o.z, o.w]))
    estimate = np.array([pitch, message.pose.pose.position.z, message.twist.twist.angular.y,
                         message.twist.twist.linear.z])
    horizontal = np.array([message.pose.pose.position.x, message.twist.twist.linear.x])
    return estimate, horizontal


def disturbance_message(stamp: object, d_q: float, d_w: float) -> object:
    """d̂ as AccelStamped (a :mod:`stvtol_common.wire` object): angular.y = d_q [rad/s²],
    linear.z = d_w [m/s²]; linear.x = 0 (d_u not estimated)."""
    return wire.accel_stamped(stamp, MAP_NED, (0.0, 0.0, d_w), (0.0, d_q, 0.0))
