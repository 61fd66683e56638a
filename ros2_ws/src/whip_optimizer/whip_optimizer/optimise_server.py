"""
The optimiser node's `optimise` action and service: one target's search, logged.

Both run the same search: the action with feedback per evaluation and cancel, the service
answering at its end (progress on `optimise/progress`). Over the nodes a CMA-ES
generation is spread over the `worker_namespaces` pairs; `record` keeps a bag.
"""
import time

from whip_bag.bag import bag_path
from whip_bag.recorder import Recorder
from whip_common.output import shown
from whip_common.services import REQUEST_QOS
from whip_common.study import TIMESTEP
from whip_common.targets import target_position
from whip_msgs.action import Optimise as OptimiseAction
from whip_msgs.msg import OptimiseProgress
from whip_msgs.srv import Optimise
from whip_search.pool import in_process_episodes
from whip_search.search import MAX_BUDGET, MAX_EVALUATIONS, OPTIMISERS
from whip_search.target_search import PooledEpisodes, SearchFinished, SearchSpec, TargetSearch

from .goal_server import (
    cancelled,
    GoalServer,
    requested_log,
    requested_period,
)
from .node_episodes import NodeEpisodePool

BACKENDS = ('nodes', 'inprocess')
RECORD_MODES = ('best', 'all')
PLANT_AND_CONTROLLER_TOPICS = ('/joint_states', '/torque_command', '/whip_state', '/whip_markers')


