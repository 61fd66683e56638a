"""
whip demo: the main job: start the nodes, optimise target 3 through them, stop them.

The main job: three node processes, the optimise service for a target at the study's
control period (Table 1 row 3 in 39 evaluations for target 3).
"""
import sys
import time

from . import optimise
from .. import arguments

HELP = 'start the nodes, optimise target 3 through them, stop them'


def add_arguments(parser) -> None:
    """Return the options of `whip demo`."""
    optimise.add_search_options(parser, "plant control period (default: the study's 0.1 ms)",
                                record='best')
    parser.add_argument('--lockstep-cpu', type=arguments.cpu, metavar='CPU',
                        default=arguments.last_cpu(),
                        help='run plant and controller on this one CPU; they alternate, and a '
                        f'wake-up on one CPU is cheaper (default {arguments.last_cpu()}; -1: '
                        'any CPU)')


def main(args) -> int:
    """Start the nodes, run `whip optimise` against them, stop them."""
    from whip_common.output import runs_directory

    from ..launcher import node_parameters, NodeProcesses
    log_dir = runs_directory() / f'nodes-{time.strftime("%Y%m%d-%H%M%S")}'
    print(f'starting whip_plant, impedance_controller, whip_optimizer (logs in {log_dir})',
          file=sys.stderr)
    cpu = None if args.lockstep_cpu < 0 else args.lockstep_cpu
    with NodeProcesses(node_parameters(args.control_period), log_dir=log_dir,
                       lockstep_cpu=cpu) as nodes:
        pids = ', '.join(f'{name} pid {p.pid}' for name, p in nodes.processes.items())
        print(f'node processes: {pids}', file=sys.stderr)
        print(f'calling /optimise for target {args.target} (backend nodes, control period '
              f'{args.control_period or 1e-4} s)', file=sys.stderr)
        return optimise.main(args)
