"""
What the optimiser node's action servers share: the one search slot, goal ends, log names.

Each action (optimise, campaign, strike) is a GoalServer with a `run(goal_handle, result)`
of its own module; the server takes the slot when it accepts a goal (refusing one while a
search runs), ends the goal as canceled, succeeded or aborted, and frees the slot.
"""
from pathlib import Path
import re

from rclpy.action import ActionServer, CancelResponse, GoalResponse

from .target_search import default_log_path

FILE_NAME = re.compile(r'[A-Za-z0-9][A-Za-z0-9._-]{0,127}')


class GoalServer:
    """An action server of `node` whose goals hold its search slot while they run."""

    def __init__(self, node, action_type, name: str, run):
        """Serve `name`; `run(goal_handle, result)` fills the result of an accepted goal."""
        self._node, self._type, self._name, self._run = node, action_type, name, run
        self._server = ActionServer(node, action_type, name, self._execute,
                                    goal_callback=self._on_goal,
                                    cancel_callback=lambda _: CancelResponse.ACCEPT,
                                    callback_group=node.callback_group)

    def _on_goal(self, goal) -> GoalResponse:
        slot = self._node.slot
        if not slot.take(f'a {self._name} goal'):
            self._node.get_logger().warning(f'goal refused: {slot.busy_reason()}')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _execute(self, goal_handle):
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
    """One search at a time: who holds the slot, for the refusals' reason."""

    def __init__(self):
        """Return a free slot."""
        import threading
        self._lock = threading.Lock()
        self.holder = None

    def take(self, who: str) -> bool:
        """Take the slot for `who`; False if it is held."""
        with self._lock:
            if self.holder is not None:
                return False
            self.holder = who
            return True

    def free(self) -> None:
        """Free the slot."""
        with self._lock:
            self.holder = None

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
        check_name(request.log_name, '.jsonl', 'log name')
    if request.resume and not request.log_name:
        raise ValueError('resume needs the log_name of the run to continue')
    if request.log_name:
        return Path(output_dir) / request.log_name
    return default_log_path(default_name, output_dir)


def check_name(name: str, suffix: str, what: str) -> None:
    """Raise ValueError unless `name` is a plain file name ending in `suffix` (no path)."""
    if not (name.endswith(suffix) and FILE_NAME.fullmatch(name[:-len(suffix)] or '-')):
        raise ValueError(f'{what} {name!r}: use letters, digits, ".", "_" and "-" only, '
                         f'ending in {suffix} (a name, not a path)')


def cancelled(node, goal_handle):
    """Return a should_stop for a goal: its cancel was asked, or the node shuts down."""
    return lambda: goal_handle.is_cancel_requested or node.shutting_down.is_set()
