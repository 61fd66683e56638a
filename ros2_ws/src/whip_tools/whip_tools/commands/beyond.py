"""whip beyond: the paper's open questions on its own model, as docs/beyond/README.md."""
import sys

from .. import arguments

HELP = "answer the paper's open questions: optimisers, primitives, campaigns, adaptation"
DESCRIPTION = ('Run the searches whose logs are missing from OUT/logs (all of them from '
               'nothing: hours on 2 cores; minutes with the committed logs), then write '
               'OUT/README.md: evaluations to the first hit per optimiser and target at equal '
               'budgets, target 6 per primitive, campaigns over all six targets, the '
               "strikes' planarity and duration sensitivity, their robustness to whip model "
               'error, adaptation to perturbed whips, and robust searches.')


def add_arguments(parser) -> None:
    """Return the options of `whip beyond`."""
    parser.add_argument('--out', default='docs/beyond', help='report directory (default '
                        'docs/beyond)')
    parser.add_argument('--paper-logs', default='docs/paper/logs', metavar='DIR',
                        help='the DIRECT-L logs of `whip paper` (default docs/paper/logs; '
                        'searched again if missing)')
    parser.add_argument('--workers', type=arguments.budget, default=2,
                        help='worker processes (default 2)')


def main(args) -> int:
    """Write the report."""
    from whip_analysis.beyond_report import write_report
    write_report(args.out, args.paper_logs, workers=args.workers,
                 report=lambda line: print(line, file=sys.stderr))
    return 0
