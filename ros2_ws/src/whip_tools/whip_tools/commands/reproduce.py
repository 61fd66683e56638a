"""
whip reproduce: a search in-process (DIRECT-L by default), or the rest of an interrupted one.

Search the 9 movement parameters with NLopt DIRECT-L and the study's bounds, start point,
stopval and budget, or with another optimiser (CMA-ES, CRS2-LM, seeded) or primitive (more
submovements, a time-varying stiffness). Every evaluation is appended to a JSON-lines log
(default runs/). Progress goes to stderr.
"""
import sys

from .. import arguments
from ..progress import SearchProgress

HELP = "run a search in-process (DIRECT-L, the study's, by default)"


def add_arguments(parser) -> None:
    """Return the options of `whip reproduce`."""
    parser.add_argument('--target', type=arguments.target, required=True,
                        help='study target 1-6, or x,y,z in metres')
    arguments.add_budget(parser)
    parser.add_argument('--log', help='evaluation log path (JSON lines; a new file unless '
                        '--resume)')
    parser.add_argument('--resume', action='store_true',
                        help='continue the interrupted search of --log: its logged '
                        'evaluations are fed back without simulating them again, then the '
                        "search goes on (the settings must match the log's; a larger "
                        '--max-evaluations extends a finished search)')
    parser.add_argument('--json', action='store_true',
                        help='end with one JSON line: target, evaluations, params, l_star, '
                        'hit, wall_s, replayed')
    arguments.add_optimiser_options(parser)
    parser.add_argument('--workers', type=arguments.budget, default=1,
                        help='episode processes for a CMA-ES generation (default 1; the '
                        'result is the same with any number)')
    arguments.add_whip_option(parser)
    arguments.add_save_option(parser)
    parser.add_argument('--record', metavar='BAG', help='run the best movement once more, '
                        "in-process, into a new bag at BAG: the nodes' topics (joint_states, "
                        'torque_command, clock, whip_state, whip_markers), in simulation time')


def _record(args, spec, whip, result) -> None:
    """Run the best movement once more, in-process, into the bag --record names."""
    from whip_common.targets import target_position
    from whip_search.episode import EpisodeRunner
    from whip_search.primitives import PRIMITIVES

    from ..episode_bag import record_episode
    movement = PRIMITIVES[spec.primitive].movement(list(result.params))
    episode, path = record_episode(EpisodeRunner(whip=whip), movement,
                                   target_position(args.target), args.record)
    print(f'bag of the best episode: {path} (L* {episode.l_star:.4f} m)', file=sys.stderr)


def main(args) -> int:
    """Run (or resume) the search and print its best evaluation."""
    from whip_search.pool import in_process_episodes
    from whip_search.search import OPTIMISERS
    from whip_search.target_search import SearchFinished, TargetSearch
    arguments.check_log(args, 'search')
    arguments.check_output('--save', args.save, replace=True)
    arguments.check_output('--record', args.record, replace=False)
    spec = arguments.search_spec(args)
    whip = arguments.whip_of(args)
    workers = args.workers if OPTIMISERS[spec.optimiser].batched else 1
    progress = SearchProgress(args.max_evaluations)
    try:
        with in_process_episodes(workers=workers, whip=whip) as episodes:
            search = TargetSearch(target=args.target, episodes=episodes,
                                  budget=args.max_evaluations, spec=spec, log_path=args.log,
                                  resume=args.resume)
            result = search.run(on_evaluation=progress)
    except SearchFinished as finished:
        print(f'whip reproduce: {finished}', file=sys.stderr)
        result = finished.result
    finally:
        progress.close()
    arguments.save_best(args, result)
    if args.record and result.evaluations:
        _record(args, spec, whip, result)
    arguments.report_search(args, result)
    return 0
