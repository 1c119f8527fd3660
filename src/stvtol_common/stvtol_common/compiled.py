"""How every compiled kernel of the project is built, and the warm-up of their caches.

Each piece of math (plant derivative, RK4, actuators, IMU, wind steps, mocap, bridge filter,
observers, control laws) is written once as a scalar, row-at-a-time function compiled by
Numba with :func:`kernel`: no Python objects inside, parameters as ``typing.NamedTuple``s of
floats, state and outputs in float64 arrays. The nodes, the batch loop, the campaigns, the
tests and the benchmarks call the same compiled functions, so a batch row and the same seed
run alone are equal bit for bit.

The options are fixed here, once:

- ``cache=True``: the machine code is stored next to the source (``__pycache__``) and loaded
  by the next process in ~0.1 s per kernel instead of compiled again;
- no ``fastmath``: IEEE-754 double arithmetic with no re-association or contraction, so a
  result does not depend on how LLVM vectorises a loop;
- ``error_model="numpy"``: a division by zero gives inf/NaN as in NumPy (which the plant's
  divergence checks then report) instead of raising inside the kernel.

A module with kernels lists itself in :data:`KERNEL_MODULES` and defines ``warm()``, which
calls each of its kernels once with representative arguments (the types the callers pass, so
the cached specialisation is the one used). ``python -m stvtol_common.compiled`` (run by
``make setup``) warms them all, so a node starts without compiling.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from numba import njit

F = TypeVar("F", bound=Callable[..., Any])

#: Options of every kernel (module docstring).
KERNEL_OPTIONS: dict[str, Any] = {"cache": True, "fastmath": False, "error_model": "numpy"}

#: Modules holding kernels; each defines ``warm()``.
KERNEL_MODULES: tuple[str, ...] = (
    "stvtol_dynamics.kernels",
    "stvtol_wind.kernels",
    "stvtol_mocap_bridge.kernels",
    "stvtol_control.kernels",
)


def kernel(function: F) -> F:
    """Compile ``function`` with the project's kernel options (:data:`KERNEL_OPTIONS`)."""
    return njit(**KERNEL_OPTIONS)(function)


def warm(modules: Sequence[str] = KERNEL_MODULES) -> list[tuple[str, float]]:
    """Import each module and call its ``warm()``; returns (module, seconds) per module.

    A module that does not exist yet is skipped (a package may have no kernels)."""
    timings = []
    for name in modules:
        started = time.perf_counter()
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as error:
            if error.name != name:
                raise
            continue
        module.warm()
        timings.append((name, time.perf_counter() - started))
    return timings


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m stvtol_common.compiled [MODULE …]``: compile and cache the kernels."""
    names = list(argv if argv is not None else sys.argv[1:]) or list(KERNEL_MODULES)
    started = time.perf_counter()
    for name, seconds in warm(names):
        print(f"  kernels of {name}: ready in {seconds:.1f} s")
    print(f"compiled kernels ready ({time.perf_counter() - started:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
