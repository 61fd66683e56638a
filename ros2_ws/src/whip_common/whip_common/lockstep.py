"""The lockstep transport: its QoS, direct subscriptions, stamps, and waiting on the graph.

Lockstep loops (a plant waiting for the torque that answers its state, a controller waiting
for the next state) cannot afford an executor's per-message overhead; DirectSubscription is
the pattern of rclpy's own wait_for_message, kept alive for many messages.
"""
import time

from builtin_interfaces.msg import Time
from rclpy.callback_groups import CallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerGuardCondition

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
    """Poll `condition()` until it is true or `timeout_s` passes; whether it became true.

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


class DirectSubscription:
    """A subscription read directly through its own wait set, outside any executor."""

    def __init__(self, node, msg_type, topic: str, qos=LOCKSTEP_QOS):
        """Subscribe `node` to `topic`; messages are read by take, never by callbacks."""
        self._sub = node.create_subscription(msg_type, topic, lambda _: None, qos,
                                             callback_group=NeverExecuted())
        self._msg_type = msg_type
        self._node = node
        self._interrupt = SignalHandlerGuardCondition(context=node.context)
        self._wait_set = _rclpy.WaitSet(1, 1, 0, 0, 0, 0, node.context.handle)
        self._sub_pointer = self._sub.handle.pointer

    @property
    def subscription(self):
        """The rclpy Subscription (for graph queries such as its publisher count)."""
        return self._sub

    def take_now(self):
        """The next queued message, or None."""
        taken = self._sub.handle.take_message(self._msg_type, False)
        return None if taken is None else taken[0]

    def take(self, timeout_s: float, poll_s: float = 0.0):
        """The next message, waiting up to `timeout_s`; None on timeout or interrupt.

        For the first `poll_s` it polls instead of sleeping in the wait set: in a lockstep
        loop the answer is usually microseconds away, and waking a sleeping thread costs
        more than that.
        """
        message = self.take_now()
        if message is not None:
            return message
        if poll_s > 0.0:
            give_up = time.perf_counter() + min(poll_s, timeout_s)
            while time.perf_counter() < give_up:
                message = self.take_now()
                if message is not None:
                    return message
        wait_set = self._wait_set
        wait_set.clear_entities()
        wait_set.add_subscription(self._sub.handle)
        wait_set.add_guard_condition(self._interrupt.handle)
        wait_set.wait(int(timeout_s * 1e9))
        if self._sub_pointer in wait_set.get_ready_entities('subscription'):
            return self.take_now()
        return None

    def destroy(self) -> None:
        """Destroy the subscription and its guard condition."""
        self._node.destroy_subscription(self._sub)
        self._interrupt.destroy()

    def drain(self) -> int:
        """Discard everything queued (stale messages of an earlier episode)."""
        count = 0
        while self.take_now() is not None:
            count += 1
        return count
