"""
whip ros: the ROS graph without ros2cli: nodes, topics, parameters, lifecycle, calls, run.

The ros2 command's everyday verbs for a system whose install has no ros2cli (ROS 2 from
PyPI): `whip ros nodes`, `topic echo|hz`, `param list|get|set|dump`, `lifecycle get|set`,
`service call`, `action send_goal`, `run`. Each prints what the `ros2` verb prints, and
takes its arguments in the same syntax (requests and goals as YAML, "{target: 3}").
"""
import importlib

from .. import arguments

HELP = 'look at and drive the running system without ros2cli (nodes, topics, params ...)'
VERBS = ('nodes', 'topic', 'param', 'lifecycle', 'service', 'action', 'run')


def add_arguments(parser) -> None:
    """Add the verbs, each a module of whip_tools.ros_verbs."""
    verbs = parser.add_subparsers(dest='verb', required=True)
    for name in VERBS:
        module = importlib.import_module(f'whip_tools.ros_verbs.{name}')
        verb = verbs.add_parser(name, help=module.HELP,
                                description=arguments.description(module))
        module.add_arguments(verb)
        verb.set_defaults(func=module.main)


def main(args) -> int:
    """Run the verb (set_defaults gives each verb's own main)."""
    return args.func(args)
