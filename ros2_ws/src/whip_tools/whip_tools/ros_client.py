"""The `whip` command's side of the ROS graph: a node spun in a background thread."""
import os
import threading
from contextlib import contextmanager

import rclpy
from rclpy.executors import SingleThreadedExecutor
from whip_msgs.msg import OptimiseProgress
from whip_common.lockstep import wait_until
from whip_msgs.srv import Optimise
from whip_optimizer.node_episodes import call
from whip_optimizer.search import Evaluation


@contextmanager
def ros_node(name: str = 'whip_cli'):
    """A node whose callbacks (service answers, progress) run in a background thread."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f'{name}_{os.getpid()}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        yield node
    finally:
        executor.shutdown()
        spinner.join(timeout=5.0)
        node.destroy_node()
        rclpy.shutdown(context=context)


def optimise(node, request: Optimise.Request, on_progress=None, timeout_s: float = 24 * 3600.0):
    """Call the optimiser's `optimise` service; `on_progress(Evaluation)` as it runs."""
    client = node.create_client(Optimise, 'optimise')
    progress = None
    if on_progress:
        progress = node.create_subscription(
            OptimiseProgress, 'optimise/progress', lambda m: on_progress(
                Evaluation(m.evaluation, list(m.params), m.l_star, m.hit, m.wall_s)), 100)
        # Match the optimiser's publisher first, or the first evaluations go unseen.
        wait_until(lambda: progress.get_publisher_count() > 0, 10.0)
    try:
        return call(client, request, timeout_s)
    finally:
        node.destroy_client(client)
        if progress is not None:
            node.destroy_subscription(progress)
