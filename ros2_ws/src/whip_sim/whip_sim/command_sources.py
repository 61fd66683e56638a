"""
Where the plant's torque of each tick comes from: lockstep or a driver's real-time loop.

Both are called once per control tick by the shared tick loop, `source(tick, q, dq)`, and
return the torque that acts for that tick. They talk to the controller through a
transport, so they run (and are tested) without ROS:

    transport.publish_state(stamp_ns, q, dq, effort)   # the joint state of a tick
    transport.take(timeout_s, poll_s) -> Command | None # the next torque command
    transport.idle(until)                               # viewing work, until a wall time
    transport.check_writers(tick)                       # EpisodeFailed: a foreign writer

Lockstep waits for the answer to each state, so a run is deterministic. The real-time
loop starts each tick at its wall time and never waits past a deadline: a command not
there by then is a miss, and the previous torque acts again, as a robot's driver does;
past `max_consecutive_misses` in a row the episode stops (Franka's communication reflex).
`delay_ticks` 1 applies the answer to tick k's state from tick k + 1, as drivers that
overlap the exchange with the next cycle do: the controller has a whole period.
"""
from array import array
import math
import os
import time
from typing import NamedTuple

from whip_common.episodes import EpisodeFailed, GUARD_TRIPPED, GuardTripped
from whip_common.inbox import Drops, effort_problem
from whip_common.study import N_JOINTS
from whip_common.system_key import command_tag

# s of wall time: a lockstep state (or a real-time episode's first) unanswered this long is
# sent again
RESEND_AFTER = 0.1


class Command(NamedTuple):
    """A torque command as the plant reads it (a tuple: one is built each tick)."""

    stamp_ns: int          # the stamp of the joint state it answers (None: the latest)
    movement_id: int       # None for a forward command, which carries none
    effort: list
    tag: int = 0           # its keyed digest (whip_common.system_key); a forward one has none


class _Answers:
    """
    The commands of one episode: each checked, kept by the stamp they answer.

    A command that cannot be this episode's answer is dropped and counted (`drops`), never
    raised: malformed, another movement's, not tagged with the system's key (`transport.key`:
    a peer's), or answering a state this plant has not sent (a foreign peer's, or a stale
    one). Every tick also checks that no writer other than
    the one controller publishes commands or joint states (`transport.check_writers`):
    a foreign writer fails the episode, named.
    """

    def __init__(self, transport, movement_id: int):
        """Answers to the states sent (`sending` each), checked against the movement id."""
        self._transport, self._movement_id = transport, movement_id
        self._key = transport.key
        self._sent = set()        # stamps of the states sent this episode
        self._early = {}          # answers to states after the one waited for
        self.heard = 0.0          # wall time of the last command received
        self.drops = Drops()

    def wait_for(self, stamp_ns: int, timeout_s: float, poll_s: float = 0.0,
                 clock=time.perf_counter):
        """Return the effort answering the state stamped `stamp_ns`, or None after `timeout_s`."""
        if stamp_ns in self._early:
            return self._early.pop(stamp_ns)
        give_up = clock() + timeout_s
        while True:
            remaining = give_up - clock()
            command = self._transport.take(max(remaining, 0.0), poll_s)
            if command is None:
                return None
            self.heard = clock()
            effort = self.check(command)
            if effort is not None:
                if command.stamp_ns in (stamp_ns, None):   # None: forward, the newest
                    return effort
                if command.stamp_ns > stamp_ns:
                    self._early[command.stamp_ns] = effort
            if remaining <= 0:
                return None

    def sending(self, stamp_ns: int) -> None:
        """Note a state about to be sent: answers to it may come."""
        self._sent.add(stamp_ns)

    def drop_queued(self) -> None:
        """
        Drop the answers queued before this episode's first state goes out.

        They are an earlier episode's, late (real time, or a failed episode, lets them be).
        """
        while self._transport.take(0.0) is not None:
            pass

    def check(self, command: Command):
        """Return the effort of a command this episode can use, or None (dropped, counted)."""
        if command.movement_id is not None and command.movement_id != self._movement_id:
            self.drops.drop(('another movement', f'movement id {command.movement_id}, not '
                             f"this episode's {self._movement_id}"))
            return None
        if command.movement_id is not None and command.tag != command_tag(
                self._key, command.stamp_ns, command.movement_id, command.effort):
            self.drops.drop(('not tagged with the key', 'its tag does not verify with the '
                             "system's key (a peer's command)"))
            return None
        if command.stamp_ns is not None and command.stamp_ns not in self._sent:
            self.drops.drop(('no state sent', f'it answers t = {command.stamp_ns / 1e9:.4f} s, '
                             'a joint state this plant has not sent'))
            return None
        problem = effort_problem(command.effort, N_JOINTS)
        if problem:
            self.drops.drop(problem)
            return None
        return command.effort

    def timeout_reason(self) -> str:
        """Return what the commands dropped say about an answer that never came ('' none)."""
        summary = self.drops.summary()
        return f' ({summary})' if summary else ''


