"""
An in-process episode written as a bag of the nodes' topics (`whip reproduce --record`).

The messages are those the plant and controller nodes publish in a lockstep episode:
`/joint_states` at every tick (stamped with the tick's time, its effort the torque acting
before it), the `/torque_command` answering it, `/clock` at the plant's clock rate and
`/whip_state` and `/whip_markers` at its viewing rate and at the episode's last instant.
Log times are simulation times, as `ros2 bag record --use-sim-time` gives them.
"""
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from whip_bag.bag import BagWriter, SYSTEM_TOPICS
from whip_common import study
from whip_common.lockstep import set_stamp
from whip_common.system_key import command_tag, system_key
from whip_msgs.msg import TorqueCommand
from whip_sim.plant_transport import SceneView

EPISODE_TOPICS = ('/joint_states', '/torque_command', '/clock', '/whip_state', '/whip_markers')


class EpisodeBag:
    """`observer` and `after_step` hooks of EpisodeRunner.run that write one episode."""

    def __init__(self, runner, movement_id: int, path, frame_id: str = 'world'):
        """Open a new bag at `path` for an episode of `runner` (an EpisodeRunner)."""
        self._writer = BagWriter(path, {t: SYSTEM_TOPICS[t] for t in EPISODE_TOPICS})
        self.path = self._writer.path
        self._schedule = runner.schedule
        self._plant = runner.plant
        self._view = SceneView(runner.plant)
        self._view.frame_id = frame_id
        self._state = JointState(name=list(study.JOINT_NAMES))
        self._state.header.frame_id = frame_id
        self._command = TorqueCommand(name=list(study.JOINT_NAMES), movement_id=movement_id)
        self._key = system_key()         # tagged as the controller tags its commands
        self._clock = Clock()
        self._view_every = self._schedule.ticks_per(study.VIEWING_RATE)
        self._clock_every = self._schedule.ticks_per(study.CLOCK_RATE)
        self._effort = [0.0] * len(study.JOINT_NAMES)
        self._tick = None
        self._write_clock(0)

    def observer(self, t: float, q, dq) -> None:
        """Write the joint state of a tick, as the plant publishes it."""
        self._tick = 0 if self._tick is None else self._tick + 1
        stamp = self._schedule.stamp_ns(self._tick)
        set_stamp(self._state.header.stamp, stamp)
        self._state.position, self._state.velocity = list(q), list(dq)
        self._state.effort = self._effort
        self._write('/joint_states', stamp, self._state)

    def after_step(self, tick: int) -> None:
        """Write the torque command that acted, then /clock and the view at their rates."""
        stamp = self._schedule.stamp_ns(tick)
        self._effort = self._plant.data.ctrl.tolist()
        set_stamp(self._command.header.stamp, stamp)
        self._command.effort = self._effort
        self._command.tag = command_tag(self._key, stamp, self._command.movement_id, self._effort)
        self._write('/torque_command', stamp, self._command)
        if self._schedule.clock_due(tick, self._clock_every):
            self._write_clock(self._schedule.stamp_ns(tick + 1))
        if self._schedule.view_due(tick, self._view_every):
            self._write_view(tick)

    def close(self) -> None:
        """Show the last instant (as the plant ends an episode) and close the bag."""
        last = self._tick
        if last is not None and self._schedule.last_view_due(last, self._view_every):
            self._write_view(last)
        self._writer.close()

    def _write_view(self, tick: int) -> None:
        stamp = self._schedule.end_stamp_ns(tick)
        whip, markers = self._view.messages(stamp, self._view.capture())
        self._write('/whip_state', stamp, whip)
        self._write('/whip_markers', stamp, markers)

    def _write_clock(self, stamp: int) -> None:
        set_stamp(self._clock.clock, stamp)
        self._write('/clock', stamp, self._clock)

    def _write(self, topic: str, stamp: int, message) -> None:
        self._writer.write(topic, stamp, serialize_message(message))


def record_episode(runner, movement, xyz, path):
    """Run `movement` on `runner` in-process into a new bag at `path`; (result, bag path)."""
    bag = EpisodeBag(runner, movement.movement_id, path)
    try:
        result = runner.run(movement, xyz, observer=bag.observer, after_step=bag.after_step)
    finally:
        bag.close()
    return result, bag.path
