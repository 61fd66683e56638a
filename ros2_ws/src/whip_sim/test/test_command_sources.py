"""
The plant's command sources without ROS: a fake controller on a virtual wall clock.

The fake answers each joint state after a latency chosen per tick (or never); a command's
effort carries the stamp it answers, so the torque each tick applied shows which answer
acted. Deadlines, misses, held torques, runs and the guard are checked exactly.
"""
import heapq

import pytest
from whip_common.episodes import EpisodeFailed
from whip_common.system_key import command_tag
from whip_common.timing import TickSchedule
from whip_sim.command_sources import Command, DeadlineStats, LockstepCommands, RealtimeCommands

MOVEMENT_ID = 7
PERIOD = 1e-3                                   # s of wall time per tick (factor 1)
SCHEDULE = TickSchedule(steps=200, hold=10, timestep_ns=100_000)     # 20 ticks of 1 ms


class VirtualClock:
    """Wall time that moves only when the code under test waits (or spins: 1 us a look)."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        self.now += 1e-6
        return self.now

    def sleep(self, seconds):
        self.now += max(seconds, 0.0)


class FakeController:
    """A transport: `latency(tick)` s after a state is published its answer arrives."""

    key = bytes(32)     # the system's key, as the plant's transport holds it

    def __init__(self, clock, latency, movement_id=MOVEMENT_ID):
        self.clock, self.latency, self.movement_id = clock, latency, movement_id
        self.queue, self.published = [], []

    def publish_state(self, stamp_ns, q, dq, effort):
        self.published.append((self.clock.now, stamp_ns))
        delay = self.latency(stamp_ns // SCHEDULE.stamp_ns(1))
        if delay is not None:
            heapq.heappush(self.queue, (self.clock.now + delay, stamp_ns))

    def take(self, timeout_s, poll_s=0.0):
        if self.queue and self.queue[0][0] <= self.clock.now + timeout_s:
            arrival, stamp_ns = heapq.heappop(self.queue)
            self.clock.now = max(self.clock.now, arrival)
            effort = [float(stamp_ns)] * 4
            tag = command_tag(self.key, stamp_ns, self.movement_id, effort)
            return Command(stamp_ns, self.movement_id, effort, tag)
        self.clock.now += timeout_s
        return None

    def idle(self, until):
        pass

    def check_writers(self, tick):
        pass


def run(source, ticks=SCHEDULE.count):
    """Return the torque of each tick, as the stamp (in ticks) of the answer that acted."""
    return [int(source(tick, [0.0] * 4, [0.0] * 4)[0]) // SCHEDULE.stamp_ns(1)
            for tick in range(ticks)]


class FakeForwardController(FakeController):
    """Answers as ros2_control's forward effort controller takes them: no stamp."""

    def take(self, timeout_s, poll_s=0.0):
        command = super().take(timeout_s, poll_s)
        return command and Command(None, None, command.effort)


def realtime(latency, delay=0, max_misses=20, transport_type=FakeController, **options):
    clock = VirtualClock()
    transport = transport_type(clock, latency)
    source = RealtimeCommands(transport, SCHEDULE, MOVEMENT_ID, period_wall=PERIOD,
                              start_timeout=1.0,
                              command_timeout=1.0, delay_ticks=delay,
                              max_consecutive_misses=max_misses, controller='/fake_controller',
                              spin_s=2e-4, clock=clock, sleep=clock.sleep, **options)
    return source, transport


def test_lockstep_applies_the_answer_to_each_state():
    clock = VirtualClock()
    source = LockstepCommands(FakeController(clock, lambda tick: 0.05), SCHEDULE, MOVEMENT_ID,
                              start_timeout=1.0, command_timeout=1.0)
    assert run(source) == list(range(SCHEDULE.count))


def test_lockstep_with_delay_one_applies_the_answer_to_the_state_before():
    clock = VirtualClock()
    source = LockstepCommands(FakeController(clock, lambda tick: 0.05), SCHEDULE, MOVEMENT_ID,
                              start_timeout=1.0, command_timeout=1.0, delay_ticks=1)
    assert run(source) == [0, 0, *range(1, SCHEDULE.count - 1)]


def test_lockstep_fails_an_episode_whose_answer_never_comes_or_is_another_movements():
    clock = VirtualClock()
    source = LockstepCommands(FakeController(clock, lambda tick: None if tick == 3 else 0.0),
                              SCHEDULE, MOVEMENT_ID, start_timeout=1.0, command_timeout=0.5)
    with pytest.raises(EpisodeFailed, match='t = 0.0030 s within 0.5 s'):
        run(source)
    other = LockstepCommands(FakeController(clock, lambda tick: 0.0, movement_id=8), SCHEDULE,
                             MOVEMENT_ID, start_timeout=1.0, command_timeout=0.5)
    with pytest.raises(EpisodeFailed, match='another movement'):
        run(other)


