"""
The rclpy internals this project reaches, in one place, each with the reason.

Checked against rclpy 7.1.5 (ROS 2 Jazzy, the wheel requirements.txt pins); the tests
that use each (tests/test_nodes.py, test_hostile.py, test_bursts.py) fail when one moves.

- `WaitSet`: the C extension's wait set, to take a subscription's messages without an
  executor on the lockstep loop's hot path (whip_common.lockstep): an executor's wait and
  dispatch cost tens of microseconds a tick.
- `own_lifecycle_state(node)`: a LifecycleNode's own state; Jazzy's rclpy keeps the state
  machine private (`_state_machine`) and has no public getter.
- `serve_lifecycle(node, qos)`: a LifecycleNode's five services with a queue of our own.
  rcl creates them with the services' default depth of 10, so a burst of 500 get_state
  calls had 21-40 answered and the rest waited for ever; the node is made without its
  communication interface (its transition_event publisher stays) and serves the same
  names with rclpy's own callbacks (private: `_LifecycleNodeMixin__on_*`).
- rclpy's change_state callback passes any transition id to the state machine, which
  raises RCLError ("Transition is not registered") for one that the current state does
  not offer; the error leaves the executor and the node's process ends. The callback is
  wrapped to answer such a request with success False and log the reason, and the node
  goes on.
"""
from lifecycle_msgs.srv import ChangeState, GetAvailableStates, GetAvailableTransitions, GetState
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

WaitSet = _rclpy.WaitSet
LIFECYCLE_SERVICES = {'change_state': ChangeState, 'get_state': GetState,
                      'get_available_states': GetAvailableStates,
                      'get_available_transitions': GetAvailableTransitions,
                      'get_transition_graph': GetAvailableTransitions}


def own_lifecycle_state(node) -> str:
    """Return the label of a LifecycleNode's current state ('active', 'inactive' ...)."""
    return node._state_machine.current_state[1]


def available_transitions(node) -> dict:
    """Return {transition id: label} of the transitions the node's current state offers."""
    return {entry[0]: entry[1] for entry in node._state_machine.available_transitions}


def serve_lifecycle(node, qos) -> dict:
    """
    Serve a LifecycleNode's services (`~/change_state` ...) with `qos`; {name: Service}.

    The node must be made with enable_communication_interface=False, or it serves each
    name twice.
    """
    services = {}
    for name, srv_type in LIFECYCLE_SERVICES.items():
        callback = getattr(node, f'_LifecycleNodeMixin__on_{name}')
        if name == 'change_state':
            callback = _refusing_unavailable(node, callback)
        services[name] = node.create_service(srv_type, f'~/{name}', callback, qos_profile=qos)
    return services


def _refusing_unavailable(node, handle):
    """Wrap a change_state callback: an unavailable transition gets success False."""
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
    return change_state
