"""Generic save/restore of a batched object graph's state, row by row (envelope analysis).

The envelope linearises the closed loop by finite differences of its one-tick map, so it needs
the loop's state as a vector per batch row, to read and to overwrite. Rather than list the
state of every core by hand (which would silently go stale when a control law gains an
internal state), :func:`discover` walks the object graph from a root — instance attributes,
``__slots__``, lists, tuples, deques, dicts, dataclasses — and collects every *slot* that holds
per-row memory:

* a writeable float ``numpy`` array whose first axis is the batch (shape (B, …)), or
* a ``scipy.spatial.transform.Rotation`` of length B (read and written as (B, 4) quaternions).

Arrays are written in place (aliases see the change); an array sharing memory with one found
earlier is skipped. Integer/bool arrays (stamps, counters, flags), scalars and objects without
the batch axis are not states here: they are restored by copying the whole graph
(``copy.deepcopy``), which is how every finite-difference evaluation starts. Constant per-row
arrays (prefilter matrices, gains stored per row) are collected too; the linearisation drops
them afterwards (:mod:`stvtol_control.envelope_linear`: rows of the Jacobian equal to a unit
row are parameters, not states).
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from types import FunctionType, MethodType, ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from stvtol_common.compiled import Specialised

Array = NDArray[np.float64]

#: One step of a path: ("attr", name) or ("item", key).
Step = tuple[str, Any]


@dataclass(frozen=True)
class Slot:
    """One per-row memory location: its path from the root, per-row shape, kind."""

    path: tuple[Step, ...]
    row_shape: tuple[int, ...]
    kind: str  # "array" | "rotation"

    @property
    def size(self) -> int:
        """Entries per row."""
        return math.prod(self.row_shape)

    @property
    def name(self) -> str:
        """Readable path, e.g. ``controller.pitch_filter.state``."""
        parts = []
        for kind, key in self.path:
            parts.append(f".{key}" if kind == "attr" else f"[{key!r}]")
        return "".join(parts).lstrip(".")


#: Not state: code (a kernel called through its specialisation among it), a generator, scalars.
_SKIP_TYPES = (ModuleType, FunctionType, MethodType, type, Specialised, np.random.Generator, str,
               bytes, int, float, complex, bool, type(None))


def _children(obj: Any) -> Iterator[tuple[Step, Any]]:
    if isinstance(obj, dict):
        for key in sorted(obj, key=repr):
            yield ("item", key), obj[key]
        return
    if isinstance(obj, list | tuple | deque):
        for index, value in enumerate(obj):
            yield ("item", index), value
        return
    names: list[str] = []
    if hasattr(obj, "__dict__"):
        names.extend(sorted(vars(obj)))
    for cls in type(obj).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if name not in names and hasattr(obj, name):
                names.append(name)
    for name in names:
        yield ("attr", name), getattr(obj, name)


def discover(root: Any, batch: int) -> list[Slot]:
    """Every per-row float slot reachable from ``root`` (module docstring), in a fixed order."""
    slots: list[Slot] = []
    seen: set[int] = set()
    arrays: list[np.ndarray] = []

    def visit(obj: Any, path: tuple[Step, ...]) -> None:
        if isinstance(obj, _SKIP_TYPES) or id(obj) in seen:
            return
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            if (obj.ndim >= 1 and obj.shape[0] == batch and obj.dtype == np.float64
                    and obj.flags.writeable
                    and not any(np.shares_memory(obj, other) for other in arrays)):
                arrays.append(obj)
                slots.append(Slot(path, tuple(obj.shape[1:]), "array"))
            return
        if isinstance(obj, Rotation):
            if not obj.single and len(obj) == batch:
                slots.append(Slot(path, (4,), "rotation"))
            return
        if dataclasses.is_dataclass(obj) or hasattr(obj, "__dict__") or isinstance(
                obj, dict | list | tuple | deque) or hasattr(type(obj), "__slots__"):
            for step, child in _children(obj):
                visit(child, path + (step,))

    visit(root, ())
    return slots


def _resolve(root: Any, path: tuple[Step, ...]) -> tuple[Any, Step]:
    parent = root
    for kind, key in path[:-1]:
        parent = getattr(parent, key) if kind == "attr" else parent[key]
    return parent, path[-1]


def _get(root: Any, path: tuple[Step, ...]) -> Any:
    parent, (kind, key) = _resolve(root, path)
    return getattr(parent, key) if kind == "attr" else parent[key]


def _set(root: Any, path: tuple[Step, ...], value: Any) -> None:
    parent, (kind, key) = _resolve(root, path)
    if kind == "attr":
        object.__setattr__(parent, key, value)  # frozen dataclasses too
    else:
        parent[key] = value


def state_size(slots: list[Slot]) -> int:
    """Entries per row over all slots."""
    return sum(slot.size for slot in slots)


def read(root: Any, slots: list[Slot]) -> Array:
    """The state matrix (B, n): every slot's row flattened, in slot order."""
    columns = []
    for slot in slots:
        value = _get(root, slot.path)
        if slot.kind == "rotation":
            columns.append(value.as_quat())
        else:
            array = np.asarray(value)
            columns.append(array.reshape(array.shape[0], -1))
    return np.concatenate(columns, axis=1)


def write(root: Any, slots: list[Slot], values: Array) -> None:
    """Overwrite every slot with the columns of ``values`` (B, n) (arrays in place)."""
    offset = 0
    for slot in slots:
        block = values[:, offset: offset + slot.size]
        offset += slot.size
        if slot.kind == "rotation":
            _set(root, slot.path, Rotation.from_quat(block))
        else:
            target = _get(root, slot.path)
            target[...] = block.reshape(target.shape)


def column_names(slots: list[Slot]) -> list[str]:
    """One name per state entry: ``path[i,j]``."""
    names = []
    for slot in slots:
        for index in np.ndindex(*slot.row_shape) if slot.row_shape else [()]:
            suffix = "[" + ",".join(map(str, index)) + "]" if index else ""
            names.append(slot.name + suffix)
    return names
