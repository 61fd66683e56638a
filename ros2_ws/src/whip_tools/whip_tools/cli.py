"""`whip`: score movements, search strikes in-process or through the ROS 2 nodes, benchmark.

Run `whip --help` or `whip COMMAND --help` for the options.
"""
import argparse
import json
import sys

from whip_common.movement import Movement

from whip_optimizer.episode import EpisodeRunner
from .progress import SearchProgress
from whip_optimizer.search import MAX_EVALUATIONS
from whip_optimizer.targets import target_position

PARAM_NAMES = 'q0i1 q0i2 q0i3 q0i4 q0f1 q0f2 q0f3 q0f4 D'


def _target(text: str):
    """A study target number (1-6) or 'x,y,z' in metres."""
    try:
        if ',' in text:
            return target_position([float(v) for v in text.split(',')])
        target_position(int(text))
        return int(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError('must be a positive number')
    return value


def cmd_episode(args) -> int:
    try:
        movement = Movement.from_params(args.params)
    except ValueError as error:
        print(f'whip episode: {error}', file=sys.stderr)
        return 2
    if args.backend == 'nodes':
        from whip_optimizer.node_episodes import EpisodeFailed, NodeEpisodes
        from .ros_client import ros_node
        with ros_node() as node:
            try:
                episodes = NodeEpisodes(node, control_period=args.control_period or 0.0)
                episodes.check_active()
                result = episodes.run(movement, target_position(args.target))
            except EpisodeFailed as error:
                print(f'whip episode: {error}', file=sys.stderr)
                return 1
    else:
        runner = EpisodeRunner(control_period=args.control_period)
        result = runner.run(movement, target_position(args.target))
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        outcome = 'hit' if result.hit else 'miss'
        print(f'{outcome}: L* = {result.l_star:.6f} m, closest node {result.closest_node} '
              f'at t = {result.closest_time:.4f} s, {result.steps} steps'
              f'{", UNSTABLE" if result.unstable else ""}, {result.wall_s:.2f} s wall')
    return 0


def cmd_reproduce(args) -> int:
    from whip_optimizer.reproduce import search_in_process
    progress = SearchProgress(args.max_evaluations)
    try:
        result = search_in_process(args.target, args.max_evaluations, args.log,
                                   on_evaluation=progress)
    finally:
        progress.close()
    _report_search(args, result)
    return 0


def _report_search(args, result) -> None:
    summary = {'target': args.target, 'evaluations': result.evaluations,
               'params': list(result.params), 'l_star': result.l_star, 'hit': result.hit,
               'wall_s': result.wall_s}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f'target {args.target}: {result.evaluations} evaluations, '
              f'L* = {result.l_star:.4f} m ({"hit" if result.hit else "miss"}), '
              f'{result.wall_s:.1f} s')
        print('params (' + PARAM_NAMES + '):')
        print('  ' + ' '.join(f'{v:.3f}' for v in result.params))


def _optimise_goal(args):
    """The action goal (the service request's fields) that `args` ask for."""
    from whip_msgs.action import Optimise
    target = args.target
    goal = Optimise.Goal(max_evaluations=args.max_evaluations, backend=args.backend,
                         control_period=args.control_period or 0.0,
                         record='' if args.record == 'none' else args.record,
                         bag_name=args.bag_name or '')
    if isinstance(target, int):
        goal.target = target
    else:
        goal.target, goal.target_xyz = 0, list(target)
    return goal


