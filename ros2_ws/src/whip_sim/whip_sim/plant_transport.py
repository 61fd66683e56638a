"""
The plant node's side of the wire: joint states out, torque commands in, the view.

What the command sources (command_sources.py) see of ROS: `publish_state`, `take` and
`idle`. Messages are built once and filled in place on the hot path. The viewing messages
(/clock, whip_state, whip_markers) go out after each tick in lockstep; in real time they
wait for the time a tick leaves (`idle`), so they never make a tick late.
"""
import time

from geometry_msgs.msg import Point
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from visualization_msgs.msg import Marker, MarkerArray
from whip_common import study
from whip_common.episodes import EpisodeFailed
from whip_common.inbox import MAX_ELEMENTS
from whip_common.lockstep import DirectSubscriptions, LOCKSTEP_QOS, set_stamp
from whip_common.services import UNKNOWN_NODE
from whip_common.signals import signalled
from whip_common.timing import Shutter, to_nanoseconds
from whip_msgs.msg import TorqueCommand, WhipState

from .command_sources import Command

TORQUE_TOPIC = 'torque_command'
FORWARD_TOPIC = 'effort_controller/commands'     # ros2_control's forward effort controller
STAMPED_ONLY = (0,)          # the command subscriptions lockstep reads: TorqueCommand
WRITERS_EVERY = 100          # ticks between counts of the joint states' writers
REFUSE_EVERY = 100           # ticks between refusals of the requests an episode keeps waiting
# s for the graph to name a newly discovered writer's node: 1 s was too short on a
# loaded 2-core host (the writer then named by its GID alone)
NAMES_WITHIN = 3.0
DESCRIPTION_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
# whip_state kept for a subscriber that falls behind (a motion capture sampling it at
# 1 kHz, an optimiser fitting a throw to it): every frame of a 10 s episode, none lost.
VIEW_QOS = QoSProfile(depth=10_000, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE)


