"""A subscription read directly through its own wait set, outside any executor.

Lockstep loops (a plant waiting for the torque that answers its state, a controller
waiting for the next state) cannot afford an executor's per-message overhead; this is the
pattern of rclpy's own wait_for_message, kept alive for many messages.
"""
import time

from rclpy.callback_groups import CallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerGuardCondition


class NeverExecuted(CallbackGroup):
    """Keeps the subscription out of the node's executor: only `take` reads it."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


class DirectSubscription:
    def __init__(self, node, msg_type, topic: str, qos):
        self._sub = node.create_subscription(msg_type, topic, lambda _: None, qos,
                                             callback_group=NeverExecuted())
        self._msg_type = msg_type
        self._interrupt = SignalHandlerGuardCondition(context=node.context)
        self._wait_set = _rclpy.WaitSet(1, 1, 0, 0, 0, 0, node.context.handle)
        self._sub_pointer = self._sub.handle.pointer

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

    def drain(self) -> int:
        """Discard everything queued (stale messages of an earlier episode)."""
        count = 0
        while self.take_now() is not None:
            count += 1
        return count
