"""
What several `whip` commands share: argument types, option groups, files they read.

A type raises argparse.ArgumentTypeError with the reason, so a bad value ends in the one
line of the error contract before anything runs; a file that cannot be used raises
UsageError (exit status 2).
"""
import argparse
import json
import math
import os
from pathlib import Path
import sys

from whip_common.limits import check_control_period, check_realtime_factor, check_seed, MAX_SEED
from whip_common.study import TARGETS, TIMESTEP
from whip_common.targets import target_position
from whip_common.timing import period_steps
from whip_search.primitives import DEFAULT_PRIMITIVE, PRIMITIVES
from whip_search.search import DEFAULT_OPTIMISER, MAX_BUDGET, MAX_EVALUATIONS, OPTIMISERS

PARAM_NAMES = 'q0i1 q0i2 q0i3 q0i4 q0f1 q0f2 q0f3 q0f4 D'


def description(module) -> str:
    """Return a command module's --help description: its docstring after the first line."""
    return (module.__doc__ or '').strip().partition('\n')[2].strip()


class UsageError(Exception):
    """A bad invocation found after parsing (exit status 2)."""


def target(text: str):
    """Return a study target number (1-6) or 'x,y,z' in metres."""
    try:
        if ',' in text:
            return target_position([float(v) for v in text.split(',')])
        number = int(text)
    except ValueError as error:
        if ',' in text:
            raise argparse.ArgumentTypeError(f'{text!r}: {error}') from None
        raise argparse.ArgumentTypeError(f'{text!r} is neither a study target 1-6 nor x,y,z in '
                                         'metres') from None
    try:
        target_position(number)
    except ValueError as error:
        raise argparse.ArgumentTypeError(f'{error} (or give x,y,z in metres)') from None
    return number


def study_target(text: str) -> int:
    """Return a study target number, 1-6."""
    if text.strip() not in {str(t) for t in TARGETS}:
        raise argparse.ArgumentTypeError(f'the study has targets 1-6, got {text!r}')
    return int(text)


def positive_float(text: str) -> float:
    """Return a positive finite number."""
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f'must be a positive finite number, got {text}')
    return value


def control_period(text: str) -> float:
    """Return a control period: a whole number of physics steps, at most 10 ms."""
    value = positive_float(text)
    try:
        period_steps(check_control_period(value), TIMESTEP)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return value


def realtime_factor(text: str) -> float:
    """Return a real-time factor within whip_common.limits' bounds."""
    try:
        return check_realtime_factor(positive_float(text))
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def port(text: str) -> int:
    """Return a TCP port."""
    value = int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f'must be a TCP port in 1..65535, got {value}')
    return value


def budget(text: str) -> int:
    """Parse an evaluation budget, or any count of the same range."""
    value = int(text)
    if not 1 <= value <= MAX_BUDGET:
        raise argparse.ArgumentTypeError(f'must be in 1..{MAX_BUDGET}, got {value}')
    return value


def seed(text: str) -> int:
    """Return a seed of the stochastic optimisers."""
    try:
        return check_seed(int(text))
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def command_delay(text: str) -> int:
    """Ticks between a state and the tick its torque acts from: 0 or 1."""
    value = int(text)
    if value not in (0, 1):
        raise argparse.ArgumentTypeError(f'must be 0 or 1, got {value}')
    return value


def cpu(text: str) -> int:
    """Return a CPU this process may run on, or -1 for any."""
    value = int(text)
    if value != -1 and value not in os.sched_getaffinity(0):
        raise argparse.ArgumentTypeError(f'CPU {value} is not one this process may use '
                                         f'({sorted(os.sched_getaffinity(0))}; -1: any)')
    return value


def last_cpu() -> int:
    """Return the highest CPU this process may use."""
    return max(os.sched_getaffinity(0))


def add_budget(command, default: int = MAX_EVALUATIONS, what: str = 'evaluation budget'):
    """--max-evaluations."""
    command.add_argument('--max-evaluations', type=budget, default=default,
                         help=f'{what}, 1..{MAX_BUDGET} (default {default})')


