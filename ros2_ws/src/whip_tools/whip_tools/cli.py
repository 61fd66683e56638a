"""`whip`: score movements, search strikes in-process or through the ROS 2 nodes, benchmark.

Run `whip --help` or `whip COMMAND --help` for the options. Every expected failure (a bad
argument, a missing or damaged file, an unreachable or inactive node, a failed episode)
ends with one line on stderr, `whip COMMAND: ...`, and exit status 2 (usage) or 1 (runtime);
arguments are checked before anything is written.
"""
import argparse
import json
import math
import os
import sys
from pathlib import Path

from whip_common.movement import Movement
from whip_common.study import TIMESTEP
from whip_common.timing import period_steps
from whip_optimizer.episode import EpisodeRunner
from whip_optimizer.primitives import DEFAULT_PRIMITIVE, PRIMITIVES
from whip_optimizer.search import DEFAULT_OPTIMISER, MAX_BUDGET, MAX_EVALUATIONS, OPTIMISERS
from whip_optimizer.targets import target_position

from .progress import SearchProgress

PARAM_NAMES = 'q0i1 q0i2 q0i3 q0i4 q0f1 q0f2 q0f3 q0f4 D'


class UsageError(Exception):
    """A bad invocation found after parsing (exit status 2)."""


class WhipParser(argparse.ArgumentParser):
    """argparse with the error contract: one line `whip COMMAND: ...`, exit status 2."""

    def error(self, message):
        """Print one line and exit 2 (argparse would print the usage too)."""
        self.exit(2, f'{self.prog}: {message} (see `{self.prog} --help`)\n')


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
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f'must be a positive finite number, got {text}')
    return value


def _control_period(text: str) -> float:
    value = _positive_float(text)
    try:
        period_steps(value, TIMESTEP)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return value


def _realtime_factor(text: str) -> float:
    value = _positive_float(text)
    if value > 100.0:
        raise argparse.ArgumentTypeError(f'must be at most 100, got {value}')
    return value


def _port(text: str) -> int:
    value = int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f'must be a TCP port in 1..65535, got {value}')
    return value


def _budget(text: str) -> int:
    value = int(text)
    if not 1 <= value <= MAX_BUDGET:
        raise argparse.ArgumentTypeError(f'must be in 1..{MAX_BUDGET}, got {value}')
    return value


def _seed(text: str) -> int:
    from whip_optimizer.reproduce import MAX_SEED
    value = int(text)
    if not 1 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f'must be in 1..{MAX_SEED}, got {value}')
    return value


def _cpu(text: str) -> int:
    value = int(text)
    if value != -1 and value not in os.sched_getaffinity(0):
        raise argparse.ArgumentTypeError(f'CPU {value} is not one this process may use '
                                         f'({sorted(os.sched_getaffinity(0))}; -1: any)')
    return value


def cmd_episode(args) -> int:
    """Score one movement, in-process or through the running nodes."""
    movement = _movement(args)
    if args.backend == 'nodes':
        from whip_optimizer.node_episodes import NodeEpisodes
        from .ros_client import ros_node
        with ros_node() as node:
            episodes = NodeEpisodes(node, control_period=args.control_period or 0.0,
                                    realtime_factor=args.realtime or -1.0)
            episodes.check_active()
            result = episodes.run(movement, target_position(args.target))
    else:
        if args.realtime:
            raise UsageError('--realtime needs --backend nodes (the plant node keeps time)')
        runner = EpisodeRunner(control_period=args.control_period)
        result = runner.run(movement, target_position(args.target))
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        outcome = 'hit' if result.hit else 'miss'
        print(f'{outcome}: L* = {result.l_star:.6f} m, closest node {result.closest_node} '
              f'at t = {result.closest_time:.4f} s, {result.steps} steps'
              f'{", UNSTABLE" if result.unstable else ""}, {result.wall_s:.2f} s wall')
        if result.real_time_factor:
            print(f'real time x{result.real_time_factor:.3f}: {result.deadline_misses} deadline '
                  f'misses, command latency p50 {result.latency_p50_us:.0f} us, p99 '
                  f'{result.latency_p99_us:.0f} us, max {result.latency_max_us:.0f} us')
    return 0


