"""The picture of an atlas: how far its sweeps reach per direction, and its cover by radius."""
import numpy as np
from whip_strike.atlas import AZIMUTH_BINS, DIRECTION_BIN_DEG, ELEVATION_BINS

from .plotting import plt


def draw_atlas(atlas, coverage: dict, path) -> None:
    """Write a PNG: the farthest reach per direction, and cells passed within a hit per shell."""
    figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6),
                                         gridspec_kw={'width_ratios': [1.6, 1]})
    reach = np.asarray(atlas.direction_reach, float).reshape(AZIMUTH_BINS, ELEVATION_BINS)
    shown = np.ma.masked_where(reach <= 0, reach)
    image = left.imshow(shown.T, origin='lower', aspect='auto', cmap='viridis',
                        extent=(-180, 180, -90, 90), vmin=max(1.0, float(shown.min())))
    figure.colorbar(image, ax=left, label='farthest a scored node got (m)')
    left.set_xlabel('azimuth (deg)')
    left.set_ylabel('elevation (deg)')
    left.set_title(f'reach per {DIRECTION_BIN_DEG:g} deg direction (white: none)')
    inner = [s[0] for s in coverage['shells']]
    share = [100 * c / n if n else 0.0 for _, c, n in coverage['shells']]
    right.bar(inner, share, width=0.09, align='edge', color='tab:purple')
    right.set_xlabel('distance from the shoulder (m)')
    right.set_ylabel('cells passed within a hit (%)')
    right.set_title(f'{atlas.size} movements, {atlas.meta["episodes"]} episodes')
    right.set_xlim(0, 2.6)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