def add_optimiser_options(command) -> None:
    """--optimiser, --seed and --primitive."""
    command.add_argument('--optimiser', choices=list(OPTIMISERS), default=DEFAULT_OPTIMISER,
                         help='; '.join(f'{o.name}: {o.summary}' for o in OPTIMISERS.values())
                         + f' (default {DEFAULT_OPTIMISER})')
    command.add_argument('--seed', type=seed, default=1,
                         help='seed of ' + ' and '.join(o.name for o in OPTIMISERS.values()
                                                        if o.stochastic)
                         + f', 1..{MAX_SEED} (default 1; the others have none)')
    command.add_argument('--primitive', choices=list(PRIMITIVES), default=DEFAULT_PRIMITIVE,
                         help='the movement family searched: ' + '; '.join(
                             f'{p.name} ({p.size} parameters): {p.description}'
                             for p in PRIMITIVES.values()) + f' (default {DEFAULT_PRIMITIVE})')


def add_whip_option(command) -> None:
    """--whip FILE: the plant's whip, which the controller and the optimiser do not see."""
    command.add_argument('--whip', metavar='FILE',
                         help='run the in-process plant with this whip: a JSON object with any '
                         'of node_mass (kg), link_length (m), stiffness (N m/rad), damping '
                         "(N m s/rad), the rest the study's (format: docs/beyond/README.md); "
                         'the controller keeps its model of the whip, as on a robot')


def add_run_options(command, what: str) -> None:
    """--control-period, --log and --resume of a run over the plant that logs its throws."""
    command.add_argument('--control-period', type=control_period, default=None,
                         metavar='SECONDS', help='control period (default: the physics step '
                         "in-process, the plant's parameter with nodes)")
    command.add_argument('--log', help='log path (JSON lines; default runs/)')
    command.add_argument('--resume', action='store_true', help=f'continue the {what} of --log')


def add_log_name(command, what: str) -> None:
    """--log-name: a log the optimiser node writes, named inside its output_dir."""
    command.add_argument('--log-name', help=f"name of the {what} log inside the optimiser's "
                         'output_dir (NAME.jsonl, not a path; nodes)')


def add_command_delay(command, effect: str) -> None:
    """--command-delay N: ticks between a joint state and the tick its torque acts from."""
    command.add_argument('--command-delay', type=command_delay, metavar='N', help=effect)


def check_name(name: str, option: str) -> None:
    """Raise UsageError unless `name` is a plain name: letters, digits, '.', '_', '-'."""
    from whip_common.output import check_name as plain_name
    try:
        plain_name(name, option)
    except ValueError as error:
        raise UsageError(str(error)) from None


def check_log(args, what: str) -> None:
    """Raise UsageError for a --resume without --log, or a --log that is a directory."""
    if args.resume and not args.log:
        raise UsageError(f'--resume needs the --log of the {what} to continue')
    if args.log and Path(args.log).is_dir():
        raise UsageError(f'--log {args.log} is a directory; name a log file')


def add_cluster_options(command) -> None:
    """--workers and --address: where a study's jobs run (whip_search.pool)."""
    command.add_argument('--workers', type=budget, default=2,
                         help='worker processes on this machine (default 2; 1: run in this '
                         'process)')
    command.add_argument('--address', metavar='HOST:PORT', help='a running Ray cluster to run '
                         'on instead (ray start --head ...); --workers is then ignored')


def summary_of(args, in_process, over_the_nodes) -> dict:
    """Return the JSON object of the path --backend names; printed as one line with --json."""
    summary = over_the_nodes(args) if args.backend == 'nodes' else in_process(args)
    if args.json:
        print(json.dumps(summary))
    return summary


def read_json(path, option: str):
    """Return the JSON value of a file an option names; UsageError if unreadable or not JSON."""
    try:
        return json.loads(Path(path).read_text())
    except OSError as error:
        raise UsageError(f'{option} {path}: {error.strerror}') from None
    except json.JSONDecodeError as error:
        raise UsageError(f'{option} {path} is not JSON: {error}') from None


