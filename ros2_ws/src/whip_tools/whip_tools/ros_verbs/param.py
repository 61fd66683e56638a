"""
whip ros param list|get|set|dump NODE [NAME [VALUE]]: a node's parameters.

As `ros2 param`: `list NODE` names them; `get NODE NAME` prints "Double value is: 0.0001";
`set NODE NAME VALUE` (VALUE in YAML: 0.001, true, [1, 2], text) prints "Set parameter
successful", or one line with the node's reason for refusing (exit 1); `dump NODE` prints
them all as a parameters file.
"""
import yaml

from ..arguments import UsageError

HELP = "a node's parameters: list, get, set (a refusal prints the node's reason), dump"
KINDS = {1: 'Boolean', 2: 'Integer', 3: 'Double', 4: 'String', 5: 'Byte array',
         6: 'Boolean array', 7: 'Integer array', 8: 'Double array', 9: 'String array'}


def add_arguments(parser) -> None:
    """list|get|set|dump NODE [NAME [VALUE]]."""
    parser.add_argument('action', choices=('list', 'get', 'set', 'dump'))
    parser.add_argument('node', help='the node, e.g. /whip_plant')
    parser.add_argument('name', nargs='?', help='the parameter (get, set)')
    parser.add_argument('value', nargs='?', help='the value, as YAML (set)')
    parser.add_argument('--timeout', type=float, default=10.0, help='s to wait (default 10)')


def main(args) -> int:
    """Run the action on the node's parameter services."""
    from whip_common.services import call, ServiceFailed

    from ..ros_client import ros_node
    if args.action in ('get', 'set') and not args.name:
        raise UsageError(f'{args.action} needs the parameter name')
    if args.action == 'set' and args.value is None:
        raise UsageError('set needs a value (YAML: 0.001, true, [1, 2], text)')
    name = args.node if args.node.startswith('/') else '/' + args.node
    with ros_node('whip_ros_param') as node:
        def ask(kind, service, request):
            try:
                return call(node.create_client(kind, f'{name}/{service}'), request,
                            args.timeout, 1.0)
            except ServiceFailed:
                raise RuntimeError(f'{name} answers no {service}: is it running? (start the '
                                   'system with whip up)') from None
        ACTIONS[args.action](ask, name, args)
    return 0


def _list_or_dump(ask, name, args) -> None:
    from rcl_interfaces.srv import GetParameters, ListParameters
    from rclpy.parameter import parameter_value_to_python
    names = sorted(ask(ListParameters, 'list_parameters', ListParameters.Request()).result.names)
    if args.action == 'list':
        print(f'{name}:')
        for parameter in names:
            print(f'  {parameter}')
        return
    values = ask(GetParameters, 'get_parameters', GetParameters.Request(names=names))
    dump = {name: {'ros__parameters': {n: parameter_value_to_python(v)
                                       for n, v in zip(names, values.values)}}}
    print(yaml.safe_dump(dump, sort_keys=False).rstrip())


def _get(ask, name, args) -> None:
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python
    value = ask(GetParameters, 'get_parameters',
                GetParameters.Request(names=[args.name])).values[0]
    if value.type == 0:
        raise RuntimeError(f'{name} has no parameter {args.name!r}')
    print(f'{KINDS[value.type]} value is: {parameter_value_to_python(value)}')


def _set(ask, name, args) -> None:
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    try:
        value = yaml.safe_load(args.value)
    except yaml.YAMLError:
        value = args.value
    parameter = Parameter(args.name, value=value).to_parameter_msg()
    result = ask(SetParameters, 'set_parameters',
                 SetParameters.Request(parameters=[parameter])).results[0]
    if not result.successful:
        raise RuntimeError(f'setting parameter failed: {result.reason}')
    print('Set parameter successful')


ACTIONS = {'list': _list_or_dump, 'dump': _list_or_dump, 'get': _get, 'set': _set}