def _movement(args) -> Movement:
    """The movement of --params or --movement FILE; UsageError if it is malformed."""
    if args.movement is None:
        try:
            return Movement.from_params(args.params)
        except ValueError as error:
            raise UsageError(error) from None
    try:
        data = json.loads(Path(args.movement).read_text())
    except OSError as error:
        raise UsageError(f'--movement {args.movement}: {error.strerror}') from None
    except json.JSONDecodeError as error:
        raise UsageError(f'--movement {args.movement} is not JSON: {error}') from None
    try:
        return Movement.from_json(data)
    except ValueError as error:
        raise UsageError(f'--movement {args.movement}: {error}') from None


def _search_spec(args):
    """The SearchSpec of --optimiser, --seed and --primitive."""
    from whip_optimizer.reproduce import SearchSpec
    try:
        return SearchSpec(args.optimiser, args.seed, args.primitive).check()
    except ValueError as error:
        raise UsageError(error) from None


def cmd_reproduce(args) -> int:
    """A search in-process (DIRECT-L by default), or the rest of an interrupted one."""
    from whip_optimizer.reproduce import SearchFinished, search_in_process
    if args.resume and not args.log:
        raise UsageError('--resume needs the --log of the search to continue')
    if args.log and Path(args.log).is_dir():
        raise UsageError(f'--log {args.log} is a directory; name a log file')
    spec = _search_spec(args)
    progress = SearchProgress(args.max_evaluations)
    try:
        result = search_in_process(args.target, args.max_evaluations, args.log,
                                   on_evaluation=progress, resume=args.resume, spec=spec,
                                   workers=args.workers)
    except SearchFinished as finished:
        print(f'whip reproduce: {finished}', file=sys.stderr)
        result = finished.result
    finally:
        progress.close()
    _report_search(args, result)
    return 0


def _report_search(args, result) -> None:
    summary = {'target': args.target, 'evaluations': result.evaluations,
               'params': list(result.params), 'l_star': result.l_star, 'hit': result.hit,
               'wall_s': result.wall_s, 'replayed': getattr(result, 'replayed', 0)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f'target {args.target}: {result.evaluations} evaluations, '
              f'L* = {result.l_star:.4f} m ({"hit" if result.hit else "miss"}), '
              f'{result.wall_s:.1f} s')
        primitive = PRIMITIVES[args.primitive]
        print('params (' + ' '.join(primitive.names) + '):')
        print('  ' + ' '.join(f'{v:.3f}' for v in result.params))


def _optimise_goal(args):
    """The action goal (the service request's fields) that `args` ask for."""
    from whip_msgs.action import Optimise
    target = args.target
    goal = Optimise.Goal(max_evaluations=args.max_evaluations, backend=args.backend,
                         control_period=args.control_period or 0.0,
                         record='' if args.record == 'none' else args.record,
                         bag_name=args.bag_name or '', log_name=args.log_name or '',
                         resume=args.resume, optimiser=args.optimiser, seed=args.seed,
                         primitive=args.primitive)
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
    """Republish a bag's messages with their recorded timing."""
    from whip_bag.bag import check_bag
    from .replay import replay
    from .ros_client import ros_node
    check_bag(args.bag)
    with ros_node('whip_replay') as node:
        count = replay(node, args.bag, rate=args.rate, topics=args.topics, loop=args.loop,
                       wait_for_subscribers_s=args.wait,
                       report=lambda line: print(line, file=sys.stderr))
    print(f'published {count} messages from {args.bag}', file=sys.stderr)
    return 0


def cmd_report(args) -> int:
    """Figures of a search log or a recorded episode."""
    from whip_analysis.report import report
    from whip_bag.bag import check_bag
    path = Path(args.path)
    if not path.exists():
        raise UsageError(f'{path}: no such log or bag')
    if path.suffix != '.jsonl':
        check_bag(path)
    out_dir = args.out or path.resolve().parent / 'figures'
    if args.video and path.suffix == '.jsonl':
        raise UsageError('--video needs a bag (an evaluation log has no episode to render)')
    for figure in report(args.path, out_dir, duration=args.duration, video=args.video):
        print(figure)
    return 0


