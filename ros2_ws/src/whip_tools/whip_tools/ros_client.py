"""The `whip` command's side of the ROS graph: a node spun in a background thread."""
from contextlib import contextmanager
import os
import threading
import time

from action_msgs.msg import GoalStatus
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from whip_common.liveliness import PeerWatch
from whip_common.lockstep import wait_until
from whip_common.services import ask_parameters, call, RESEND_EVERY, ServiceFailed
from whip_msgs.action import Optimise as OptimiseAction
from whip_msgs.msg import OptimiseProgress
from whip_msgs.srv import Optimise
from whip_search.search import Evaluation

OPTIMISER = 'whip_optimizer'
SYSTEM_NODES = ('whip_plant', 'impedance_controller', OPTIMISER)
# s a goal waits to hear the system's nodes first (a death before that goes unreported);
# bounded, as a plant and controller may live in another namespace (worker_namespaces)
PEERS_HEARD_WITHIN = 5.0
# s a result may still come after the optimiser's lapse is confirmed (a live node's
# announcement can lapse for over a second while a peer dies); a dead one sends none. A
# stall longer than the grace is not covered: once, the result came > 1.6 s late
RESULT_GRACE_S = 0.3
SAY_WAITING_AFTER = 2.0     # s of a wait before a command says what it waits for
# s a command waits for a service or action server to appear: a node just started in the
# background may still be importing (over 10 s on a loaded 2-core machine)
SERVER_WAIT = 30.0
DESTROY_WITHIN = 5.0        # s for the executor's thread to destroy an action client
GOAL_STATUS = {GoalStatus.STATUS_SUCCEEDED: 'succeeded', GoalStatus.STATUS_CANCELED: 'canceled',
               GoalStatus.STATUS_ABORTED: 'aborted'}


