"""One episode in-process: the plant and the impedance law in the shared tick loop."""
import time
from dataclasses import asdict, dataclass

from whip_common.movement import Movement
from whip_common.study import EPISODE_DURATION
from whip_common.tick_loop import run_ticks
from whip_common.timing import TickSchedule
from whip_controller.impedance import ImpedanceController
from whip_controller.trajectory import stiffness_scale
from whip_sim.plant import Approach, WhipPlant


def l_star(approach: Approach) -> float:
    """The study's objective: 0 for a hit, else the closest centre distance."""
    return 0.0 if approach.hit else approach.distance


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode scored, with its wall time."""

    l_star: float
    hit: bool
    closest_node: int
    closest_time: float
    unstable: bool
    steps: int
    wall_s: float
    # Real-time mode only (the nodes' wall clock); 0 in lockstep and in-process.
    deadline_misses: int = 0
    latency_p50_us: float = 0.0
    latency_p99_us: float = 0.0
    latency_max_us: float = 0.0
    real_time_factor: float = 0.0

    @classmethod
    def from_approach(cls, approach: Approach, wall_s: float) -> 'EpisodeResult':
        """Score a sensor's Approach."""
        return cls(l_star=l_star(approach), hit=approach.hit, closest_node=approach.node,
                   closest_time=approach.time, unstable=approach.unstable,
                   steps=approach.steps, wall_s=wall_s)

    def as_dict(self) -> dict:
        """The fields as a dict (the `--json` keys of `whip episode`)."""
        return asdict(self)


class EpisodeRunner:
    """Runs movements against targets; keeps its plant and controller between episodes."""

    def __init__(self, plant: WhipPlant = None, controller: ImpedanceController = None,
                 duration: float = EPISODE_DURATION, control_period: float = None):
        """A runner of `duration` s episodes; the control period defaults to the step."""
        self.plant = plant or WhipPlant()
        self.controller = controller or ImpedanceController()
        dt = self.plant.timestep
        self.schedule = TickSchedule.for_episode(duration, control_period or dt, dt)

    def run(self, movement: Movement, target, observer=None) -> EpisodeResult:
        """One episode; `observer(t, q, dq)` if given sees the state at every control tick."""
        start = time.perf_counter()
        controller, schedule = self.controller, self.schedule
        controller.set_movement(movement)
        self.plant.reset(movement.initial, target)
        # The reference torque depends on time only: precomputed while the virtual
        # trajectory moves, one constant value once it holds its last target.
        times = [schedule.time(i) for i in range(schedule.count)]
        moving = [controller.reference_torque(t) for t in times if t < movement.end]
        holding = controller.reference_torque(movement.end)
        references = moving + [holding] * (schedule.count - len(moving))
        feedback = controller.feedback_torque

        if movement.stiffness_scale:
            scales = [stiffness_scale(movement, t) for t in times]
            scaled = controller.scaled_feedback_torque

            def torque(tick, q, dq):
                return scaled(references[tick], scales[tick], q, dq)
        else:
            def torque(tick, q, dq):
                return feedback(references[tick], q, dq)

        if observer is None:
            command = torque
        else:
            def command(tick, q, dq):
                observer(times[tick], q, dq)
                return torque(tick, q, dq)

        approach, _ = run_ticks(self.plant, schedule, command)
        return EpisodeResult.from_approach(approach, time.perf_counter() - start)
