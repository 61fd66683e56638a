"""
What the optimiser node's action servers share: the one search slot, goal ends, log names.

Each action (optimise, campaign, strike) is a GoalServer with a `run(goal_handle, result)`
of its own module; the server takes the slot when it accepts a goal (refusing one while a
search runs), ends the goal as canceled, succeeded or aborted, and frees the slot.
"""
from pathlib import Path

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from whip_common.output import check_name, refuse_link, shown
from whip_common.services import REQUEST_QOS
from whip_search.evaluation_log import log_exists
from whip_search.target_search import default_log_path

AFTER_CANCEL_WAIT_S = 60.0     # s a goal sent after a cancel waits for the slot


class GoalServer:
    """An action server of `node` whose goals hold its search slot while they run."""

    def __init__(self, node, action_type, name: str, run):
        """Serve `name`; `run(goal_handle, result)` fills the result of an accepted goal."""
        self._node, self._type, self._name, self._run = node, action_type, name, run
        self._server = ActionServer(node, action_type, name, self._execute,
                                    goal_callback=self._on_goal,
                                    cancel_callback=self._on_cancel,
                                    callback_group=node.callback_group,
                                    goal_service_qos_profile=REQUEST_QOS,
                                    result_service_qos_profile=REQUEST_QOS,
                                    cancel_service_qos_profile=REQUEST_QOS)

    def _on_goal(self, goal) -> GoalResponse:
        """Accept a goal if the slot is free, or held by a search being cancelled."""
        slot = self._node.slot
        if slot.take(f'a {self._name} goal') or slot.queue_after_cancel():
            return GoalResponse.ACCEPT
        self._node.get_logger().warning(f'goal refused: {slot.busy_reason()}')
        return GoalResponse.REJECT

    def _on_cancel(self, goal_handle) -> CancelResponse:
        self._node.slot.cancelling()
        return CancelResponse.ACCEPT

    def _execute(self, goal_handle):
        slot = self._node.slot
        if slot.holder is None or slot.queued:      # accepted after a cancel: wait for it
            if not slot.take_queued(f'a {self._name} goal', AFTER_CANCEL_WAIT_S):
                result = self._type.Result(success=False, message='request refused: '
                                           + slot.busy_reason())
                goal_handle.abort()
                return result
        try:
            result = self._type.Result()
            try:
                self._run(goal_handle, result)
            except Exception as error:          # answer the caller whatever went wrong
                self._node.get_logger().error(f'{self._name} stopped: {error}')
                result.success, result.message = False, f'{self._name} stopped: {error}'
            if self._node.shutting_down.is_set():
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
            self._node.slot.free()


class SearchSlot:
    """
    One search at a time: who holds the slot, for the refusals' reason.

    A goal that comes while the holder is being cancelled is accepted and waits for it
    (one such goal at a time): a cancel then a new goal is the usual way to change a search.
    """

    def __init__(self):
        """Return a free slot."""
        import threading
        self._lock = threading.Condition()
        self.holder, self.queued, self._cancelling = None, False, False

    def take(self, who: str) -> bool:
        """Take the slot for `who`; False if it is held."""
        with self._lock:
            if self.holder is not None or self.queued:
                return False
            self.holder, self._cancelling = who, False
            return True

    def cancelling(self) -> None:
        """Note that the holder was asked to stop."""
        with self._lock:
            self._cancelling = self.holder is not None

    def queue_after_cancel(self) -> bool:
        """Queue one goal behind a holder being cancelled; False if it cannot be."""
        with self._lock:
            if not self._cancelling or self.queued:
                return False
            self.queued = True
            return True

    def take_queued(self, who: str, timeout_s: float) -> bool:
        """Wait for the cancelled holder to free the slot, then take it; False on timeout."""
        with self._lock:
            self._lock.wait_for(lambda: self.holder is None, timeout_s)
            self.queued = False
            if self.holder is not None:
                return False
            self.holder, self._cancelling = who, False
            return True

    def free(self) -> None:
        """Free the slot."""
        with self._lock:
            self.holder, self._cancelling = None, False
            self._lock.notify_all()

    def busy_reason(self) -> str:
        """Return why a request is refused while the slot is held."""
        return (f'a search is already running ({self.holder}): cancel it or wait for it '
                '(one search at a time)')


def requested_log(request, output_dir, default_name) -> Path:
    """
    Return the log a request names inside `output_dir`, or a new one's path.

    ValueError for a name that is not a plain `.jsonl` file name, or a resume without one.
    """
    if request.log_name:
        check_name(request.log_name, 'log name', '.jsonl')
    if request.resume and not request.log_name:
        raise ValueError('resume needs the log_name of the run to continue')
    if not request.log_name:
        return default_log_path(default_name, output_dir)
    path = Path(output_dir) / request.log_name
    for kept in (path, path.with_name(path.name + '.gz'), path.with_name(path.name + '.rewrite')):
        refuse_link(kept, 'log')
    if request.resume and not log_exists(path):
        raise ValueError(f'no log {shown(request.log_name)} in the output directory to resume')
    return path


def requested_period(period: float) -> float:
    """Return a request's control period: 0 (the plant's) or a valid one; ValueError."""
    if period == 0.0:
        return period
    from whip_common.limits import check_control_period
    from whip_common.study import TIMESTEP
    from whip_common.timing import period_steps
    period_steps(check_control_period(period), TIMESTEP)
    return period


def cancelled(node, goal_handle):
    """Return a should_stop for a goal: its cancel was asked, or the node shuts down."""
    return lambda: goal_handle.is_cancel_requested or node.shutting_down.is_set()
