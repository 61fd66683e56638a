"""
docs/interfaces.md's parameter tables, read from the nodes' own declarations.

`python -m whip_tools.interfaces_doc` prints them; a test keeps the file's block (between
its `<!-- parameters -->` markers) equal to what this prints.
"""
import os

from rcl_interfaces.msg import ParameterType
import rclpy

MARKER = '<!-- parameters -->'
TYPES = {ParameterType.PARAMETER_BOOL: 'bool', ParameterType.PARAMETER_INTEGER: 'int',
         ParameterType.PARAMETER_DOUBLE: 'float', ParameterType.PARAMETER_STRING: 'string',
         ParameterType.PARAMETER_DOUBLE_ARRAY: 'float[]',
         ParameterType.PARAMETER_STRING_ARRAY: 'string[]',
         ParameterType.PARAMETER_INTEGER_ARRAY: 'int[]',
         ParameterType.PARAMETER_BOOL_ARRAY: 'bool[]'}


def node_classes():
    """Return (executable, node class) of the system's three nodes."""
    from whip_controller.controller_node import ImpedanceControllerNode
    from whip_optimizer.optimiser_node import OptimiserNode
    from whip_sim.plant_node import PlantNode
    return [('whip_sim plant_node', PlantNode),
            ('whip_controller impedance_controller', ImpedanceControllerNode),
            ('whip_optimizer optimiser_node', OptimiserNode)]


def parameter_tables() -> str:
    """Return one Markdown table per node: name, type, default, range, what it does."""
    context = rclpy.Context()
    rclpy.init(context=context)
    blocks = []
    root = os.environ.get('WHIP_ROOT')
    os.environ['WHIP_ROOT'] = '$WHIP_ROOT'        # defaults under it, not this machine's path
    try:
        for executable, node_class in node_classes():
            node = node_class(context=context)
            try:
                blocks.append(_table(node, executable))
            finally:
                node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
        if root is None:
            os.environ.pop('WHIP_ROOT')
        else:
            os.environ['WHIP_ROOT'] = root
    return '\n'.join(blocks)


def _table(node, executable: str) -> str:
    lines = [f'### `{node.get_name()}` ({executable})', '',
             '| parameter | type | default | range | what it does, when it applies |',
             '|---|---|---|---|---|']
    for name in sorted(node._parameters):
        if name in ('use_sim_time', 'start_type_description_service'):      # rclpy's own
            continue
        descriptor = node.describe_parameter(name)
        value = node.get_parameter(name).value
        lines.append(f'| `{name}` | {TYPES.get(descriptor.type, "?")} | {_value(value)} | '
                     f'{_range(descriptor)} | {_cell(descriptor.description)}'
                     f'{_read_only(descriptor)} |')
    return '\n'.join(lines) + '\n'


def _read_only(descriptor) -> str:
    if descriptor.read_only and 'read only' not in descriptor.description:
        return ' (read only)'
    return ''


def _range(descriptor) -> str:
    for found in (descriptor.floating_point_range, descriptor.integer_range):
        if found:
            return f'{found[0].from_value:g} .. {found[0].to_value:g}'
    return ''


def _value(value) -> str:
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        items = list(value)
        shown = ', '.join(f'{v:g}' if isinstance(v, float) else repr(v) for v in items[:4])
        return f'[{shown}{", ..." if len(items) > 4 else ""}] ({len(items)})'
    if isinstance(value, str):
        return f'`{value}`' if value else '""'
    return f'{value:g}' if isinstance(value, float) else str(value).lower() \
        if isinstance(value, bool) else str(value)


def _cell(text: str) -> str:
    return ' '.join(text.split()).replace('|', '\\|')


if __name__ == '__main__':
    print(parameter_tables(), end='')
