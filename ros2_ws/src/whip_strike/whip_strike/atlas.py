"""
An atlas of strikes: movements simulated once on the model, indexed by where they pass.

The atlas knows no target. Each movement of the primitive was simulated once on the
study's model with no target near, and its sweep (the scored nodes at every physics step)
reduced to what a planner asks of it: for every cell of a grid over the workspace, the
movements whose scored nodes pass nearest the cell's centre. A target's nearest passes
are then read from its cell and the cells about it, with no episode.

A full sweep is 21,001 steps x 15 nodes: 95 KB a movement even at 2 ms in 16-bit
millimetres, too much to keep for thousands. The cells keep, for each, the
PASSES_PER_CELL nearest passes within PASS_RADIUS of the centre (movement, distance), and
per direction from the shoulder (DIRECTION_BIN_DEG bins of azimuth and elevation) the
farthest any movement reached and which: the edge of the reach.

File (`.npz`, numpy's zip of arrays; `whip atlas info FILE` prints and draws it):
- `meta`: a JSON string: `atlas` (format), `primitive`, `control_period`, `model_sha256`,
  `seed`, `movements` (asked for), `space_filling`, `batch`, `complete`, `batches`,
  `episodes`, `wall_s`, and the grid: `cell`, `extent`, `passes_per_cell`, `pass_radius`,
  `sample_stride`, `direction_bin_deg`;
- `params` (N x 9, float64): the movements; `origin` (N, uint8): 0 space-filling, 1 from
  the search at the edge; `reach` (N, float32): the farthest a scored node got (m);
  `unstable` (N, bool): diverged, left out of the cells;
- `cells` (M, int32): flat indices (i * G + j) * G + k of the cells with a pass, cell
  (i, j, k) spanning [-extent + i * cell, -extent + (i + 1) * cell) in x (j: y, k: z),
  G = 2 extent / cell; `cell_movements` (M x K, int32, -1 empty) and `cell_distances`
  (M x K, uint16, tenths of a millimetre) their passes, nearest first;
- `direction_reach` (A x E, float32, m) and `direction_elite` (A x E, int32): per bin of
  azimuth (-180 deg up) and elevation (-90 deg up) the farthest radius and its movement.
"""
from dataclasses import dataclass
import json
import math
import os
from pathlib import Path

import numpy as np
from whip_common.output import open_file

ATLAS_FORMAT = 1
DEFAULT_ATLAS = 'strike-atlas.npz'     # shipped in the package's atlas/ (make atlas)
CELL = 0.05                 # m: grid cell edge
EXTENT = 2.5                # m: the grid spans [-EXTENT, EXTENT) on each axis
PASSES_PER_CELL = 4
PASS_RADIUS = 0.075         # m: passes kept within this of a cell's centre
SAMPLE_STRIDE = 5           # physics steps between the sweep samples indexed (0.5 ms)
DIRECTION_BIN_DEG = 10.0
DISTANCE_UNIT = 1e-4        # m per count of `cell_distances`
EMPTY_DISTANCE = np.iinfo(np.uint16).max
# What names an atlas's content (its digest): the rest of `meta` tells how it was built.
IDENTITY_KEYS = ('atlas', 'primitive', 'control_period', 'model_sha256', 'cell', 'extent',
                 'passes_per_cell', 'pass_radius', 'sample_stride', 'direction_bin_deg')
GRID = round(2 * EXTENT / CELL)
AZIMUTH_BINS = round(360 / DIRECTION_BIN_DEG)
ELEVATION_BINS = round(180 / DIRECTION_BIN_DEG)
MAX_SHELL = 10             # cells: how far `nearest` looks about a point (0.5 m)
# The 27 cells about (and including) a point's own.
_NEIGHBOURS = np.array([(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)])


class AtlasError(ValueError):
    """A file that is not an atlas, or one built on another model or primitive."""


@dataclass(frozen=True)
class Candidate:
    """A movement of the atlas and how near it passes a point, at most (m)."""

    movement: int
    params: tuple
    distance: float


