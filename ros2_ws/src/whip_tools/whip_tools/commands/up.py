"""whip up: start the plant, controller and optimiser nodes and keep them up until Ctrl-C."""
import sys

from . import view
from .. import arguments

HELP = 'start the plant, controller and optimiser nodes until Ctrl-C'
DESCRIPTION = ('Start whip_plant, impedance_controller and whip_optimizer, each in its own '
               'process with its YAML parameters (the pip-based stand-in for the launch file), '
               'bring the managed ones to active and print one line, "running ...", on stderr '
               'once they are (scripts can wait for it). A node that dies is reported at once '
               'by name; with --respawn it is started again and brought back to active.')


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
    parser.add_argument('--command-delay', type=arguments.command_delay, metavar='N',
                        help="the plant's command_delay_ticks: 1 gives the controller a whole "
                        'period (its torque acts from the next tick)')
    parser.add_argument('--view', type=arguments.port, nargs='?', const=8765, metavar='PORT',
                        help='also start the live view (a Foxglove WebSocket server, default '
                        'port 8765)')
    parser.add_argument('--lockstep-cpu', type=arguments.cpu, metavar='CPU',
                        help='run plant and controller on this one CPU (faster lockstep on VMs)')
    parser.add_argument('--respawn', action='store_true',
                        help='start a node that died again and bring it back to active (as '
                        "launch_ros's respawn): a search waits for it and goes on")
    parser.add_argument('--whip', metavar='FILE',
                        help="the plant's whip (the whip_* parameters, applied at configure): "
                        'a JSON object with any of node_mass, link_length, stiffness, damping '
                        "(format: docs/beyond/README.md); the controller keeps the study's")


def main(args) -> int:
    """Start, supervise until Ctrl-C or SIGTERM, stop."""
    from ..launcher import node_parameters, NodeProcesses, refuse_duplicates, supervise
    parameters = node_parameters(control_period=args.control_period, realtime=args.realtime,
                                 command_delay=args.command_delay,
                                 whip=arguments.whip_of(args), respawn=args.respawn)
    lock = refuse_duplicates()            # held while the nodes run
    cpu = None if args.lockstep_cpu in (None, -1) else args.lockstep_cpu
    nodes = NodeProcesses(parameters, lockstep_cpu=cpu).start()
    live = view.start_view(args.view) if args.view else None
    print('running ' + ', '.join(nodes.processes) + ' (Ctrl-C stops them)', file=sys.stderr)
    try:
        return supervise(nodes, respawn=args.respawn,
                         report=lambda line: print(line, file=sys.stderr))
    finally:
        if live is not None:
            live.close()
        nodes.stop()
        lock.close()
