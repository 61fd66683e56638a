"""
whip adapt: from a strike found on the model, search on the plant as it is, in few throws.

Throw the movement of --movement at --target on the plant (in-process with --whip FILE, or
the running nodes, whose whip is the plant's whip_* parameters); if it misses, search about
it with BOBYQA (a local trust-region method), small steps first, until a hit or the budget;
with --repertoire, the repertoire's candidates (strikes adapted in simulation to other
whips) come first, each after a miss the one that hits most of the simulated whips still
consistent with the misses. The controller and the optimiser keep the study's model of the
whip, as on a robot. The JSON (last line) has target, evaluations, hit, l_star, params,
movement, wall_s, log.
"""
import json

from .. import arguments
from ..arguments import UsageError
from ..progress import SearchProgress

HELP = "adapt a model's strike to the plant as it is (a whip that is not the model)"
DEFAULT_BUDGET = 50


def add_arguments(parser) -> None:
    """Return the options of `whip adapt`."""
    parser.add_argument('--target', type=arguments.study_target, required=True,
                        help='study target 1-6')
    parser.add_argument('--movement', metavar='FILE', required=True,
                        help="the model's strike, a movement JSON file (format: "
                        'docs/beyond/README.md)')
    arguments.add_whip_option(parser)
    parser.add_argument('--repertoire', metavar='FILE', help='a repertoire file for the '
                        'target, built from this movement (format: docs/beyond/README.md; '
                        'whip beyond writes one per target)')
    arguments.add_budget(parser, DEFAULT_BUDGET, 'throws at most')
    parser.add_argument('--backend', choices=['inprocess', 'nodes'], default='inprocess',
                        help='inprocess: a plant in this process (with --whip); nodes: the '
                        'running plant and controller nodes')
    arguments.add_run_options(parser, 'adaptation')
    parser.add_argument('--save', metavar='FILE', help='write the adapted strike (or the best '
                        'movement) to this movement file')
    parser.add_argument('--json', action='store_true', help='end with one JSON line')


def main(args) -> int:
    """Adapt and print the outcome."""
    from whip_search.adaptation import adaptation as adapting
    arguments.check_log(args, 'adaptation')
    movement = arguments.movement_of(args)
    whip = arguments.whip_of(args)
    repertoire = None
    if args.repertoire:
        from whip_search.repertoire import Repertoire
        repertoire = Repertoire.read(args.repertoire)
    progress = SearchProgress(args.max_evaluations)
    try:
        with _episodes(args, whip) as episodes:
            adaptation = adapting(target=args.target, strike=movement, episodes=episodes,
                                  budget=args.max_evaluations, log_path=args.log,
                                  resume=args.resume, repertoire=repertoire)
            result = adaptation.run(on_evaluation=lambda target, e: progress(e))
    finally:
        progress.close()
    outcome = result.per_target[args.target]
    adapted = adaptation.primitive.movement(outcome.params)
    if args.save:
        from whip_analysis.beyond import write_movement
        write_movement(args.save, adapted, f'target {args.target}, adapted in '
                       f'{outcome.evaluations} throws ({"hit" if outcome.hit else "miss"})')
    summary = {'target': args.target, 'evaluations': outcome.evaluations, 'hit': outcome.hit,
               'l_star': outcome.l_star, 'params': outcome.params,
               'movement': adapted.to_json(), 'wall_s': result.wall_s,
               'log': str(adaptation.log_path)}
    if args.json:
        print(json.dumps(summary))
    else:
        ending = 'hit' if outcome.hit else f'no hit (best L* {outcome.l_star:.4f} m)'
        print(f'target {args.target}: {ending} after {outcome.evaluations} throws, '
              f'{result.wall_s:.1f} s (log {adaptation.log_path})')
    return 0


def _episodes(args, whip):
    """In-process episodes with the given whip, or the nodes' (a context manager)."""
    from contextlib import contextmanager

    @contextmanager
    def over_the_nodes():
        from whip_optimizer.node_episodes import NodeEpisodes

        from ..ros_client import ros_node
        with ros_node() as node:
            episodes = NodeEpisodes(node, control_period=args.control_period or 0.0)
            episodes.check_active()
            episodes.resolve_control_period()
            yield episodes

    if args.backend == 'nodes':
        if whip is not None:
            raise UsageError("--whip is for the in-process plant; the nodes' whip is the "
                             "plant's whip_* parameters (whip up --whip FILE)")
        return over_the_nodes()
    from whip_search.pool import in_process_episodes
    return in_process_episodes(args.control_period, whip=whip)
