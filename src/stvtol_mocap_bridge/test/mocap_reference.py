"""Independent references for the mocap tests: share no code with the package's kernels.

Imported by the tests as ``mocap_reference`` (conftest.py puts this directory on sys.path).

* :func:`kalman_predict` / :func:`kalman_update` — the constant-velocity Kalman filter in
  matrix form (F, Q, H as matrices, NumPy products, Joseph form), one (2, 3) state;
* :class:`ReferenceEstimator` — the bridge's estimator done the straightforward way, with scipy
  ``Rotation`` objects composed per sample and the matrix-form filter, for clean streams.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

H = np.array([[1.0, 0.0]])

#: R_{N←ENU} and R_{FLU←FRD} written out (the frame maps' W and B for the ``enu`` convention),
#: and R_{zup←yup} (docs/design.md §3).
NED_FROM_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FLU_FROM_FRD = np.diag([1.0, -1.0, -1.0])
ZUP_FROM_YUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def world_and_body(frame: str) -> tuple[np.ndarray, np.ndarray]:
    """(W, B) = (R_{N←W_m}, R_{B_m←F}) as matrices."""
    if frame == "enu":
        return NED_FROM_ENU, FLU_FROM_FRD
    return NED_FROM_ENU @ ZUP_FROM_YUP, ZUP_FROM_YUP.T @ FLU_FROM_FRD


def reference_mocap_to_ned(position, quaternion, frame):
    """p_ned = W p_m, R_{N←F} = W R(q_m) B with scipy ``Rotation`` (canonical w ≥ 0)."""
    world, body = world_and_body(frame)
    rotation = Rotation.from_matrix(world @ Rotation.from_quat(quaternion).as_matrix() @ body)
    return np.asarray(position) @ world.T, rotation.as_quat(canonical=True)


def reference_ned_to_mocap(position, quaternion, frame):
    """p_m = Wᵀ p_ned, R(q_m) = Wᵀ R_{N←F} Bᵀ with scipy ``Rotation`` (canonical)."""
    world, body = world_and_body(frame)
    rotation = Rotation.from_matrix(world.T @ Rotation.from_quat(quaternion).as_matrix()
                                    @ body.T)
    return np.asarray(position) @ world, rotation.as_quat(canonical=True)


def kalman_predict(state, cov, dt, q):
    """S⁻ = F S, P⁻ = F P Fᵀ + Q with F = [[1, Δt], [0, 1]], Q = q[[Δt³/3, Δt²/2], [Δt²/2, Δt]]."""
    f = np.array([[1.0, dt], [0.0, 1.0]])
    noise = q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
    return f @ state, f @ cov @ f.T + noise


def kalman_update(state, cov, z, r):
    """K = P Hᵀ (H P Hᵀ + r)⁻¹; S⁺ = S + K (z − H S); P⁺ = (I − KH) P (I − KH)ᵀ + K r Kᵀ."""
    gain = cov @ H.T / (H @ cov @ H.T + r)
    state = state + gain @ (np.atleast_2d(z) - H @ state)
    i_kh = np.eye(2) - gain @ H
    return state, i_kh @ cov @ i_kh.T + r * gain @ gain.T


class ReferenceEstimator:
    """The estimator's filters composed as the equations read (``pose_estimator`` docstring)."""

    def __init__(self, config) -> None:
        self.config = config
        self.stamp_ns = None

    def update(self, stamp_ns, position_mocap, quaternion_mocap):
        config = self.config
        q = np.asarray(quaternion_mocap, dtype=float)
        position, quaternion = reference_mocap_to_ned(position_mocap, q / np.linalg.norm(q),
                                                      config.frame)
        measured = Rotation.from_quat(quaternion)
        dt = None if self.stamp_ns is None else (stamp_ns - self.stamp_ns) / 1e9
        self.stamp_ns = stamp_ns
        r_p, r_a = config.position_noise_m**2, config.attitude_noise_rad**2
        if dt is None or dt > config.reset_gap_s:
            self.state = np.vstack([position, np.zeros(3)])
            self.cov = np.diag([r_p, config.initial_velocity_std_mps**2])
            self.attitude, self.rate = measured, np.zeros(3)
            self.att_cov = np.diag([r_a, config.initial_angular_rate_std_radps**2])
        else:
            prior, prior_cov = kalman_predict(self.state, self.cov, dt, config.acceleration_psd)
            self.state, self.cov = kalman_update(prior, prior_cov, position, r_p)
            predicted = self.attitude * Rotation.from_rotvec(self.rate * dt)
            prior_att = np.vstack([np.zeros(3), self.rate])
            _, prior_att_cov = kalman_predict(prior_att, self.att_cov, dt,
                                              config.angular_acceleration_psd)
            innovation = (predicted.inv() * measured).as_rotvec()
            posterior, self.att_cov = kalman_update(prior_att, prior_att_cov, innovation, r_a)
            self.attitude = predicted * Rotation.from_rotvec(posterior[0])
            self.rate = posterior[1]
        return {
            "position_ned": position, "quaternion_frd_ned": quaternion,
            "filtered_position_ned": self.state[0],
            "filtered_quaternion_frd_ned": self.attitude.as_quat(canonical=True),
            "velocity_ned": self.state[1],
            "velocity_body": measured.as_matrix().T @ self.state[1],
            "angular_rate_body": self.rate,
            "filtered_pose_covariance": np.diag([self.cov[0, 0]] * 3 + [self.att_cov[0, 0]] * 3),
            "twist_covariance": np.diag([self.cov[1, 1]] * 3 + [self.att_cov[1, 1]] * 3),
        }