def test_real_time_ticks_start_on_the_wall_clock_and_answers_in_time_are_no_misses():
    source, transport = realtime(lambda tick: 0.4 * PERIOD)
    assert run(source) == list(range(SCHEDULE.count))
    starts = [t for t, _ in transport.published]
    assert all(abs(starts[k] - (source.start + k * PERIOD)) < 2e-5
               for k in range(1, SCHEDULE.count))
    stats = source.stats
    assert (stats.misses, stats.longest_run) == (0, 0)
    assert stats.percentile_us(0.5) == pytest.approx(400, abs=5)


class LateMatchingController(FakeController):
    """Loses the first `lost` states: its subscription had not matched the plant's yet."""

    lost = 3

    def publish_state(self, stamp_ns, q, dq, effort):
        if self.lost:
            self.lost -= 1
            self.published.append((self.clock.now, stamp_ns))
            return
        super().publish_state(stamp_ns, q, dq, effort)


def test_the_first_state_is_sent_again_until_a_controller_that_matched_late_answers_it():
    source, transport = realtime(lambda tick: 0.4 * PERIOD,
                                 transport_type=LateMatchingController)
    assert run(source) == list(range(SCHEDULE.count))
    assert [stamp for _, stamp in transport.published[:4]] == [0, 0, 0, 0]
    assert source.stats.misses == 0 and source.drops.total == 0


def test_a_plant_behind_the_wall_clock_still_yields_the_cpu_every_tick():
    """At SCHED_FIFO, a loop that never blocks starves the middleware's threads of its rank."""
    yields = []
    source, transport = realtime(lambda tick: 0.0 if tick == 0 else None,   # the handshake only
                                 max_misses=100, yield_cpu=lambda: yields.append(tick))
    clock = transport.clock
    for tick in range(SCHEDULE.count):
        before = len(yields)
        source(tick, [0.0] * 4, [0.0] * 4)
        clock.now += 3 * PERIOD                  # physics slower than the period: behind
        assert tick == 0 or len(yields) > before, f'tick {tick} never yielded'


def test_a_late_answer_is_a_miss_and_the_previous_torque_acts_again():
    late = {5, 9, 10, 11}
    source, _ = realtime(lambda tick: 1.5 * PERIOD if tick in late else 0.2 * PERIOD)
    applied = run(source)
    expected = []
    for tick in range(SCHEDULE.count):
        expected.append(expected[-1] if tick in late else tick)
    assert applied == expected
    assert (source.stats.misses, source.stats.longest_run) == (4, 3)


def test_a_late_forward_command_is_not_taken_for_the_next_state_s_answer():
    # Without a stamp, the late answer to tick 5 would act at tick 6, and every answer after
    # it a tick late (the loop a tick behind from then on).
    source, _ = realtime(lambda tick: 1.5 * PERIOD if tick == 5 else 0.2 * PERIOD,
                         transport_type=FakeForwardController)
    assert run(source) == [*range(5), 4, *range(6, SCHEDULE.count)]
    assert (source.stats.misses, source.stats.longest_run) == (1, 1)


def test_delay_one_gives_the_controller_a_whole_period():
    source, _ = realtime(lambda tick: 0.9 * PERIOD, delay=1)
    assert run(source) == [0, *range(0, SCHEDULE.count - 1)]
    assert source.stats.misses == 0
    slow, _ = realtime(lambda tick: 1.2 * PERIOD if tick == 4 else 0.5 * PERIOD, delay=1)
    applied = run(slow)
    assert applied[5] == applied[4] == 3 and applied[6] == 5
    assert slow.stats.misses == 1


def test_the_guard_stops_the_episode_after_too_many_misses_in_a_row():
    source, _ = realtime(lambda tick: 0.1 * PERIOD if tick < 3 else None, max_misses=5)
    with pytest.raises(EpisodeFailed, match=r'6 consecutive .* /fake_controller .* = 5'):
        run(source)
    assert source.stats.longest_run == 6


def test_an_earlier_episodes_late_answers_still_queued_do_not_fail_the_next():
    source, transport = realtime(lambda tick: 0.4 * PERIOD)
    stale = Command(SCHEDULE.stamp_ns(15), MOVEMENT_ID + 1, [0.0] * 4)
    transport.take = lambda timeout_s, poll_s=0.0, take=transport.take: \
        stale_first.pop() if stale_first else take(timeout_s, poll_s)
    stale_first = [stale, stale]
    assert run(source) == list(range(SCHEDULE.count))
    assert source.stats.misses == 0


def test_latency_percentiles_are_order_statistics():
    stats = DeadlineStats()
    for value in range(1, 1001):
        stats.answered(value * 1e-6)
    assert (stats.percentile_us(0.5), stats.percentile_us(0.99), stats.percentile_us(0.999),
            stats.percentile_us(1.0)) == pytest.approx((500, 990, 999, 1000))
    assert DeadlineStats().percentile_us(0.5) == 0.0
