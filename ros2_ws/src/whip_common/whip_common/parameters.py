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


class ParameterRefused(ValueError):
    """A parameter value given at start that the node's checks refuse."""


def check_declared(node, check) -> None:
    """
    Run a node's on-set check over its declared values: overrides given at start.

    A value given on the command line or in a parameters file is declared without the
    on-set callback; this gives it the checks a live set gets. ParameterRefused names
    the parameter and the node's reason.
    """
    from rclpy.parameter import Parameter
    for name in node.list_parameters([], 0).names:
        parameter = node.get_parameter(name)
        if parameter.type_ == Parameter.Type.NOT_SET:
            continue
        result = check([parameter])
        if not result.successful:
            raise ParameterRefused(f'{name} = {parameter.value!r} refused: {result.reason}')


def make_node(make):
    """
    Return `make()`, or None after printing why its start was refused (one line).

    A value out of a parameter's range (rclpy's check at declaration) or refused by the
    node's own checks (ParameterRefused) ends the node's start with its reason; its main
    then exits 2, with no traceback.
    """
    from rclpy.exceptions import InvalidParameterValueException
    try:
        return make()
    except (ParameterRefused, InvalidParameterValueException) as error:
        import sys
        print(f'{sys.argv[0].rsplit("/", 1)[-1]}: {" ".join(str(error).split())}',
              file=sys.stderr)
        return None
