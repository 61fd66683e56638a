"""One episode in-process: the plant and the impedance controller in one loop."""
import time
from dataclasses import asdict, dataclass

from whip_controller.impedance import ImpedanceController
from whip_controller.trajectory import Movement
from whip_sim.plant import Approach, WhipPlant
from whip_sim.timing import EPISODE_DURATION, TickSchedule, period_steps, step_count


def l_star(approach: Approach) -> float:
    """The study's objective: 0 for a hit, else the closest centre distance."""
    return 0.0 if approach.hit else approach.distance


@dataclass(frozen=True)
class EpisodeResult:
    l_star: float
    hit: bool
    closest_node: int
    closest_time: float
    unstable: bool
    steps: int
    wall_s: float

    @classmethod
    def from_approach(cls, approach: Approach, wall_s: float) -> 'EpisodeResult':
        return cls(l_star=l_star(approach), hit=approach.hit, closest_node=approach.node,
                   closest_time=approach.time, unstable=approach.unstable,
                   steps=approach.steps, wall_s=wall_s)

    def as_dict(self) -> dict:
        return asdict(self)


class EpisodeRunner:
    """Runs movements against targets; keeps its plant and controller between episodes."""

    def __init__(self, plant: WhipPlant = None, controller: ImpedanceController = None,
                 duration: float = EPISODE_DURATION, control_period: float = None):
        self.plant = plant or WhipPlant()
        self.controller = controller or ImpedanceController()
        dt = self.plant.timestep
        self.schedule = TickSchedule(step_count(duration, dt), period_steps(control_period or dt, dt),
                                     round(dt * 1e9))

    def run(self, movement: Movement, target, observer=None) -> EpisodeResult:
        """One episode; `observer(t, q, dq)` if given sees the state at every control tick."""
        start = time.perf_counter()
        plant, controller, schedule = self.plant, self.controller, self.schedule
        controller.set_movement(movement)
        plant.reset(movement.initial, target)
        sensor = plant.start_sensing(schedule.steps)
        # The reference torque depends on time only: precomputed while the virtual
        # trajectory moves, one constant value once it holds q0f.
        times = [schedule.time(i) for i in range(schedule.count)]
        moving = [controller.reference_torque(t) for t in times if t < movement.duration]
        holding = controller.reference_torque(movement.duration)
        feedback, joint_state, step = controller.feedback_torque, plant.joint_state, plant.step
        hold, check_every, last = schedule.hold, schedule.check_every, schedule.count - 1
        for i in range(schedule.count):
            q, dq = joint_state()
            if observer is not None:
                observer(times[i], q, dq)
            reference = moving[i] if i < len(moving) else holding
            step(feedback(reference, q, dq), hold if i < last else schedule.hold_steps(i))
            if i % check_every == check_every - 1 and sensor.evaluate():
                break
        return EpisodeResult.from_approach(sensor.approach(), time.perf_counter() - start)
