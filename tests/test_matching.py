"""
What tells a new reader that its writer sends to it: an answer from the writer's node.

A reader made now sees a known writer at once (`get_publisher_count`), but the writer sends
to it only once the writer's node has read the reader's announcement; under load that
comes later, and what the writer publishes meanwhile is lost to the reader. A node's
readers are announced in the order they are made, over one reliable stream, so the answer
of a service client made after the reader, from the writer's node, says the writer has
matched it: whip_common.services.heard_by_writers, which a strike calls before its first
throw and a recording before its run (a clean-clone run whose strike did not wait lost
frames of its first throw and fitted another whip).

Here a peer publishes on `pong` as it answers `ping`, through a client made before any
reader: every reader that heard_by_writers has waited for gets that message. (Without
the wait, beside four busy processes on two cores, 12 of 150 readers missed it.)
"""
import subprocess
import sys
import threading

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger
from whip_common.lockstep import wait_until
from whip_common.services import call, heard_by_writers
from whip_tools.ros_client import ros_node

READERS = 60
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
PEER = """
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

rclpy.init()
node = Node('ping_peer')
pong = node.create_publisher(String, 'pong', QoSProfile(depth=10,
                             reliability=ReliabilityPolicy.RELIABLE))


def ping(request, response):
    pong.publish(String(data='pong'))
    response.success = True
    return response


node.create_service(Trigger, 'ping', ping)
try:
    rclpy.spin(node)
except Exception:
    pass
"""


@pytest.fixture
def peer(isolated_ros_domain):
    """Run the ping peer in a process of its own, beside a busy CPU; end both after."""
    peer = subprocess.Popen([sys.executable, '-c', PEER], stderr=subprocess.DEVNULL)
    burner = subprocess.Popen([sys.executable, '-c', 'import os\nos.nice(19)\nwhile True: pass'])
    yield peer
    for process in (peer, burner):
        process.kill()
        process.wait(10)


@pytest.mark.timeout(120)
def test_a_reader_made_before_a_client_gets_what_the_writer_sends_as_it_answers(peer):
    with ros_node('whip_test_matching') as node:
        ping = node.create_client(Trigger, 'ping')
        lost = []
        for reader in range(READERS):
            heard = threading.Event()
            subscription = node.create_subscription(String, 'pong', lambda _: heard.set(), QOS)
            assert wait_until(lambda: subscription.get_publisher_count() == 1, 20.0), reader
            assert heard_by_writers(node, ['/pong']) == []
            assert call(ping, Trigger.Request(), 20.0).success
            if not heard.wait(5.0):
                lost.append(reader)
            node.destroy_subscription(subscription)
        assert not lost, f'readers that missed what was sent as the peer answered: {lost}'
