"""How every compiled kernel of the project is built, and the warm-up of their caches.

Each piece of math (plant derivative, RK4, actuators, IMU, wind steps, mocap, bridge filter,
observers, control laws) is written once as a scalar, row-at-a-time function compiled by
Numba with :func:`kernel`: no Python objects inside, parameters as ``typing.NamedTuple``s of
floats, state and outputs in float64 arrays. The nodes, the batch loop, the campaigns, the
tests and the benchmarks call the same compiled functions, so a batch row and the same seed
run alone are equal bit for bit.

The options are fixed here, once:

- ``cache=True``: the machine code is stored on disk (see *Cache validity*) and loaded by the
  next process in ~0.1 s per kernel instead of compiled again;
- no ``fastmath``: IEEE-754 double arithmetic with no re-association or contraction, so a
  result does not depend on how LLVM vectorises a loop;
- ``error_model="numpy"``: a division by zero gives inf/NaN as in NumPy (which the plant's
  divergence checks then report) instead of raising inside the kernel.

**Cache validity.** Numba keys a function's cache on its own source file only: a compiled
caller (the batch engine) would keep running the old machine code of a kernel it inlined from
another file after that file changed. So the cache lives in a directory named by a hash of
every kernel source (:func:`cache_directory`: the ``kernels`` subpackages, the engine and this
module): any change to any of them starts a new, empty cache, and a stale one is never loaded.

A module with kernels lists itself in :data:`KERNEL_MODULES` and defines ``warm()``, which
calls each of its kernels once with representative arguments (the types the callers pass, so
the cached specialisation is the one used). ``python -m stvtol_common.compiled`` (run by
``make setup``) warms them all, so a node starts without compiling.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numba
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
    "stvtol_campaign.engine",
)


#: The packages whose ``kernels`` subpackage (and the engine) the cache key covers.
_KERNEL_PACKAGES = ("stvtol_dynamics", "stvtol_wind", "stvtol_mocap_bridge", "stvtol_control",
                    "stvtol_campaign")


def _kernel_sources() -> list[Path]:
    """Every source file whose code a compiled function may inline, in a fixed order."""
    files = [Path(__file__)]
    for package in _KERNEL_PACKAGES:
        spec = importlib.util.find_spec(package)
        if spec is None or not spec.submodule_search_locations:
            continue
        root = Path(next(iter(spec.submodule_search_locations)))
        files += sorted((root / "kernels").glob("*.py"))
        files += sorted(root.glob("engine*.py"))
    return files


def cache_directory() -> Path:
    """Where the compiled kernels are cached: ``<environment>/numba-cache/<hash of every
    kernel source>`` (module docstring), under the Python environment (the virtualenv)."""
    digest = hashlib.sha256()
    for path in _kernel_sources():
        digest.update(str(path.name).encode())
        digest.update(path.read_bytes())
    return Path(sys.prefix) / "numba-cache" / digest.hexdigest()[:16]


numba.config.CACHE_DIR = str(cache_directory())


def kernel(function: F) -> F:
    """Compile ``function`` with the project's kernel options (:data:`KERNEL_OPTIONS`)."""
    return njit(**KERNEL_OPTIONS)(function)


def specialisation(dispatcher: Any, arguments: tuple) -> Callable[..., Any] | None:
    """The compiled function the kernel ``dispatcher`` runs for ``arguments``: the overload of
    exactly their types, or None (none compiled for them yet, or no JIT).

    Calling it is what the dispatcher does after matching the argument types, minus the
    matching, which for the ``NamedTuple`` constants is done in Python, field by field, on
    every call (several µs, more than a one-row kernel runs). A caller keeps it only while it
    passes the very same argument objects (its own C arrays, its constants), whose types cannot
    change, and looks it up again when one is replaced. It relies on Numba's dispatcher
    internals (``overloads``, ``typeof_pyval``, ``entry_point``; Numba 0.6x): where they are
    missing the answer is None and the caller keeps the dispatcher."""
    try:
        signature = tuple(dispatcher.typeof_pyval(argument) for argument in arguments)
        overload = dispatcher.overloads.get(signature)
    except (AttributeError, TypeError, ValueError):
        return None
    return None if overload is None else overload.entry_point


class Specialised:
    """The kernel ``dispatcher`` called through the compiled specialisation of the arguments
    it is first given (:func:`specialisation`): through the dispatcher on that first call, and
    for good where no specialisation is found. For a caller that passes arguments of the same
    types on every call (its own C arrays and constants); :meth:`forget` when one of them is
    replaced, and the next call looks the specialisation up again."""

    __slots__ = ("dispatcher", "_entry")

    def __init__(self, dispatcher: Any) -> None:
        self.dispatcher = dispatcher
        self._entry: Callable[..., Any] | None = None

    def __call__(self, *arguments: Any) -> Any:
        entry = self._entry
        if entry is not None:
            return entry(*arguments)
        result = self.dispatcher(*arguments)  # compiles or loads the specialisation
        self._entry = specialisation(self.dispatcher, arguments) or self.dispatcher
        return result

    @property
    def specialised(self) -> bool:
        """True once calls go to a specialisation, not through the dispatcher."""
        return self._entry is not None and self._entry is not self.dispatcher

    def forget(self) -> None:
        """Look the specialisation up again on the next call (an argument was replaced)."""
        self._entry = None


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


def prune_caches() -> list[Path]:
    """Remove the cache directories of other kernel sources than these; returns them."""
    current = Path(numba.config.CACHE_DIR)
    removed = []
    for directory in sorted(current.parent.glob("*")):
        if directory.is_dir() and directory != current:
            shutil.rmtree(directory, ignore_errors=True)
            removed.append(directory)
    return removed


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m stvtol_common.compiled [MODULE …]``: compile and cache the kernels (and
    drop the caches of older kernel sources)."""
    names = list(argv if argv is not None else sys.argv[1:]) or list(KERNEL_MODULES)
    prune_caches()
    print(f"compiled kernels: cache {numba.config.CACHE_DIR} (the first build takes minutes)")
    started = time.perf_counter()
    for name, seconds in warm(names):
        print(f"  kernels of {name}: ready in {seconds:.1f} s")
    print(f"compiled kernels ready ({time.perf_counter() - started:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
