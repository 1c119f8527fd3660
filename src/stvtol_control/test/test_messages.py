"""Odometry → controller measurement (docs/design.md §3): the values, and each bad field named."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from scipy.spatial.transform import Rotation

from stvtol_control.messages import measurement_from_odometry

PITCH_1_4 = (0.0, math.sin(0.7), 0.0, math.cos(0.7))  # θ = 1.4 rad


def _odometry(quaternion=PITCH_1_4) -> Odometry:
    message = Odometry(child_frame_id="base_link_frd")
    p, o = message.pose.pose.position, message.pose.pose.orientation
    p.x, p.y, p.z = 0.5, -0.25, -1.0
    o.x, o.y, o.z, o.w = quaternion
    v, w = message.twist.twist.linear, message.twist.twist.angular
    v.x, v.y, v.z = 1.0, 0.1, -0.3
    w.x, w.y, w.z = 0.01, 0.2, -0.02
    return message


def test_body_velocity_goes_to_ned_and_pitch_comes_from_the_quaternion():
    m = measurement_from_odometry(_odometry(), 5)
    assert m.stamp_ns == 5
    np.testing.assert_allclose(m.velocity_ned, Rotation.from_quat(m.quaternion).apply(
        [1.0, 0.1, -0.3]), rtol=0, atol=1e-15)
    assert m.pitch == pytest.approx(1.4, abs=1e-12)
    np.testing.assert_array_equal(m.position, [0.5, -0.25, -1.0])
    np.testing.assert_array_equal(m.body_rates, [0.01, 0.2, -0.02])


@pytest.mark.parametrize("field, attribute", [
    ("pose.position", lambda m: m.pose.pose.position), ("pose.orientation",
                                                        lambda m: m.pose.pose.orientation),
    ("twist.linear", lambda m: m.twist.twist.linear),
    ("twist.angular", lambda m: m.twist.twist.angular)])
def test_a_non_finite_value_is_refused_naming_its_field(field, attribute):
    message = _odometry()
    attribute(message).x = math.nan
    with pytest.raises(ValueError, match=f"odometry {field} is not finite"):
        measurement_from_odometry(message, 0)


def test_a_quaternion_far_from_unit_is_refused():
    with pytest.raises(ValueError, match="not a unit quaternion"):
        measurement_from_odometry(_odometry((0.0, 0.0, 0.0, 1.2)), 0)


def test_the_fields_path_is_the_message_path_and_the_rotation_is_scipys_bit_for_bit():
    from stvtol_control.messages import _rotation, measurement_from_fields

    rng = np.random.default_rng(23)
    for _ in range(2000):
        q = rng.normal(size=4)
        q /= math.sqrt(float(q @ q))
        v = rng.normal(size=3)
        np.testing.assert_array_equal(_rotation(*q.tolist()) @ v,
                                      Rotation.from_quat(q).apply(v))
    message = _odometry((0.01, math.sin(0.7), -0.02, math.cos(0.7)))
    by_message = measurement_from_odometry(message, 5)
    p, o = message.pose.pose.position, message.pose.pose.orientation
    v, w = message.twist.twist.linear, message.twist.twist.angular
    by_fields = measurement_from_fields(5, "base_link_frd", (p.x, p.y, p.z, o.x, o.y, o.z, o.w,
                                                             v.x, v.y, v.z, w.x, w.y, w.z))
    for field in ("position", "quaternion", "velocity_ned", "body_rates"):
        np.testing.assert_array_equal(getattr(by_fields, field), getattr(by_message, field))
    assert by_fields.pitch == by_message.pitch
    inertial = measurement_from_fields(5, "map_ned", (0.0,) * 6 + (1.0, 1.0, 2.0, 3.0, 0, 0, 0))
    np.testing.assert_array_equal(inertial.velocity_ned, [1.0, 2.0, 3.0])  # not rotated


def test_a_command_is_read_by_joint_name_and_refused_when_incomplete_or_not_finite():
    from stvtol_control.messages import command_from_positions

    names = ("left_servo", "right_servo", "left_motor", "right_motor")
    np.testing.assert_array_equal(command_from_positions(names, (0.1, 0.2, 0.3, 0.4)),
                                  [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(command_from_positions(names[::-1], (0.4, 0.3, 0.2, 0.1)),
                                  [0.1, 0.2, 0.3, 0.4])
    with pytest.raises(ValueError, match=r"lacks joints \['right_motor'\]"):
        command_from_positions(names[:3], (0.1, 0.2, 0.3))
    with pytest.raises(ValueError, match="lacks joints positions"):
        command_from_positions(names, (0.1, 0.2, 0.3, 0.4, 0.5))
    with pytest.raises(ValueError, match="not finite"):
        command_from_positions(names, (0.1, math.inf, 0.3, 0.4))
