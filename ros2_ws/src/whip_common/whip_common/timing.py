"""
Episode timing shared by every runner: steps, control ticks, integer-nanosecond stamps.

Times are derived from integer nanoseconds, exactly as a stamped message carries them,
so that in-process and distributed runs feed the controller the same floats.
"""
from array import array
import math

import numpy as np

EVALUATE_EVERY = 200         # physics steps between checks for a hit or an instability


def step_count(duration: float, timestep: float) -> int:
    """Count the steps taken by `while t <= duration`, t = 0, dt, 2 dt, ..."""
    return int(duration / timestep + 1e-7) + 1


def period_steps(control_period: float, timestep: float) -> int:
    """Physics steps per control period; the period must be a whole number of steps."""
    if not (math.isfinite(control_period) and control_period > 0):
        raise ValueError(f'control period must be a positive number of seconds, '
                         f'got {control_period}')
    steps = round(control_period / timestep)
    if steps < 1 or abs(steps * timestep - control_period) > 1e-12:
        raise ValueError(f'control period {control_period} s is not a multiple of the '
                         f'physics step {timestep} s')
    return steps


def to_nanoseconds(stamp) -> int:
    """Return a stamp (builtin_interfaces/Time, or any with sec and nanosec) in integer ns."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def seconds(stamp_ns: int) -> float:
    """Nanoseconds to seconds, the one conversion every runner uses."""
    return stamp_ns / 1e9


class TickSchedule:
    """
    The control ticks of one episode.

    Tick i starts at step i * hold and holds its torque for `hold` physics steps (the last
    tick for what remains).
    """

    def __init__(self, steps: int, hold: int, timestep_ns: int, duration: float = None,
                 period: float = None):
        """
        Hold `steps` physics steps of `timestep_ns` each, `hold` steps per control tick.

        `duration` and `period` (s) are the episode length and control period asked for.
        """
        self.steps, self.hold, self.timestep_ns = steps, hold, timestep_ns
        self.count = (steps + hold - 1) // hold
        self.check_every = max(1, EVALUATE_EVERY // hold)
        self.duration = duration
        self.period = period if period is not None else hold * timestep_ns / 1e9

    @classmethod
    def for_episode(cls, duration: float, control_period: float, timestep: float):
        """
        Return the schedule of an episode of `duration` s.

        ValueError for a period that is not a whole number of physics steps.
        """
        return cls(step_count(duration, timestep), period_steps(control_period, timestep),
                   round(timestep * 1e9), duration, control_period)

    def stamp_ns(self, tick: int) -> int:
        """Return the simulation time of tick `tick` in integer nanoseconds."""
        return tick * self.hold * self.timestep_ns

    def time(self, tick: int) -> float:
        """Return the simulation time of tick `tick` in seconds, as a stamp gives it."""
        return seconds(self.stamp_ns(tick))

    def hold_steps(self, tick: int) -> int:
        """Physics steps tick `tick` holds its torque for."""
        return min(self.hold, self.steps - tick * self.hold)

    def end_stamp_ns(self, tick: int) -> int:
        """Return the simulation time at the end of tick `tick`'s physics steps (ns)."""
        return self.stamp_ns(tick) + self.hold_steps(tick) * self.timestep_ns

    def ticks_per(self, rate_hz: float) -> int:
        """Ticks between messages at `rate_hz` of simulation time; 0 for a rate of 0 (off)."""
        if rate_hz <= 0:
            return 0
        return max(1, round(1.0 / (rate_hz * self.period)))

    def view_due(self, tick: int, every: int, ticks_run: int = None) -> bool:
        """
        Whether a viewer shows the state at the end of tick `tick` (`every` from ticks_per).

        Every `every`-th tick from tick 0, and the episode's last (`ticks_run` ticks run):
        the rule of the plant's whip_state and of an in-process motion capture.
        """
        if not every:
            return False
        return tick % every == 0 or (ticks_run is not None and tick == ticks_run - 1)

    def last_view_due(self, last: int, every: int) -> bool:
        """Whether the episode's last tick needs a view of its own (view_due did not show it)."""
        return bool(every) and last % every != 0

    def clock_due(self, tick: int, every: int) -> bool:
        """Whether /clock (every `every` ticks) goes out after tick `tick`, for the next one."""
        following = tick + 1
        return bool(every) and following % every == 0 and following < self.count


class Shutter:
    """
    When a camera takes a frame of a stream of states: the first at or after each k / rate.

    The one rule of the motion capture model (whip_mocap.capture) and of the plant's
    whip_state when it feeds one (its `camera_rate`): the states the plant sends are then
    exactly those the camera takes. `unseen` counts the frame instants after the first frame
    that passed with no state of their own (a stream sparser than the camera).
    """

    def __init__(self, rate: float):
        """Open at time 0, then every 1 / rate s of plant time."""
        self._period_ns, self._next_ns = 1e9 / rate, 0.0
        self.unseen, self._frames = 0, 0

    def takes(self, stamp_ns: int) -> bool:
        """Whether the state at `stamp_ns` (states come in time order) gives a frame."""
        if stamp_ns < self._next_ns:
            return False
        instants = 0
        while self._next_ns <= stamp_ns:
            self._next_ns += self._period_ns
            instants += 1
        if self._frames:
            self.unseen += instants - 1
        self._frames += 1
        return True


class StageTimes:
    """
    Wall time per stage of a loop (take, law, publish ...): means and 99th percentiles.

    Samples are kept as doubles and summarised by NumPy: a summary of a whole episode's
    answers (21,001 a stage at 0.1 ms) takes well under a millisecond of the GIL, which a
    lockstep answer loop in another thread of the process is waiting for.
    """

    def __init__(self, stages):
        """No samples yet for `stages`."""
        self.samples = {stage: array('d') for stage in stages}

    def record(self, stage: str, seconds: float) -> None:
        """One sample of a stage."""
        self.samples[stage].append(seconds)

    @property
    def count(self) -> int:
        """Count the samples of the first stage."""
        return len(next(iter(self.samples.values())))

    def summary(self) -> dict:
        """{'<stage>_mean_us': ..., '<stage>_p99_us': ...} over the samples so far."""
        summary = {}
        for stage, values in self.samples.items():
            mean = p99 = 0.0
            if values:
                # A slice is copied under the GIL: NumPy may release it while it reads a
                # buffer, and the answer loop's append would then find the array exported.
                samples = np.frombuffer(values[:])
                rank = math.ceil(0.99 * len(samples)) - 1
                mean, p99 = samples.mean(), np.partition(samples, rank)[rank]
            summary[f'{stage}_mean_us'], summary[f'{stage}_p99_us'] = (float(mean) * 1e6,
                                                                       float(p99) * 1e6)
        return summary

    def clear(self) -> None:
        """Forget the samples."""
        for values in self.samples.values():
            del values[:]
