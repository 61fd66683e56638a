"""
Building an atlas: space-filling movements, then a search that pushes sweeps to the edge.

Random movements of the primitive cover the inside of the reach but rarely go to its
edge, where a fully stretched whip passes (the far study targets lie there). So the build
has two phases, both blind to any target:
1. space filling: a scrambled Sobol sequence over the primitive's bounds (SPACE_FILLING
   of the movements);
2. a quality-diversity search at the edge (MAP-Elites; Mouret and Clune 2015): each
   direction bin from the shoulder keeps the movement whose scored nodes got farthest in
   it, and each batch mutates the elites of bins drawn at random (Iso+LineDD variation,
   Vassiliades and Mouret 2018): a child that reaches farther in any bin takes it over.
Every movement, from either phase, goes into the atlas's cells.

A batch's movements depend only on the atlas before it and on (seed, batch number), and
the batch's sweeps are merged in order: the atlas is the same whatever runs the batches
(this process, a local Ray, a cluster) and whether the build was interrupted. The atlas
file is rewritten every CHECKPOINT_S and at the end; `resume` goes on from the file.
"""
import math
from pathlib import Path
import time

import numpy as np
from whip_common.limits import check_seed
from whip_common.movement import Movement
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
from whip_sim.plant import WhipPlant

from .atlas import Atlas, AtlasError, summarise
from .simulator import Simulator

SPACE_FILLING = 0.25        # of the movements: the first phase
BATCH = 32                  # movements simulated per batch (and per checkpoint at most)
ISO_SIGMA = 0.03            # Iso+LineDD: isotropic step, in the box scaled to [0, 1]
LINE_SIGMA = 0.2            # and the step along the line to another elite
CHECKPOINT_S = 60.0
MAX_MOVEMENTS = 200_000

_simulators = {}


def sweep_summary(job):
    """Task: (control period, params) -> the SweepSummary of one movement on the model."""
    control_period, params = job
    if control_period not in _simulators:
        _simulators[control_period] = Simulator(control_period=control_period)
    sweep = _simulators[control_period].sweep(Movement.from_params(params))
    return summarise(sweep.positions, sweep.unstable)


def model_sha256(control_period) -> str:
    """Return the digest of the study's model at a control period (an atlas names it)."""
    plant = WhipPlant()
    return plant.provenance(2.1, control_period or plant.timestep)['model_sha256']


class AtlasBuild:
    """One atlas build: its file, size, seed and control period; `run` does the batches."""

    def __init__(self, out, movements: int, seed: int = 1, control_period: float = None,
                 resume: bool = False, batch: int = BATCH, checkpoint_s: float = CHECKPOINT_S):
        """Check everything before anything runs; ValueError or AtlasError if wrong."""
        self.out = Path(out)
        if not 1 <= movements <= MAX_MOVEMENTS:
            raise ValueError(f'movements must be in 1..{MAX_MOVEMENTS}, got {movements}')
        check_seed(seed)
        period = float(control_period or WhipPlant().timestep)
        settings = {'primitive': 'single', 'control_period': period,
                    'model_sha256': model_sha256(period), 'seed': seed,
                    'space_filling': max(1, math.ceil(SPACE_FILLING * movements)),
                    'batch': batch}
        if self.out.is_dir():
            raise ValueError(f'{self.out} is a directory, not an atlas file')
        if resume and self.out.exists():
            self.atlas = Atlas.read(self.out)
            changed = [k for k, v in settings.items() if self.atlas.meta.get(k) != v]
            if changed:
                raise AtlasError(f'{self.out} was built with other settings ({", ".join(changed)}'
                                 '): build a new atlas')
            if self.atlas.size > movements:
                raise AtlasError(f'{self.out} holds {self.atlas.size} movements, more than '
                                 f'{movements}')
        elif self.out.exists():
            raise ValueError(f'{self.out} exists: --resume goes on with it, or name another '
                             'file')
        else:
            self.atlas = Atlas(settings)
        self.atlas.meta['movements'] = movements
        self.movements, self.seed, self.control_period = movements, seed, period
        self.batch, self.checkpoint_s = batch, checkpoint_s
        self._sobol = None

    def run(self, map_jobs, on_batch=None) -> Atlas:
        """
        Simulate the batches still to do, checkpointing; return the atlas.

        `map_jobs(function, jobs)` -> [function(job)] in order: a Pool's `run`.
        """
        atlas, last_write = self.atlas, time.monotonic()
        while atlas.size < self.movements:
            started = time.perf_counter()
            batch = self.next_batch()
            summaries = map_jobs(sweep_summary, [(self.control_period, p) for p, _ in batch])
            for (params, origin), summary in zip(batch, summaries):
                atlas.add(params, origin, summary)
            meta = atlas.meta
            meta['batches'] += 1
            meta['episodes'] += len(batch)
            meta['wall_s'] += time.perf_counter() - started
            meta['complete'] = atlas.size >= self.movements
            if meta['complete'] or time.monotonic() - last_write >= self.checkpoint_s:
                atlas.write(self.out)
                last_write = time.monotonic()
            if on_batch:
                on_batch(atlas)
        if not atlas.meta['complete'] or not self.out.exists():
            atlas.meta['complete'] = True
            atlas.write(self.out)
        return atlas

    def next_batch(self) -> list:
        """Return the next batch's [(params, origin)]: space filling first, then the edge."""
        atlas = self.atlas
        count = min(self.batch, self.movements - atlas.size)
        filling = atlas.meta['space_filling']
        if atlas.size < filling:
            end = atlas.size + min(count, filling - atlas.size)
            units = self._sobol_points(filling)[atlas.size:end]
            return [(self._params(u), 0) for u in units]
        rng = np.random.default_rng([self.seed, atlas.meta['batches']])
        bins = atlas.occupied_bins()
        parents = atlas.elites(rng.choice(bins, size=count))
        partners = atlas.elites(rng.choice(bins, size=count))
        batch = []
        for parent, partner in zip(parents, partners):
            u, v = self._unit(atlas.params[parent]), self._unit(atlas.params[partner])
            child = u + ISO_SIGMA * rng.standard_normal(len(u)) + \
                LINE_SIGMA * rng.standard_normal() * (v - u)
            batch.append((self._params(np.clip(child, 0.0, 1.0)), 1))
        return batch

    def _sobol_points(self, count: int) -> np.ndarray:
        if self._sobol is None:
            from scipy.stats import qmc
            sobol = qmc.Sobol(len(LOWER_BOUNDS), scramble=True, seed=self.seed)
            self._sobol = sobol.random_base2(max(0, math.ceil(math.log2(count))))[:count]
        return self._sobol

    @staticmethod
    def _params(unit) -> tuple:
        low, high = np.asarray(LOWER_BOUNDS), np.asarray(UPPER_BOUNDS)
        return tuple(float(v) for v in low + np.asarray(unit) * (high - low))

    @staticmethod
    def _unit(params) -> np.ndarray:
        low, high = np.asarray(LOWER_BOUNDS), np.asarray(UPPER_BOUNDS)
        return (np.asarray(params) - low) / (high - low)
