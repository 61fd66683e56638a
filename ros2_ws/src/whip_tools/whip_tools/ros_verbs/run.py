"""
whip ros run PKG EXECUTABLE [ARGS ...]: start one node as `ros2 run` does.

As `ros2 run whip_sim plant_node --ros-args -p control_period:=0.001`: finds the executable
where ros2 run looks (the package's lib/<package>/ in the install prefixes) and runs it in
this process, every argument after it passed on (--ros-args, -p, --params-file, -r, __ns,
__node); Ctrl-C stops it as it stops the node.
"""
import os
from pathlib import Path

HELP = 'start one node of a package in the foreground (ros2 run), --ros-args and all'


def add_arguments(parser) -> None:
    """PKG EXECUTABLE [ARGS]."""
    parser.add_argument('package')
    parser.add_argument('executable')
    parser.add_argument('arguments', nargs='...', help='passed on (e.g. --ros-args -p x:=1)')


def main(args) -> int:
    """Replace this process by the node's (it keeps the terminal and its signals)."""
    from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    try:
        prefix = Path(get_package_prefix(args.package))
    except PackageNotFoundError:
        raise RuntimeError(f'package {args.package!r} not found (is the workspace built and '
                           'sourced? . scripts/env.sh)') from None
    path = prefix / 'lib' / args.package / args.executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        found = sorted(p.name for p in (prefix / 'lib' / args.package).glob('*')
                       if os.access(p, os.X_OK)) if (prefix / 'lib' / args.package).is_dir() \
            else []
        raise RuntimeError(f'no executable {args.executable!r} in package {args.package} '
                           f'(its executables: {", ".join(found) or "none"})')
    os.execv(str(path), [str(path), *args.arguments])
