"""
Peers seen alive or dead within two seconds, whatever the DDS participant lease.

Each node announces itself on `<node>/alive` with one message naming its incarnation
(process id and start time), kept for late subscribers (transient local), from a publisher
whose liveliness is AUTOMATIC with a lease of LEASE_S: DDS asserts it for as long as the
process runs, so a killed node's writer lapses after at most LEASE_S (the participant's own
lease, which decides when the graph forgets it, is 20 s by default). A PeerWatch hears the
lapses as liveliness events and the incarnations as messages. A death is either:

- a lapse that has lasted CONFIRM_S with no other peer lapsed: a node that is alive can
  lapse for a moment and come back (on a loaded machine; or while a peer dies holding the
  lock of a shared-memory port, when every sender to the watch's participant stalls for
  a second per try and live peers lapse together with the dead one: docs/faults.md); a
  killed one does not. While peers are lapsed together, the one that stays lapsed once
  the others are back is the dead one; a shared lapse counts once it has lasted
  SHARED_CONFIRM_S (the whole system killed);
- a new incarnation: a node respawned faster than the lease never lapses (its new writer
  comes before the old one lapses), but it announces another process.
"""
import os
import threading
import time

from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from .services import resolve

# s: a killed node's announcement lapses after at most this; a live node's can lapse for a
# moment on a loaded machine (0.5 s did), so a lapse counts only once it has lasted CONFIRM_S
LEASE_S = 1.0
CONFIRM_S = 1.0            # s a lapse must last to count as a death (0.4 was too short)
CONFIRMED_WITHIN = LEASE_S + CONFIRM_S     # s from a death to its confirmation, at most
# s a lapse shared with another peer's must last to count whatever the others do: a stall
# of the shared-memory transport after a kill kept live peers lapsed until 2.4 s after it
SHARED_CONFIRM_S = 3.0
CONFIRMED_IN_ANY_CASE = LEASE_S + SHARED_CONFIRM_S   # s from a death to its confirmation
ALIVE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL,
                       liveliness=LivelinessPolicy.AUTOMATIC,
                       liveliness_lease_duration=Duration(seconds=LEASE_S))


def announce(node):
    """Return the publisher that tells peers `node` is alive (`~/alive`); keep it."""
    publisher = node.create_publisher(String, '~/alive', ALIVE_QOS)
    publisher.publish(String(data=f'pid {os.getpid()} started {time.time_ns()}'))
    return publisher


class _Peer:
    """What is known of one peer."""

    def __init__(self):
        self.alive = None          # True / False as last heard; None: never heard of
        self.lapsed_at = None      # when its writer lapsed (while it stays lapsed)
        self.incarnation = None    # the process it last announced
        self.replaced_at = float('-inf')  # when an announcement named a new process
        self.counted = False       # this incarnation's death is counted
        self.deaths = 0            # confirmed deaths so far
        self.reported = (0, None)  # (deaths, alive) as changes() last said