class PlantTransport:
    """Publishers and command subscriptions of a plant node, for one plant."""

    def __init__(self, node, plant, robot_description: str = '', key: bytes = b'',
                 refuse_waiting=None):
        """
        Create the topics of `node` for `plant` (a WhipPlant); `key` checks commands.

        `refuse_waiting()`, if given, runs every REFUSE_EVERY ticks of an episode: the node
        answers the requests that came during it.
        """
        self._node, self._plant = node, plant
        self.key = key
        self._refuse_waiting = refuse_waiting
        self._state = JointState(name=list(study.JOINT_NAMES))
        self._state_pub = node.create_publisher(JointState, 'joint_states', LOCKSTEP_QOS)
        self._states_topic = node.resolve_topic_name('joint_states')
        self._me = node.get_fully_qualified_name()
        self._clean = (1, 1)        # writer counts last found to be the system's own
        self._forward_writers = 0   # the forward commands' writers, as last counted
        self._clock_pub = node.create_publisher(Clock, '/clock', 10)
        self._whip_pub = node.create_publisher(WhipState, 'whip_state', VIEW_QOS)
        self._marker_pub = node.create_publisher(MarkerArray, 'whip_markers', 10)
        self._description_pub = node.create_publisher(String, 'robot_description',
                                                      DESCRIPTION_QOS)
        self._description_topic = node.resolve_topic_name('robot_description')
        self._foreign_description = ()      # the other writers last named
        if robot_description:
            self._description_pub.publish(String(data=robot_description))
        self._commands = DirectSubscriptions(node, [(TORQUE_TOPIC, TorqueCommand),
                                                    (FORWARD_TOPIC, Float64MultiArray)])
        self._oversized = set()     # command readers that took an oversized message
        self._clock = Clock()
        self._view = SceneView(plant)
        self._realtime = False
        self._pending = []          # viewing work of real-time ticks: (cost key, function)
        self._costs = {'clock': 0.0, 'view': 0.0, 'refuse': 0.0}

    # -- what the command sources use ------------------------------------------------------
    def publish_state(self, stamp_ns: int, q, dq, effort) -> None:
        """Return the joint state of a tick (and the effort acting before it)."""
        state = self._state
        set_stamp(state.header.stamp, stamp_ns)
        state.position, state.velocity, state.effort = q, dq, effort
        self._state_pub.publish(state)

    def take(self, timeout_s: float, poll_s: float = 0.0):
        """
        Return the next torque command, or None after `timeout_s`.

        A TorqueCommand carries the stamp of the state it answers; a Float64MultiArray
        (forward command, real time only) does not: it answers the latest state. Lockstep
        needs stamped commands, so it neither waits on nor takes forward ones. A signal to
        the node ends the episode here, with an answer to its caller.
        """
        if signalled():
            raise EpisodeFailed('stopped: the plant was signalled (Ctrl-C or SIGTERM)')
        found = self._commands.take_any(timeout_s, poll_s,
                                        among=None if self._realtime else STAMPED_ONLY)
        if found is None:
            return None
        index, message = found
        effort = message.effort if index == 0 else message.data
        if len(effort) > MAX_ELEMENTS:
            self._oversized.add(index)      # a peer's: its reader is renewed after the episode
        if index == 0:
            return Command(to_nanoseconds(message.header.stamp), message.movement_id,
                           effort, message.tag)
        return Command(None, None, effort)

    def sweep(self) -> None:
        """
        Between episodes: drop the commands queued, renewing readers that held oversized ones.

        A reader keeps a buffer as large as the largest message it took (the middleware's
        history), so a peer's 100 MB command would pin 100 MB per slot of it until then.
        """
        def note(index, message):
            effort = message.effort if index == 0 else message.data
            if len(effort) > MAX_ELEMENTS:
                self._oversized.add(index)
        self._commands.take_all(note)
        for index in sorted(self._oversized):
            self._commands.renew(index)
        self._oversized.clear()
        self._check_description()

    def _check_description(self) -> None:
        """
        Name (once, as an error) a node other than this plant writing robot_description.

        The topic keeps its last message for late subscribers (transient local), from every
        writer: a peer's URDF would reach a robot_state_publisher or RViz beside this one.
        None of the system's nodes reads it, so episodes go on.
        """
        if self._node.count_publishers(self._description_topic) <= 1:
            self._foreign_description = ()
            return
        others = tuple(sorted(set(self._writers('robot_description')) - {self._me}))
        if others and others != self._foreign_description:
            self._node.get_logger().error(
                f'a node other than this plant writes robot_description ({", ".join(others)}):'
                " a late subscriber may get its URDF, not the plant's")
        self._foreign_description = others

    def idle(self, until: float) -> None:
        """Do pending viewing work that fits before wall time `until` (its cost measured)."""
        while self._pending:
            kind, work = self._pending[0]
            if time.perf_counter() + self._costs[kind] > until:
                return
            self._pending.pop(0)
            t0 = time.perf_counter()
            work()
            self._costs[kind] = max(0.8 * self._costs[kind], time.perf_counter() - t0)

    def _named_writers(self) -> dict[str, list[str]]:
        """Name the writers of the topics checked, waiting NAMES_WITHIN for unnamed ones."""
        deadline = time.monotonic() + NAMES_WITHIN
        while True:        # a writer just discovered may not have its node's name yet
            found = {topic: self._writers(topic) for topic in
                     (TORQUE_TOPIC, FORWARD_TOPIC, 'joint_states')}
            unnamed = any(w.startswith('an unnamed') for names in found.values() for w in names)
            if not unnamed or time.monotonic() > deadline:
                return found
            time.sleep(0.02)

    def check_writers(self, tick: int) -> None:
        """
        Raise EpisodeFailed if a node other than the controller or this plant writes.

        Commands must come from one node, joint states from this plant alone: another
        writer on either could change the episode's result. Each tick asks the command
        subscriptions how many writers they match (a microsecond or two); the joint
        states' writers are counted every WRITERS_EVERY ticks, and so are the forward
        commands' in lockstep, which never reads them; tick 0, and a count above the last one
        found clean, look them up in the graph. Writers are told apart by node name: a
        respawned node's dead predecessor lingers in the graph under the same name, and
        a peer that takes another's name is not seen (SROS2's enclaves are the answer).
        """
        stamped, forward = self._commands.subscriptions
        counted = tick % WRITERS_EVERY == 0
        if counted or self._realtime:
            self._forward_writers = forward.get_publisher_count()
        commands = stamped.get_publisher_count() + self._forward_writers
        states = self._node.count_publishers(self._states_topic) if counted else 0
        clean_commands, clean_states = self._clean
        # A count that falls is the new clean one: a writer that then joins is looked up.
        self._clean = (min(clean_commands, commands), min(clean_states, states) if counted
                       else clean_states)
        if tick and commands <= self._clean[0] and states <= self._clean[1]:
            return
        found = self._named_writers()
        writers = sorted(set(found[TORQUE_TOPIC] + found[FORWARD_TOPIC]))
        if len(writers) > 1:
            raise EpisodeFailed(f'more than one node writes torque commands '
                                f'({", ".join(writers)}): a foreign writer could change the '
                                "episode's result")
        others = sorted(set(found['joint_states']) - {self._me})
        if others:
            raise EpisodeFailed(f'a node other than this plant writes joint_states '
                                f'({", ".join(others)}): a foreign writer could change the '
                                "episode's result")
        # Clean as far as the graph names them: counts it has not named yet stay suspect.
        self._clean = (min(commands, len(found[TORQUE_TOPIC]) + len(found[FORWARD_TOPIC])),
                       min(states, len(found['joint_states'])) if counted else self._clean[1])

    def _writers(self, topic: str) -> list:
        """Return the names of the nodes that write a topic (an unnamed one by its GID)."""
        infos = self._node.get_publishers_info_by_topic(self._node.resolve_topic_name(topic))
        return [f'an unnamed node (gid {bytes(info.endpoint_gid)[:8].hex()})'
                if UNKNOWN_NODE in info.node_name
                else _qualified(info.node_namespace, info.node_name) for info in infos]

    def controller_name(self) -> str:
        """Return the node(s) publishing torque commands, as a reason names them."""
        names = sorted({info.node_name for topic in (TORQUE_TOPIC, FORWARD_TOPIC)
                        for info in self._node.get_publishers_info_by_topic(
                            self._node.resolve_topic_name(topic))})
        return ', '.join(names) or 'the impedance controller'

    # -- what the plant node uses ------------------------------------------------------------
    def start_episode(self, schedule, settings: dict, realtime: bool) -> None:
        """Set the viewing rates and frame of this episode; /clock at 0."""
        self._schedule, self._realtime = schedule, realtime
        self._pending.clear()
        self._state.header.frame_id = settings['frame_id']
        self._view.frame_id = settings['frame_id']
        self._view_every = schedule.ticks_per(settings['viewing_rate'])
        camera_rate = settings['camera_rate']
        self._camera = Shutter(camera_rate) if camera_rate > 0 else None
        self._clock_every = schedule.ticks_per(settings['clock_rate'])
        if self._clock_every:
            self._publish_clock(0)

    def after_step(self, tick: int) -> None:
        """After a tick's physics: /clock for the next tick, the view, at their rates."""
        schedule = self._schedule
        if schedule.clock_due(tick, self._clock_every):
            self._later('clock', self._publish_clock, schedule.stamp_ns(tick + 1))
        if schedule.view_due(tick, self._view_every):
            self._show(schedule.end_stamp_ns(tick))
        if tick % REFUSE_EVERY == 0 and self._refuse_waiting is not None:
            self._later('refuse', self._refuse_waiting)

    def end_episode(self, ticks: int) -> None:
        """
        Do the pending viewing work, then show the episode's last instant.

        A view is stamped with the time of the state it shows (the end of its tick), the
        last one with the episode's end, so that a subscriber knows it has every frame.
        """
        for _, work in self._pending:
            work()
        self._pending.clear()
        last = ticks - 1
        if self._schedule.last_view_due(last, self._view_every):
            self._show(self._schedule.end_stamp_ns(last), now=True)

    def destroy(self) -> None:
        """Destroy the publishers and subscriptions."""
        for publisher in (self._state_pub, self._clock_pub, self._whip_pub, self._marker_pub,
                          self._description_pub):
            self._node.destroy_publisher(publisher)
        self._commands.destroy()

    # -- viewing -------------------------------------------------------------------------------
    def _later(self, kind, function, *arguments):
        """Run now in lockstep; in real time when a tick leaves time for it."""
        if self._realtime:
            self._pending.append((kind, lambda: function(*arguments)))
        else:
            function(*arguments)

    def _show(self, stamp_ns: int, now: bool = False) -> None:
        """Publish the view at `stamp_ns` (now, or as _later does), if the camera takes it."""
        if self._camera is not None and not self._camera.takes(stamp_ns):
            return
        if now:
            self._publish_view(stamp_ns, self._view.capture())
        else:
            self._later('view', self._publish_view, stamp_ns, self._view.capture())

    def _publish_clock(self, stamp_ns: int) -> None:
        set_stamp(self._clock.clock, stamp_ns)
        self._clock_pub.publish(self._clock)

    def _publish_view(self, stamp_ns: int, captured) -> None:
        whip, markers = self._view.messages(stamp_ns, captured)
        self._whip_pub.publish(whip)
        self._marker_pub.publish(markers)


