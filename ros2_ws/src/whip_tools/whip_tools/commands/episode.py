"""
whip episode: score one movement against a target, in-process or through the nodes.

Simulate one movement (2.1 s or until a hit) and report L*.
"""
import json
import sys

from whip_common.targets import target_position

from .. import arguments
from ..arguments import PARAM_NAMES, UsageError

HELP = 'score one movement against a target'


def add_arguments(parser) -> None:
    """Return the options of `whip episode`."""
    parser.add_argument('--target', type=arguments.target, required=True,
                        help='study target 1-6, or x,y,z in metres (shoulder frame)')
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument('--params', type=float, nargs=9, metavar='P',
                       help=f'the 9 movement parameters: {PARAM_NAMES} (rad, rad, s)')
    which.add_argument('--movement', metavar='FILE',
                       help='a movement JSON file: initial, final, duration and optionally '
                       'submovements and stiffness_scale (format: docs/beyond/README.md)')
    parser.add_argument('--control-period', type=arguments.control_period, default=None,
                        metavar='SECONDS', help='controller period, a multiple of the '
                        '0.1 ms physics step (default: every physics step)')
    parser.add_argument('--backend', choices=['inprocess', 'nodes'], default='inprocess',
                        help='inprocess: plant and controller in this process; nodes: the '
                        'running plant and controller nodes (start them with `whip up`)')
    parser.add_argument('--realtime', type=arguments.realtime_factor, metavar='FACTOR',
                        help='with --backend nodes: run on the wall clock at FACTOR times '
                        'real time (late torques are deadline misses; the JSON then holds '
                        'deadline_misses, longest_miss_run, latency_p50_us, latency_p99_us, '
                        'latency_p999_us, latency_max_us, real_time_factor); default: lockstep')
    arguments.add_command_delay(parser, '0: the torque answering tick k acts from tick k (the '
                                'study); 1: from tick k + 1, as a driver that overlaps the '
                                'exchange with the next cycle (default: 0 in-process, the '
                                "plant's parameter with nodes)")
    arguments.add_whip_option(parser)
    parser.add_argument('--json', action='store_true',
                        help='print one JSON object (l_star at full precision)')


def main(args) -> int:
    """Run the episode and print its result."""
    movement = arguments.movement_of(args)
    whip = arguments.whip_of(args)
    xyz = target_position(args.target)
    if args.backend == 'nodes':
        if whip is not None:
            raise UsageError("--whip is for the in-process plant; the nodes' whip is the "
                             "plant's whip_* parameters (whip up --whip FILE)")
        from whip_optimizer.node_episodes import NodeEpisodes

        from ..ros_client import ros_node, saying_what_it_waits_for
        with ros_node() as node:
            episodes = NodeEpisodes(node, control_period=args.control_period or 0.0,
                                    realtime_factor=args.realtime or -1.0,
                                    command_delay_ticks=_or(args.command_delay, -1))
            with saying_what_it_waits_for(
                    'the plant and controller nodes (`whip up` starts them)',
                    lambda line: print(f'whip episode: {line}', file=sys.stderr, flush=True)):
                episodes.check_active()
            result = episodes.run(movement, xyz)
    else:
        if args.realtime:
            raise UsageError('--realtime needs --backend nodes (the plant node keeps time)')
        from whip_search.episode import EpisodeRunner
        runner = EpisodeRunner(control_period=args.control_period, whip=whip,
                               command_delay_ticks=_or(args.command_delay, 0))
        result = runner.run(movement, xyz)
    if args.json:
        print(json.dumps(result.as_dict()))
        return 0
    outcome = 'hit' if result.hit else 'miss'
    print(f'{outcome}: L* = {result.l_star:.6f} m, closest node {result.closest_node} '
          f'at t = {result.closest_time:.4f} s, {result.steps} steps'
          f'{", UNSTABLE" if result.unstable else ""}, {result.wall_s:.2f} s wall')
    if result.real_time_factor:
        print(f'real time x{result.real_time_factor:.3f}: {result.deadline_misses} deadline '
              f'misses (longest run {result.longest_miss_run}), command latency p50 '
              f'{result.latency_p50_us:.0f} us, p99 {result.latency_p99_us:.0f} us, p99.9 '
              f'{result.latency_p999_us:.0f} us, max {result.latency_max_us:.0f} us')
    return 0


def _or(value, default):
    return default if value is None else value
