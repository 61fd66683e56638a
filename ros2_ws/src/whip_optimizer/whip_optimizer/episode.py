"""One episode in-process: the plant and the impedance controller in one loop."""
import time
from dataclasses import asdict, dataclass

from whip_controller.impedance import ImpedanceController
from whip_controller.trajectory import Movement
from whip_sim.plant import Approach, WhipPlant

EPISODE_DURATION = 2.1       # s: simulate while t <= 2.1 (21,001 steps at 0.1 ms)
EVALUATE_EVERY = 200         # physics steps between checks for a hit or an instability


def step_count(duration: float, timestep: float) -> int:
    """Steps taken by `while t <= duration`, t = 0, dt, 2 dt, ..."""
    return int(duration / timestep + 1e-7) + 1


def step_time(step: int, timestep_ns: int) -> float:
    """Time of a step from integer nanoseconds, exactly as a stamped JointState gives it."""
    return (step * timestep_ns) / 1e9


def period_steps(control_period: float, timestep: float) -> int:
    steps = round(control_period / timestep)
    if steps < 1 or abs(steps * timestep - control_period) > 1e-12:
        raise ValueError(f'control period {control_period} s is not a multiple of the '
                         f'physics step {timestep} s')
    return steps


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

    def as_dict(self) -> dict:
        return asdict(self)


class EpisodeRunner:
    """Runs movements against one target; keeps its plant and controller between episodes."""

    def __init__(self, plant: WhipPlant = None, controller: ImpedanceController = None,
                 duration: float = EPISODE_DURATION, control_period: float = None):
        self.plant = plant or WhipPlant()
        self.controller = controller or ImpedanceController()
        dt = self.plant.timestep
        self.timestep_ns = round(dt * 1e9)
        self.steps = step_count(duration, dt)
        self.hold = period_steps(control_period or dt, dt)

    def run(self, movement: Movement, target) -> EpisodeResult:
        start = time.perf_counter()
        plant, controller, hold = self.plant, self.controller, self.hold
        controller.set_movement(movement)
        plant.reset(movement.initial, target)
        sensor = plant.start_sensing(self.steps)
        # The reference torque depends on time only: precomputed while the virtual
        # trajectory moves, one constant value once it holds q0f.
        times = [step_time(k, self.timestep_ns) for k in range(0, self.steps, hold)]
        moving = [controller.reference_torque(t) for t in times if t < movement.duration]
        holding = controller.reference_torque(movement.duration)
        feedback, joint_state, step = controller.feedback_torque, plant.joint_state, plant.step
        check_every = max(1, EVALUATE_EVERY // hold)
        last = len(times) - 1
        tail = self.steps - last * hold           # the final tick may hold for fewer steps
        for i in range(len(times)):
            q, dq = joint_state()
            reference = moving[i] if i < len(moving) else holding
            step(feedback(reference, q, dq), hold if i < last else tail)
            if i % check_every == check_every - 1 and sensor.evaluate():
                break
        approach = sensor.approach()
        return EpisodeResult(l_star=l_star(approach), hit=approach.hit,
                             closest_node=approach.node, closest_time=approach.time,
                             unstable=approach.unstable, steps=approach.steps,
                             wall_s=time.perf_counter() - start)
