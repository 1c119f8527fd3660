"""Import ROS 2 message classes by type name (``pkg/msg/Type``) without rosidl_runtime_py."""

from __future__ import annotations

import importlib
from typing import Any


def import_message_type(msgtype: str) -> type[Any]:
    """The Python class of ``msgtype``, e.g. ``"nav_msgs/msg/Odometry"``; ImportError if absent."""
    package, kind, name = (msgtype.split("/") + ["", ""])[:3]
    if kind != "msg" or not package or not name:
        raise ImportError(f"'{msgtype}' is not a message type name of the form pkg/msg/Type")
    try:
        module = importlib.import_module(f"{package}.msg")
    except ImportError as error:
        raise ImportError(f"message package '{package}' is not installed ({error})") from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise ImportError(f"package '{package}' has no message '{name}'") from None