def _node_parameters(control_period):
    return {'whip_plant': {'control_period': control_period}} if control_period else {}


def cmd_up(args) -> int:
    """Start the nodes and keep them up until Ctrl-C or SIGTERM (they die with it)."""
    import signal
    import time
    from .launcher import NodeProcesses, running_duplicates
    duplicates = running_duplicates()
    if duplicates:
        raise RuntimeError(
            f'{", ".join(duplicates)} already running on ROS_DOMAIN_ID '
            f'{os.environ.get("ROS_DOMAIN_ID", "0")}: stop that `whip up` (Ctrl-C), or use '
            'another ROS_DOMAIN_ID')
    cpu = None if args.lockstep_cpu in (None, -1) else args.lockstep_cpu
    parameters = _node_parameters(args.control_period)
    if args.realtime:
        parameters.setdefault('whip_plant', {})['realtime_factor'] = args.realtime
    nodes = NodeProcesses(parameters, lockstep_cpu=cpu).start()
    view = _start_view(args.view) if args.view else None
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
        if view is not None:
            view.close()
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


def _start_view(port: int):
    """A live view in this process (a relay node spun in a thread); `.close()` ends it."""
    from contextlib import ExitStack
    from .ros_client import ros_node
    from .view import LiveView
    stack = ExitStack()
    node = stack.enter_context(ros_node('whip_view'))
    view = LiveView(node, port=port)
    stack.callback(view.stop)
    print(f'live view: Foxglove WebSocket server on ws://127.0.0.1:{view.port} (open it in '
          'the Foxglove app; layout: docs/foxglove/whip-layout.json)', file=sys.stderr)
    return stack


def cmd_view(args) -> int:
    """Relay the system's topics to the Foxglove app until Ctrl-C."""
    import time
    stack = _start_view(args.port)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
    finally:
        stack.close()


def cmd_bag(args) -> int:
    """Bag tools: repair a killed recording."""
    from whip_bag.bag import repair_bag
    out, count = repair_bag(args.path, args.out)
    print(f'recovered {count} messages of {args.path} into {out}', file=sys.stderr)
    print(out)
    return 0


def cmd_paper(args) -> int:
    from whip_analysis.paper_report import write_report
    write_report(args.out, workers=args.workers, sensitivity=not args.no_sensitivity,
                 report=lambda line: print(line, file=sys.stderr))
    return 0


def cmd_beyond(args) -> int:
    from whip_analysis.beyond_report import write_report
    write_report(args.out, args.paper_logs, workers=args.workers,
                 report=lambda line: print(line, file=sys.stderr))
    return 0


def cmd_bench(args) -> int:
    from . import bench
    if args.what == 'episode':
        bench.episode_vs_bare(repeats=args.repeats)
    elif args.what == 'workers':
        bench.workers_speedup()
    elif args.what == 'realtime':
        bench.realtime()
    elif args.what == 'cma':
        bench.cma_es_speedup()
    else:
        bench.nodes_vs_inprocess(repeats=args.repeats)
    return 0


def _last_cpu():
    import os
    return max(sorted(os.sched_getaffinity(0)))