class Lifelines:
    """
    Deaths and returns of named peers from their writers' liveliness and announcements.

    No ROS: PeerWatch feeds it; `now` is time.monotonic().

    Only the changes of an event are read, and only their signs: Fast DDS's counts drift
    while a dead process's writer lingers in the graph (its participant's lease, 20 s). A
    watch made then starts at zero with a live writer matched, later ones go below zero,
    and that writer's removal comes as an alive writer lost or as a lapsed one, either way.
    """

    def __init__(self, names):
        self._peers = {name: _Peer() for name in names}

    def writer_changed(self, name, alive_change, not_alive_change, writers, now) -> None:
        """
        Take one liveliness event; `writers`: the peer's publishers in the graph.

        Only a writer that left (no change up) reads `writers`: PeerWatch asks the graph
        for it then only, as a query on every event would put the graph's lock before each
        lapse.
        """
        peer = self._peers[name]
        # Just after a respawn's announcement a lapse is the old process's; after a first
        # sighting it is the node's own (a watch may first hear a node just before it dies).
        respawned = now - peer.replaced_at < LEASE_S
        if not_alive_change > 0:                   # a writer lapsed
            if peer.alive and not respawned:
                peer.alive, peer.lapsed_at = False, now
        elif alive_change > 0:                     # a writer is alive: a new one, or back
            if peer.lapsed_at is not None and not_alive_change == 0:
                peer.deaths += 1                   # new while the lapsed one stays: respawned
                peer.counted = True                # (its announcement may come later)
            peer.alive, peer.lapsed_at = True, None
        elif peer.alive and writers == 0:          # the last writer left: the node stopped
            peer.alive, peer.lapsed_at = False, now
        # Otherwise a lapsed writer left the graph (its participant's lease ended).

    def announced(self, name, incarnation, now) -> None:
        """Take an announcement naming the peer's process."""
        peer = self._peers[name]
        if peer.incarnation not in (None, incarnation):
            peer.replaced_at = now
            if not peer.counted:
                peer.deaths += 1                   # respawned before it lapsed
        peer.incarnation = incarnation
        peer.counted, peer.alive, peer.lapsed_at = False, True, None

    def _confirm(self, now) -> None:
        """
        Count the lapses that have lasted long enough as deaths (once each).

        CONFIRM_S for a lapse of its own, SHARED_CONFIRM_S while other peers are lapsed.
        """
        lapsed = [peer for peer in self._peers.values() if peer.lapsed_at is not None]
        needed = CONFIRM_S if len(lapsed) == 1 else SHARED_CONFIRM_S
        for peer in lapsed:
            if now - peer.lapsed_at >= needed:
                peer.deaths += 1
                peer.counted, peer.lapsed_at = True, None

    def deaths(self, now) -> dict:
        """Return {name: confirmed deaths}, to compare before and after a call."""
        self._confirm(now)
        return {name: peer.deaths for name, peer in self._peers.items()}

    def alive(self, name) -> bool:
        """Whether `name` was heard and has not lapsed since."""
        return bool(self._peers[name].alive)

    def changes(self, now) -> list:
        """Return [(name, alive)]: each confirmed death, each return, since the last call."""
        self._confirm(now)
        found = []
        for name, peer in self._peers.items():
            if peer.alive is None:
                continue
            alive = peer.alive or peer.lapsed_at is not None
            deaths, was_alive = peer.reported
            found += [(name, False)] * (peer.deaths - deaths)
            if alive and (peer.deaths > deaths or was_alive is False):
                found.append((name, True))
            peer.reported = (peer.deaths, alive)
        return found


class PeerWatch:
    """
    Which of the named peers are alive, from their announcements (see the module's docstring).

    `peers` are node names as the caller resolves them (relative to its namespace, or
    `namespace`). `changes()` gives the deaths (confirmed) and returns since its last call.
    """

    def __init__(self, node, peers, namespace: str = ''):
        """Watch `peers` (node names) through `node`, which an executor spins."""
        self._node = node
        self._lock = threading.Condition()
        self._lifelines = Lifelines(peers)
        self._subscriptions = []
        for name in peers:
            topic = f'{resolve(name, namespace) if namespace else name}/alive'
            events = SubscriptionEventCallbacks(
                liveliness=lambda info, name=name, topic=topic: self._liveliness(
                    name, topic, info))
            self._subscriptions.append(node.create_subscription(
                String, topic, lambda message, name=name: self._announced(name, message),
                ALIVE_QOS, event_callbacks=events))

    def _liveliness(self, name, topic, info) -> None:
        left = info.alive_count_change <= 0 and info.not_alive_count_change <= 0
        writers = self._node.count_publishers(topic) if left else None
        with self._lock:
            self._lifelines.writer_changed(name, info.alive_count_change,
                                           info.not_alive_count_change, writers,
                                           time.monotonic())
            self._lock.notify_all()

    def _announced(self, name, message) -> None:
        with self._lock:
            self._lifelines.announced(name, message.data, time.monotonic())
            self._lock.notify_all()

    def deaths(self) -> dict:
        """Return {name: confirmed deaths}, to compare before and after a call."""
        with self._lock:
            return self._lifelines.deaths(time.monotonic())

    def died_since(self, deaths: dict) -> list:
        """Return the peers whose death was confirmed since `deaths` (an earlier deaths())."""
        now = self.deaths()
        return [name for name, count in now.items() if count > deaths.get(name, 0)]

    def changes(self) -> list:
        """Return [(name, alive)]: each confirmed death, each return, since the last call."""
        with self._lock:
            return self._lifelines.changes(time.monotonic())

    def wait_for_death(self, deaths: dict, timeout_s: float) -> list:
        """Return the peers whose death is confirmed since `deaths`, waiting up to timeout_s."""
        deadline = time.monotonic() + timeout_s
        while True:
            dead = self.died_since(deaths)
            if dead or time.monotonic() >= deadline:
                return dead
            time.sleep(0.05)

    def wait_alive(self, names, timeout_s: float) -> list:
        """Wait until every one of `names` is alive, timeout_s in all; return those not."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while True:
                missing = [name for name in names if not self._lifelines.alive(name)]
                remaining = deadline - time.monotonic()
                if not missing or remaining <= 0:
                    return missing
                self._lock.wait(remaining)

    def destroy(self) -> None:
        """Stop watching."""
        for subscription in self._subscriptions:
            self._node.destroy_subscription(subscription)