@dataclass
class SweepSummary:
    """What one sweep gives the atlas: its cells' nearest passes and its reach per direction."""

    cells: np.ndarray        # flat cell indices
    distances: np.ndarray    # uint16 counts of DISTANCE_UNIT
    bins: np.ndarray         # flat direction bins (azimuth * ELEVATION_BINS + elevation)
    bin_reach: np.ndarray    # float32 farthest radius in each bin (m)
    reach: float
    unstable: bool


def summarise(positions: np.ndarray, unstable: bool) -> SweepSummary:
    """Reduce a sweep (steps x nodes x 3) to its SweepSummary."""
    points = positions[::SAMPLE_STRIDE].reshape(-1, 3)
    points = points[np.all(np.abs(points) < EXTENT, axis=1)]
    own = np.floor((points + EXTENT) / CELL).astype(np.int64)
    nearest = np.full(GRID ** 3, np.inf, np.float32)
    for offset in _NEIGHBOURS:
        cell = own + offset
        inside = np.all((cell >= 0) & (cell < GRID), axis=1)
        cell, near = cell[inside], points[inside]
        distance = np.linalg.norm(near - ((cell + 0.5) * CELL - EXTENT), axis=1)
        np.minimum.at(nearest, (cell[:, 0] * GRID + cell[:, 1]) * GRID + cell[:, 2],
                      distance.astype(np.float32))
    cells = np.flatnonzero(nearest <= PASS_RADIUS)
    radius = np.linalg.norm(points, axis=1)
    farthest = np.zeros(AZIMUTH_BINS * ELEVATION_BINS, np.float32)
    np.maximum.at(farthest, direction_bins(points, radius), radius.astype(np.float32))
    bins = np.flatnonzero(farthest > 0)
    return SweepSummary(cells.astype(np.int32), _counts(nearest[cells]), bins.astype(np.int32),
                        farthest[bins], float(radius.max()) if len(radius) else 0.0,
                        bool(unstable))


def direction_bins(points: np.ndarray, radius: np.ndarray = None) -> np.ndarray:
    """Return the flat direction bin of each point (azimuth * ELEVATION_BINS + elevation)."""
    radius = np.linalg.norm(points, axis=1) if radius is None else radius
    azimuth = np.degrees(np.arctan2(points[:, 1], points[:, 0]))
    elevation = np.degrees(np.arcsin(np.clip(points[:, 2] / np.maximum(radius, 1e-12), -1, 1)))
    a = np.clip(((azimuth + 180) / DIRECTION_BIN_DEG).astype(np.int64), 0, AZIMUTH_BINS - 1)
    e = np.clip(((elevation + 90) / DIRECTION_BIN_DEG).astype(np.int64), 0,
                ELEVATION_BINS - 1)
    return a * ELEVATION_BINS + e


def _counts(distances) -> np.ndarray:
    return np.minimum(np.round(np.asarray(distances) / DISTANCE_UNIT),
                      EMPTY_DISTANCE - 1).astype(np.uint16)


def _shell(own, shell: int) -> list:
    """Return the grid cells in cubic shell `shell` about `own` (shell 1: the 27 nearest)."""
    reach = range(-shell, shell + 1)
    cells = [own + (a, b, c) for a in reach for b in reach for c in reach
             if shell == 1 or max(abs(a), abs(b), abs(c)) == shell]
    return [c for c in cells if np.all(c >= 0) and np.all(c < GRID)]


def cell_of(xyz) -> tuple:
    """Return the grid cell (i, j, k) holding a point."""
    return tuple(int(math.floor((v + EXTENT) / CELL)) for v in xyz)


def default_atlas_path() -> Path:
    """Return the atlas installed with the package (share/whip_strike/atlas/)."""
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('whip_strike')) / 'atlas' / DEFAULT_ATLAS


def cell_centre(cell) -> np.ndarray:
    """Return the centre of grid cell (i, j, k) (m)."""
    return (np.asarray(cell, float) + 0.5) * CELL - EXTENT