class LockstepCommands:
    """
    Each tick publishes its state and waits for the command it needs, however long.

    Delay 0: tick k applies the answer to its own state; delay 1: the answer to tick
    k - 1's state (tick 0 its own), so the answer to tick k is computed while tick k's
    physics runs. A state unanswered for RESEND_AFTER is published again (one sent before
    the controller's subscription matched is lost).
    """

    def __init__(self, transport, schedule, movement_id: int, *, start_timeout: float,
                 command_timeout: float, poll_s: float = 0.0, delay_ticks: int = 0,
                 controller: str = 'the impedance controller'):
        """
        Give commands for the ticks of `schedule` (whip_common.timing.TickSchedule).

        `controller` names the command's sender in the reason an episode fails.
        """
        self._transport, self._schedule = transport, schedule
        self._answers = _Answers(transport, movement_id)
        self._start_timeout, self._command_timeout = start_timeout, command_timeout
        self._poll_s, self._delay, self._controller = poll_s, delay_ticks, controller
        self._effort = [0.0] * N_JOINTS
        self._sent = {}           # stamp -> (q, dq, effort) of the states still awaited
        self.stats = None         # lockstep keeps no deadline statistics

    @property
    def drops(self) -> Drops:
        """Return the commands this episode dropped, by kind."""
        return self._answers.drops

    def __call__(self, tick: int, q, dq):
        """Return the torque of tick `tick`, whose state is q, dq."""
        stamp_ns = self._schedule.stamp_ns(tick)
        if tick == 0:
            self._answers.drop_queued()
        self._transport.check_writers(tick)
        self._publish(stamp_ns, q, dq)
        wanted = stamp_ns if self._delay == 0 or tick == 0 else self._schedule.stamp_ns(tick - 1)
        if tick == 1 and self._delay:
            self._sent.pop(wanted, None)
            return self._effort                     # tick 0's answer, already taken
        self._effort = self._await(wanted, self._start_timeout if tick == 0
                                   else self._command_timeout)
        return self._effort

    def _publish(self, stamp_ns, q, dq):
        self._sent[stamp_ns] = (q, dq, self._effort)
        self._answers.sending(stamp_ns)
        self._transport.publish_state(stamp_ns, q, dq, self._effort)

    def _await(self, stamp_ns, timeout_s):
        deadline = time.monotonic() + timeout_s
        while True:
            wait = min(deadline - time.monotonic(), RESEND_AFTER)
            effort = self._answers.wait_for(stamp_ns, max(wait, 0.0), self._poll_s)
            if effort is not None:
                self._sent.pop(stamp_ns, None)
                return effort
            if time.monotonic() >= deadline:
                raise EpisodeFailed(
                    f'no torque command answered the joint state at t = {stamp_ns / 1e9:.4f} s '
                    f'within {timeout_s} s: is {self._controller} running and following a '
                    f'movement?{self._answers.timeout_reason()}')
            q, dq, effort = self._sent[stamp_ns]
            self._transport.publish_state(stamp_ns, q, dq, effort)      # sent again