def build_parser() -> argparse.ArgumentParser:
    parser = WhipParser(
        prog='whip', description='Whip-targeting with motor primitives (Nah et al. 2023): '
        'score movements, search strikes in-process or through the ROS 2 nodes, record, '
        "replay and picture bags, regenerate the paper's analyses, benchmark.")
    sub = parser.add_subparsers(dest='command', required=True)

    episode = sub.add_parser(
        'episode', help='score one movement against a target',
        description='Simulate one movement (2.1 s or until a hit) and report L*.')
    episode.add_argument('--target', type=_target, required=True,
                         help='study target 1-6, or x,y,z in metres (shoulder frame)')
    which = episode.add_mutually_exclusive_group(required=True)
    which.add_argument('--params', type=float, nargs=9, metavar='P',
                       help=f'the 9 movement parameters: {PARAM_NAMES} (rad, rad, s)')
    which.add_argument('--movement', metavar='FILE',
                       help='a movement JSON file: initial, final, duration and optionally '
                       'submovements and stiffness_scale (format: docs/beyond/README.md)')
    episode.add_argument('--control-period', type=_control_period, default=None,
                         metavar='SECONDS', help='controller period, a multiple of the '
                         '0.1 ms physics step (default: every physics step)')
    episode.add_argument('--backend', choices=['inprocess', 'nodes'], default='inprocess',
                         help='inprocess: plant and controller in this process; nodes: the '
                         'running plant and controller nodes (start them with `whip up`)')
    episode.add_argument('--realtime', type=_realtime_factor, metavar='FACTOR',
                         help='with --backend nodes: run on the wall clock at FACTOR times '
                         'real time (late torques are deadline misses; the JSON then holds '
                         'deadline_misses, latency_p50_us, latency_p99_us, latency_max_us, '
                         'real_time_factor); default: lockstep')
    episode.add_argument('--json', action='store_true',
                         help='print one JSON object (l_star at full precision)')
    episode.set_defaults(func=cmd_episode)

    def optimiser_options(command):
        command.add_argument('--optimiser', choices=OPTIMISERS, default=DEFAULT_OPTIMISER,
                             help="direct-l: the study's NLopt DIRECT-L (deterministic); "
                             'cma-es: pycma CMA-ES; crs2-lm: NLopt controlled random search '
                             f'(default {DEFAULT_OPTIMISER})')
        command.add_argument('--seed', type=_seed, default=1,
                             help='seed of cma-es and crs2-lm, 1.. (default 1; direct-l has '
                             'none)')
        command.add_argument('--primitive', choices=list(PRIMITIVES), default=DEFAULT_PRIMITIVE,
                             help='the movement family searched: ' + '; '.join(
                                 f'{p.name} ({p.size} parameters): {p.description}'
                                 for p in PRIMITIVES.values()) + f' (default {DEFAULT_PRIMITIVE})')

    reproduce = sub.add_parser(
        'reproduce', help="run a search in-process (DIRECT-L, the study's, by default)",
        description="Search the 9 movement parameters with NLopt DIRECT-L and the study's "
        'bounds, start point, stopval and budget, or with another optimiser (CMA-ES, CRS2-LM, '
        'seeded) or primitive (more submovements, a time-varying stiffness). Every evaluation '
        'is appended to a JSON-lines log (default runs/). Progress goes to stderr.')
    reproduce.add_argument('--target', type=_target, required=True,
                           help='study target 1-6, or x,y,z in metres')
    reproduce.add_argument('--max-evaluations', type=_budget, default=MAX_EVALUATIONS,
                           help=f'evaluation budget, 1..{MAX_BUDGET} (default '
                           f'{MAX_EVALUATIONS})')
    reproduce.add_argument('--log', help='evaluation log path (JSON lines; a new file '
                           'unless --resume)')
    reproduce.add_argument('--resume', action='store_true',
                           help='continue the interrupted search of --log: its logged '
                           'evaluations are fed back without simulating them again, then '
                           "the search goes on (the settings must match the log's)")
    reproduce.add_argument('--json', action='store_true',
                           help='end with one JSON line: target, evaluations, params, '
                           'l_star, hit, wall_s')
    optimiser_options(reproduce)
    reproduce.add_argument('--workers', type=_budget, default=1,
                           help='episode processes for a CMA-ES generation (default 1; the '
                           'result is the same with any number)')
    reproduce.set_defaults(func=cmd_reproduce)

    def search_options(command, default_period_help, record='none'):
        command.add_argument('--target', type=_target, default=3,
                             help='study target 1-6, or x,y,z in metres (default 3)')
        command.add_argument('--max-evaluations', type=_budget, default=MAX_EVALUATIONS,
                             help=f'evaluation budget, 1..{MAX_BUDGET} (default '
                             f'{MAX_EVALUATIONS})')
        command.add_argument('--backend', choices=['nodes', 'inprocess'], default='nodes',
                             help='where the optimiser runs episodes (default nodes)')
        command.add_argument('--control-period', type=_control_period, default=None,
                             metavar='SECONDS', help=default_period_help)
        command.add_argument('--record', choices=['none', 'best', 'all'], default=record,
                             help="record a bag in runs/: the best movement's episode, "
                             f'or every episode (default {record})')
        command.add_argument('--bag-name', help='name of the bag inside runs/ (not a path)')
        command.add_argument('--log-name', help='name of the evaluation log inside the '
                             "optimiser's output_dir (NAME.jsonl, not a path)")
        command.add_argument('--resume', action='store_true',
                             help='continue the interrupted search of --log-name')
        command.add_argument('--json', action='store_true',
                             help='end with one JSON line with the keys of `whip reproduce`')
        optimiser_options(command)

    optimise = sub.add_parser(
        'optimise', help="send a goal to the running optimiser node's `optimise` action",
        description='Ask the whip_optimizer node (started by `whip up`) to search a strike '
        'through its `optimise` action: a progress bar from its feedback; Ctrl-C cancels the '
        'search on the server and prints the best movement so far. One search at a time: a '
        'goal sent while another search runs is refused.')
    search_options(optimise, 'control period of the episodes (default: the plant parameter)')
    optimise.set_defaults(func=cmd_optimise)

    up = sub.add_parser(
        'up', help='start the plant, controller and optimiser nodes until Ctrl-C',
        description='Start whip_plant, impedance_controller and whip_optimizer, each in its own '
        'process with its YAML parameters (the pip-based stand-in for the launch file).')
    up.add_argument('--control-period', type=_control_period, default=None, metavar='SECONDS',
                    help="override the plant's control_period parameter")
    up.add_argument('--realtime', type=_realtime_factor, nargs='?', const=1.0, metavar='FACTOR',
                    help='run episodes on the wall clock at FACTOR times real time (default '
                    '1.0); searches stay in lockstep')
    up.add_argument('--view', type=_port, nargs='?', const=8765, metavar='PORT',
                    help='also start the live view (a Foxglove WebSocket server, default '
                    'port 8765)')
    up.add_argument('--lockstep-cpu', type=_cpu, metavar='CPU',
                    help='run plant and controller on this one CPU (faster lockstep on VMs)')
    up.set_defaults(func=cmd_up)

    demo = sub.add_parser(
        'demo', help='start the nodes, optimise target 3 through them, stop them',
        description='The main job: three node processes, the optimise service for a target at '
        "the study's control period (Table 1 row 3 in 39 evaluations for target 3).")
    search_options(demo, "plant control period (default: the study's 0.1 ms)", record='best')
    demo.add_argument('--lockstep-cpu', type=_cpu, metavar='CPU', default=_last_cpu(),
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
    replay.add_argument('--wait', type=_positive_float, default=5.0, metavar='SECONDS',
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
    report.add_argument('--video', action='store_true',
                        help='a bag only: also render the throw with MuJoCo offscreen (OSMesa) '
                        'to MP4, at real time and 4x slowed down, and a PNG of its last frame')
    report.set_defaults(func=cmd_report)

    view = sub.add_parser(
        'view', help='live view: relay the system to the Foxglove app (WebSocket)',
        description="Start a Foxglove WebSocket server that relays the plant's markers, joint "
        'states, whip state, /clock and the optimisation progress with their ROS 2 schemas. '
        'Open ws://127.0.0.1:PORT in the Foxglove app and import '
        'docs/foxglove/whip-layout.json (3D scene, joint angles, L* over evaluations).')
    view.add_argument('--port', type=_port, default=8765, help='WebSocket port (default 8765)')
    view.set_defaults(func=cmd_view)

    bag = sub.add_parser('bag', help='bag tools: repair a killed recording',
                         description='Tools for rosbag2 bags.')
    bag_sub = bag.add_subparsers(dest='bag_command', required=True)
    repair = bag_sub.add_parser(
        'repair', help="rewrite a killed recording's readable messages into a complete bag",
        description='A recorder killed with SIGKILL leaves an .mcap without its summary and '
        'without metadata.yaml. This reads the messages up to where the file is cut off and '
        'writes them, with their topics and log times, into a new complete bag (PATH-repaired '
        'unless --out), leaving PATH as it is.')
    repair.add_argument('path', help='the damaged bag directory')
    repair.add_argument('--out', help='where to write the repaired bag (default PATH-repaired)')
    repair.set_defaults(func=cmd_bag)

    paper = sub.add_parser(
        'paper', help="regenerate the study's analyses as a report beside the paper's numbers",
        description='Run the six Table 1 searches (or reuse the logs in OUT/logs), then Table 2 '
        '(hand-path planarity), Figure 8 (impedance eigenvector contributions) and Figure 7 '
        '(sensitivity), and write OUT/README.md with figures and a verdict per row.')
    paper.add_argument('--out', default='docs/paper', help='report directory (default docs/paper)')
    paper.add_argument('--workers', type=_budget, default=2, help='worker processes (default 2)')
    paper.add_argument('--no-sensitivity', action='store_true',
                       help='skip Figure 7 (its ~1,000 episodes are the longest part)')
    paper.set_defaults(func=cmd_paper)

    beyond = sub.add_parser(
        'beyond', help="answer the paper's open questions: optimisers, primitives, robustness",
        description='Run the searches whose logs are missing from OUT/logs (all of them from '
        'nothing: about an hour on 2 cores; minutes with the committed logs), then write '
        'OUT/README.md: evaluations to the first hit per optimiser and target, target 6 per '
        "primitive (storing the simplest hitting movement), the new strikes' planarity and "
        'duration sensitivity, their robustness to whip model error, and robust searches.')
    beyond.add_argument('--out', default='docs/beyond', help='report directory (default '
                        'docs/beyond)')
    beyond.add_argument('--paper-logs', default='docs/paper/logs', metavar='DIR',
                        help='the DIRECT-L logs of `whip paper` (default docs/paper/logs; '
                        'searched again if missing)')
    beyond.add_argument('--workers', type=_budget, default=2, help='worker processes (default 2)')
    beyond.set_defaults(func=cmd_beyond)

    bench = sub.add_parser('bench', help='benchmarks (ratios measured side by side)')
    bench.add_argument('what', choices=['episode', 'nodes', 'workers', 'realtime', 'cma'],
                       help='episode: in-process episode vs a bare mj_step loop; '
                       'nodes: distributed episode vs in-process, at 0.1 ms and 1 ms periods; '
                       'workers: speedup of a pool of episode workers, 1 vs 2 (and more); '
                       'realtime: the plant on the wall clock, misses and latency at 1 kHz '
                       'and 500 Hz over the Table 1 movements; cma: a CMA-ES search serial '
                       'and with its generations over 2 workers')
    bench.add_argument('--repeats', type=_budget, default=5, help='runs per ratio (default 5)')
    bench.set_defaults(func=cmd_bench)
    return parser


def main(argv=None) -> int:
    """Run one command; expected failures end in one line on stderr, never a traceback."""
    from whip_common.services import ServiceFailed
    args = build_parser().parse_args(argv)
    words = ['whip', args.command] + ([args.bag_command] if args.command == 'bag' else [])
    command = ' '.join(words)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print(f'{command}: interrupted', file=sys.stderr)
        return 130
    except UsageError as error:
        print(f'{command}: {error}', file=sys.stderr)
        return 2
    except (ValueError, OSError, RuntimeError, ServiceFailed) as error:
        print(f'{command}: {_one_line(error)}', file=sys.stderr)
        return 1
    except Exception as error:           # a bug: still one line, with what it was
        print(f'{command}: unexpected {type(error).__name__}: {_one_line(error)}',
              file=sys.stderr)
        return 1


def _one_line(error) -> str:
    return ' '.join(str(error).split()) or type(error).__name__


if __name__ == '__main__':
    sys.exit(main())
