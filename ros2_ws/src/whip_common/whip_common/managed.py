"""The lifecycle both managed nodes share: serve while active, release on cleanup/shutdown."""
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn


class ServingNode(LifecycleNode):
    """
    A lifecycle node that serves only while active.

    Subclasses build what they need in on_configure and undo it in `_release`;
    `self._active` tells their callbacks whether to serve.
    """

    def __init__(self, name: str, **node_options):
        """Not configured, not serving."""
        super().__init__(name, **node_options)
        self._active = False

    def on_activate(self, state) -> TransitionCallbackReturn:
        """Start serving."""
        self._active = True
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        """Stop serving (transitions wait for a callback that is running)."""
        self._active = False
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        """Release what configure built."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        """Release everything, from whatever state."""
        self._active = False
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self) -> None:
        """Release first: a loop thread still waiting on a wait set aborts the process."""
        self._active = False
        self._release()
        super().destroy_node()

    def _release(self) -> None:
        """Undo on_configure (overridden by each node)."""