class DeadlineStats:
    """What a real-time episode measured: misses and their runs, latencies, the wall clock."""

    def __init__(self, ticks: int = 0):
        """Nothing measured yet (room for `ticks` latencies)."""
        self.misses = 0
        self.run = 0                  # consecutive misses now
        self.longest_run = 0
        self.latencies = array('d')   # s, joint state published -> its command received
        self.real_time_factor = 0.0
        self.ticks = 0
        self.publish_s = 0.0          # wall time spent publishing states
        self.outside_s = 0.0          # wall time between ticks outside the source (physics)
        self.idle_work_s = 0.0        # wall time spent on viewing work in idle time

    def miss(self) -> int:
        """Count a miss; the length of the current run."""
        self.misses += 1
        self.run += 1
        self.longest_run = max(self.longest_run, self.run)
        return self.run

    def answered(self, latency_s: float) -> None:
        """Count an answer in time."""
        self.run = 0
        self.latencies.append(latency_s)

    def percentile_us(self, fraction: float) -> float:
        """Return the latency below which `fraction` of the commands came (us); 0 if none came."""
        if not self.latencies:
            return 0.0
        ordered = sorted(self.latencies)
        index = min(len(ordered) - 1, max(0, math.ceil(fraction * len(ordered)) - 1))
        return ordered[index] * 1e6