def cmd_optimise(args) -> int:
    """Send an optimise goal; feedback as a progress bar; Ctrl-C cancels it on the server."""
    from whip_common.services import ServiceFailed
    from .ros_client import OptimiseGoal, ros_node
    progress = SearchProgress(args.max_evaluations)
    interrupted = False
    try:
        with ros_node() as node:
            goal = OptimiseGoal(node, _optimise_goal(args), on_feedback=progress)
            try:
                answer = goal.run()
            except KeyboardInterrupt:
                interrupted = True
                progress.close()
                print('whip optimise: cancelling the search on the server ...', file=sys.stderr)
                answer = goal.cancel()
            finally:
                goal.destroy()
    except ServiceFailed as error:
        print(f'whip optimise: {error}', file=sys.stderr)
        return 1
    finally:
        progress.close()
    if answer.log_path:
        print(f'evaluation log: {answer.log_path}', file=sys.stderr)
    if interrupted:
        print(f'whip optimise: {answer.message or "canceled"}', file=sys.stderr)
        if answer.evaluations:
            _report_search(args, answer)
        return 130
    if not answer.success:
        print(f'whip optimise: {answer.message}', file=sys.stderr)
        return 1
    if answer.bag_path:
        print(f'bag of the {"best episode" if args.record == "best" else "search"}: '
              f'{answer.bag_path}', file=sys.stderr)
    _report_search(args, answer)
    return 0


def cmd_replay(args) -> int:
    from .replay import replay
    from .ros_client import ros_node
    with ros_node('whip_replay') as node:
        try:
            count = replay(node, args.bag, rate=args.rate, topics=args.topics, loop=args.loop,
                           wait_for_subscribers_s=args.wait,
                           report=lambda line: print(line, file=sys.stderr))
        except ValueError as error:
            print(f'whip replay: {error}', file=sys.stderr)
            return 2
    print(f'published {count} messages from {args.bag}', file=sys.stderr)
    return 0


def cmd_report(args) -> int:
    from pathlib import Path
    from whip_analysis.report import report
    out_dir = args.out or Path(args.path).resolve().parent / 'figures'
    for figure in report(args.path, out_dir, duration=args.duration):
        print(figure)
    return 0


def _node_parameters(control_period):
    return {'whip_plant': {'control_period': control_period}} if control_period else {}


def cmd_up(args) -> int:
    import signal
    import time
    from .launcher import NodeProcesses
    nodes = NodeProcesses(_node_parameters(args.control_period),
                          lockstep_cpu=args.lockstep_cpu).start()
    print('running ' + ', '.join(nodes.processes) + ' (Ctrl-C stops them)', file=sys.stderr)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))   # stop the nodes on SIGTERM too
    try:
        while not nodes.dead():
            time.sleep(0.5)
        print(f'stopped unexpectedly: {", ".join(nodes.dead())}', file=sys.stderr)
        return 1
    except (KeyboardInterrupt, SystemExit):
        return 0
    finally:
        nodes.stop()


def cmd_demo(args) -> int:
    """Start the three nodes, optimise target 3 through them, stop them."""
    import time
    from .launcher import NodeProcesses
    from whip_common.output import runs_directory
    log_dir = runs_directory() / f'nodes-{time.strftime("%Y%m%d-%H%M%S")}'
    print(f'starting whip_plant, impedance_controller, whip_optimizer (logs in {log_dir})',
          file=sys.stderr)
    cpu = None if args.lockstep_cpu is None or args.lockstep_cpu < 0 else args.lockstep_cpu
    with NodeProcesses(_node_parameters(args.control_period), log_dir=log_dir,
                       lockstep_cpu=cpu) as nodes:
        pids = ', '.join(f'{name} pid {p.pid}' for name, p in nodes.processes.items())
        print(f'node processes: {pids}', file=sys.stderr)
        print(f'calling /optimise for target {args.target} '
              f'(backend nodes, control period {args.control_period or 1e-4} s)', file=sys.stderr)
        return cmd_optimise(args)


def cmd_paper(args) -> int:
    from whip_analysis.paper_report import write_report
    write_report(args.out, workers=args.workers, sensitivity=not args.no_sensitivity,
                 report=lambda line: print(line, file=sys.stderr))
    return 0


