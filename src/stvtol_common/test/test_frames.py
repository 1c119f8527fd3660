"""Pitch ↔ quaternion conventions of the topic contract (docs/design.md §3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stvtol_common.frames import pitch_to_quaternion, quaternion_to_pitch


def test_pitch_of_any_quaternion_is_the_nose_axis_angle_scipy_gives() -> None:
    rng = np.random.default_rng(3)
    quaternions = rng.standard_normal((500, 4)) * rng.uniform(0.2, 5.0, (500, 1))  # not unit
    nose = Rotation.from_quat(quaternions).apply([1.0, 0.0, 0.0])
    expected = np.arctan2(-nose[:, 2], nose[:, 0])
    np.testing.assert_allclose(quaternion_to_pitch(quaternions), expected, rtol=0, atol=1e-12)
    single = [float(v) for v in quaternions[7]]
    assert quaternion_to_pitch(single) == pytest.approx(expected[7], abs=1e-12)
    # Far from unit length either way: the squares must not overflow or underflow.
    for scale in (1e160, 1e-160):
        np.testing.assert_allclose(quaternion_to_pitch(quaternions[:20] * scale), expected[:20],
                                   rtol=0, atol=1e-12)


def test_pitch_round_trip_over_the_whole_circle() -> None:
    pitch = np.linspace(-np.pi + 1e-9, np.pi, 721)
    np.testing.assert_allclose(quaternion_to_pitch(pitch_to_quaternion(pitch)), pitch,
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("quaternion", [[0.0, 0.0, 0.0, 0.0], [np.nan, 0.0, 0.0, 1.0]])
def test_zero_or_nan_quaternion_is_refused_like_scipy(quaternion: list[float]) -> None:
    with pytest.raises(ValueError, match="norm"):
        Rotation.from_quat(quaternion)
    with pytest.raises(ValueError, match="norm"):
        quaternion_to_pitch(quaternion)


def test_the_one_sample_functions_are_the_array_functions_bit_for_bit() -> None:
    from stvtol_common.frames import pitch_of, pitch_quaternion

    rng = np.random.default_rng(17)
    pitches = np.concatenate([rng.uniform(-np.pi, np.pi, 5000), np.pi / 2 + rng.normal(
        scale=0.1, size=5000), [0.0, np.pi, -np.pi, np.pi / 2]])
    quaternions = np.concatenate([rng.standard_normal((5000, 4)),
                                  pitch_to_quaternion(pitches[:5000])
                                  + rng.normal(scale=1e-3, size=(5000, 4))])
    for pitch in pitches:
        assert pitch_quaternion(pitch) == tuple(pitch_to_quaternion(pitch).tolist())
    for q in quaternions:
        assert pitch_of(*q.tolist()) == float(quaternion_to_pitch(q))
    for bad in ((0.0, 0.0, 0.0, 0.0), (np.nan, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, np.nan)):
        with pytest.raises(ValueError, match="zero or NaN norm"):
            pitch_of(*bad)
        with pytest.raises(ValueError, match="zero or NaN norm"):
            quaternion_to_pitch(bad)
