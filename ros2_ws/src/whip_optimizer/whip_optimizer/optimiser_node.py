"""whip_optimizer: the `optimise` service, DIRECT-L over episodes of the plant and controller.

Each evaluation sets the controller's movement, runs one plant episode, and scores L* from
the plant's report; progress goes out on `optimise/progress` and into a JSON-lines log.
The "inprocess" backend runs the same search without the other nodes, for comparison.
"""
import math
import time

import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from whip_msgs.msg import OptimiseProgress
from whip_msgs.srv import Optimise

from whip_common.movement import Movement

from whip_bag.bag import bag_path
from .node_episodes import EpisodeFailed, NodeEpisodes
from whip_bag.recorder import Recorder
from whip_common.output import runs_directory
from whip_common.parameters import declare

from .reproduce import default_log_path, run_search, search_in_process
from .targets import target_position
from .search import MAX_EVALUATIONS

BACKENDS = ('nodes', 'inprocess')
RECORD_MODES = ('best', 'all')
PLANT_AND_CONTROLLER_TOPICS = ('/joint_states', '/torque_command', '/whip_state', '/whip_markers')
MAX_BUDGET = 100_000


class OptimiserNode(Node):
    def __init__(self, **node_options):
        super().__init__('whip_optimizer', **node_options)
        self.episode_timeout = declare(self, 'episode_timeout', 300.0, 'wall time (s) one '
                                       'episode may take before the search fails')
        self.output_dir = declare(self, 'output_dir', str(runs_directory()), 'where '
                                  'evaluation logs and bags are written (requests name a bag '
                                  'inside it, never a path)')
        self._progress = self.create_publisher(OptimiseProgress, 'optimise/progress', 10)
        self.create_service(Optimise, 'optimise', self._optimise,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self._episode_clients = {}

    def _episodes(self, control_period: float) -> NodeEpisodes:
        if control_period not in self._episode_clients:
            self._episode_clients[control_period] = NodeEpisodes(
                self, control_period=control_period, timeout_s=self.episode_timeout)
        return self._episode_clients[control_period]

    def _optimise(self, request, response):
        try:
            target, budget, backend, period = _check(request)
            bag = self._bag_request(request, backend)
        except ValueError as error:
            response.success, response.message = False, f'request refused: {error}'
            return response
        log_path = default_log_path(target, self.output_dir)
        progress = _ProgressPublisher(self._progress, budget)
        self.get_logger().info(f'optimising target {target} ({backend}, budget {budget}), '
                               f'log {log_path}')
        try:
            if backend == 'inprocess':
                result = search_in_process(target, budget, log_path, progress,
                                           control_period=period or None)
            else:
                episodes = self._episodes(period)
                recorder = Recorder(self, bag) if request.record == 'all' else None
                if recorder:
                    recorder.wait_for_publishers(PLANT_AND_CONTROLLER_TOPICS)
                try:
                    result = run_search(episodes.run, target, budget, log_path, progress)
                finally:
                    if recorder:
                        recorder.stop()
                if request.record == 'best':
                    self._record_episode(bag, episodes, result.params, target)
                response.bag_path = str(bag or '')
        except EpisodeFailed as error:
            response.success, response.message = False, f'search stopped: {error}'
            response.log_path = str(log_path)
            return response
        except Exception as error:         # answer the caller whatever went wrong
            self.get_logger().error(f'search failed: {error!r}')
            response.success, response.message = False, f'search failed: {error!r}'
            response.log_path = str(log_path)
            return response
        response.success = True
        response.message = (f'{"hit" if result.hit else "miss"} after {result.evaluations} '
                            'evaluations')
        response.params, response.l_star, response.hit = result.params, result.l_star, result.hit
        response.evaluations, response.wall_s = result.evaluations, result.wall_s
        response.log_path = str(log_path)
        self.get_logger().info(response.message)
        return response


    def _bag_request(self, request, backend):
        """The bag to record into, or None; ValueError for a bad request."""
        if not request.record:
            return None
        if request.record not in RECORD_MODES:
            raise ValueError(f'record must be one of {", ".join(RECORD_MODES)} or empty')
        if backend != 'nodes':
            raise ValueError('recording needs the nodes backend (it records their topics)')
        return bag_path(self.output_dir, request.bag_name or None)

    def _record_episode(self, bag, episodes, params, target):
        """Run the best movement once more with the recorder on.

        Episodes are deterministic, so this is the best evaluation's episode again.
        """
        recorder = Recorder(self, bag)
        try:
            recorder.wait_for_publishers(PLANT_AND_CONTROLLER_TOPICS)
            episodes.run(Movement.from_params(params), target_position(target))
            time.sleep(0.2)                      # the last messages in flight
        finally:
            recorder.stop()


def _check(request):
    """(target, budget, backend, control period) of a request, or ValueError with a reason."""
    target = tuple(request.target_xyz) if request.target == 0 else int(request.target)
    target_position(target)                  # ValueError with the reason if it is not one
    budget = request.max_evaluations or MAX_EVALUATIONS
    if budget > MAX_BUDGET:
        raise ValueError(f'max_evaluations {budget} exceeds {MAX_BUDGET}')
    backend = request.backend or 'nodes'
    if backend not in BACKENDS:
        raise ValueError(f'unknown backend {backend!r}: use one of {", ".join(BACKENDS)}')
    period = request.control_period
    if not (math.isfinite(period) and period >= 0):
        raise ValueError(f'control_period must be positive (or 0 for the default), got {period}')
    return target, budget, backend, period


class _ProgressPublisher:
    def __init__(self, publisher, budget):
        self._publisher, self._budget = publisher, budget
        self._best = None

    def __call__(self, evaluation):
        if self._best is None or evaluation.l_star < self._best.l_star:
            self._best = evaluation
        self._publisher.publish(OptimiseProgress(
            evaluation=evaluation.number, max_evaluations=self._budget,
            params=evaluation.params, l_star=evaluation.l_star, hit=evaluation.hit,
            wall_s=evaluation.wall_s,
            best_l_star=self._best.l_star, best_params=self._best.params))


def main(args=None):
    rclpy.init(args=args)
    node = OptimiserNode()
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
