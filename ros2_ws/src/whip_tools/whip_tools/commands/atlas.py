"""
whip atlas: build an atlas of strikes on the model (no target), or say what one covers.

An atlas holds movements of the primitive simulated once each on the study's model with no
target, indexed by the cells of the workspace their whip passes nearest: `whip strike`
plans from its nearest passes to any target. `build` simulates space-filling movements,
then a search that pushes the sweeps to the edge of the reach (on --workers processes, or
as Ray tasks on the cluster at --address); `info` prints what an atlas covers and draws it.
Format: whip_strike/atlas.py and docs/beyond/README.md.
"""
import json
from pathlib import Path
import sys

from .. import arguments
from ..progress import CountProgress

HELP = 'build an atlas of strikes simulated on the model, or describe one'
DEFAULT_MOVEMENTS = 4096


def add_arguments(parser) -> None:
    """`whip atlas build` and `whip atlas info`."""
    verbs = parser.add_subparsers(dest='verb', required=True)
    build = verbs.add_parser('build', help='simulate movements into an atlas file',
                             description='Simulate --movements movements on the model (the '
                             'first quarter space filling, the rest pushing to the edge), '
                             'checkpointing the file every minute; --resume goes on with it. '
                             'The same file results whatever runs the batches.')
    build.add_argument('--out', required=True, metavar='FILE', help='the atlas file (.npz)')
    build.add_argument('--movements', type=arguments.budget, default=DEFAULT_MOVEMENTS,
                       help=f'movements in all (default {DEFAULT_MOVEMENTS})')
    build.add_argument('--seed', type=arguments.seed, default=1, help='seed (default 1)')
    build.add_argument('--control-period', type=arguments.control_period, default=None,
                       metavar='SECONDS', help='control period (default the physics step)')
    arguments.add_cluster_options(build)
    build.add_argument('--resume', action='store_true', help='go on with the build in --out')
    build.add_argument('--json', action='store_true', help='end with one JSON line')
    info = verbs.add_parser('info', help='what an atlas covers, and a PNG of it',
                            description='Print how an atlas was built and what it covers '
                            '(by radius and direction from the shoulder), and draw it.')
    info.add_argument('atlas', nargs='?', help='the atlas file (default the installed one, '
                      'which `whip strike` plans from)')
    info.add_argument('--plot', metavar='PNG', help='where to draw it (default NAME.png in the '
                      "current directory, NAME the atlas file's name)")
    info.add_argument('--json', action='store_true', help='print one JSON object instead')


def main(args) -> int:
    """Build or describe an atlas."""
    return _build(args) if args.verb == 'build' else _info(args)


def _build(args) -> int:
    from whip_search.pool import Pool
    from whip_strike.atlas_build import AtlasBuild
    build = AtlasBuild(args.out, args.movements, seed=args.seed,
                       control_period=args.control_period, resume=args.resume)
    progress = CountProgress(args.movements, 'movements')
    with Pool(args.workers, args.address) as pool:
        atlas = build.run(pool.run, on_batch=lambda a: progress(a.size))
    progress.close()
    meta = atlas.meta
    summary = {'atlas': str(args.out), 'movements': atlas.size, 'episodes': meta['episodes'],
               'wall_s': meta['wall_s'], 'sha256': atlas.sha256}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f'{args.out}: {atlas.size} movements, {meta["episodes"]} episodes, '
              f'{meta["wall_s"]:.0f} s of building')
    return 0


def _info(args) -> int:
    from whip_strike.atlas import Atlas, default_atlas_path
    args.atlas = args.atlas or str(default_atlas_path())
    atlas = Atlas.read(args.atlas)
    coverage = atlas.coverage()
    meta = atlas.meta
    plot = Path(args.plot or f'{Path(args.atlas).name}.png')
    from whip_analysis.atlas_figure import draw_atlas
    draw_atlas(atlas, coverage, plot)
    if args.json:
        print(json.dumps({'meta': meta, 'sha256': atlas.sha256, 'size': atlas.size,
                          'coverage': coverage, 'plot': str(plot)}))
        return 0
    edge = sum(1 for o in atlas.origin if o == 1)
    print(f'{args.atlas}: {atlas.size} movements ({atlas.size - edge} space filling, {edge} '
          f'at the edge; {sum(atlas.unstable)} diverged), {meta["episodes"]} episodes, '
          f'{meta["wall_s"]:.0f} s of building{"" if meta["complete"] else " (incomplete)"}')
    print(f'model {meta["model_sha256"][:12]}, control period {meta["control_period"]:g} s, '
          f'seed {meta["seed"]}; digest {atlas.sha256[:12]}')
    print(f'directions reached: {coverage["directions"]} of {coverage["direction_bins"]} '
          f'bins of {meta["direction_bin_deg"]:g} deg; farthest {coverage["farthest"]:.3f} m')
    print('cells passed within a hit, by distance from the shoulder:')
    for inner, covered, cells in coverage['shells']:
        if covered:
            print(f'  {inner:.1f}-{inner + 0.1:.1f} m: {covered:6d} of {cells:6d} '
                  f'({100 * covered / cells:5.1f}%)')
    print(f'drew {plot}', file=sys.stderr)
    return 0
