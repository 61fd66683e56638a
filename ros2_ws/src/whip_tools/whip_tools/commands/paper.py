"""
whip paper: the study's analyses as a report beside the paper's numbers.

Run the six Table 1 searches (or reuse the logs in OUT/logs), then Table 2 (hand-path
planarity), Figure 8 (impedance eigenvector contributions) and Figure 7 (sensitivity), and
write OUT/README.md with figures and a verdict per row.
"""
import sys

from .. import arguments

HELP = "regenerate the study's analyses as a report beside the paper's numbers"


def add_arguments(parser) -> None:
    """Return the options of `whip paper`."""
    parser.add_argument('--out', default='docs/paper', help='report directory (default '
                        'docs/paper)')
    parser.add_argument('--workers', type=arguments.budget, default=2,
                        help='worker processes (default 2)')
    parser.add_argument('--no-sensitivity', action='store_true',
                        help='skip Figure 7 (its ~1,000 episodes are the longest part)')


def main(args) -> int:
    """Write the report."""
    from whip_analysis.paper_report import write_report
    write_report(args.out, workers=args.workers, sensitivity=not args.no_sensitivity,
                 report=lambda line: print(line, file=sys.stderr))
    return 0
