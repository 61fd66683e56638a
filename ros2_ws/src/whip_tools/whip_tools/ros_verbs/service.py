"""
whip ros service call SERVICE TYPE [REQUEST_YAML]: call a service, print the response.

As `ros2 service call /optimise whip_msgs/srv/Optimise "{target: 3, max_evaluations: 39}"`:
waits for the service to appear (up to 30 s, saying so after 2), prints the request it
makes, waits for the response (--timeout) and prints it as YAML. A malformed request, or an
unknown field, ends in one line naming it.
"""
from ..arguments import UsageError

HELP = 'call a service with a YAML request and print the response (ros2 service call)'


def add_arguments(parser) -> None:
    """Call SERVICE TYPE [REQUEST]."""
    parser.add_argument('action', choices=('call',))
    parser.add_argument('service')
    parser.add_argument('type', help='e.g. whip_msgs/srv/Optimise')
    parser.add_argument('request', nargs='?', default='', help='the request as YAML')
    parser.add_argument('--timeout', type=float, default=24 * 3600.0,
                        help='s to wait for the response (default a day)')


def main(args) -> int:
    """Make the call."""
    from whip_common.services import call, ServiceFailed

    from ..ros_client import ros_node, saying_what_it_waits_for, SERVER_WAIT
    from ..ros_messages import MessageError, to_yaml, typed_request
    try:
        kind, request = typed_request(args.type, 'srv', args.request)
    except MessageError as error:
        raise UsageError(error) from None
    with ros_node('whip_ros_service') as node:
        client = node.create_client(kind, args.service)
        with saying_what_it_waits_for(f'service {args.service} to become available',
                                      lambda line: print(line, flush=True)):
            available = client.wait_for_service(timeout_sec=SERVER_WAIT)
        if not available:
            raise RuntimeError(f'service {args.service} is not available after {SERVER_WAIT:g} '
                               's (start the system with whip up)')
        print(f'requester: making request: {to_yaml(request)}\n', flush=True)
        try:
            response = call(client, request, args.timeout)
        except ServiceFailed as error:
            raise RuntimeError(str(error)) from None
        print(f'response:\n{to_yaml(response)}')
    return 0
