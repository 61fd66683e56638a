"""
whip up: start the plant, controller and optimiser nodes and keep them up until Ctrl-C.

Start whip_plant, impedance_controller and whip_optimizer, each in its own process with its
YAML parameters (the pip-based stand-in for the launch file), bring the managed ones to
active and print one line, "running ...", on stderr once they are (scripts can wait for
it). A node that dies is reported at once by name; with --respawn it is started again and
brought back to active.
"""
import sys

from . import view
from .. import arguments
from ..launcher import ALL_NODES, MOCAP, NODES

NODE_NAMES = tuple(n.name for n in ALL_NODES)

HELP = 'start the plant, controller and optimiser nodes until Ctrl-C'


def add_arguments(parser) -> None:
    """Return the options of `whip up`."""
    parser.add_argument('--control-period', type=arguments.control_period, default=None,
                        metavar='SECONDS', help="override the plant's control_period parameter")
    parser.add_argument('--realtime', type=arguments.realtime_factor, nargs='?', const=1.0,
                        metavar='FACTOR',
                        help='run episodes on the wall clock at FACTOR times real time '
                        "(default 1.0), with a driver's real-time setup for plant and "
                        'controller (SCHED_FIFO where allowed, each on its own CPU, locked '
                        'memory, the garbage collector frozen); searches stay in lockstep')
    arguments.add_command_delay(parser, "the plant's command_delay_ticks: 1 gives the "
                                'controller a whole period (its torque acts from the next tick)')
    parser.add_argument('--view', type=arguments.port, nargs='?', const=8765, metavar='PORT',
                        help='also start the live view (a Foxglove WebSocket server, default '
                        'port 8765)')
    parser.add_argument('--lockstep-cpu', type=arguments.cpu, metavar='CPU',
                        help='run plant and controller on this one CPU (faster lockstep on VMs)')
    parser.add_argument('--mocap', action='store_true',
                        help='also start the motion capture stand-in (whip_mocap: markers on '
                        "the whip as PointCloud2 on mocap/markers, as a lab's driver "
                        'publishes them), with the plant publishing whip_state for it (the '
                        "camera's instants of a 1 kHz stream); strikes then see the throws "
                        'through it')
    parser.add_argument('--respawn', action='store_true',
                        help='start a node that died again and bring it back to active (as '
                        "launch_ros's respawn): a search waits for it and goes on")
    parser.add_argument('--nodes', nargs='+', metavar='NODE', choices=NODE_NAMES,
                        help=f'start only these ({", ".join(NODE_NAMES)}; default all): one '
                        'container a node')
    parser.add_argument('-p', dest='overrides', action='append', default=[],
                        type=_override, metavar='NODE:NAME:=VALUE',
                        help='a parameter of one node (VALUE in YAML), e.g. '
                        'whip_plant:control_period:=0.001; checked by the node at its start '
                        'as a live set is (a refusal stops whip up with its reason)')
    parser.add_argument('--params-file', dest='params_files', action='append', default=[],
                        metavar='FILE', help='a ROS 2 parameters file (several nodes in one: '
                        '"whip_plant: {ros__parameters: {...}}"), after the nodes\' own YAML')
    parser.add_argument('--whip', metavar='FILE',
                        help="the plant's whip (the whip_* parameters, applied at configure): "
                        'a JSON object with any of node_mass, link_length, stiffness, damping '
                        "(format: docs/beyond/README.md); the controller keeps the study's")


def _override(text: str):
    """Return (node, name, value text) of NODE:NAME:=VALUE."""
    import argparse
    node, _, rest = text.partition(':')
    name, found, value = rest.partition(':=')
    if node not in NODE_NAMES or not name or not found:
        raise argparse.ArgumentTypeError(f'{text!r}: use NODE:NAME:=VALUE with NODE one of '
                                         f'{", ".join(NODE_NAMES)}')
    return node, name, value


def main(args) -> int:
    """Start, supervise until Ctrl-C or SIGTERM, stop."""
    from pathlib import Path

    from ..launcher import node_parameters, NodeProcesses, refuse_duplicates, supervise
    parameters = node_parameters(control_period=args.control_period, realtime=args.realtime,
                                 command_delay=args.command_delay,
                                 whip=arguments.whip_of(args), respawn=args.respawn,
                                 mocap=args.mocap)
    for node, name, value in args.overrides:
        parameters.setdefault(node, {})[name] = value
    for path in args.params_files:
        if not Path(path).is_file():
            raise arguments.UsageError(f'--params-file {path}: no such file')
    if args.nodes:
        chosen = tuple(n for n in ALL_NODES if n.name in args.nodes)
    else:
        chosen = NODES + ((MOCAP,) if args.mocap else ())
    lock = refuse_duplicates(nodes=chosen)            # held while the nodes run
    cpu = None if args.lockstep_cpu in (None, -1) else args.lockstep_cpu
    nodes = NodeProcesses(parameters, lockstep_cpu=cpu, nodes=chosen,
                          params_files=[str(Path(p).resolve()) for p in args.params_files])
    try:
        nodes.start()
    except RuntimeError:
        lock.close()
        raise
    live = view.start_view(args.view) if args.view else None
    try:
        print('running ' + ', '.join(nodes.processes) + ' (Ctrl-C stops them)', file=sys.stderr)
        return supervise(nodes, respawn=args.respawn,
                         report=lambda line: print(line, file=sys.stderr))
    except KeyboardInterrupt:       # a script's `kill -INT` right after "running": a stop too
        return 0
    finally:
        if live is not None:
            live.close()
        nodes.stop()
        lock.close()
