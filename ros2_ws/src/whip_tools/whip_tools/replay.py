"""Republish a bag's messages with their recorded timing (the raw CDR, untouched)."""
import time

from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from whip_bag.bag import bag_topics, read_messages
from whip_bag.recorder import message_class
from whip_common.lockstep import wait_until

REPLAY_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def _messages(bag, topics) -> list:
    """Return the bag's messages on `topics` (all if None); ValueError if there are none."""
    if topics:
        present = {topic for topic, _ in bag_topics(bag)}
        missing = sorted(set(topics) - present)
        if missing:
            raise ValueError(f'{bag} has no topic {", ".join(missing)}; its topics: '
                             f'{", ".join(sorted(present))}')
    messages = list(read_messages(bag, topics))
    if not messages:
        raise ValueError(f'{bag} has no messages on {topics or "any topic"}')
    return messages


def replay(node, bag, rate: float = 1.0, topics=None, loop: bool = False,
           wait_for_subscribers_s: float = 5.0, report=None) -> int:
    """
    Publish the bag's messages (of `topics`, default all) at `rate` x recorded speed.

    /clock is replayed from the bag like any topic. Returns the messages published.
    """
    if not rate > 0:
        raise ValueError('rate must be positive')
    messages = _messages(bag, topics)
    publishers = {}
    for topic, msgtype, _, _ in messages:
        if topic not in publishers:
            publishers[topic] = node.create_publisher(message_class(msgtype), topic, REPLAY_QOS)
    waited = time.monotonic()
    wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()),
               wait_for_subscribers_s)
    if report:
        lonely = [t for t, p in publishers.items() if not p.get_subscription_count()]
        report(f'waited {time.monotonic() - waited:.1f} s for subscribers'
               + (f'; none on {", ".join(lonely)}' if lonely else ''))
    published = 0
    while True:
        first = messages[0][2]
        start = time.perf_counter()
        for topic, _, stamp, data in messages:
            delay = start + (stamp - first) / 1e9 / rate - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            publishers[topic].publish(data)
            published += 1
        if report:
            report(f'replayed {len(messages)} messages of {len(publishers)} topics')
        if not loop:
            # Reliable delivery is asynchronous: let the subscribers acknowledge everything
            # before the caller shuts the node down.
            for publisher in publishers.values():
                publisher.wait_for_all_acked(Duration(seconds=5))
            return published