class RealtimeCommands:
    """
    A driver's loop: tick k starts at its wall time, start + k period / factor.

    Tick 0 is a lockstep handshake (the episode starts when the controller first answers;
    its state is sent again until then, as lockstep's are).
    Delay 0: tick k publishes its state and waits for the answer until tick k + 1 is due.
    Delay 1: tick k applies the answer to tick k - 1's state if it came before tick k was
    due, and publishes its state without waiting. A tick whose answer is late holds the
    previous torque (a miss), and the late answer is dropped (answers queued when a tick
    starts are taken before its state goes out, so none passes for a later state's); more than
    `max_consecutive_misses` in a row stop the episode; so does silence for
    `command_timeout`. Between ticks the plant takes answers as they come and does its
    viewing work in the time left (`transport.idle(until)`), then sleeps, and spins the last
    `spin_s` before the tick is due (a sleep overshoots by tens of microseconds). An answer
    is polled for `poll_s` before the plant sleeps on it (waking a sleeping process costs
    hundreds of microseconds on a VM).
    """

    def __init__(self, transport, schedule, movement_id: int, *, period_wall: float,
                 start_timeout: float, command_timeout: float, delay_ticks: int = 0,
                 max_consecutive_misses: int = 20, controller: str = 'the controller',
                 spin_s: float = 0.0, poll_s: float = 0.0, clock=time.perf_counter,
                 sleep=time.sleep, yield_cpu=os.sched_yield):
        """
        Real-time commands for `schedule`, a control period of `period_wall` s of wall time.

        `controller` names the command's sender in the reason an episode stops.
        """
        self._transport, self._schedule = transport, schedule
        self._answers = _Answers(transport, movement_id)
        self._period, self._delay = period_wall, delay_ticks
        self._start_timeout, self._command_timeout = start_timeout, command_timeout
        self._max_run, self._controller = max_consecutive_misses, controller
        self._spin, self._poll, self._clock, self._sleep = spin_s, poll_s, clock, sleep
        self._yield = yield_cpu              # while spinning: the middleware's threads run
        self._effort = [0.0] * N_JOINTS
        self.start = 0.0          # wall time of tick 0's answer: the episode's clock
        self._published = {}      # stamp -> wall time, states whose answer may still come
        self._arrived = {}        # stamp -> (effort, latency s), answers not yet applied
        self.stats = DeadlineStats(schedule.count)

    @property
    def drops(self) -> Drops:
        """Return the commands this episode dropped, by kind."""
        return self._answers.drops

    def __call__(self, tick: int, q, dq):
        """Return the torque of tick `tick`, whose state is q, dq."""
        stamp_ns = self._schedule.stamp_ns(tick)
        self._transport.check_writers(tick)
        if tick == 0:
            self._returned = self._handshake(stamp_ns, q, dq)
            return self._effort
        self.stats.outside_s += self._clock() - self._returned
        due = self.start + tick * self._period
        self._until(due)
        self.stats.ticks += 1
        self._take_queued()
        self._publish(stamp_ns, q, dq)
        if self._delay:
            wanted = self._schedule.stamp_ns(tick - 1)
        else:
            wanted = stamp_ns
            self._take_until(due + self._period, wanted)
        answer = self._arrived.pop(wanted, None)
        self._published.pop(wanted, None)          # a later answer to it is dropped
        if answer is None:
            self._missed()
        else:
            self._effort = answer[0]
            self.stats.answered(answer[1])
        self._returned = self._clock()
        return self._effort

    def _handshake(self, stamp_ns, q, dq):
        """
        Tick 0 in lockstep: its state sent every RESEND_AFTER until the answer comes.

        A state sent before the controller's subscription matched the plant's publisher is
        lost (seen under load: the episode failed at start_timeout, the controller idle).
        """
        self._answers.drop_queued()
        self._answers.sending(stamp_ns)
        give_up = self._clock() + self._start_timeout
        effort = None
        while effort is None and self._clock() < give_up:
            self._transport.publish_state(stamp_ns, q, dq, self._effort)
            wait = min(RESEND_AFTER, give_up - self._clock())
            effort = self._answers.wait_for(stamp_ns, max(wait, 0.0), clock=self._clock)
        if effort is None:
            raise EpisodeFailed(f'no torque command answered the first joint state within '
                                f'{self._start_timeout} s: is {self._controller} running and '
                                f'following a movement?{self._answers.timeout_reason()}')
        self._effort = effort
        self.start = self._answers.heard = self._clock()
        if self._delay:                           # tick 1 applies this answer
            self._arrived[stamp_ns] = (effort, 0.0)
            self._published[stamp_ns] = self.start
        return self.start

    def _publish(self, stamp_ns, q, dq):
        t0 = self._clock()
        self._answers.sending(stamp_ns)
        self._transport.publish_state(stamp_ns, q, dq, self._effort)
        self._published[stamp_ns] = t0
        self.stats.publish_s += self._clock() - t0

    def _take_until(self, deadline, wanted=None) -> None:
        """Take answers as they come until `deadline`, or until the answer to `wanted`."""
        while wanted not in self._arrived:
            remaining = deadline - self._clock()
            command = self._transport.take(max(remaining, 0.0), self._poll)
            if command is None:
                return
            self._file(command)
            if remaining <= 0:
                return

    def _take_queued(self) -> None:
        """
        Take every answer already queued, before the next state goes out.

        They answer states gone by: a late forward command (it has no stamp) taken after
        the next state would pass for that state's answer, and the loop would run a tick
        behind from then on.
        """
        while True:
            command = self._transport.take(0.0)
            if command is None:
                return
            self._file(command)

    def _file(self, command) -> None:
        """File an answer under the state it answers, with its latency (or drop it)."""
        now = self._answers.heard = self._clock()
        effort = self._answers.check(command)
        if effort is None:
            return
        # A forward command has no stamp: it answers the latest state.
        stamp = command.stamp_ns if command.stamp_ns is not None else \
            max(self._published, default=None)
        sent = self._published.get(stamp)
        if sent is not None:
            self._arrived[stamp] = (effort, now - sent)

    def _until(self, due) -> None:
        """
        Until tick `due`: answers as they come, viewing work in the time left, then wait.

        The last `spin_s` are spent polling for answers, not sleeping (a sleep overshoots).
        """
        if self._published:                       # delay 1: the answer to the last state
            self._take_until(due - self._spin, max(self._published))
        t0 = self._clock()
        self._transport.idle(due - self._spin)
        self.stats.idle_work_s += self._clock() - t0
        remaining = due - self._spin - self._clock()
        if remaining > 0:
            self._sleep(remaining)
        while True:
            # At least one yield a tick, even behind time: at SCHED_FIFO a loop that never
            # blocks starves the middleware's threads of its priority (its answers, its
            # liveliness), and once behind it would never catch up.
            self._yield()
            if self._clock() >= due:
                return
            if self._published:
                self._take_until(0.0, max(self._published))

    def _missed(self):
        run = self.stats.miss()
        if run > self._max_run:
            raise GuardTripped(f'{GUARD_TRIPPED}{run} consecutive torque commands from '
                               f'{self._controller} missed their deadline (more than '
                               f'max_consecutive_misses = {self._max_run}), as a robot does')
        if self._clock() - self._answers.heard > self._command_timeout:
            raise EpisodeFailed(f'no torque command for {self._command_timeout} s of wall '
                                f'time: is {self._controller} running?')
