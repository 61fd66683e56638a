"""
whip beyond: the paper's open questions on its own model, as docs/beyond/README.md.

Run the searches whose logs are missing from OUT/logs (all of them from nothing: hours on 2
cores; minutes with the committed logs), then write OUT/README.md: evaluations to the first
hit per optimiser and target at equal budgets, target 6 per primitive, campaigns over all
six targets, the strikes' planarity and duration sensitivity, their robustness to whip
model error, adaptation to perturbed whips, robust searches, and `whip strike` judged on
targets and whips nobody tuned on (docs/beyond/strike-protocol.md). Jobs run on --workers
processes (or as Ray tasks on the cluster at --address). With --tune NAME, only the
strike's tuning set runs, with the --set settings, into OUT/logs/strike-tuning/NAME/, and
its summary is printed. With --report-only, the report is written from the logs as they
stand, with the strike cases not yet finished counted apart (a long study looked at while
it runs).
"""
import argparse
from dataclasses import fields
import sys

from .. import arguments

HELP = "answer the paper's open questions: optimisers, primitives, campaigns, adaptation"


def add_arguments(parser) -> None:
    """Return the options of `whip beyond`."""
    parser.add_argument('--out', default='docs/beyond', help='report directory (default '
                        'docs/beyond)')
    parser.add_argument('--paper-logs', default='docs/paper/logs', metavar='DIR',
                        help='the DIRECT-L logs of `whip paper` (default docs/paper/logs; '
                        'searched again if missing)')
    arguments.add_cluster_options(parser)
    parser.add_argument('--atlas', metavar='FILE', help="the strike study's atlas (default: "
                        'the one installed with whip_strike)')
    parser.add_argument('--tune', metavar='NAME', help="run the strike's tuning set only, "
                        'into OUT/logs/strike-tuning/NAME/')
    parser.add_argument('--note', default='', help='what else the tuning run changes (kept '
                        'with its settings)')
    parser.add_argument('--report-only', action='store_true', help='write the report from '
                        'the logs as they stand, in this process, running no strike case')
    parser.add_argument('--wall-clock', action='store_true', help='run the second strike '
                        "study's wall-clock column over the nodes (whip up --realtime --mocap "
                        'per whip), into OUT/logs/strike2-wall/, then write the report')
    parser.add_argument('--set', metavar='KEY=VALUE', action='append', default=[],
                        type=_setting, help='a planner setting of the tuning run: ' +
                        ', '.join(_planner_fields()))


def _planner_fields() -> dict:
    from whip_strike.planner import PlannerSettings
    return {f.name: f.type for f in fields(PlannerSettings)}


def _setting(text: str):
    key, _, value = text.partition('=')
    kinds = _planner_fields()
    if key not in kinds:
        raise argparse.ArgumentTypeError(f'unknown setting {key!r}: use one of '
                                         f'{", ".join(kinds)}')
    kind = int if kinds[key] in (int, 'int') else float
    try:
        return key, kind(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{key} needs a number, got {value!r}') from None


def main(args) -> int:
    """Write the report, or run one tuning run of the strike."""
    from pathlib import Path

    from whip_strike.atlas import default_atlas_path
    atlas = args.atlas or default_atlas_path()
    if args.tune:
        from whip_analysis.beyond_strike import tune
        from whip_search.pool import Pool
        from whip_strike.planner import PlannerSettings
        arguments.check_name(args.tune, '--tune')
        settings = PlannerSettings(**dict(args.set)).check()
        with Pool(args.workers, args.address) as pool:
            tune(Path(args.out) / 'logs', args.tune, atlas, settings, pool.run, args.note)
        return 0
    if args.set:
        raise arguments.UsageError('--set is for a tuning run (--tune NAME)')
    if args.wall_clock:
        from ..wall_clock_study import run_wall_clock
        run_wall_clock(Path(args.out) / 'logs',
                       report=lambda line: print(line, file=sys.stderr, flush=True))
    from whip_analysis.beyond_report import write_report
    write_report(args.out, args.paper_logs, workers=args.workers, address=args.address,
                 atlas=atlas, report=lambda line: print(line, file=sys.stderr),
                 report_only=args.report_only)
    return 0
