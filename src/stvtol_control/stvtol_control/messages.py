"""Message ↔ array conversions for the control nodes (topic contract, docs/design.md §3).

Only the nodes import this module. Odometry from the bridge (or ground truth) is
``map_ned``/``base_link_frd``: pose in NED, twist in body FRD; the observer's state uses
``child_frame_id = map_ned`` with inertial velocities and the pitch rate in twist.angular.y.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from nav_msgs.msg import Odometry
from numpy.typing import NDArray
from sensor_msgs.msg import JointState

from stvtol_common import wire
from stvtol_common.frames import MAP_NED, pitch_of, pitch_quaternion, pitch_to_quaternion
from stvtol_dynamics import layout as L

Array = NDArray[np.float64]


class Measurement(NamedTuple):
    """One odometry sample in the controller's terms (NED, SI); immutable (a NamedTuple: made
    on every odometry message, several times cheaper than a frozen dataclass)."""

    stamp_ns: int
    position: Array  # (3,) NED
    quaternion: Array  # (4,) x, y, z, w
    pitch: float
    velocity_ned: Array  # (3,)
    body_rates: Array  # (3,)


def measurement_from_odometry(message: Odometry, stamp_ns: int) -> Measurement:
    """Convert a message object; see :func:`measurement_from_fields`."""
    p = message.pose.pose.position
    o = message.pose.pose.orientation
    v = message.twist.twist.linear
    w = message.twist.twist.angular
    return measurement_from_fields(stamp_ns, message.child_frame_id,
                                   (p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z,
                                    w.x, w.y, w.z))


def measurement_from_fields(stamp_ns: int, child_frame_id: str,
                            fields: Sequence[float]) -> Measurement:
    """Convert odometry fields — position (3), orientation (x, y, z, w), twist linear (3),
    angular (3), as :func:`stvtol_common.wire.odometry_fields` reads them — with the twist in
    ``child_frame_id``; raises ValueError naming the field when a value is non-finite or the
    orientation is not a unit quaternion."""
    values = np.array(fields, dtype=float)
    if not all(map(math.isfinite, fields)):
        for name, value in (("pose.position", values[0:3]), ("pose.orientation", values[3:7]),
                            ("twist.linear", values[7:10]), ("twist.angular", values[10:])):
            if not np.isfinite(value).all():
                raise ValueError(f"odometry {name} is not finite: {value.tolist()}")
    quaternion = values[3:7]
    norm = math.sqrt(float(quaternion @ quaternion))
    if abs(norm - 1.0) > 0.01:
        raise ValueError(f"odometry orientation has norm {norm:.4f}, not a unit quaternion")
    x, y, z, w = (float(c) / norm for c in fields[3:7])  # q/‖q‖, elementwise as in numpy
    velocity = values[7:10]
    velocity_ned = velocity if child_frame_id == MAP_NED else _rotation(x, y, z, w) @ velocity
    return Measurement(stamp_ns, values[0:3], np.array([x, y, z, w]), pitch_of(x, y, z, w),
                       velocity_ned, values[10:])


def _rotation(x: float, y: float, z: float, w: float) -> Array:
    """The rotation matrix of quaternion (x, y, z, w), normalised and formed as
    ``scipy.spatial.transform.Rotation.from_quat(q).as_matrix()`` forms it, so that
    ``_rotation(q) @ v`` is ``Rotation.from_quat(q).apply(v)`` bit for bit (tested) for a
    fraction of its cost."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    return np.array([x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw),
                     2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw),
                     2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2]).reshape(3, 3)


def command_from_joint_state(message: JointState) -> Array:
    """[δ_L, δ_R, σ_L, σ_R] by joint name; see :func:`command_from_positions`."""
    return command_from_positions(message.name, message.position)


def command_from_positions(names: Sequence[str], positions: Sequence[float]) -> Array:
    """[δ_L, δ_R, σ_L, σ_R] from a JointState's names and positions (as
    :func:`stvtol_common.wire.joint_state_fields` reads them); ValueError when a joint is
    missing or non-finite."""
    if len(names) == len(positions) and tuple(names) == L.JOINT_NAMES:
        command = np.array(positions, dtype=float)  # the contract's order, as sent
    else:
        by_name = dict(zip(names, positions, strict=False))
        missing = [name for name in L.JOINT_NAMES if name not in by_name]
        if missing or len(names) != len(positions):
            raise ValueError(f"command lacks joints {missing or 'positions'}")
        command = np.array([by_name[name] for name in L.JOINT_NAMES], dtype=float)
    if not all(map(math.isfinite, command.tolist())):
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
    p, o = message.pose.pose.position, message.pose.pose.orientation
    v, w = message.twist.twist.linear, message.twist.twist.angular
    return estimate_from_fields((p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.x, v.y, v.z,
                                 w.x, w.y, w.z))


def estimate_from_fields(fields: Sequence[float]) -> tuple[Array, Array]:
    """(θ̂, ẑ, q̂, ŵ) and horizontal (x̂, û) from an observer state's odometry fields (as
    :func:`stvtol_common.wire.odometry_fields` reads them)."""
    x, _, z, qx, qy, qz, qw, u, _, w, _, q, _ = fields
    return (np.array([pitch_of(qx, qy, qz, qw), z, q, w], dtype=float),
            np.array([x, u], dtype=float))


def disturbance_message(stamp: object, d_q: float, d_w: float) -> object:
    """d̂ as AccelStamped (a :mod:`stvtol_common.wire` object): angular.y = d_q [rad/s²],
    linear.z = d_w [m/s²]; linear.x = 0 (d_u not estimated)."""
    return wire.accel_stamped(stamp, MAP_NED, (0.0, 0.0, d_w), (0.0, d_q, 0.0))


class ControlEncoders:
    """A node's preallocated CDR images of the control messages (:mod:`stvtol_common.wire`
    encoders; one set per node, never shared between threads): the same bytes as the
    builders above."""

    def __init__(self) -> None:
        self.odometry = wire.OdometryEncoder(MAP_NED, MAP_NED)
        self.accel = wire.AccelStampedEncoder(MAP_NED)
        self.joints = wire.JointStateEncoder(list(L.JOINT_NAMES))

    def state(self, stamp_ns: int, x: float, z: float, u: float, w: float, pitch: float,
              pitch_rate: float, y: float = 0.0,
              quaternion: Sequence[float] | None = None) -> bytes:
        """:func:`state_odometry`'s CDR; ``y`` [m] and ``quaternion`` (x, y, z, w) replace the
        position's 0 and the pitch's quaternion (the 6-DOF reference's y_d and attitude)."""
        return self.odometry.encode(stamp_ns, (x, y, z),
                                    pitch_quaternion(pitch) if quaternion is None
                                    else quaternion, (u, 0.0, w), (0.0, pitch_rate, 0.0))

    def disturbance(self, stamp_ns: int, d_q: float, d_w: float) -> bytes:
        """:func:`disturbance_message`'s CDR."""
        return self.accel.encode(stamp_ns, (0.0, 0.0, d_w), (0.0, d_q, 0.0))

    def command(self, stamp_ns: int, command: Array) -> bytes:
        """:func:`joint_state`'s CDR."""
        return self.joints.encode(stamp_ns, command)