class SceneView:
    """The whip state and the arm, whip and target markers, built once, filled per view."""

    def __init__(self, plant):
        """Messages for `plant`'s whip nodes."""
        self._plant = plant
        self.frame_id = 'world'
        nodes = plant.params.whip.nodes
        self._whip = WhipState(nodes=[Point() for _ in range(nodes)])
        self._arm = [Point(), Point(), Point()]
        target = _marker(3, Marker.SPHERE, 2 * plant.params.target_radius, (0.1, 0.6, 0.9, 1.0))
        self._markers = MarkerArray(markers=[
            _marker(0, Marker.LINE_STRIP, 0.04, (0.2, 0.2, 0.2, 1.0), self._arm),
            _marker(1, Marker.LINE_STRIP, 0.008, (0.4, 0.3, 0.6, 1.0),
                    self._arm[2:] + self._whip.nodes),
            _marker(2, Marker.SPHERE_LIST, 2 * plant.params.whip.node_radius,
                    (0.55, 0.2, 0.8, 1.0), self._whip.nodes),
            target,
        ])

    def capture(self):
        """Return the positions to show, copied now (the plant moves on)."""
        plant = self._plant
        return (plant.node_positions(), plant.elbow_position(), plant.hand_position(),
                plant.target.copy())

    def messages(self, stamp_ns: int, captured):
        """(WhipState, MarkerArray) of captured positions, stamped `stamp_ns`."""
        nodes, elbow, hand, target = captured
        for point, (x, y, z) in zip(self._whip.nodes, nodes.tolist()):
            point.x, point.y, point.z = x, y, z
        for point, (x, y, z) in zip(self._arm[1:], (elbow.tolist(), hand.tolist())):
            point.x, point.y, point.z = x, y, z
        header = self._whip.header
        set_stamp(header.stamp, stamp_ns)
        header.frame_id = self.frame_id
        position = self._markers.markers[3].pose.position
        position.x, position.y, position.z = target.tolist()
        for marker in self._markers.markers:
            marker.header = header
        return self._whip, self._markers


def _qualified(namespace: str, name: str) -> str:
    return f'{namespace.rstrip("/")}/{name}'


def _marker(ident, kind, scale, rgba, points=()):
    marker = Marker(ns='whip', id=ident, type=kind, action=Marker.ADD)
    marker.scale.x = marker.scale.y = marker.scale.z = scale
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = rgba
    marker.pose.orientation.w = 1.0
    marker.points = list(points)
    return marker