class OptimiseServer:
    """The `optimise` action and service of the optimiser node, and its progress topic."""

    def __init__(self, node):
        """Serve both on `node` (the optimiser node: its slot, settings and clients)."""
        self._node = node
        self._progress = node.create_publisher(OptimiseProgress, 'optimise/progress', 10)
        node.create_service(Optimise, 'optimise', self._service, qos_profile=REQUEST_QOS,
                            callback_group=node.callback_group)
        self._action = GoalServer(node, OptimiseAction, 'optimise', self._goal)

    def _goal(self, goal_handle, result) -> None:
        start = time.perf_counter()

        def feedback(evaluation, best, budget):
            goal_handle.publish_feedback(OptimiseAction.Feedback(
                evaluation=evaluation.number, max_evaluations=budget,
                params=evaluation.params, l_star=evaluation.l_star, hit=evaluation.hit,
                best_l_star=best.l_star, best_params=best.params,
                elapsed_s=time.perf_counter() - start))

        self.search(goal_handle.request, result, feedback, cancelled(self._node, goal_handle))

    def _service(self, request, response):
        slot = self._node.slot
        if not slot.take('an optimise service call'):
            response.success, response.message = False, f'request refused: {slot.busy_reason()}'
            return response
        try:
            self.search(request, response)
        finally:
            slot.free()
        return response

    def search(self, request, answer, feedback=None, should_stop=None) -> None:
        """Run the search `request` asks for; fill `answer` (service response or result)."""
        node, settings = self._node, self._node.settings()
        try:
            target, budget, backend, period, spec = _check(request)
            bag = _bag_request(request, backend, settings['output_dir'])
            log_path = requested_log(request, settings['output_dir'], target)
        except ValueError as error:
            answer.success, answer.message = False, f'request refused: {error}'
            return
        answer.log_path = str(log_path)
        progress = _Progress(self._progress, budget, feedback)
        node.get_logger().info(f'optimising target {target} ({backend}, {spec.optimiser}, '
                               f'{spec.primitive}, budget {budget}), log {log_path}')
        search = {'target': target, 'budget': budget, 'spec': spec, 'log_path': log_path,
                  'resume': request.resume}
        try:
            if backend == 'inprocess':
                with in_process_episodes(period or None) as episodes:
                    result = TargetSearch(episodes=episodes, **search).run(progress,
                                                                           should_stop)
            else:
                result = self._search_nodes(search, request.record, bag, period, settings,
                                            progress, should_stop)
                answer.bag_path = str(bag or '')
            answer.success = not result.stopped
            outcome = 'hit' if result.hit else 'miss'
            answer.message = (f'canceled after {result.evaluations} evaluations, best: '
                              f'{outcome}' if result.stopped else
                              f'{outcome} after {result.evaluations} evaluations')
        except SearchFinished as finished:
            result = finished.result
            answer.success, answer.message = True, str(finished)
        except Exception as error:         # answer the caller whatever went wrong
            node.get_logger().error(f'search stopped: {error}')
            answer.success, answer.message = False, f'search stopped: {error}'
            _logged_so_far(answer, log_path)
            return
        answer.params, answer.l_star, answer.hit = result.params, result.l_star, result.hit
        answer.evaluations, answer.wall_s = result.evaluations, result.wall_s
        node.get_logger().info(answer.message)

    def _search_nodes(self, search, record, bag, period, settings, progress, should_stop):
        """Return the search over the plant and controller pairs; the bag it asks for."""
        node = self._node
        episodes = node.pair_episodes(settings, period)
        namespaces = [n for n in settings['worker_namespaces'] if n] or ['']
        if OPTIMISERS[search['spec'].optimiser].batched and len(namespaces) > 1:
            pool = NodeEpisodePool(node, namespaces, episodes.control_period)
            pool.check_active()
            episodes = PooledEpisodes(episodes, pool.run_all)
        target_search = TargetSearch(episodes=episodes, **search)
        recorder = Recorder(node, bag, use_sim_time=True) if record == 'all' else None
        if recorder:
            recorder.wait_for_publishers(PLANT_AND_CONTROLLER_TOPICS)
        try:
            result = target_search.run(progress, should_stop)
        finally:
            if recorder:
                recorder.stop()
        if record == 'best' and result.evaluations:
            self._record_episode(bag, episodes, target_search.primitive.movement(result.params),
                                 target_search.xyz)
        return result

    def _record_episode(self, bag, episodes, movement, xyz):
        """
        Run the best movement once more with the recorder on.

        Episodes are deterministic, so this is the best evaluation's episode again. Log
        time is simulation time (/clock), so a replay runs at the strike's own pace. The
        bag is closed once it holds every joint state and command of the episode.
        """
        recorder = Recorder(self._node, bag, use_sim_time=True)
        try:
            recorder.wait_for_publishers(PLANT_AND_CONTROLLER_TOPICS)
            result = episodes.run(movement, xyz)
            ticks = -(-result.steps // round(episodes.control_period / TIMESTEP))
            recorder.wait_for_counts({'/joint_states': ticks, '/torque_command': ticks})
        finally:
            recorder.stop()


def _bag_request(request, backend, output_dir):
    """Return the bag to record into, or None; ValueError for a bad request."""
    if not request.record:
        return None
    if request.record not in RECORD_MODES:
        raise ValueError(f'record must be one of {", ".join(RECORD_MODES)} or empty')
    if backend != 'nodes':
        raise ValueError('recording needs the nodes backend (it records their topics)')
    return bag_path(output_dir, request.bag_name or None)


def _check(request):
    """(target, budget, backend, control period, SearchSpec) of a request, or ValueError."""
    target = tuple(request.target_xyz) if request.target == 0 else int(request.target)
    target_position(target)                  # ValueError with the reason if it is not one
    budget = request.max_evaluations or MAX_EVALUATIONS
    if budget > MAX_BUDGET:
        raise ValueError(f'max_evaluations {budget} exceeds {MAX_BUDGET}')
    backend = request.backend or 'nodes'
    if backend not in BACKENDS:
        raise ValueError(f'unknown backend {shown(backend)}: use one of {", ".join(BACKENDS)}')
    period = requested_period(request.control_period)
    default = SearchSpec()
    spec = SearchSpec(request.optimiser or default.optimiser, request.seed or default.seed,
                      request.primitive or default.primitive).check()
    return target, budget, backend, period, spec


class _Progress:
    """After each evaluation: the progress topic, and the action's feedback if any."""

    def __init__(self, publisher, budget, feedback=None):
        self._publisher, self._budget, self._feedback = publisher, budget, feedback
        self._best = None

    def __call__(self, evaluation):
        if self._best is None or evaluation.l_star < self._best.l_star:
            self._best = evaluation
        self._publisher.publish(OptimiseProgress(
            evaluation=evaluation.number, max_evaluations=self._budget,
            params=evaluation.params, l_star=evaluation.l_star, hit=evaluation.hit,
            wall_s=evaluation.wall_s,
            best_l_star=self._best.l_star, best_params=self._best.params))
        if self._feedback is not None:
            self._feedback(evaluation, self._best, self._budget)


def _logged_so_far(answer, log_path) -> None:
    """Fill a failed search's answer with the evaluations its log holds, and the best."""
    from whip_search.evaluation_log import log_exists, LogError, read_log
    try:
        records = read_log(log_path)[1] if log_exists(log_path) else []
    except LogError:
        return
    if records:
        best = min(records, key=lambda r: r['l_star'])
        answer.evaluations = len(records)
        answer.params, answer.l_star, answer.hit = best['params'], best['l_star'], best['hit']