@contextmanager
def ros_node(name: str = 'whip_cli'):
    """Give a node whose callbacks (answers, feedback) run in a background thread."""
    context = rclpy.Context()
    # No rclpy signal handler: Ctrl-C stays a KeyboardInterrupt and the node stays up, so a
    # command can still cancel its goal on the server.
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(f'{name}_{os.getpid()}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    # The spin ends when `done` is: shut down from this thread while the spinner ran, the
    # executor's guard condition was destroyed under a callback ending (InvalidHandle).
    done = Future()
    spinner = threading.Thread(target=executor.spin_until_future_complete, args=(done,),
                               daemon=True)
    spinner.start()
    try:
        yield node
    finally:
        done.set_result(None)
        spinner.join(timeout=5.0)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


@contextmanager
def saying_what_it_waits_for(what: str, report):
    """`report('waiting for WHAT ...')` if the block lasts SAY_WAITING_AFTER s."""
    timer = threading.Timer(SAY_WAITING_AFTER, report, (f'waiting for {what} ...',))
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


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


class ActionGoal:
    """
    One goal of an action of the optimiser: feedback as it runs, cancel, the result.

    `run()` sends the goal and waits for the result; `cancel()` (from another thread, or
    after a KeyboardInterrupt in `run`) asks the server to stop and waits for its answer.
    The optimiser, plant and controller are watched: `report(line)` hears at once of a
    death (a respawning system goes on), and a dead optimiser ends `run` naming whoever
    died first.
    """

    def __init__(self, node, action_type, name: str, goal, on_feedback=None,
                 server_timeout_s: float = SERVER_WAIT, report=None):
        """Return a goal for the action server `name` of `node`'s namespace."""
        self._client = ActionClient(node, action_type, name)
        self._node, self._name = node, name
        self._goal, self._on_feedback = goal, on_feedback
        self._server_timeout_s = server_timeout_s
        self._handle = None
        self.status = None
        self._deaths = []
        self._report = report or (lambda line: None)
        self._watch = PeerWatch(node, SYSTEM_NODES)

    def _look_at_peers(self) -> None:
        """Report the deaths and returns of the system's nodes since the last look."""
        for name, alive in self._watch.changes():
            if not alive:
                self._deaths.append(name)
            self._report(f'{name} {"is back" if alive else "stopped (its liveliness lapsed)"}')

    def run(self, timeout_s: float = 24 * 3600.0):
        """Send the goal, wait for the result; ServiceFailed if refused or unreachable."""
        with saying_what_it_waits_for(f'the action {self._name} of {OPTIMISER} (`whip up` '
                                      'starts it)', self._report):
            served = self._client.wait_for_server(timeout_sec=self._server_timeout_s)
        if not served:
            raise ServiceFailed(f'action {self._name} is not available: {OPTIMISER} is not '
                                'running (start the system with `whip up`)')
        self._watch.wait_alive(SYSTEM_NODES, PEERS_HEARD_WITHIN)
        self._handle = self._send_goal()
        if not self._handle.accepted:
            raise ServiceFailed('the optimiser refused the goal: a search is already running '
                                '(one search at a time; see its log)')
        return self._wait_for_result(timeout_s)

    def _send_goal(self):
        """
        Send the goal once the optimiser is known to answer this node; its handle.

        A request sent before a restarted optimiser matched this client is lost, while the
        dead one still counts as matched until its participant lease ends; so its parameter
        service is asked first, again every RESEND_EVERY until it answers.
        """
        ask_parameters(self._node, OPTIMISER, self._server_timeout_s, RESEND_EVERY)
        answer = self._send(lambda: self._client.send_goal_async(
            self._goal, feedback_callback=self._feedback))
        if not answer.wait(self._server_timeout_s):
            raise ServiceFailed('the optimiser did not answer the goal')
        return answer.result()

    def _send(self, send) -> '_Answer':
        """
        Call `send()` (which sends a request, giving its future) in the executor's thread.

        Used for the goal and the result request (a cancel, sent once a goal runs, is
        answered long after it is filed).

        rclpy's ActionClient files a request's future only after sending it, with no lock:
        an answer the executor takes in between is dropped ("Ignoring unexpected goal
        response"), which lost one goal in six in a trial. Sent from the thread that takes
        the answers, none is lost.
        """
        answer = _Answer()
        self._node.executor.create_task(lambda: answer.follow(send()))
        return answer

    def cancel(self, timeout_s: float = 60.0):
        """Cancel the goal on the server and return its result (the best so far)."""
        if self._handle is None:
            raise ServiceFailed('no goal to cancel')
        done = threading.Event()
        self._handle.cancel_goal_async().add_done_callback(lambda _: done.set())
        done.wait(self._server_timeout_s)
        return self._wait_for_result(timeout_s)

    def _wait_for_result(self, timeout_s):
        answer = self._send(self._handle.get_result_async)
        deadline = time.monotonic() + timeout_s
        while not answer.wait(0.1):
            self._look_at_peers()
            if OPTIMISER in self._deaths and not answer.wait(RESULT_GRACE_S):
                # a respawned one knows no goal
                earlier = [name for name in self._deaths if name != OPTIMISER]
                first = f' after {earlier[0]}' if earlier else ''
                raise ServiceFailed(f'{OPTIMISER} stopped{first} before the search ended; its '
                                    'log keeps every evaluation so far: resume it with '
                                    '--log-name --resume')
            if time.monotonic() > deadline:
                raise ServiceFailed(f'no result within {timeout_s} s')
        self._look_at_peers()
        outcome = answer.result()
        self.status = GOAL_STATUS.get(outcome.status, str(outcome.status))
        return outcome.result

    def _feedback(self, message):
        if self._on_feedback is not None:
            self._on_feedback(message.feedback)

    def destroy(self) -> None:
        """Destroy the action client."""
        self._watch.destroy()
        destroy_action_client(self._node, self._client)


def destroy_action_client(node, client: ActionClient) -> None:
    """
    Destroy an action client of `node` in its executor's thread, or here if that is gone.

    rclpy's ActionClient.destroy frees the client before taking it off the node: an
    executor building its wait set in another thread meanwhile fails ("action client
    pointer is invalid", rclpy issue 1385) and its thread ends, and the node hears
    nothing more (a fuzzing test's every later call went unanswered).
    """
    executor = node.executor
    if executor is None:
        client.destroy()
        return
    done = threading.Event()
    executor.create_task(client.destroy).add_done_callback(lambda _: done.set())
    if not done.wait(DESTROY_WITHIN):
        client.destroy()                 # the executor no longer spins


class _Answer:
    """The answer to a request sent from the executor's thread, waited for in another."""

    def __init__(self):
        self._done = threading.Event()
        self._future = None

    def follow(self, future) -> None:
        self._future = future
        future.add_done_callback(lambda _: self._done.set())

    def wait(self, timeout_s: float) -> bool:
        """Whether the answer came within `timeout_s`."""
        return self._done.wait(timeout_s)

    def result(self):
        """Return the answer (after `wait` said it came)."""
        return self._future.result()


class OptimiseGoal(ActionGoal):
    """One goal of the `optimise` action; feedback as whip_search.search.Evaluation."""

    def __init__(self, node, goal: OptimiseAction.Goal, on_feedback=None,
                 server_timeout_s: float = SERVER_WAIT, report=None):
        """Return a goal for the action server `optimise` of `node`'s namespace."""
        def evaluation(f):
            on_feedback(Evaluation(f.evaluation, list(f.params), f.l_star, f.hit, f.elapsed_s))
        super().__init__(node, OptimiseAction, 'optimise', goal,
                         evaluation if on_feedback else None, server_timeout_s, report)