def cmd_bench(args) -> int:
    from . import bench
    if args.what == 'episode':
        bench.episode_vs_bare(repeats=args.repeats)
    elif args.what == 'workers':
        bench.workers_speedup()
    else:
        bench.nodes_vs_inprocess(repeats=args.repeats)
    return 0


def _last_cpu():
    import os
    return max(sorted(os.sched_getaffinity(0)))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='whip', description='Whip-targeting with motor primitives (Nah et al. 2023): '
        'score movements, search strikes in-process or through the ROS 2 nodes, record, '
        "replay and picture bags, regenerate the paper's analyses, benchmark.")
    sub = parser.add_subparsers(dest='command', required=True)

    episode = sub.add_parser(
        'episode', help='score one movement against a target',
        description='Simulate one movement (2.1 s or until a hit) and report L*.')
    episode.add_argument('--target', type=_target, required=True,
                         help='study target 1-6, or x,y,z in metres (shoulder frame)')
    episode.add_argument('--params', type=float, nargs=9, required=True,
                         metavar='P', help=f'the 9 movement parameters: {PARAM_NAMES} '
                         '(rad, rad, s)')
    episode.add_argument('--control-period', type=_positive_float, default=None,
                         metavar='SECONDS', help='controller period, a multiple of the '
                         '0.1 ms physics step (default: every physics step)')
    episode.add_argument('--backend', choices=['inprocess', 'nodes'], default='inprocess',
                         help='inprocess: plant and controller in this process; nodes: the '
                         'running plant and controller nodes (start them with `whip up`)')
    episode.add_argument('--json', action='store_true',
                         help='print one JSON object (l_star at full precision)')
    episode.set_defaults(func=cmd_episode)

    reproduce = sub.add_parser(
        'reproduce', help='run the DIRECT-L search in-process',
        description="Search the 9 movement parameters with NLopt DIRECT-L and the study's "
        'bounds, start point, stopval and budget. Every evaluation is appended to a JSON-lines '
        'log (default runs/). Progress goes to stderr.')
    reproduce.add_argument('--target', type=_target, required=True,
                           help='study target 1-6, or x,y,z in metres')
    reproduce.add_argument('--max-evaluations', type=int, default=MAX_EVALUATIONS,
                           help=f'evaluation budget (default {MAX_EVALUATIONS})')
    reproduce.add_argument('--log', help='evaluation log path (JSON lines, appended)')
    reproduce.add_argument('--json', action='store_true',
                           help='end with one JSON line: target, evaluations, params, '
                           'l_star, hit, wall_s')
    reproduce.set_defaults(func=cmd_reproduce)

    def search_options(command, default_period_help, record='none'):
        command.add_argument('--target', type=_target, default=3,
                             help='study target 1-6, or x,y,z in metres (default 3)')
        command.add_argument('--max-evaluations', type=int, default=MAX_EVALUATIONS,
                             help=f'evaluation budget (default {MAX_EVALUATIONS})')
        command.add_argument('--backend', choices=['nodes', 'inprocess'], default='nodes',
                             help='where the optimiser runs episodes (default nodes)')
        command.add_argument('--control-period', type=_positive_float, default=None,
                             metavar='SECONDS', help=default_period_help)
        command.add_argument('--record', choices=['none', 'best', 'all'], default=record,
                             help="record a bag in runs/: the best movement's episode, "
                             f'or every episode (default {record})')
        command.add_argument('--bag-name', help='name of the bag inside runs/ (not a path)')
        command.add_argument('--json', action='store_true',
                             help='end with one JSON line with the keys of `whip reproduce`')

    optimise = sub.add_parser(
        'optimise', help="call the running optimiser node's `optimise` service",
        description='Ask the whip_optimizer node (started by `whip up`) to search a strike; '
        'shows its progress topic while it runs.')
    search_options(optimise, 'control period of the episodes (default: the plant parameter)')
    optimise.set_defaults(func=cmd_optimise)

    up = sub.add_parser(
        'up', help='start the plant, controller and optimiser nodes until Ctrl-C',
        description='Start whip_plant, impedance_controller and whip_optimizer, each in its own '
        'process with its YAML parameters (the pip-based stand-in for the launch file).')
    up.add_argument('--control-period', type=_positive_float, default=None, metavar='SECONDS',
                    help="override the plant's control_period parameter")
    up.add_argument('--lockstep-cpu', type=int, metavar='CPU',
                    help='run plant and controller on this one CPU (faster lockstep on VMs)')
    up.set_defaults(func=cmd_up)

    demo = sub.add_parser(
        'demo', help='start the nodes, optimise target 3 through them, stop them',
        description='The main job: three node processes, the optimise service for a target at '
        "the study's control period (Table 1 row 3 in 39 evaluations for target 3).")
    search_options(demo, "plant control period (default: the study's 0.1 ms)", record='best')
    demo.add_argument('--lockstep-cpu', type=int, metavar='CPU', default=_last_cpu(),
                      help='run plant and controller on this one CPU; they alternate, and a '
                      f'wake-up on one CPU is cheaper (default {_last_cpu()}; -1: any CPU)')
    demo.set_defaults(func=cmd_demo)

    replay = sub.add_parser(
        'replay', help='republish a bag with its recorded timing',
        description='Publish the messages of a rosbag2 bag (MCAP) to running nodes or viewers '
        'with their recorded timing; /clock is replayed from the bag.')
    replay.add_argument('bag', help='bag directory (metadata.yaml + .mcap)')
    replay.add_argument('--rate', type=_positive_float, default=1.0, help='speed factor')
    replay.add_argument('--topics', nargs='+', help='only these topics (default: all)')
    replay.add_argument('--loop', action='store_true', help='start over at the end, until Ctrl-C')
    replay.add_argument('--wait', type=float, default=5.0, metavar='SECONDS',
                        help='wait up to this long for a subscriber on every topic before '
                        'starting (default 5; discovery can take a few seconds)')
    replay.set_defaults(func=cmd_replay)

    report = sub.add_parser(
        'report', help='PNG figures (and a GIF) of a search log or a recorded episode',
        description='From an evaluation log (.jsonl): L* against evaluation (Figure 2). From a '
        'bag: arm and whip snapshots (Figure 3), the hand path with its best-fit plane '
        '(Figure 5) and an animation of the throw.')
    report.add_argument('path', help='evaluation log (.jsonl) or bag directory')
    report.add_argument('--out', help='output directory (default: figures/ beside the input)')
    report.add_argument('--duration', type=_positive_float,
                        help='movement duration D for the hand path (default: up to the '
                        'closest approach)')
    report.set_defaults(func=cmd_report)

    paper = sub.add_parser(
        'paper', help="regenerate the study's analyses as a report beside the paper's numbers",
        description='Run the six Table 1 searches (or reuse the logs in OUT/logs), then Table 2 '
        '(hand-path planarity), Figure 8 (impedance eigenvector contributions) and Figure 7 '
        '(sensitivity), and write OUT/README.md with figures and a verdict per row.')
    paper.add_argument('--out', default='docs/paper', help='report directory (default docs/paper)')
    paper.add_argument('--workers', type=int, default=2, help='worker processes (default 2)')
    paper.add_argument('--no-sensitivity', action='store_true',
                       help='skip Figure 7 (its ~1,000 episodes are the longest part)')
    paper.set_defaults(func=cmd_paper)

    bench = sub.add_parser('bench', help='benchmarks (ratios measured side by side)')
    bench.add_argument('what', choices=['episode', 'nodes', 'workers'],
                       help='episode: in-process episode vs a bare mj_step loop; '
                       'nodes: distributed episode vs in-process, at 0.1 ms and 1 ms periods; '
                       'workers: speedup of a pool of episode workers, 1 vs 2 (and more)')
    bench.add_argument('--repeats', type=int, default=5)
    bench.set_defaults(func=cmd_bench)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print('interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
