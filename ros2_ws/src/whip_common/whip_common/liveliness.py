"""
Peers seen alive or dead within a second, whatever the DDS participant lease.

Each node announces itself with a publisher on `<node>/alive` whose liveliness is
AUTOMATIC with a lease of LEASE_S: DDS asserts it for as long as the process runs, so a
killed node's writer lapses after at most LEASE_S (the participant's own lease, which
decides when the graph forgets it, is 20 s by default). A PeerWatch subscribes to the
peers' announcements and hears each lapse as a liveliness event: no message is ever sent.
"""
import threading
import time

from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import LivelinessPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Empty

from .services import resolve

# s: a killed node is seen dead after at most this (with headroom for a loaded machine,
# where a shorter lease made live nodes lapse: a lapse must not be a false alarm)
LEASE_S = 1.5
ALIVE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       liveliness=LivelinessPolicy.AUTOMATIC,
                       liveliness_lease_duration=Duration(seconds=LEASE_S))


def announce(node):
    """Return the publisher that tells peers `node` is alive (`~/alive`); keep it."""
    return node.create_publisher(Empty, '~/alive', ALIVE_QOS)


class PeerWatch:
    """
    Which of the named peers are alive, from their announcements' liveliness.

    `peers` are node names as the caller resolves them (relative to its namespace, or
    `namespace`); `on_change(name, alive)` is called from the executor on every change.
    """

    def __init__(self, node, peers, namespace: str = '', on_change=None):
        """Watch `peers` (node names) through `node`, which an executor spins."""
        self._node, self._on_change = node, on_change
        self._alive = {}
        self._deaths = {}          # name -> how many times it was seen to die
        self._changed = threading.Condition()
        self._subscriptions = []
        for name in peers:
            topic = f'{resolve(name, namespace) if namespace else name}/alive'
            events = SubscriptionEventCallbacks(
                liveliness=lambda info, name=name: self._liveliness(name, info))
            self._subscriptions.append(node.create_subscription(
                Empty, topic, lambda _: None, ALIVE_QOS, event_callbacks=events))

    def _liveliness(self, name, info) -> None:
        alive = info.alive_count > 0
        with self._changed:
            before = self._alive.get(name)
            self._alive[name] = alive
            if before and not alive:
                self._deaths[name] = self._deaths.get(name, 0) + 1
            self._changed.notify_all()
        if before is not None and before != alive and self._on_change is not None:
            self._on_change(name, alive)

    def alive(self, name):
        """Tell True or False as last heard, None if never heard of."""
        return self._alive.get(name)

    def dead(self) -> list:
        """Return the peers that were alive and are not any more."""
        return [name for name, alive in self._alive.items() if alive is False]

    def deaths(self) -> dict:
        """{name: how many times it was seen to die}, to compare before and after a call."""
        return dict(self._deaths)

    def died_since(self, deaths: dict) -> list:
        """Return the peers seen to die since `deaths` (an earlier `deaths()`)."""
        return [name for name, count in self._deaths.items() if count > deaths.get(name, 0)]

    def wait_alive(self, name, timeout_s: float) -> bool:
        """Wait until `name` is alive; whether it is."""
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while not self._alive.get(name):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._changed.wait(remaining)
            return True

    def destroy(self) -> None:
        """Stop watching."""
        for subscription in self._subscriptions:
            self._node.destroy_subscription(subscription)
