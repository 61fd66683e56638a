"""
whip bench: benchmarks that print ratios measured side by side in one run.

Benchmarks that print ratios and tables measured side by side in one run.
"""
from .. import arguments

HELP = 'benchmarks (ratios measured side by side)'
BENCHMARKS = {
    'episode': 'in-process episode vs a bare mj_step loop',
    'nodes': 'distributed episode vs in-process, at 0.1 ms and 1 ms periods',
    'workers': 'speedup of a pool of episode workers, 1 vs 2 (and more)',
    'realtime': 'the real-time loop beside its floor (a bare rclpy ping-pong): misses, '
                'longest miss run, latency percentiles, per-tick costs, over the Table 1 '
                "movements at 1 kHz, with command delay 0 and 1, plain, with a driver's "
                'setup, and with the motion capture stand-in up beside it',
    'cma': 'a CMA-ES search serial and with its generations over 2 workers',
    'checks': "the per-message checks' cost a tick (shape, names, finiteness, writers) on the "
              "system's own messages, beside the tick's messaging",
    'atlas': "an atlas build's simulated episodes per second per core, in this process and "
             'on 2 worker processes, beside a bare mj_step loop',
}

# The options that belong to one benchmark (argparse's dest: that benchmark).
OPTION_OF = {'setup': 'realtime', 'target': 'realtime', 'control_period': 'nodes'}


def add_arguments(parser) -> None:
    """Return the benchmark to run."""
    parser.add_argument('what', choices=list(BENCHMARKS),
                        help='; '.join(f'{name}: {text}' for name, text in BENCHMARKS.items()))
    parser.add_argument('--repeats', type=arguments.budget, default=5,
                        help='runs per ratio (default 5)')
    parser.add_argument('--setup', action='append', choices=('plain', 'driver', 'mocap'),
                        help='realtime only: a setup to run (repeatable; default all three): '
                        "plain; driver (a driver's setup: CPUs, SCHED_FIFO, locked memory); "
                        "mocap (the driver's setup with the motion capture beside it)")
    parser.add_argument('--target', type=arguments.study_target, action='append',
                        help='realtime only: a Table 1 movement to run (repeatable; default '
                        'all six, 1-6)')
    parser.add_argument('--control-period', type=arguments.control_period, action='append',
                        help='nodes only: a control period (s) to compare at (repeatable; '
                        'default 0.0001 and 0.001)')


def main(args) -> int:
    """Run the benchmark."""
    from .. import bench
    for option, benchmark in OPTION_OF.items():
        if getattr(args, option) and args.what != benchmark:
            raise arguments.UsageError(f"--{option.replace('_', '-')} is for the {benchmark} "
                                       f'benchmark, not {args.what}')
    if args.what == 'episode':
        bench.episode_vs_bare(repeats=args.repeats)
    elif args.what == 'workers':
        bench.workers_speedup()
    elif args.what == 'realtime':
        names = args.setup or list(bench.SETUP_NAMES)
        bench.realtime(repeats=args.repeats,
                       setups=tuple(bench.SETUP_NAMES[name] for name in bench.SETUP_NAMES
                                    if name in names),
                       targets=tuple(sorted(set(args.target or bench.TABLE1))))
    elif args.what == 'cma':
        bench.cma_es_speedup()
    elif args.what == 'atlas':
        bench.atlas_throughput()
    elif args.what == 'checks':
        bench.checks_cost()
    else:
        bench.nodes_vs_inprocess(repeats=args.repeats,
                                 periods=tuple(args.control_period or bench.NODES_PERIODS))
    return 0
