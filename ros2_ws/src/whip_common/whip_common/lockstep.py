"""
The lockstep transport: its QoS, direct subscriptions, stamps, and waiting on the graph.

Lockstep loops (a plant waiting for the torque that answers its state, a controller waiting
for the next state) cannot afford an executor's per-message overhead; DirectSubscription is
the pattern of rclpy's own wait_for_message, kept alive for many messages.
"""
import os
import time

from builtin_interfaces.msg import Time
from rclpy.callback_groups import CallbackGroup
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerGuardCondition

from .rclpy_internals import WaitSet

# Joint states and torque commands: reliable, a short queue (one message is in flight).
LOCKSTEP_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def to_stamp(nanoseconds: int) -> Time:
    """Integer nanoseconds as a builtin_interfaces/Time."""
    sec, nanosec = divmod(nanoseconds, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def set_stamp(stamp, nanoseconds: int) -> None:
    """Write integer nanoseconds into an existing Time (no allocation on the hot path)."""
    stamp.sec, stamp.nanosec = divmod(nanoseconds, 1_000_000_000)


def wait_until(condition, timeout_s: float, poll_s: float = 0.02) -> bool:
    """
    Poll `condition()` until it is true or `timeout_s` passes; whether it became true.

    For graph events that rclpy offers no wait for (a publisher or subscriber matched).
    """
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() >= deadline:
            return False
        time.sleep(poll_s)
    return True


class NeverExecuted(CallbackGroup):
    """Keeps a subscription out of the node's executor: only a direct take reads it."""

    def can_execute(self, entity) -> bool:
        """Never: the executor must leave this entity alone."""
        return False

    def beginning_execution(self, entity) -> bool:
        """Never begins: see can_execute."""
        return False

    def ending_execution(self, entity) -> None:
        """Nothing to end."""


class DirectSubscriptions:
    """
    Subscriptions of one node read by take, never by callbacks, through one wait set.

    The one take loop of the project: the lockstep plant and controller, the recorder and
    the live view read their topics this way. `raw` takes the CDR bytes untouched.
    """

    def __init__(self, node, topics, qos=LOCKSTEP_QOS, raw: bool = False):
        """Subscribe `node` to `topics`, [(topic, message type)], outside its executor."""
        self._group, self._qos, self._raw, self._node = NeverExecuted(), qos, raw, node
        self.subscriptions = [self._subscribe(topic, msg_type) for topic, msg_type in topics]
        self.topics = [topic for topic, _ in topics]
        self._interrupt = SignalHandlerGuardCondition(context=node.context)
        self._wait_set = WaitSet(len(self.subscriptions), 1, 0, 0, 0, 0, node.context.handle)
        self._every = tuple(range(len(self.subscriptions)))
        self._index_handles()
        self.last_take_s = 0.0

    def _subscribe(self, topic, msg_type):
        return self._node.create_subscription(msg_type, topic, lambda _: None, self._qos,
                                              callback_group=self._group, raw=self._raw)

    def _index_handles(self) -> None:
        self._handles = [sub.handle for sub in self.subscriptions]     # taken from each tick
        self._types = [sub.msg_type for sub in self.subscriptions]
        self._pointers = [handle.pointer for handle in self._handles]

    def renew(self, index: int = 0) -> None:
        """
        Subscribe to topic `index` again, dropping what its reader holds.

        The middleware's reader keeps a buffer per slot of its history as large as the
        largest message it has taken (rmw_fastrtps's PREALLOCATED_WITH_REALLOC history):
        after an oversized message from a peer, a new reader is the way to free them.
        """
        old = self.subscriptions[index]
        self._node.destroy_subscription(old)        # first: the topic's pool goes with it
        self.subscriptions[index] = self._subscribe(self.topics[index], old.msg_type)
        self._index_handles()

    def take_now(self, index: int = 0):
        """
        Return the next queued message of subscription `index`, or None.

        `last_take_s` is the wall time the last successful take cost (deserialising it).
        """
        t0 = time.perf_counter()
        taken = self._handles[index].take_message(self._types[index], self._raw)
        if taken is None:
            return None
        self.last_take_s = time.perf_counter() - t0
        return taken[0]

    def wait(self, timeout_s: float, among=None) -> list:
        """
        Wait up to `timeout_s` for a message; the indices of the ready subscriptions.

        `among`: the indices of the subscriptions to wait on (all by default).
        """
        among = self._every if among is None else among
        wait_set = self._wait_set
        wait_set.clear_entities()
        for index in among:
            wait_set.add_subscription(self.subscriptions[index].handle)
        wait_set.add_guard_condition(self._interrupt.handle)
        wait_set.wait(int(timeout_s * 1e9))
        ready = set(wait_set.get_ready_entities('subscription'))
        return [i for i in among if self._pointers[i] in ready]

    def take_any(self, timeout_s: float, poll_s: float = 0.0, among=None):
        """
        (index, message) of the next message of any subscription, or None after `timeout_s`.

        None also on an interrupt. `among` limits it to some subscriptions (their indices):
        the others' messages stay queued. For the first `poll_s` it polls instead of
        sleeping in the wait set: in a lockstep loop the answer is usually microseconds
        away, and waking a sleeping thread costs more than that.
        """
        among = self._every if among is None else among
        found = self._first_queued(among)
        if found is not None or timeout_s <= 0:
            return found
        if poll_s > 0.0:
            give_up = time.perf_counter() + min(poll_s, timeout_s)
            while time.perf_counter() < give_up:
                found = self._first_queued(among)
                if found is not None:
                    return found
                # Let the middleware's threads deliver it: with SCHED_FIFO on one CPU a
                # thread that never yields starves its equals.
                os.sched_yield()
        for index in self.wait(timeout_s, among):
            message = self.take_now(index)
            if message is not None:
                return index, message
        return None

    def _first_queued(self, among):
        for index in among:
            message = self.take_now(index)
            if message is not None:
                return index, message
        return None

    def take_all(self, handle) -> int:
        """Take every queued message, subscription by subscription: handle(index, message)."""
        taken = 0
        for index in self._every:
            while True:
                message = self.take_now(index)
                if message is None:
                    break
                handle(index, message)
                taken += 1
        return taken

    def destroy(self) -> None:
        """Destroy the subscriptions and the guard condition."""
        for sub in self.subscriptions:
            self._node.destroy_subscription(sub)
        self._interrupt.destroy()


class DirectSubscription(DirectSubscriptions):
    """One topic read directly: `take` gives its next message."""

    def __init__(self, node, msg_type, topic: str, qos=LOCKSTEP_QOS):
        """Subscribe `node` to `topic`; messages are read by take, never by callbacks."""
        super().__init__(node, [(topic, msg_type)], qos)

    @property
    def subscription(self):
        """Return the rclpy Subscription (for graph queries such as its publisher count)."""
        return self.subscriptions[0]

    def take(self, timeout_s: float, poll_s: float = 0.0):
        """Return the next message, waiting up to `timeout_s`; None on timeout or interrupt."""
        found = self.take_any(timeout_s, poll_s)
        return None if found is None else found[1]
