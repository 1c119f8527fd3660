"""Frame algebra ENU / Y-up mocap ↔ NED/FRD on known poses (expected values derived by hand), and
the compiled maps and quaternion kernels against scipy ``Rotation``."""

from __future__ import annotations

import numpy as np
import pytest
from mocap_reference import reference_mocap_to_ned, reference_ned_to_mocap
from scipy.spatial.transform import Rotation

from stvtol_common.frames import pitch_to_quaternion, quaternion_to_pitch
from stvtol_mocap_bridge.kernels.quaternion import (
    canonical,
    normalised,
    quaternion_product,
    quaternion_to_matrix,
    quaternion_to_rotvec,
    rotvec_to_quaternion,
    scipy_canonical,
)
from stvtol_mocap_bridge.mocap_frames import mocap_to_ned, ned_to_mocap

S45 = np.sqrt(0.5)


def same_rotation(q_a, q_b, atol=1e-12) -> bool:
    """Quaternions equal up to sign (q and −q are the same rotation)."""
    return bool(np.allclose(Rotation.from_quat(q_a).as_matrix(),
                            Rotation.from_quat(q_b).as_matrix(), atol=atol))


def test_position_enu_and_yup_axes():
    # NED (north 1, east 2, down −3 = 3 m up).
    p_ned = np.array([1.0, 2.0, -3.0])
    p_enu, _ = ned_to_mocap(p_ned, [0, 0, 0, 1], "enu")
    p_yup, _ = ned_to_mocap(p_ned, [0, 0, 0, 1], "yup")
    np.testing.assert_allclose(p_enu, [2.0, 1.0, 3.0], atol=1e-12)  # east, north, up
    np.testing.assert_allclose(p_yup, [2.0, 3.0, -1.0], atol=1e-12)  # east, up, south
    np.testing.assert_allclose(mocap_to_ned(p_enu, [0, 0, 0, 1], "enu")[0], p_ned, atol=1e-12)
    np.testing.assert_allclose(mocap_to_ned(p_yup, [0, 0, 0, 1], "yup")[0], p_ned, atol=1e-12)


def test_hover_nose_up_belly_north():
    # Hover: FRD nose → up, belly (+z FRD) → north. In ENU/FLU: forward → up (0,0,1), left →
    # west (−1,0,0), FLU up (the back) → south (0,−1,0): columns of R_{ENU←FLU}.
    expected_enu = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    q_hover = pitch_to_quaternion(np.pi / 2)
    _, q_enu = ned_to_mocap([0, 0, -1], q_hover, "enu")
    np.testing.assert_allclose(Rotation.from_quat(q_enu).as_matrix(), expected_enu, atol=1e-12)
    _, q_ned = mocap_to_ned([0, 1, 1], Rotation.from_matrix(expected_enu).as_quat(), "enu")
    assert same_rotation(q_ned, q_hover)
    assert quaternion_to_pitch(q_ned) == pytest.approx(np.pi / 2, abs=1e-12)


def test_level_nose_north_and_yawed_east():
    # Level, nose north: NED identity ↔ ENU yaw +90° (forward = +y north).
    _, q_enu = ned_to_mocap([0, 0, 0], [0, 0, 0, 1], "enu")
    assert same_rotation(q_enu, [0, 0, S45, S45])
    # Yawed 90° (nose east): ENU identity.
    q_yaw_east = Rotation.from_euler("z", 90, degrees=True).as_quat()
    _, q_enu = ned_to_mocap([0, 0, 0], q_yaw_east, "enu")
    assert same_rotation(q_enu, [0, 0, 0, 1])
    _, q_ned = mocap_to_ned([0, 0, 0], [0, 0, 0, 1], "enu")
    assert same_rotation(q_ned, q_yaw_east)


def test_tilted_roll_with_nose_east():
    # NED yaw 90° then roll +30° (right wing down) ↔ ENU roll +30° about east (left wing up).
    roll = np.deg2rad(30.0)
    q_ned = Rotation.from_euler("ZYX", [90.0, 0.0, 30.0], degrees=True).as_quat()
    _, q_enu = ned_to_mocap([0, 0, 0], q_ned, "enu")
    assert same_rotation(q_enu, [np.sin(roll / 2), 0, 0, np.cos(roll / 2)])


def test_yup_level_nose_north():
    # Y-up world: x east, y up, z south; body x forward, y up, z right. Nose north, level:
    # forward = −z, up = y, right (east) = x — a +90° rotation about y.
    _, q_yup = ned_to_mocap([0, 0, 0], [0, 0, 0, 1], "yup")
    assert same_rotation(q_yup, [0, S45, 0, S45])
    # Hover in Y-up: forward = up (0,1,0), body up (the back) = south (0,0,1), right = east.
    _, q_hover_yup = ned_to_mocap([0, 0, 0], pitch_to_quaternion(np.pi / 2), "yup")
    expected = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(Rotation.from_quat(q_hover_yup).as_matrix(), expected, atol=1e-12)


