"""
whip view: relay the system's topics to the Foxglove app until Ctrl-C.

Start a Foxglove WebSocket server that relays the plant's markers, joint states, whip
state, /clock and the optimisation progress with their ROS 2 schemas. Open
ws://127.0.0.1:PORT in the Foxglove app and import docs/foxglove/whip-layout.json (3D
scene, joint angles, L* over evaluations).
"""
import sys
import time

from .. import arguments

HELP = 'live view: relay the system to the Foxglove app (WebSocket)'


def add_arguments(parser) -> None:
    """Return the options of `whip view`."""
    parser.add_argument('--port', type=arguments.port, default=8765,
                        help='WebSocket port (default 8765)')


def start_view(port: int):
    """Return a live view in this process (a relay node spun in a thread); `.close()` ends it."""
    from contextlib import ExitStack

    from ..ros_client import ros_node
    from ..view import LiveView
    stack = ExitStack()
    node = stack.enter_context(ros_node('whip_view'))
    view = LiveView(node, port=port)
    stack.callback(view.stop)
    print(f'live view: Foxglove WebSocket server on ws://127.0.0.1:{view.port} (open it in '
          'the Foxglove app; layout: docs/foxglove/whip-layout.json)', file=sys.stderr)
    return stack


def main(args) -> int:
    """Relay until Ctrl-C."""
    stack = start_view(args.port)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
    finally:
        stack.close()
