"""
Node parameters: one way to declare them, with descriptors, ranges and live checks.

A parameter is declared with a description and, for numbers, the range a `ros2 param set`
is checked against (rclpy refuses a value outside it with a reason). Checks a range cannot
express go in the node's on-set callback, which refuses a bad value with a reason too.
"""
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)


def declare(node, name: str, default, description: str, read_only: bool = False,
            value_range: tuple = None):
    """
    Declare `name` on `node` with its default, description and range; return its value.

    `value_range` is (low, high), inclusive, for a float or integer parameter.
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if value_range is not None:
        low, high = value_range
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
        else:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    return node.declare_parameter(name, default, descriptor).value


def refuse(reason: str) -> SetParametersResult:
    """Return the answer of an on-set callback that refuses a change."""
    return SetParametersResult(successful=False, reason=reason)


def accept() -> SetParametersResult:
    """Return the answer of an on-set callback that accepts a change."""
    return SetParametersResult(successful=True)


def values(node, names) -> dict:
    """Return the current values of `names` on `node` (read at the start of each episode)."""
    return {name: node.get_parameter(name).value for name in names}
