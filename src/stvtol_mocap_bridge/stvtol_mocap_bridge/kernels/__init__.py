"""Compiled kernels of the mocap package (``stvtol_common.compiled``), one module per piece:

* :mod:`.quaternion` — Hamilton product, normalisation, canonical forms, Exp/Log, R(q);
* :mod:`.frames` — the mocap ↔ NED/FRD pose maps;
* :mod:`.cv_filter` — the constant-velocity Kalman filter (predict/update);
* :mod:`.emulator` — the mocap emulator's capture model;
* :mod:`.estimator` — the bridge's pose estimator (checks, frame map, filters).

The Python classes (``MocapEmulator``, ``BatchPoseEstimator``, ``MocapPoseEstimator``) call the
rows kernels for a batch and for one run (B = 1), so a batch row equals its run alone bit for
bit.
"""

from __future__ import annotations

from stvtol_mocap_bridge.kernels import cv_filter, emulator, estimator, frames, quaternion


def warm() -> None:
    """Compile every kernel of the package for the argument types its callers pass."""
    for module in (quaternion, frames, cv_filter, emulator, estimator):
        module.warm()
