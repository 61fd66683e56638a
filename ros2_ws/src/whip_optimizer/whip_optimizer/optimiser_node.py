"""
whip_optimizer: searches over episodes of the plant and controller, as an action and a service.

DIRECT-L over the study's 9-parameter movement unless a request names another optimiser
(cma-es, crs2-lm, with a seed) or primitive. With `worker_namespaces` naming several plant
and controller pairs, each CMA-ES generation is spread over them (the results are a serial
search's); single episodes go to the first.

The action `optimise` (whip_msgs/action/Optimise) gives feedback per evaluation and can be
cancelled: the search stops before its next episode and returns the best so far. The
service `optimise` (whip_msgs/srv/Optimise) runs the same search and answers when it ends;
progress also goes out on `optimise/progress`. One search at a time: a goal or a call that
comes while one runs is refused at once (the service answers why). Every evaluation goes
into a JSON-lines log. The "inprocess" backend runs the same search without the other nodes.
"""
import math
from pathlib import Path
import re
import threading
import time

import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from whip_bag.bag import bag_path
from whip_bag.recorder import Recorder
from whip_common.episodes import EpisodeFailed
from whip_common.liveliness import announce
from whip_common.output import runs_directory
from whip_common.parameters import declare, values
from whip_common.study import TARGETS, TIMESTEP
from whip_common.targets import target_position
from whip_msgs.action import Campaign as CampaignAction
from whip_msgs.action import Optimise as OptimiseAction
from whip_msgs.msg import OptimiseProgress, TargetResult
from whip_msgs.srv import Optimise

from .campaign import Campaign
from .node_episodes import NodeEpisodePool, NodeEpisodes
from .search import MAX_BUDGET, MAX_EVALUATIONS
from .target_search import (
    default_log_path,
    PooledEpisodes,
    SearchFinished,
    SearchSpec,
    TargetSearch,
)
from .workers import in_process_episodes

BACKENDS = ('nodes', 'inprocess')
RECORD_MODES = ('best', 'all')
PLANT_AND_CONTROLLER_TOPICS = ('/joint_states', '/torque_command', '/whip_state', '/whip_markers')
LOG_NAME = re.compile(r'[A-Za-z0-9][A-Za-z0-9._-]{0,127}\.jsonl')


