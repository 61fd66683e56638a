"""Episodes run by the plant and controller nodes, called through their services.

The calling node must be spun by an executor in another thread (the optimiser node's
multi-threaded executor, or a background thread in the `whip` command): calls wait on an
event, not by spinning.
"""
import threading
import time

from rclpy.callback_groups import ReentrantCallbackGroup
from whip_msgs.srv import RunEpisode, SetMovement
from whip_sim.plant import Approach

from .episode import EpisodeResult

PLANT_SERVICE = '/whip_plant/run_episode'
CONTROLLER_SERVICE = '/impedance_controller/set_movement'
SET_MOVEMENT_TIMEOUT = 10.0   # s: a trivial call, re-sent every 2 s until answered


class EpisodeFailed(RuntimeError):
    pass


def call(client, request, timeout_s: float, resend_every: float = None):
    """Call a service and wait for the answer, at most `timeout_s` in all.

    An idempotent request may be sent again every `resend_every` s: a server that has just
    (re)started can lose a request sent before it matched the client, while the graph still
    shows its dead predecessor as ready.
    """
    if not client.wait_for_service(timeout_sec=min(timeout_s, 10.0)):
        raise EpisodeFailed(f'service {client.srv_name} is not available: is its node running?')
    done = threading.Event()
    start = time.monotonic()
    deadline = start + timeout_s
    while True:
        done.clear()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        resend_at = start + resend_every if resend_every else deadline
        while not done.wait(min(1.0, max(min(deadline, resend_at) - time.monotonic(), 0.0))):
            now = time.monotonic()
            if now >= deadline:
                problem = f'did not answer within {timeout_s} s'
            elif not client.service_is_ready():
                problem = 'went away before answering (its node stopped?)'
            elif now >= resend_at:
                break
            else:
                continue
            client.remove_pending_request(future)
            raise EpisodeFailed(f'service {client.srv_name} {problem}')
        if future.done():
            return future.result()
        client.remove_pending_request(future)
        start = time.monotonic()


class NodeEpisodes:
    """`run(movement, xyz)` like EpisodeRunner.run, over the distributed system."""

    def __init__(self, node, control_period: float = 0.0, duration: float = 0.0,
                 timeout_s: float = 300.0, namespace: str = ''):
        """`namespace`: of a plant and controller pair started in one (e.g. '/worker1')."""
        group = ReentrantCallbackGroup()
        self._plant = node.create_client(RunEpisode, namespace + PLANT_SERVICE,
                                         callback_group=group)
        self._controller = node.create_client(SetMovement, namespace + CONTROLLER_SERVICE,
                                              callback_group=group)
        self.control_period, self.duration, self.timeout_s = control_period, duration, timeout_s

    def run(self, movement, xyz) -> EpisodeResult:
        set_movement = SetMovement.Request()
        _fill_movement(set_movement.movement, movement)
        answer = call(self._controller, set_movement, SET_MOVEMENT_TIMEOUT, resend_every=2.0)
        if not answer.success:
            raise EpisodeFailed(f'controller refused the movement: {answer.message}')
        request = RunEpisode.Request(target=[float(v) for v in xyz], duration=self.duration,
                                     control_period=self.control_period)
        _fill_movement(request.movement, movement)
        answer = call(self._plant, request, self.timeout_s)
        if not answer.success:
            raise EpisodeFailed(f'plant episode failed: {answer.message}')
        r = answer.result
        approach = Approach(distance=r.closest_distance, hit=r.hit, node=r.closest_node,
                            time=r.closest_time, unstable=r.unstable, steps=r.steps)
        return EpisodeResult.from_approach(approach, r.wall_s)


def _fill_movement(message, movement) -> None:
    message.initial = list(movement.initial)
    message.final = list(movement.final)
    message.duration = movement.duration


class NodeEpisodePool:
    """Spread independent episodes over plant and controller pairs in `namespaces`.

    One thread per pair; `map(jobs)` returns results in job order, as a serial run would.
    """

    def __init__(self, node, namespaces, control_period: float = 0.0):
        self._workers = [NodeEpisodes(node, control_period=control_period, namespace=ns)
                         for ns in namespaces]

    def map(self, jobs):
        from concurrent.futures import ThreadPoolExecutor
        from whip_common.movement import Movement
        jobs = list(jobs)
        results = [None] * len(jobs)
        queue = list(enumerate(jobs))
        lock = threading.Lock()

        def work(episodes):
            while True:
                with lock:
                    if not queue:
                        return
                    index, (params, xyz) = queue.pop(0)
                results[index] = episodes.run(Movement.from_params(params), xyz)

        with ThreadPoolExecutor(len(self._workers)) as threads:
            for future in [threads.submit(work, w) for w in self._workers]:
                future.result()
        return results
