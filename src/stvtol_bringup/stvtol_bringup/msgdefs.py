"""ROS 2 message definitions for MCAP schemas, without a ROS runtime.

A schema in a rosbag2 MCAP file is the type's ``.msg`` text followed by the definitions of every
nested type (the ``ros2msg`` encoding ``ros2 bag`` writes), plus the RIHS01 type hash. Both come
from rosbags' bundled Jazzy type store; a type it does not know is loaded from the ``.msg`` files
installed with the interface package (``<prefix>/share/<pkg>/msg/<Type>.msg`` under
``sys.prefix`` and every ``AMENT_PREFIX_PATH`` entry), nested types included.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore


class UnknownMessageType(LookupError):  # noqa: N818 - reads better at the raise site
    """No definition could be found for a message type."""


@dataclass(frozen=True)
class MessageDefinition:
    """A message type's schema text (``ros2msg``) and RIHS01 hash."""

    msgtype: str
    text: str
    rihs01: str


def _search_prefixes() -> list[Path]:
    prefixes = [Path(sys.prefix)]
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            prefixes.append(Path(entry))
    return prefixes


def _find_msg_file(msgtype: str) -> Path | None:
    package, _, name = msgtype.partition("/msg/")
    for prefix in _search_prefixes():
        candidate = prefix / "share" / package / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
    return None


class MessageDefinitions:
    """Cache of schema texts; one instance per writer/player."""

    def __init__(self, typestore: Typestore | None = None) -> None:
        self.typestore = typestore if typestore is not None else get_typestore(Stores.ROS2_JAZZY)
        self._cache: dict[str, MessageDefinition] = {}

    def _register_from_files(self, msgtype: str, pending: set[str]) -> None:
        if msgtype in self.typestore.fielddefs or msgtype in pending:
            return
        path = _find_msg_file(msgtype)
        if path is None:
            raise UnknownMessageType(
                f"no definition for message type '{msgtype}' (not in the Jazzy type store and "
                f"no .msg file under {', '.join(str(p) for p in _search_prefixes())})"
            )
        pending.add(msgtype)
        types = get_types_from_msg(path.read_text(encoding="utf8"), msgtype)
        for _, fields in types.values():
            for _, field in fields:
                for nested in _nested_names(field):
                    self._register_from_files(nested, pending)
        self.typestore.register(types)

    def get(self, msgtype: str) -> MessageDefinition:
        """Schema of ``msgtype`` (e.g. ``"nav_msgs/msg/Odometry"``); raises UnknownMessageType."""
        cached = self._cache.get(msgtype)
        if cached is not None:
            return cached
        if "/msg/" not in msgtype:
            raise UnknownMessageType(f"'{msgtype}' is not a ROS 2 message type name (pkg/msg/T)")
        self._register_from_files(msgtype, set())
        text, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        definition = MessageDefinition(msgtype, text, self.typestore.hash_rihs01(msgtype))
        self._cache[msgtype] = definition
        return definition


def _nested_names(field: object) -> list[str]:
    """Names of the message types a rosbags field description refers to."""
    names: list[str] = []

    def visit(item: object) -> None:
        if isinstance(item, str) and "/msg/" in item:
            names.append(item)
        elif isinstance(item, tuple | list):
            for sub in item:
                visit(sub)

    visit(field)
    return names
