"""Episode timing shared by every runner: steps, control ticks, integer-nanosecond stamps.

Times are derived from integer nanoseconds, exactly as a stamped message carries them,
so that in-process and distributed runs feed the controller the same floats.
"""
EPISODE_DURATION = 2.1       # s: simulate while t <= 2.1 (21,001 steps at 0.1 ms)
EVALUATE_EVERY = 200         # physics steps between checks for a hit or an instability


def step_count(duration: float, timestep: float) -> int:
    """Steps taken by `while t <= duration`, t = 0, dt, 2 dt, ..."""
    return int(duration / timestep + 1e-7) + 1


def period_steps(control_period: float, timestep: float) -> int:
    """Physics steps per control period; the period must be a whole number of steps."""
    steps = round(control_period / timestep)
    if steps < 1 or abs(steps * timestep - control_period) > 1e-12:
        raise ValueError(f'control period {control_period} s is not a multiple of the '
                         f'physics step {timestep} s')
    return steps


def seconds(stamp_ns: int) -> float:
    return stamp_ns / 1e9


class TickSchedule:
    """The control ticks of one episode: tick i starts at step i * hold and holds its
    torque for `hold` physics steps (the last tick for what remains)."""

    def __init__(self, steps: int, hold: int, timestep_ns: int):
        self.steps, self.hold, self.timestep_ns = steps, hold, timestep_ns
        self.count = (steps + hold - 1) // hold
        self.check_every = max(1, EVALUATE_EVERY // hold)

    def stamp_ns(self, tick: int) -> int:
        return tick * self.hold * self.timestep_ns

    def time(self, tick: int) -> float:
        return seconds(self.stamp_ns(tick))

    def hold_steps(self, tick: int) -> int:
        return min(self.hold, self.steps - tick * self.hold)

    def check_due(self, tick: int) -> bool:
        """Whether to look for a hit after this tick (every ~EVALUATE_EVERY steps)."""
        return tick % self.check_every == self.check_every - 1
