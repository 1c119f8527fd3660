"""Parameter declaration for this package's nodes: every start-up problem is a ParameterError."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rclpy.exceptions import ParameterException
from rclpy.node import Node
from stvtol_common.params import ParameterError, ParamSpec, declare


def declare_checked(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """``stvtol_common.params.declare``, with rclpy's own refusals (out-of-range, wrong type)
    turned into :class:`ParameterError` so that ``run_node`` reports them as ``error: …``."""
    try:
        return declare(node, specs)
    except ParameterException as error:
        raise ParameterError(f"{node.get_name()}: invalid parameter: {error}") from error
