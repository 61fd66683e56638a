"""
The rclpy internals this project reaches, in one place, each with the reason.

Checked against rclpy 7.1.5 (ROS 2 Jazzy, the wheel requirements.txt pins); the tests
that use each (tests/test_nodes.py, test_hostile.py, test_bursts.py) fail when one moves.

- `WaitSet`: the C extension's wait set, to take a subscription's messages without an
  executor on the lockstep loop's hot path (whip_common.lockstep): an executor's wait and
  dispatch cost tens of microseconds a tick.
- `own_lifecycle_state(node)`: a LifecycleNode's own state; Jazzy's rclpy keeps the state
  machine private (`_state_machine`) and has no public getter.
- `refuse_unavailable_transitions(node)`: rclpy's change_state service passes any
  transition id to the state machine, which raises RCLError ("Transition is not
  registered") for one that the current state does not offer; the error leaves the
  executor and the node's process ends. The service's callback is wrapped to answer such a
  request with success False and log the reason, and the node goes on.
"""
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

WaitSet = _rclpy.WaitSet


def own_lifecycle_state(node) -> str:
    """Return the label of a LifecycleNode's current state ('active', 'inactive' ...)."""
    return node._state_machine.current_state[1]


def available_transitions(node) -> dict:
    """Return {transition id: label} of the transitions the node's current state offers."""
    return {entry[0]: entry[1] for entry in node._state_machine.available_transitions}


def refuse_unavailable_transitions(node) -> None:
    """Make the node's change_state answer an unavailable transition with success False."""
    service = node._service_change_state
    handle = service.callback

    def change_state(request, response):
        offered = available_transitions(node)
        wanted = request.transition.id
        if request.transition.label:
            wanted = next((i for i, label in offered.items()
                           if label == request.transition.label), None)
        if wanted not in offered:
            asked = request.transition.label or request.transition.id
            node.get_logger().warning(
                f'transition {asked!r} refused: the {own_lifecycle_state(node)} state offers '
                f'{", ".join(offered.values()) or "none"}')
            response.success = False
            return response
        request.transition.id, request.transition.label = wanted, ''
        return handle(request, response)
    service.callback = change_state
