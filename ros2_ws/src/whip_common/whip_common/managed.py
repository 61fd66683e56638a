"""The lifecycle both managed nodes share: serve while active, release on cleanup/shutdown."""
import threading
import time

from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from .node_main import SHUT_DOWN_STATUS
from .parameters import accept, check_declared, declare_all, refused_while_configured
from .rclpy_internals import own_lifecycle_state, serve_lifecycle
from .services import REQUEST_QOS

CONFIGURED = ('inactive', 'active')
SHUTDOWN_AFTER = 0.5          # s a shut-down node spins on, so that its answer is sent


class ServingNode(LifecycleNode):
    """
    A lifecycle node that serves only while active.

    Subclasses build what they need in on_configure and undo it in `_release`;
    `self._active` tells their callbacks whether to serve. The node declares its table of
    parameters (whip_common.parameters); a set of one that applies at configure is refused
    while the node is configured, and the rest go through the subclass's
    `check_parameters` (values given at start included).
    """

    def __init__(self, name: str, parameters, **node_options):
        """Declare `parameters` (a table of Specs); not configured, not serving."""
        super().__init__(name, enable_communication_interface=False, **node_options)
        self._active = False
        self.failure = None          # why a thread of the node failed, once one has
        self.ends_at = None          # when a shut-down node's process ends (node_main)
        # A burst answered each; a bad transition refused. {name: Service}
        self.lifecycle_services = serve_lifecycle(self, REQUEST_QOS)
        self._specs = parameters
        declare_all(self, parameters)
        self.add_on_set_parameters_callback(self._on_set)
        check_declared(self, self._on_set)

    def _on_set(self, parameters):
        configured = own_lifecycle_state(self) in CONFIGURED
        return refused_while_configured(self._specs, parameters, configured,
                                        self.get_name()) or self.check_parameters(parameters)

    def check_parameters(self, parameters):
        """Return a set's answer from the node's own checks (a subclass's; here, accept)."""
        return accept()

    def on_activate(self, state) -> TransitionCallbackReturn:
        """Start serving."""
        super().on_activate(state)
        self._active = True
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        """Stop serving (transitions wait for a callback that is running); ERROR on a failure."""
        super().on_deactivate(state)
        self._active = False
        return TransitionCallbackReturn.ERROR if self.failure else TransitionCallbackReturn.SUCCESS

    def on_error(self, state) -> TransitionCallbackReturn:
        """After a failure: release, and end (Finalized); the process then exits (main)."""
        self._active = False
        self._release()
        return TransitionCallbackReturn.FAILURE

    def fail(self, reason: str) -> None:
        """
        Go to ErrorProcessing after an unexpected error in a thread of the node.

        The reason is logged; deactivate answers ERROR, so the node goes through
        ErrorProcessing to Finalized and its process ends with status 1 (`exit_status`):
        its supervisor (whip up, launch) reports it by name, and a respawn starts it again.
        The transition runs in a thread of its own (it joins the failed thread).
        """
        if self.failure is not None:
            return
        self.failure = reason
        self._active = False
        self.get_logger().error(f'{reason}: the node goes to ErrorProcessing')
        threading.Thread(target=self._to_error, daemon=True).start()

    def _to_error(self) -> None:
        if own_lifecycle_state(self) == 'active':
            self.trigger_deactivate()
        else:
            self.on_error(None)
        self.context.try_shutdown()          # main's spin ends: the process exits 1

    def guarded(self, loop):
        """Return `loop` with a guard: an unexpected error in it is the node's `fail`."""
        def guarded_loop():
            try:
                loop()
            except Exception as error:          # a bug or a message no check caught
                if not self.context.ok():       # a Ctrl-C mid-answer: the stop, no failure
                    return
                self.fail(f'{threading.current_thread().name} stopped: '
                          f'{type(error).__name__}: {error}')
        return guarded_loop

    @property
    def exit_status(self) -> int:
        """Return the process's exit status: 1 after a failure, 3 after a shutdown, else 0."""
        if self.failure:
            return 1
        return SHUT_DOWN_STATUS if self.ends_at is not None else 0

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        """Release what configure built."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        """
        Release everything, from whatever state; then end the process.

        A finalized node serves nothing again: its process ends (status SHUT_DOWN_STATUS)
        once the transition is answered, so that its supervisor (whip up, launch) says so
        and a respawn starts it again.
        """
        self._active = False
        self._release()
        self.get_logger().warning('shut down by a lifecycle transition: the process ends')
        self.ends_at = time.monotonic() + SHUTDOWN_AFTER
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self) -> None:
        """Release first: a loop thread still waiting on a wait set aborts the process."""
        self._active = False
        self._release()
        super().destroy_node()

    def _release(self) -> None:
        """Undo on_configure (overridden by each node)."""
