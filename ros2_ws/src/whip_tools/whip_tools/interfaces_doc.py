"""
What is written from the nodes' parameter schemas: docs/interfaces.md's tables, the YAMLs.

Each node declares from its table of Specs (whip_common.parameters); this writes the same
tables into docs/interfaces.md (between its `<!-- parameters -->` markers) and into
whip_bringup's config/*.yaml. `python -m whip_tools.interfaces_doc` prints the tables;
`--write` writes both into the repository at the working directory (or --root). Tests keep
both equal to what this writes.
"""
import argparse
from contextlib import contextmanager
import os
from pathlib import Path

MARKER = '<!-- parameters -->'


def schemas():
    """Return (node name, executable, its schema's module, its Specs) of the system's nodes."""
    from whip_controller import controller_node
    from whip_mocap import mocap_node
    from whip_optimizer import optimiser_node
    from whip_sim import plant_node
    return [('whip_plant', 'whip_sim plant_node', 'whip_sim/plant_node.py',
             plant_node.PARAMETERS),
            ('impedance_controller', 'whip_controller impedance_controller',
             'whip_controller/controller_node.py', controller_node.PARAMETERS),
            ('whip_optimizer', 'whip_optimizer optimiser_node',
             'whip_optimizer/optimiser_node.py', optimiser_node.PARAMETERS),
            ('whip_mocap', 'whip_mocap mocap_node', 'whip_mocap/mocap_node.py',
             mocap_node.PARAMETERS)]


@contextmanager
def _machine_free_defaults():
    """Defaults under runs/ as `$WHIP_ROOT/runs`, not this machine's path."""
    root = os.environ.get('WHIP_ROOT')
    os.environ['WHIP_ROOT'] = '$WHIP_ROOT'
    try:
        yield
    finally:
        if root is None:
            os.environ.pop('WHIP_ROOT')
        else:
            os.environ['WHIP_ROOT'] = root


def parameter_tables() -> str:
    """Return one Markdown table per node: name, type, default, range, what it does."""
    with _machine_free_defaults():
        return '\n'.join(_table(name, executable, specs)
                         for name, executable, _, specs in schemas())


def config_files() -> dict:
    """Return {whip_bringup's config file name: its YAML text}."""
    from whip_common.parameters import config_yaml
    return {f'{name}.yaml': config_yaml(name, specs, source)
            for name, _, source, specs in schemas()}


def _table(node: str, executable: str, specs) -> str:
    lines = [f'### `{node}` ({executable})', '',
             '| parameter | type | default | range | what it does, when it applies |',
             '|---|---|---|---|---|']
    for spec in sorted(specs, key=lambda s: s.name):
        value = spec.default_value()
        shown = f'{spec.value_range[0]:g} .. {spec.value_range[1]:g}' if spec.value_range else ''
        read_only = ' (read only)' if spec.read_only and 'read only' not in spec.description \
            else ''
        lines.append(f'| `{spec.name}` | {_type(value)} | {_value(value)} | {shown} | '
                     f'{_cell(spec.description)}{read_only} |')
    return '\n'.join(lines) + '\n'


def _type(value) -> str:
    names = {bool: 'bool', int: 'int', float: 'float', str: 'string'}
    if isinstance(value, (list, tuple)):
        return f'{names[type(value[0])]}[]'
    return names[type(value)]


def _value(value) -> str:
    if isinstance(value, (list, tuple)):
        items = list(value)
        shown = ', '.join(f'{v:g}' if isinstance(v, float) else repr(v) for v in items[:4])
        return f'[{shown}{", ..." if len(items) > 4 else ""}] ({len(items)})'
    if isinstance(value, str):
        return f'`{value}`' if value else '""'
    return f'{value:g}' if isinstance(value, float) else str(value).lower() \
        if isinstance(value, bool) else str(value)


def _cell(text: str) -> str:
    return ' '.join(text.split()).replace('|', '\\|')


def write(root: Path) -> None:
    """Write the tables into docs/interfaces.md and the YAMLs into whip_bringup/config/."""
    doc = root / 'docs' / 'interfaces.md'
    before, _, after = doc.read_text().split(MARKER)
    doc.write_text(f'{before}{MARKER}\n{parameter_tables()}{MARKER}{after}')
    config = root / 'ros2_ws' / 'src' / 'whip_bringup' / 'config'
    for name, text in config_files().items():
        (config / name).write_text(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--write', action='store_true', help='write docs/interfaces.md and '
                        "whip_bringup's config/*.yaml into the repository")
    parser.add_argument('--root', default='.', help='the repository (default: here)')
    args = parser.parse_args()
    if args.write:
        write(Path(args.root))
    else:
        print(parameter_tables(), end='')


if __name__ == '__main__':
    main()