class Atlas:
    """Movements, their nearest passes per cell and the reach per direction (see module)."""

    def __init__(self, meta: dict):
        """Return an empty atlas with `meta` (primitive, control period, model, build)."""
        self.meta = {'atlas': ATLAS_FORMAT, 'cell': CELL, 'extent': EXTENT,
                     'passes_per_cell': PASSES_PER_CELL, 'pass_radius': PASS_RADIUS,
                     'sample_stride': SAMPLE_STRIDE, 'direction_bin_deg': DIRECTION_BIN_DEG,
                     'complete': False, 'batches': 0, 'episodes': 0, 'wall_s': 0.0, **meta}
        self.params, self.origin, self.reach, self.unstable = [], [], [], []
        self.movements = np.full((GRID ** 3, PASSES_PER_CELL), -1, np.int32)
        self.distances = np.full((GRID ** 3, PASSES_PER_CELL), EMPTY_DISTANCE, np.uint16)
        self.direction_reach = np.zeros(AZIMUTH_BINS * ELEVATION_BINS, np.float32)
        self.direction_elite = np.full(AZIMUTH_BINS * ELEVATION_BINS, -1, np.int32)

    @property
    def size(self) -> int:
        """Return how many movements the atlas holds."""
        return len(self.params)

    # -- building -------------------------------------------------------------------------
    def add(self, params, origin: int, summary: SweepSummary) -> int:
        """Add a movement and its sweep's summary; return its index."""
        index = self.size
        self.params.append(tuple(float(v) for v in params))
        self.origin.append(int(origin))
        self.reach.append(float(np.float32(summary.reach)))
        self.unstable.append(bool(summary.unstable))
        if summary.unstable:
            return index
        cells = summary.cells.astype(np.int64)
        rows_m, rows_d = self.movements[cells], self.distances[cells]
        better = summary.distances < rows_d[:, -1]
        cells, rows_m, rows_d = cells[better], rows_m[better], rows_d[better]
        new_d = np.concatenate([rows_d, summary.distances[better][:, None]], axis=1)
        new_m = np.concatenate([rows_m, np.full((len(cells), 1), index, np.int32)], axis=1)
        order = np.argsort(new_d, axis=1, kind='stable')[:, :PASSES_PER_CELL]
        self.distances[cells] = np.take_along_axis(new_d, order, axis=1)
        self.movements[cells] = np.take_along_axis(new_m, order, axis=1)
        bins = summary.bins.astype(np.int64)
        farther = summary.bin_reach > self.direction_reach[bins]
        self.direction_reach[bins[farther]] = summary.bin_reach[farther]
        self.direction_elite[bins[farther]] = index
        return index

    # -- asking ---------------------------------------------------------------------------
    def nearest(self, xyz, count: int) -> list:
        """
        Return up to `count` Candidates passing nearest a point, nearest first (no episode).

        A candidate's distance is at most its pass distance to a cell's centre plus the
        point's distance to that centre: cells are read in cubic shells about the point's
        own, out to MAX_SHELL, until `count` movements are found.
        """
        xyz = np.asarray(xyz, float)
        own = np.asarray(cell_of(xyz))
        estimate = {}
        for shell in range(1, MAX_SHELL + 1):
            for cell in _shell(own, shell):
                flat = (cell[0] * GRID + cell[1]) * GRID + cell[2]
                extra = float(np.linalg.norm(xyz - cell_centre(cell)))
                for movement, distance in zip(self.movements[flat], self.distances[flat]):
                    value = float(distance) * DISTANCE_UNIT + extra
                    if movement >= 0 and value < estimate.get(int(movement), math.inf):
                        estimate[int(movement)] = value
            if len(estimate) >= count:
                break
        ranked = sorted(estimate.items(), key=lambda item: (item[1], item[0]))[:count]
        return [Candidate(m, self.params[m], d) for m, d in ranked]

    def elites(self, bins) -> list:
        """Return the movements reaching farthest in the given flat direction bins."""
        return [int(self.direction_elite[b]) for b in bins if self.direction_elite[b] >= 0]

    def occupied_bins(self) -> np.ndarray:
        """Return the flat direction bins some movement reached."""
        return np.flatnonzero(self.direction_elite >= 0)

    def covered(self, within: float) -> np.ndarray:
        """Return the flat indices of cells whose centre a movement passes within `within`."""
        return np.flatnonzero(self.distances[:, 0] <= _counts(within))

    def coverage(self, shell: float = 0.1) -> dict:
        """
        Return what the atlas covers: per radius shell, the cells it passes within a hit.

        `shells`: [(inner radius m, cells with a pass within HIT of their centre, cells in
        the grid's part of the shell)]; `directions`: bins reached; `farthest`: the largest
        radius reached.
        """
        from .simulator import HIT_DISTANCE
        axis = (np.arange(GRID) + 0.5) * CELL - EXTENT
        x, y, z = np.meshgrid(axis, axis, axis, indexing='ij')
        radius = np.sqrt(x ** 2 + y ** 2 + z ** 2).ravel()
        hit = self.distances[:, 0] <= _counts(HIT_DISTANCE)
        edges = np.arange(0.0, EXTENT + shell, shell)
        shells = []
        for inner, outer in zip(edges[:-1], edges[1:]):
            inside = (radius >= inner) & (radius < outer)
            shells.append((float(inner), int(np.count_nonzero(hit & inside)),
                           int(np.count_nonzero(inside))))
        return {'shells': shells, 'directions': int(len(self.occupied_bins())),
                'direction_bins': AZIMUTH_BINS * ELEVATION_BINS,
                'farthest': float(self.direction_reach.max())}

    @property
    def sha256(self) -> str:
        """Return a digest of what the atlas holds: its model, grid and movements."""
        import hashlib
        identity = {k: self.meta.get(k) for k in IDENTITY_KEYS}
        digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode())
        digest.update(np.asarray(self.params, float).tobytes())
        return digest.hexdigest()

    # -- files ----------------------------------------------------------------------------
    def write(self, path) -> None:
        """Write the atlas file (atomically: a partial write leaves the old file)."""
        path = Path(path)
        used = np.flatnonzero(self.movements[:, 0] >= 0)
        temporary = path.with_name(path.name + '.partial.npz')
        if os.path.lexists(temporary):          # a stale one, or a link left there
            os.unlink(temporary)
        with open_file(temporary, 'xb') as out:
            self._save(out, used)
        temporary.replace(path)

    def _save(self, out, used) -> None:
        np.savez_compressed(
            out, meta=np.array(json.dumps(self.meta)),
            params=np.asarray(self.params, float).reshape(-1, 9),
            origin=np.asarray(self.origin, np.uint8), reach=np.asarray(self.reach, np.float32),
            unstable=np.asarray(self.unstable, bool),
            cells=used.astype(np.int32), cell_movements=self.movements[used],
            cell_distances=self.distances[used], direction_reach=self.direction_reach.reshape(
                AZIMUTH_BINS, ELEVATION_BINS),
            direction_elite=self.direction_elite.reshape(AZIMUTH_BINS, ELEVATION_BINS))

    @classmethod
    def read(cls, path) -> 'Atlas':
        """Read an atlas file; AtlasError with the reason if it is not one."""
        try:
            with open_file(path, 'rb') as stream, np.load(stream, allow_pickle=False) as data:
                meta = json.loads(str(data['meta']))
                if meta.get('atlas') != ATLAS_FORMAT:
                    raise AtlasError(f'{path} is not an atlas of format {ATLAS_FORMAT}')
                grid = (meta['cell'], meta['extent'], meta['passes_per_cell'])
                if grid != (CELL, EXTENT, PASSES_PER_CELL):
                    raise AtlasError(f'{path} has another grid {grid}')
                atlas = cls(meta)
                atlas.meta = meta
                atlas.params = [tuple(row) for row in data['params'].tolist()]
                atlas.origin = data['origin'].tolist()
                atlas.reach = data['reach'].tolist()
                atlas.unstable = data['unstable'].tolist()
                cells = data['cells'].astype(np.int64)
                atlas.movements[cells] = data['cell_movements']
                atlas.distances[cells] = data['cell_distances']
                atlas.direction_reach = data['direction_reach'].reshape(-1).copy()
                atlas.direction_elite = data['direction_elite'].reshape(-1).copy()
        except (OSError, ValueError, KeyError, json.JSONDecodeError) as error:
            if isinstance(error, AtlasError):
                raise
            raise AtlasError(f'cannot read the atlas {path}: {error}') from None
        return atlas
