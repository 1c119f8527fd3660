"""The live view's scene: the vehicle, its target and the fan wall as Foxglove scene messages.

ROS-free (no rclpy): geometry from plain numbers, messages from the ``foxglove-sdk`` package.

Frames. Everything is drawn in the contract's world frame ``map_ned`` (x north, y east, z down;
docs/design.md §3), the frame of the odometry and setpoint topics, so the ROS messages Foxglove
decodes from the graph (nav_msgs/Odometry, geometry_msgs/PoseStamped) sit in the same place.
Foxglove's 3D view wants a z-up frame: :func:`frame_transforms` publishes ``world`` (x north,
y west, z up) as the parent of ``map_ned``, a rotation of 180° about x.

Scene entities (ids, in ``map_ned``):

* ``vehicle`` — the wing as a box in the body frame ``base_link_frd`` (x nose, y right
  wing, z belly): chord :data:`WING_CHORD_M` along x, span :data:`WING_SPAN_M` along y,
  :data:`WING_THICKNESS_M` along z; an arrow along the nose;
* ``target`` — a sphere at the setpoint position;
* ``wind`` — an arrow from the vehicle along the wind velocity [m/s], :data:`WIND_ARROW_M_PER_MPS`
  metres per m/s;
* ``fan_wall`` — the fan area (``rows·p`` × ``cols·p``, fan pitch p) as a thin box on the plane
  x = ``wall_center_ned[0]`` of the wall frame, turned by the wall azimuth β about the vertical
  through the NED origin (stvtol_wind.fawg_geometry), with an arrow along the direction it blows.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import foxglove.messages as fm
import yaml

from stvtol_common.frames import MAP_NED, quaternion_to_pitch
from stvtol_wind.fawg_geometry import FanArrayGeometry

#: The z-up display frame Foxglove's 3D view follows (x north, y west, z up).
DISPLAY_FRAME = "world"
#: Rotation (x, y, z, w) of ``map_ned`` in ``world``: 180° about x (z down → z up).
NED_IN_DISPLAY = (1.0, 0.0, 0.0, 0.0)
#: Wing box of the drawn vehicle, body frame [m].
WING_CHORD_M = 0.25
WING_SPAN_M = 0.80
WING_THICKNESS_M = 0.03
#: Nose arrow length [m].
NOSE_ARROW_M = 0.35
#: Target sphere diameter [m].
TARGET_DIAMETER_M = 0.08
#: Wind arrow scale [m of arrow per m/s of wind]; winds below :data:`MIN_WIND_MPS` are not drawn.
WIND_ARROW_M_PER_MPS = 0.1
MIN_WIND_MPS = 1e-3
#: Thickness of the drawn fan wall [m] and length of its blowing arrow [m].
WALL_DEPTH_M = 0.05
WALL_ARROW_M = 0.5

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]


@dataclass(frozen=True)
class WallBox:
    """The fan wall as drawn: centre (NED) [m], yaw β about NED z [rad], size [m] (depth along
    the wall normal, width, height)."""

    center_ned: Vector
    yaw_rad: float
    size: Vector

    @property
    def orientation(self) -> Quaternion:
        """Quaternion (x, y, z, w) of the wall frame in ``map_ned``."""
        return yaw_quaternion(self.yaw_rad)

    @property
    def blowing_orientation(self) -> Quaternion:
        """Quaternion whose +x is the direction the wall blows (−x of the wall frame)."""
        return yaw_quaternion(self.yaw_rad + math.pi)


def yaw_quaternion(yaw_rad: float) -> Quaternion:
    """Quaternion (x, y, z, w) of a rotation by ``yaw_rad`` [rad] about the z axis."""
    return (0.0, 0.0, math.sin(0.5 * yaw_rad), math.cos(0.5 * yaw_rad))


def wall_box(geometry: FanArrayGeometry) -> WallBox:
    """The drawn wall of a fan-array geometry (its azimuth turns it about the NED origin)."""
    x, y, z = (float(v) for v in geometry.wall_center_ned)
    beta = math.radians(geometry.azimuth_deg)
    c, s = math.cos(beta), math.sin(beta)
    width = geometry.cols * geometry.fan_pitch
    return WallBox((c * x - s * y, s * x + c * y, z), beta,
                   (WALL_DEPTH_M, width, geometry.height))


#: fawg node parameter → FanArrayGeometry field.
_WALL_FIELDS = {"module_rows": "module_rows", "module_cols": "module_cols",
                "fans_per_module_rows": "fans_per_module_rows",
                "fans_per_module_cols": "fans_per_module_cols", "fan_pitch": "fan_pitch",
                "wall_center_ned": "wall_center_ned", "wall_azimuth_deg": "azimuth_deg"}


def wall_geometry(fawg_parameters: Mapping[str, Any]) -> FanArrayGeometry:
    """The wall of a fawg node with these ROS parameters (absent ones: the node's defaults,
    which are FanArrayGeometry's); raises ValueError for an invalid geometry."""
    values: dict[str, Any] = {}
    for parameter, name in _WALL_FIELDS.items():
        if parameter in fawg_parameters:
            value = fawg_parameters[parameter]
            values[name] = tuple(float(v) for v in value) if name == "wall_center_ned" else value
    return FanArrayGeometry(**values)


def wall_from_run_info(text: str) -> FanArrayGeometry | None:
    """The wall of the run described by a ``/stvtol/run/info`` text (YAML): None when the run
    has no fawg node; raises ValueError when the text or the geometry is malformed."""
    try:
        info = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ValueError(f"run info is not YAML: {error}") from None
    parameters = info.get("parameters") if isinstance(info, dict) else None
    if not isinstance(parameters, dict):
        raise ValueError("run info has no 'parameters' mapping")
    fawg = parameters.get("fawg")
    if fawg is None:
        return None
    if not isinstance(fawg, dict):
        raise ValueError("run info 'parameters.fawg' is not a mapping")
    return wall_geometry(fawg)


def arrow_orientation(vector: Sequence[float]) -> Quaternion:
    """Shortest-arc quaternion (x, y, z, w) turning +x onto ``vector`` (any non-zero length)."""
    vx, vy, vz = (float(v) for v in vector)
    norm = math.sqrt(vx * vx + vy * vy + vz * vz)
    if norm == 0.0:
        return (0.0, 0.0, 0.0, 1.0)
    vx, vy, vz = vx / norm, vy / norm, vz / norm
    w = 1.0 + vx  # cos of the angle + 1 (unnormalised half-angle form)
    if w < 1e-9:  # anti-parallel to +x: half a turn about z
        return (0.0, 0.0, 1.0, 0.0)
    qx, qy, qz = 0.0, -vz, vy  # +x × v
    scale = math.sqrt(w * w + qy * qy + qz * qz)
    return (qx / scale, qy / scale, qz / scale, w / scale)


def rotate(quaternion: Sequence[float], vector: Sequence[float]) -> Vector:
    """``vector`` rotated by the unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in quaternion)
    vx, vy, vz = (float(v) for v in vector)
    # v' = v + 2w (q × v) + 2 q × (q × v)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (vx + 2.0 * (w * cx + ccx), vy + 2.0 * (w * cy + ccy), vz + 2.0 * (w * cz + ccz))


def flight_values(position_ned: Sequence[float], orientation: Sequence[float]) -> dict[str, float]:
    """What the layout's plots show of a vehicle pose: ``pitch_deg`` (the longitudinal pitch θ
    of stvtol_common.frames, 90 = hover, no singularity there), ``altitude_m`` (−z [m]),
    ``north_m`` and ``east_m`` [m]."""
    pitch = float(quaternion_to_pitch(tuple(float(v) for v in orientation)))
    return {"pitch_deg": math.degrees(pitch), "altitude_m": -float(position_ned[2]),
            "north_m": float(position_ned[0]), "east_m": float(position_ned[1])}


FLIGHT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "title": "stvtol flight values (foxglove_scene.flight_values)",
    "properties": {
        "stamp_s": {"type": "number", "description": "message stamp [s]"},
        "pitch_deg": {"type": "number", "description": "vehicle pitch θ [deg] (90 = hover)"},
        "altitude_m": {"type": "number", "description": "vehicle altitude −z [m]"},
        "north_m": {"type": "number", "description": "vehicle north position [m]"},
        "east_m": {"type": "number", "description": "vehicle east position [m]"},
        "target_altitude_m": {"type": "number", "description": "setpoint altitude −z [m]"},
        "target_north_m": {"type": "number", "description": "setpoint north position [m]"},
        "wind_speed_mps": {"type": "number", "description": "wind speed at the vehicle [m/s]"},
    },
}


# -- Foxglove messages --------------------------------------------------------------------
def _pose(position: Sequence[float], orientation: Sequence[float]) -> fm.Pose:
    x, y, z = (float(v) for v in position)
    qx, qy, qz, qw = (float(v) for v in orientation)
    return fm.Pose(position=fm.Vector3(x=x, y=y, z=z),
                   orientation=fm.Quaternion(x=qx, y=qy, z=qz, w=qw))


def _timestamp(stamp_ns: int) -> fm.Timestamp:
    return fm.Timestamp(sec=int(stamp_ns // 1_000_000_000), nsec=int(stamp_ns % 1_000_000_000))


def _entity(stamp_ns: int, entity_id: str, **primitives: Any) -> fm.SceneEntity:
    return fm.SceneEntity(timestamp=_timestamp(stamp_ns), frame_id=MAP_NED, id=entity_id,
                          frame_locked=True, **primitives)


def vehicle_entity(stamp_ns: int, position_ned: Sequence[float],
                   orientation: Sequence[float]) -> fm.SceneEntity:
    """The vehicle at ``position_ned`` [m] with attitude ``orientation`` (x, y, z, w; body FRD →
    NED)."""
    return _entity(
        stamp_ns, "vehicle",
        cubes=[fm.CubePrimitive(pose=_pose(position_ned, orientation),
                                size=fm.Vector3(x=WING_CHORD_M, y=WING_SPAN_M,
                                                z=WING_THICKNESS_M),
                                color=fm.Color(r=0.15, g=0.45, b=0.9, a=0.9))],
        arrows=[fm.ArrowPrimitive(pose=_pose(position_ned, orientation),
                                  shaft_length=0.75 * NOSE_ARROW_M, shaft_diameter=0.02,
                                  head_length=0.25 * NOSE_ARROW_M, head_diameter=0.05,
                                  color=fm.Color(r=0.95, g=0.6, b=0.1, a=1.0))])


def target_entity(stamp_ns: int, position_ned: Sequence[float]) -> fm.SceneEntity:
    """The setpoint as a sphere at ``position_ned`` [m]."""
    return _entity(stamp_ns, "target", spheres=[fm.SpherePrimitive(
        pose=_pose(position_ned, (0.0, 0.0, 0.0, 1.0)),
        size=fm.Vector3(x=TARGET_DIAMETER_M, y=TARGET_DIAMETER_M, z=TARGET_DIAMETER_M),
        color=fm.Color(r=0.1, g=0.8, b=0.2, a=0.8))])


def wind_entity(stamp_ns: int, position_ned: Sequence[float],
                wind_ned: Sequence[float]) -> fm.SceneEntity | None:
    """The wind at the vehicle as an arrow (None below :data:`MIN_WIND_MPS`)."""
    speed = math.sqrt(sum(float(v) ** 2 for v in wind_ned))
    if speed < MIN_WIND_MPS:
        return None
    length = speed * WIND_ARROW_M_PER_MPS
    return _entity(stamp_ns, "wind", arrows=[fm.ArrowPrimitive(
        pose=_pose(position_ned, arrow_orientation(wind_ned)), shaft_length=0.8 * length,
        shaft_diameter=0.015, head_length=0.2 * length, head_diameter=0.04,
        color=fm.Color(r=0.6, g=0.8, b=1.0, a=0.9))])


def wall_entity(stamp_ns: int, wall: WallBox) -> fm.SceneEntity:
    """The fan wall and the direction it blows."""
    return _entity(
        stamp_ns, "fan_wall",
        cubes=[fm.CubePrimitive(pose=_pose(wall.center_ned, wall.orientation),
                                size=fm.Vector3(x=wall.size[0], y=wall.size[1], z=wall.size[2]),
                                color=fm.Color(r=0.5, g=0.5, b=0.55, a=0.6))],
        arrows=[fm.ArrowPrimitive(pose=_pose(wall.center_ned, wall.blowing_orientation),
                                  shaft_length=0.8 * WALL_ARROW_M, shaft_diameter=0.02,
                                  head_length=0.2 * WALL_ARROW_M, head_diameter=0.06,
                                  color=fm.Color(r=0.6, g=0.8, b=1.0, a=0.7))])


def scene_update(stamp_ns: int, vehicle: tuple[Sequence[float], Sequence[float]] | None,
                 target_ned: Sequence[float] | None, wind_ned: Sequence[float] | None,
                 wall: WallBox | None) -> fm.SceneUpdate:
    """One scene: the entities whose inputs are known (vehicle = (position, orientation))."""
    entities = []
    if wall is not None:
        entities.append(wall_entity(stamp_ns, wall))
    if target_ned is not None:
        entities.append(target_entity(stamp_ns, target_ned))
    if vehicle is not None:
        entities.append(vehicle_entity(stamp_ns, *vehicle))
        if wind_ned is not None and (wind := wind_entity(stamp_ns, vehicle[0], wind_ned)):
            entities.append(wind)
    return fm.SceneUpdate(entities=entities)


def frame_transforms(stamp_ns: int) -> fm.FrameTransforms:
    """``world`` → ``map_ned`` (:data:`NED_IN_DISPLAY`)."""
    qx, qy, qz, qw = NED_IN_DISPLAY
    return fm.FrameTransforms(transforms=[fm.FrameTransform(
        timestamp=_timestamp(stamp_ns), parent_frame_id=DISPLAY_FRAME, child_frame_id=MAP_NED,
        translation=fm.Vector3(x=0.0, y=0.0, z=0.0),
        rotation=fm.Quaternion(x=qx, y=qy, z=qz, w=qw))])
