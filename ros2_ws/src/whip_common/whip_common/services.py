"""
Service calls from a node spun in another thread, and lifecycle states and transitions.

The calling node must be spun by an executor in another thread (the optimiser node's
multi-threaded executor, or a background thread in the `whip` command): calls wait on an
event, not by spinning.
"""
import threading
import time

from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.srv import GetParameters
from rclpy.expand_topic_name import expand_topic_name
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .lockstep import wait_until

# Requests queued per service of the nodes (episodes, movements, goals, cancels, results):
# a burst of 500 of each gets an answer each, taken or refused (rclpy's default depth, 10,
# left all but 10-15 of a burst unanswered). A client sending bursts needs it too, or it
# loses answers before it takes them.
REQUEST_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'   # what the graph says of a node not yet (or never) named


def answer_waiting(service, answer) -> None:
    """
    Answer each request queued on `service` with `answer(request, response)`'s response.

    For a server inside a long callback (the plant's episode): its executor takes no
    request until the callback returns, so the callback answers those that came meanwhile,
    and none waits for the episode's end.
    """
    while True:
        with service.handle:
            request, header = service.handle.service_take_request(service.srv_type.Request)
        if header is None:
            return
        service.send_response(answer(request, service.srv_type.Response()), header)


def refuse_waiting(service, reason: str) -> None:
    """Answer each request queued on `service` with success False and `reason`."""
    def refuse(request, response):
        response.success, response.message = False, reason
        return response
    answer_waiting(service, refuse)


class ServiceFailed(RuntimeError):
    """A service was not there, did not answer in time, or went away while answering."""


def heard_by_writers(node, topics, timeout_s: float = 10.0) -> list:
    """
    Wait until the writers of `topics` send to this node's readers of them; return the silent.

    A new reader sees a known writer at once, but the writer sends to it only once the
    writer's node has read the reader's announcement (under load, after a throw's first
    frames). A node announces its readers in the order it makes them, over one reliable
    stream, so the answer of a client made now, from the writer's node, says its writer
    sends to the readers made before (tests/test_matching.py). Returns the writers' nodes
    that did not answer within `timeout_s` (no parameter services: a foreign writer's).
    """
    def writers():
        return sorted({(info.node_namespace, info.node_name) for topic in topics
                       for info in node.get_publishers_info_by_topic(topic)})

    # A writer is seen before the graph names its node (`_NODE_NAME_UNKNOWN_` until then).
    wait_until(lambda: not any(name == UNKNOWN_NODE for _, name in writers()), timeout_s)
    silent = []
    for namespace, name in writers():
        full_name = f'{namespace.rstrip("/")}/{name}'
        if name == UNKNOWN_NODE:        # still unnamed: no service to ask
            silent.append(full_name)
            continue
        try:
            ask_parameters(node, full_name, timeout_s, RESEND_EVERY)
        except ServiceFailed:
            silent.append(full_name)
    return silent


def resolve(name: str, namespace: str = '') -> str:
    """`name` as ROS resolves it in `namespace` (ROS's own rules, not string joining)."""
    return expand_topic_name(name, 'client', namespace or '/')


def call(client, request, timeout_s: float, resend_every: float = None, gone=None):
    """
    Call a service and wait for the answer, at most `timeout_s` in all.

    An idempotent request may be sent again every `resend_every` s: a server that has just
    (re)started can lose a request sent before it matched the client, while the graph still
    shows its dead predecessor as ready; such a call also outlives a server that goes away
    (a restart: the next one is asked). `gone()`, if given, is looked at every LOOK_EVERY s
    while waiting: a reason (the server's node died) ends the call with it at once.
    """
    if not client.wait_for_service(timeout_sec=min(timeout_s, 10.0)):
        raise ServiceFailed(f'service {client.srv_name} is not available: its node is not '
                            'running (start the system with `whip up`)')
    done = threading.Event()
    start = time.monotonic()
    deadline = start + timeout_s
    while True:
        done.clear()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        resend_at = start + resend_every if resend_every else deadline
        while not done.wait(min(LOOK_EVERY,
                                max(min(deadline, resend_at) - time.monotonic(), 0.0))):
            now = time.monotonic()
            reason = gone() if gone is not None else None
            if reason:
                problem = f'got no answer: {reason}'
            elif now >= deadline:
                problem = f'did not answer within {timeout_s} s'
            elif resend_every is None and not client.service_is_ready():
                problem = 'went away before answering (its node stopped?)'
            elif now >= resend_at:
                break
            else:
                continue
            client.remove_pending_request(future)
            raise ServiceFailed(f'service {client.srv_name} {problem}')
        if future.done():
            return future.result()
        client.remove_pending_request(future)
        start = time.monotonic()


def lifecycle_state(node, managed: str, timeout_s: float = 5.0) -> str:
    """Return the lifecycle state label ('active', 'inactive', ...) of the node named `managed`."""
    client = node.create_client(GetState, f'{managed}/get_state')
    try:
        return call(client, GetState.Request(), timeout_s, RESEND_EVERY).current_state.label
    finally:
        node.destroy_client(client)


def ask_parameters(node, name: str, timeout_s: float, resend_every: float = None) -> None:
    """
    Ask the node `name` for its parameters (none by name); ServiceFailed unless it answers.

    A node the graph shows may be a killed one whose participant lingers (20 s); one that
    answers serves.
    """
    client = node.create_client(GetParameters, f'{name}/get_parameters')
    try:
        call(client, GetParameters.Request(names=[]), timeout_s, resend_every)
    finally:
        node.destroy_client(client)


RESEND_EVERY = 1.0          # s: idempotent requests are re-sent until answered
LOOK_EVERY = 0.1            # s between looks at a pending call's server
TRANSITION_TIMEOUT = 5.0    # s for one transition's answer (configure builds the model)

TRANSITIONS_TO_ACTIVE = {
    State.PRIMARY_STATE_UNCONFIGURED: (Transition.TRANSITION_CONFIGURE, 'configure'),
    State.PRIMARY_STATE_INACTIVE: (Transition.TRANSITION_ACTIVATE, 'activate'),
}


def bring_to_active(node, managed: str, timeout_s: float = 30.0) -> None:
    """
    Configure and activate the managed node `managed`, as a lifecycle manager does.

    A request sent just after the node started can be lost before its service has matched
    this client; get_state is re-sent, and a transition that got no answer is retried
    after reading the state again (a transition is only asked from the state it starts at).
    """
    get_state = node.create_client(GetState, f'{managed}/get_state')
    change_state = node.create_client(ChangeState, f'{managed}/change_state')
    deadline = time.monotonic() + timeout_s
    try:
        while True:
            state = call(get_state, GetState.Request(), timeout_s, RESEND_EVERY).current_state
            if state.id == State.PRIMARY_STATE_ACTIVE:
                return
            if state.id not in TRANSITIONS_TO_ACTIVE:
                raise ServiceFailed(f'{managed} is {state.label}: it cannot be activated')
            transition, label = TRANSITIONS_TO_ACTIVE[state.id]
            request = ChangeState.Request(transition=Transition(id=transition))
            try:
                answer = call(change_state, request, TRANSITION_TIMEOUT)
            except ServiceFailed:
                if time.monotonic() > deadline:
                    raise
                continue                          # unanswered: read the state again
            if not answer.success:
                raise ServiceFailed(f'{managed} refused to {label} (see its log)')
    finally:
        node.destroy_client(get_state)
        node.destroy_client(change_state)
