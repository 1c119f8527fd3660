"""Declarative ROS parameters with descriptors, validated at start-up and at runtime.

A node lists :class:`ParamSpec` entries; :func:`declare` declares each with a
``ParameterDescriptor`` (description, range, read-only) and :func:`attach_validator` refuses a
runtime change with the reason when it violates a spec or the node's own check.
"""

from __future__ import annotations

import array
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter: name, default (its type fixes the parameter type), and constraints.

    ``minimum``/``maximum`` become a descriptor range (closed interval); ``choices`` are checked
    by the validator; ``read_only`` parameters can only be set at start-up (params file or
    ``-p``).
    """

    name: str
    default: Any
    description: str
    minimum: float | int | None = None
    maximum: float | int | None = None
    choices: Sequence[Any] = field(default_factory=tuple)
    read_only: bool = False
    #: Needed only when ``default`` is an empty list, whose element type rclpy cannot infer.
    array_type: Parameter.Type | None = None

    def descriptor(self) -> ParameterDescriptor:
        """The ``ParameterDescriptor`` announced for this parameter."""
        text = self.description
        if self.choices:
            text += f" One of: {', '.join(map(str, self.choices))}."
        descriptor = ParameterDescriptor(description=text, read_only=self.read_only)
        if self.minimum is not None or self.maximum is not None:
            if isinstance(self.default, bool):
                raise TypeError(f"parameter '{self.name}': a bool cannot have a range")
            if isinstance(self.default, int):
                descriptor.integer_range = [
                    IntegerRange(
                        from_value=int(self.minimum if self.minimum is not None else -(2**62)),
                        to_value=int(self.maximum if self.maximum is not None else 2**62),
                        step=0,
                    )
                ]
            else:
                descriptor.floating_point_range = [
                    FloatingPointRange(
                        from_value=float(self.minimum if self.minimum is not None else -1e300),
                        to_value=float(self.maximum if self.maximum is not None else 1e300),
                        step=0.0,
                    )
                ]
        return descriptor

    def check(self, value: Any) -> str | None:
        """The reason ``value`` is not allowed, or ``None`` when it is."""
        if self.choices and value not in self.choices:
            return f"'{self.name}' = {value!r} is not one of {list(self.choices)}"
        if isinstance(value, int | float) and not isinstance(value, bool):
            if self.minimum is not None and value < self.minimum:
                return f"'{self.name}' = {value} is below the minimum {self.minimum}"
            if self.maximum is not None and value > self.maximum:
                return f"'{self.name}' = {value} is above the maximum {self.maximum}"
        return None


class ParameterError(ValueError):
    """A start-up parameter is invalid; the message names the parameter, value and rule."""


def _declare_one(node: Node, spec: ParamSpec, default: Any) -> Parameter:
    """Declare one parameter; rclpy's own refusals (out of range, wrong type) become
    :class:`ParameterError` so that the entry point reports them as ``error: …``."""
    try:
        return node.declare_parameter(spec.name, default, spec.descriptor())
    except (ParameterException, TypeError) as error:
        raise ParameterError(
            f"{node.get_name()}: invalid parameter '{spec.name}': {error}"
        ) from error


def declare(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the values in force, all checked.

    Raises :class:`ParameterError` naming the first invalid parameter (out of range, wrong
    type for the declared default, not one of the choices).
    """
    values: dict[str, Any] = {}
    for spec in specs:
        if isinstance(spec.default, list) and not spec.default:
            if spec.array_type is None:
                raise TypeError(f"parameter '{spec.name}': an empty-list default needs array_type")
            parameter = _declare_one(node, spec, spec.array_type)
            value = [] if parameter.value is None else list(parameter.value)
        else:
            parameter = _declare_one(node, spec, spec.default)
            value = parameter.value
            if isinstance(value, tuple | list | array.array):
                value = list(value)
        reason = spec.check(value)
        if reason is not None:
            raise ParameterError(f"{node.get_name()}: invalid parameter {reason}")
        values[spec.name] = value
    return values


def attach_validator(
    node: Node,
    specs: Iterable[ParamSpec],
    check: Callable[[Mapping[str, Any]], str | None] | None = None,
) -> None:
    """Refuse runtime changes that break a spec or ``check``.

    ``check`` receives the proposed {name: value} set (only the changed parameters) and returns
    the reason to refuse, or ``None`` to accept. The refusal reason reaches the caller in
    ``SetParametersResult.reason`` and is logged as a warning.
    """
    by_name = {spec.name: spec for spec in specs}

    def on_set(parameters: list[Parameter]) -> SetParametersResult:
        proposed = {p.name: p.value for p in parameters}
        for name, value in proposed.items():
            spec = by_name.get(name)
            reason = spec.check(value) if spec is not None else None
            if reason is not None:
                node.get_logger().warning(f"refused parameter change: {reason}")
                return SetParametersResult(successful=False, reason=reason)
        if check is not None:
            reason = check(proposed)
            if reason is not None:
                node.get_logger().warning(f"refused parameter change: {reason}")
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