def whip_of(args):
    """Return the WhipParams of --whip FILE, or None; UsageError if the file is malformed."""
    from whip_sim.model import whip_from_json
    if not getattr(args, 'whip', None):
        return None
    try:
        return whip_from_json(read_json(args.whip, '--whip'))
    except ValueError as error:
        raise UsageError(f'--whip {args.whip}: {error}') from None


def movement_of(args):
    """Return the movement of --params or --movement FILE; UsageError if it is malformed."""
    from whip_common.movement import Movement
    if getattr(args, 'movement', None) is None:
        try:
            return Movement.from_params(args.params)
        except ValueError as error:
            raise UsageError(error) from None
    try:
        return Movement.from_json(read_json(args.movement, '--movement'))
    except ValueError as error:
        raise UsageError(f'--movement {args.movement}: {error}') from None


def search_spec(args):
    """Return the SearchSpec of --optimiser, --seed and --primitive."""
    from whip_search.target_search import SearchSpec
    try:
        return SearchSpec(args.optimiser, args.seed, args.primitive).check()
    except ValueError as error:
        raise UsageError(error) from None


def stop_reason(result, budget: int, cancelled: bool = False) -> str:
    """Why a search ended: 'hit', 'cancelled', 'budget' (all evaluations spent) or 'ended'."""
    if result.hit:
        return 'hit'
    if cancelled:
        return 'cancelled'
    return 'budget' if result.evaluations >= budget else 'ended'


STOPPED = {'hit': 'stopped at the first hit', 'cancelled': 'cancelled',
           'budget': 'stopped: its budget spent', 'ended': "stopped by the optimiser's own rule"}


def add_save_option(parser) -> None:
    """--save FILE: keep the best movement (the movement JSON format)."""
    parser.add_argument('--save', metavar='FILE', help="write the search's best movement to "
                        'this movement file (the format of --movement; docs/beyond/README.md)')


def check_output(option: str, path, replace: bool) -> None:
    """
    Refuse an output path (--save, --record) before any work is done.

    Its directory must exist; a path that exists is refused unless `replace` (a file is
    written over, never a directory).
    """
    if not path:
        return
    target = Path(path)
    folder = target.resolve().parent
    if not folder.is_dir():
        raise UsageError(f'{option} {path}: no such directory {folder}')
    if not replace and target.exists():
        raise UsageError(f'{option} {path} exists already; choose another path')
    if target.is_dir():
        raise UsageError(f'{option} {path} is a directory')


def save_best(args, result) -> None:
    """Write the best movement of `result` to --save, if given."""
    if not getattr(args, 'save', None) or not result.evaluations:
        return
    from whip_analysis.beyond import write_movement
    primitive = PRIMITIVES[getattr(args, 'primitive', DEFAULT_PRIMITIVE)]
    try:
        write_movement(args.save, primitive.movement(list(result.params)),
                       f'target {args.target}: best of {result.evaluations} evaluations, L* '
                       f'{result.l_star:.4f} m ({"hit" if result.hit else "miss"})')
    except OSError as error:
        raise UsageError(f'--save {args.save}: {error.strerror}') from None
    print(f'best movement: {args.save}', file=sys.stderr)


def report_search(args, result, cancelled: bool = False) -> None:
    """Return a search's outcome: one JSON line with --json, else two readable lines."""
    stopped = stop_reason(result, args.max_evaluations, cancelled)
    summary = {'target': args.target, 'evaluations': result.evaluations,
               'params': list(result.params), 'l_star': result.l_star, 'hit': result.hit,
               'wall_s': result.wall_s, 'replayed': getattr(result, 'replayed', 0),
               'stopped': stopped}
    if args.json:
        print(json.dumps(summary))
        return
    print(f'target {args.target}: {result.evaluations} evaluations of at most '
          f'{args.max_evaluations}, {STOPPED[stopped]}; L* = {result.l_star:.4f} m '
          f'({"hit" if result.hit else "miss"}), {result.wall_s:.1f} s')
    primitive = PRIMITIVES[getattr(args, 'primitive', DEFAULT_PRIMITIVE)]
    print('params (' + ' '.join(primitive.names) + '):')
    print('  ' + ' '.join(f'{v:.3f}' for v in result.params))
