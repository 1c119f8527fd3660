"""Compiled kernels of the wind models (docs/design.md §6): one module per piece.

:mod:`.ou` (Ornstein–Uhlenbeck step), :mod:`.mil8785c` (Dryden intensities and scales),
:mod:`.shaping` (exact discretisation of the shaping filters), :mod:`.dryden` (the physical
Dryden step), :mod:`.fawg` (fan-array flow, spin-up, duty), :mod:`.odometry` (the nodes'
ground-truth check). ``warm()`` compiles and caches them all (``python -m
stvtol_common.compiled``).
"""

from __future__ import annotations

from stvtol_wind.kernels import dryden, fawg, mil8785c, odometry, ou, shaping


def warm() -> None:
    """Call every kernel once with the argument types the real callers pass."""
    for module in (ou, mil8785c, shaping, dryden, fawg, odometry):
        module.warm()