@pytest.mark.parametrize("frame", ["enu", "yup"])
def test_round_trip_random_batch(frame):
    rng = np.random.default_rng(4)
    positions = rng.normal(size=(50, 3))
    quaternions = Rotation.random(50, rng=rng).as_quat()
    p_m, q_m = ned_to_mocap(positions, quaternions, frame)
    p_back, q_back = mocap_to_ned(p_m, q_m, frame)
    np.testing.assert_allclose(p_back, positions, atol=1e-12)
    dots = np.abs(np.sum(q_back * quaternions, axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-12)
    assert np.all(q_back[:, 3] >= 0.0)  # canonical form


def test_unknown_frame_is_refused():
    with pytest.raises(ValueError):
        mocap_to_ned([0, 0, 0], [0, 0, 0, 1], "zup-left")


@pytest.mark.parametrize("frame", ["enu", "yup"])
def test_frame_maps_equal_scipy_rotation_compositions(frame):
    # The compiled maps (4×4 matrix on the components) against the maps written with scipy
    # Rotation matrices, W·R(q)·B and Wᵀ·R(q)·Bᵀ (mocap_reference, no shared code), on random
    # poses with non-unit quaternions. Rounding only: 1e-14.
    rng = np.random.default_rng(8)
    positions = rng.normal(size=(200, 3))
    unit = Rotation.random(200, rng=rng).as_quat()
    quaternions = unit * rng.uniform(0.5, 2.0, (200, 1))
    for function, reference in ((mocap_to_ned, reference_mocap_to_ned),
                                (ned_to_mocap, reference_ned_to_mocap)):
        p, q = function(positions, quaternions, frame)
        p_ref, q_ref = reference(positions, unit, frame)
        np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-14)
        np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-14)
        assert np.all(q[:, 3] >= 0.0)


@pytest.mark.parametrize("frame", ["enu", "yup"])
def test_batch_rows_equal_single_poses_bit_for_bit(frame):
    rng = np.random.default_rng(3)
    positions = rng.normal(size=(50, 3))
    quaternions = Rotation.random(50, rng=rng).as_quat()
    for function in (mocap_to_ned, ned_to_mocap):
        p_batch, q_batch = function(positions, quaternions, frame)
        for i in range(0, 50, 7):
            p_one, q_one = function(positions[i], quaternions[i].tolist(), frame)
            assert p_one.shape == (3,) and q_one.shape == (4,)
            assert np.array_equal(p_one, p_batch[i]) and np.array_equal(q_one, q_batch[i])


def test_quaternion_kernels_equal_scipy():
    # The compiled quaternion algebra against scipy Rotation: product (composition, which
    # normalises), Exp (from_rotvec, small and large angles), Log (as_rotvec), R(q) (as_matrix)
    # and scipy's canonical sign. Rounding only: 1e-15 (Log: 1e-14, angles up to π).
    rng = np.random.default_rng(9)
    p = Rotation.random(300, rng=rng)
    q = Rotation.random(300, rng=rng)
    rotvecs = np.concatenate([rng.normal(scale=1e-4, size=(100, 3)),
                              Rotation.random(200, rng=rng).as_rotvec()])
    for i in range(300):
        a, b = tuple(p.as_quat()[i]), tuple(q.as_quat()[i])
        np.testing.assert_allclose(normalised(quaternion_product(a, b)), (p[i] * q[i]).as_quat(),
                                   rtol=0, atol=1e-15)
        np.testing.assert_allclose(canonical(quaternion_product(a, b)),
                                   (p[i] * q[i]).as_quat(canonical=True), rtol=0, atol=1e-15)
        np.testing.assert_allclose(rotvec_to_quaternion(tuple(rotvecs[i])),
                                   Rotation.from_rotvec(rotvecs[i]).as_quat(), rtol=0,
                                   atol=1e-15)
        np.testing.assert_allclose(quaternion_to_rotvec(a), p[i].as_rotvec(), rtol=0, atol=1e-14)
        np.testing.assert_allclose(np.reshape(quaternion_to_matrix(a), (3, 3)), p[i].as_matrix(),
                                   rtol=0, atol=1e-15)
        negated = tuple(-c for c in a)
        np.testing.assert_array_equal(scipy_canonical(negated), p[i].as_quat(canonical=True))
    # w = 0: the first nonzero of x, y, z decides the sign, as in scipy.
    for edge in ((0.0, -0.6, 0.8, 0.0), (-1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)):
        np.testing.assert_array_equal(scipy_canonical(edge),
                                      Rotation.from_quat(edge).as_quat(canonical=True))
