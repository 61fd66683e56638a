"""One episode in-process: the plant and the impedance law in the shared tick loop."""
import time

from whip_common.movement import Movement
from whip_common.study import EPISODE_DURATION
from whip_common.tick_loop import delayed, run_ticks
from whip_common.timing import seconds, TickSchedule
from whip_controller.impedance import ImpedanceController
from whip_sim.model import ModelParams, WhipParams
from whip_sim.plant import Approach, WhipPlant

from .episode_result import EpisodeResult, l_star


class EpisodeRunner:
    """
    Runs movements against targets; keeps its plant and controller between episodes.

    `command_delay_ticks` 1 applies the torque answering tick k's state from tick k + 1
    (tick 0 applies the answer to its own state), as a driver that overlaps the exchange
    with the next cycle does; 0 is the study's.
    """

    backend = 'inprocess'

    def __init__(self, plant: WhipPlant = None, controller: ImpedanceController = None,
                 duration: float = EPISODE_DURATION, control_period: float = None,
                 command_delay_ticks: int = 0, whip: WhipParams = None):
        """
        Return a runner of `duration` s episodes; the control period defaults to the step.

        `whip` builds the plant with that whip (the controller does not know it).
        """
        self.plant = plant or WhipPlant(ModelParams(whip=whip or WhipParams()))
        self.controller = controller or ImpedanceController()
        dt = self.plant.timestep
        self.control_period = control_period or dt
        self.schedule = TickSchedule.for_episode(duration, self.control_period, dt)
        self.duration, self.command_delay_ticks = duration, command_delay_ticks
        self.provenance = {**self.plant.provenance(duration, self.control_period,
                                                   command_delay_ticks),
                           'controller_sha256': self.controller.gains_sha256}

    def run(self, movement: Movement, target, observer=None, after_step=None,
            steps: int = None) -> EpisodeResult:
        """
        One episode; `observer(t, q, dq)` if given sees the state at every control tick.

        `after_step(tick)`, if given, runs after each tick's physics (a motion capture).
        `steps` ends the episode after that many physics steps (the whole tick that holds
        the last of them), where only its beginning is wanted.
        """
        start = time.perf_counter()
        controller, schedule = self.controller, self.schedule
        if steps is not None and steps < schedule.steps:
            ticks = -(-steps // schedule.hold)
            schedule = TickSchedule(min(ticks * schedule.hold, schedule.steps), schedule.hold,
                                    schedule.timestep_ns, schedule.duration, schedule.period)
        controller.set_movement(movement)
        self.plant.reset(movement.initial, target)
        times = [schedule.time(i) for i in range(schedule.count)]
        law = controller.torque

        def torque(tick, q, dq):
            return law(times[tick], q, dq)

        if observer is None:
            command = torque
        else:
            def command(tick, q, dq):
                observer(times[tick], q, dq)
                return torque(tick, q, dq)

        if self.command_delay_ticks:
            command = delayed(command)
        approach, ticks = run_ticks(self.plant, schedule, command, after_step)
        return self.result(approach, time.perf_counter() - start,
                           seconds(schedule.end_stamp_ns(ticks - 1)))

    def result(self, approach: Approach, wall_s: float, end_time: float = 0.0) -> EpisodeResult:
        """Score a sensor's Approach."""
        return EpisodeResult(l_star=l_star(approach.hit, approach.distance), hit=approach.hit,
                             closest_node=approach.node, closest_time=approach.time,
                             unstable=approach.unstable, steps=approach.steps, wall_s=wall_s,
                             end_time=end_time, provenance=self.provenance)
