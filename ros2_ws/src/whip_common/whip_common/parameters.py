"""
Node parameters: each node's schema, one table, and the one way to declare from it.

A node lists its parameters once, as Specs: name, default (its type), description, the
range a `ros2 param set` is checked against (rclpy refuses a value outside it with a
reason), and whether it applies live (from the next episode, movement or search) or at
configure (it shapes what configure builds: refused while the node is configured). The
node declares from its table; docs/interfaces.md's tables and whip_bringup's YAML files are
written from the same tables (`python -m whip_tools.interfaces_doc --write`; a test fails
when either differs). Checks a range cannot express go in the node's on-set callback,
which refuses a bad value with a reason too.
"""
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Spec:
    """One parameter of a node, declared once."""

    name: str
    default: object                 # its value and type; a callable for a machine's own
    description: str
    value_range: tuple = None       # (low, high), inclusive, of a number
    at_configure: bool = False      # shapes what configure builds: refused while configured
    read_only: bool = False
    in_config: bool = True          # in whip_bringup's YAML (not a default of this machine)

    def default_value(self):
        """Return the default (called, for a callable one)."""
        return self.default() if callable(self.default) else self.default


def declare_all(node, specs) -> None:
    """Declare every Spec of a node's table."""
    for spec in specs:
        declare(node, spec.name, spec.default_value(), spec.description, spec.read_only,
                spec.value_range)


def names(specs, at_configure: bool = None) -> tuple:
    """Return the names of a table's Specs: all, or those that apply at configure (or not)."""
    return tuple(s.name for s in specs if at_configure is None or s.at_configure == at_configure)


def refused_while_configured(specs, parameters, configured: bool, what: str):
    """Return the refusal of a set of an at-configure parameter while configured, or None."""
    shaping = names(specs, at_configure=True)
    for parameter in parameters:
        if parameter.name in shaping and configured:
            return refuse(f'{parameter.name} shapes the {what}: deactivate and clean up the '
                          'node, set it, then configure and activate again')
    return None


def config_yaml(node_name: str, specs, source: str) -> str:
    """Return whip_bringup's YAML of a node: every Spec in its config, with its description."""
    import yaml
    lines = [f'# Parameters of {node_name}: its declared defaults, written from its schema',
             f'# ({source}) by `python -m whip_tools.interfaces_doc --write`; edit the schema.',
             f'/**/{node_name}:', '  ros__parameters:']
    for spec in specs:
        if not spec.in_config:
            continue
        value = yaml.safe_dump(spec.default_value(), default_flow_style=True, width=1000)
        lines += [f'    # {spec.description}', f'    {spec.name}: {value.splitlines()[0]}']
    return '\n'.join(lines) + '\n'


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