class OptimiserNode(Node):
    """The optimise action and service over one search slot."""

    def __init__(self, **node_options):
        """Declare the parameters, serve the action and the service."""
        super().__init__('whip_optimizer', **node_options)
        declare(self, 'episode_timeout', 300.0, 'wall time (s) one episode may take before '
                'the search fails; applies from the next search', value_range=(1.0, 3600.0))
        declare(self, 'output_dir', str(runs_directory()), 'where evaluation logs and bags '
                'are written (requests name a bag inside it, never a path); applies from the '
                'next search')
        declare(self, 'restart_timeout', 0.0, 'wall time (s) a search waits for a plant or '
                'controller that died during an episode to come back and active (a respawn), '
                'then runs the episode again; 0: the search ends at once; applies from the '
                'next search', value_range=(0.0, 600.0))
        declare(self, 'worker_namespaces', [''], 'namespaces of the plant and controller '
                'pairs of the nodes backend: episodes go to the first, a CMA-ES generation is '
                'spread over all ([""]: the pair beside this node); applies from the next '
                'search')
        self._progress = self.create_publisher(OptimiseProgress, 'optimise/progress', 10)
        group = ReentrantCallbackGroup()
        self.create_service(Optimise, 'optimise', self._optimise_service, callback_group=group)
        self._action = ActionServer(self, OptimiseAction, 'optimise', self._execute_goal,
                                    goal_callback=self._on_goal,
                                    cancel_callback=lambda _: CancelResponse.ACCEPT,
                                    callback_group=group)
        self._campaign = ActionServer(self, CampaignAction, 'campaign', self._execute_campaign,
                                      goal_callback=self._on_goal,
                                      cancel_callback=lambda _: CancelResponse.ACCEPT,
                                      callback_group=group)
        self._alive = announce(self)
        self._shutting_down = threading.Event()
        self._slot = threading.Lock()
        self._running = None                # what holds the slot, for refusals
        self._episode_clients = {}

    # -- one search at a time ------------------------------------------------------------
    def _take_slot(self, who: str) -> bool:
        with self._slot:
            if self._running is not None:
                return False
            self._running = who
            return True

    def _free_slot(self) -> None:
        with self._slot:
            self._running = None

    def _busy_reason(self) -> str:
        return (f'a search is already running ({self._running}): cancel it or wait for it '
                '(one search at a time)')

    # -- the action ------------------------------------------------------------------------
    def _on_goal(self, goal) -> GoalResponse:
        who = 'a campaign goal' if isinstance(goal, CampaignAction.Goal) else 'an optimise goal'
        if not self._take_slot(who):
            self.get_logger().warning(f'goal refused: {self._busy_reason()}')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _execute_goal(self, goal_handle):
        try:
            result = OptimiseAction.Result()
            start = time.perf_counter()

            def feedback(evaluation, best, budget):
                goal_handle.publish_feedback(OptimiseAction.Feedback(
                    evaluation=evaluation.number, max_evaluations=budget,
                    params=evaluation.params, l_star=evaluation.l_star, hit=evaluation.hit,
                    best_l_star=best.l_star, best_params=best.params,
                    elapsed_s=time.perf_counter() - start))

            self._search(goal_handle.request, result, feedback,
                         lambda: goal_handle.is_cancel_requested or self._shutting_down.is_set())
            if self._shutting_down.is_set():
                result.success = False
                result.message = f'whip_optimizer shut down: {result.message}'
            # The goal ends here, while the node is sure to exist (see stop_searches).
            if goal_handle.is_cancel_requested:
                goal_handle.canceled()
            elif result.success:
                goal_handle.succeed()
            else:
                goal_handle.abort()
            return result
        finally:
            self._free_slot()

    def _execute_campaign(self, goal_handle):
        """Return a campaign over the plant and controller pair, feedback per evaluation."""
        try:
            result = CampaignAction.Result()
            self._campaign_over_nodes(goal_handle, result)
            if self._shutting_down.is_set():
                result.success = False
                result.message = f'whip_optimizer shut down: {result.message}'
            if goal_handle.is_cancel_requested:
                goal_handle.canceled()
            elif result.success:
                goal_handle.succeed()
            else:
                goal_handle.abort()
            return result
        finally:
            self._free_slot()

    def _campaign_over_nodes(self, goal_handle, result) -> None:
        request, start = goal_handle.request, time.perf_counter()
        settings = values(self, ('episode_timeout', 'output_dir', 'worker_namespaces',
                                 'restart_timeout'))
        hits = set()

        def feedback(target, evaluation):
            if evaluation.hit:
                hits.add(target)
            goal_handle.publish_feedback(CampaignAction.Feedback(
                evaluation=evaluation.number, target=target, l_star=evaluation.l_star,
                hit=evaluation.hit, targets_hit=sorted(hits),
                elapsed_s=time.perf_counter() - start))

        try:
            log_name = request.log_name
            if log_name and not LOG_NAME.fullmatch(log_name):
                raise ValueError(f'log name {log_name!r}: use letters, digits, ".", "_" and '
                                 '"-" only, ending in .jsonl (a name, not a path)')
            if request.resume and not log_name:
                raise ValueError('resume needs the log_name of the campaign to continue')
            log_path = (Path(settings['output_dir']) / log_name if log_name
                        else default_log_path('campaign', settings['output_dir']))
            namespace = next((n for n in settings['worker_namespaces'] if n), '')
            episodes = self._episodes(namespace, settings['episode_timeout'])
            episodes.check_active()
            episodes.restart_timeout = settings['restart_timeout']
            episodes.control_period = request.control_period
            episodes.resolve_control_period()
            campaign = Campaign(targets=list(request.targets) or sorted(TARGETS),
                                episodes=episodes, seed=request.seed or 1,
                                budget=request.max_evaluations or None, log_path=log_path,
                                resume=request.resume)
        except (ValueError, EpisodeFailed) as error:
            result.success, result.message = False, f'request refused: {error}'
            return
        result.log_path = str(campaign.log_path)
        self.get_logger().info(f'campaign over targets {campaign.order}, seed {campaign.seed}, '
                               f'log {campaign.log_path}')
        try:
            outcome = campaign.run(feedback, lambda: goal_handle.is_cancel_requested
                                   or self._shutting_down.is_set())
        except Exception as error:          # answer the caller whatever went wrong
            self.get_logger().error(f'campaign stopped: {error}')
            result.success, result.message = False, f'campaign stopped: {error}'
            return
        result.evaluations, result.all_hit = outcome.evaluations, outcome.all_hit
        result.wall_s, result.replayed = outcome.wall_s, outcome.replayed
        result.per_target = [TargetResult(target=t, evaluations=o.evaluations, hit=o.hit,
                                          l_star=o.l_star, params=o.params)
                             for t, o in outcome.per_target.items()]
        result.success = not outcome.stopped
        hit = sum(o.hit for o in outcome.per_target.values())
        result.message = (f'{"canceled" if outcome.stopped else "done"} after '
                          f'{outcome.evaluations} evaluations: {hit}/{len(campaign.order)} hit')
        self.get_logger().info(result.message)

    def stop_searches(self, timeout_s: float = 3.0) -> None:
        """Stop a running search before its next episode (or pending call) and wait for it."""
        self._shutting_down.set()
        deadline = time.monotonic() + timeout_s
        while self._running is not None and time.monotonic() < deadline:
            time.sleep(0.01)

    def _stopping(self):
        """Why episode calls must end now (the node shuts down), or None."""
        return 'whip_optimizer is shutting down' if self._shutting_down.is_set() else None

    # -- the service -----------------------------------------------------------------------
    def _optimise_service(self, request, response):
        if not self._take_slot('an optimise service call'):
            response.success, response.message = False, f'request refused: {self._busy_reason()}'
            return response
        try:
            self._search(request, response)
        finally:
            self._free_slot()
        return response

    # -- the search both serve -------------------------------------------------------------
    def _search(self, request, answer, feedback=None, cancelled=None):
        """Run the search `request` asks for; fill `answer` (service response or result)."""
        settings = values(self, ('episode_timeout', 'output_dir', 'worker_namespaces',
                                 'restart_timeout'))
        try:
            target, budget, backend, period, spec = _check(request)
            bag = self._bag_request(request, backend, settings['output_dir'])
            _check_log_name(request)
        except ValueError as error:
            answer.success, answer.message = False, f'request refused: {error}'
            return
        log_path = (Path(settings['output_dir']) / request.log_name if request.log_name
                    else default_log_path(target, settings['output_dir']))
        answer.log_path = str(log_path)
        progress = _Progress(self._progress, budget, feedback)
        self.get_logger().info(f'optimising target {target} ({backend}, {spec.optimiser}, '
                               f'{spec.primitive}, budget {budget}), log {log_path}')
        search = {'target': target, 'budget': budget, 'spec': spec, 'log_path': log_path,
                  'resume': request.resume}
        try:
            if backend == 'inprocess':
                with in_process_episodes(period or None) as episodes:
                    result = TargetSearch(episodes=episodes, **search).run(progress, cancelled)
            else:
                result = self._search_nodes(search, request.record, bag, period, settings,
                                            progress, cancelled)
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
            self.get_logger().error(f'search stopped: {error}')
            answer.success, answer.message = False, f'search stopped: {error}'
            return
        answer.params, answer.l_star, answer.hit = result.params, result.l_star, result.hit
        answer.evaluations, answer.wall_s = result.evaluations, result.wall_s
        self.get_logger().info(answer.message)

    def _search_nodes(self, search, record, bag, period, settings, progress, cancelled):
        """Return the search over the plant and controller pairs; the bag it asks for."""
        namespaces = [n for n in settings['worker_namespaces'] if n] or ['']
        episodes = self._episodes(namespaces[0], settings['episode_timeout'])
        episodes.check_active()
        episodes.restart_timeout = settings['restart_timeout']
        episodes.control_period = period
        episodes.resolve_control_period()   # the plant's parameter, fixed for this search
        if search['spec'].optimiser == 'cma-es' and len(namespaces) > 1:
            pool = NodeEpisodePool(self, namespaces, episodes.control_period)
            pool.check_active()
            episodes = PooledEpisodes(episodes, pool)
        target_search = TargetSearch(episodes=episodes, **search)
        recorder = Recorder(self, bag, use_sim_time=True) if record == 'all' else None
        if recorder:
            recorder.wait_for_publishers(PLANT_AND_CONTROLLER_TOPICS)
        try:
            result = target_search.run(progress, cancelled)
        finally:
            if recorder:
                recorder.stop()
        if record == 'best' and result.evaluations:
            self._record_episode(bag, episodes, target_search.primitive.movement(result.params),
                                 target_search.xyz)
        return result

    def _episodes(self, namespace: str, timeout_s: float) -> NodeEpisodes:
        """Return the clients of the pair in `namespace` (kept: a new client must match first)."""
        key = (namespace, timeout_s)
        if key not in self._episode_clients:
            self._episode_clients[key] = NodeEpisodes(
                self, timeout_s=timeout_s, namespace=namespace, interrupted=self._stopping,
                report=lambda line: self.get_logger().warning(line))
        return self._episode_clients[key]

    def _bag_request(self, request, backend, output_dir):
        """Return the bag to record into, or None; ValueError for a bad request."""
        if not request.record:
            return None
        if request.record not in RECORD_MODES:
            raise ValueError(f'record must be one of {", ".join(RECORD_MODES)} or empty')
        if backend != 'nodes':
            raise ValueError('recording needs the nodes backend (it records their topics)')
        return bag_path(output_dir, request.bag_name or None)

    def _record_episode(self, bag, episodes, movement, xyz):
        """
        Run the best movement once more with the recorder on.

        Episodes are deterministic, so this is the best evaluation's episode again. Log
        time is simulation time (/clock), so a replay runs at the strike's own pace. The
        bag is closed once it holds every joint state and command of the episode.
        """
        recorder = Recorder(self, bag, use_sim_time=True)
        try:
            recorder.wait_for_publishers(PLANT_AND_CONTROLLER_TOPICS)
            result = episodes.run(movement, xyz)
            ticks = -(-result.steps // round(episodes.control_period / TIMESTEP))
            recorder.wait_for_counts({'/joint_states': ticks, '/torque_command': ticks})
        finally:
            recorder.stop()


def _check_log_name(request) -> None:
    if request.log_name and not LOG_NAME.fullmatch(request.log_name):
        raise ValueError(f'log name {request.log_name!r}: use letters, digits, ".", "_" and "-" '
                         'only, ending in .jsonl (a name, not a path)')
    if request.resume and not request.log_name:
        raise ValueError('resume needs the log_name of the search to continue')


def _check(request):
    """(target, budget, backend, control period, SearchSpec) of a request, or ValueError."""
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


def main(args=None):
    """
    Run the optimiser node until Ctrl-C or shutdown.

    Ctrl-C (SIGINT) stops a running search before the node goes (its goal aborted, its log
    complete), so nothing is done on a destroyed node.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = OptimiserNode()
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.stop_searches()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
