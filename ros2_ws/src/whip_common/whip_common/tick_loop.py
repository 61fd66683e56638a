"""
The physics/control tick loop that every episode runs, in-process or through nodes.

One loop for both paths is what makes a distributed episode equal to the in-process one by
construction: they differ only in where the torque of a tick comes from (a direct call to
the impedance law, or a TorqueCommand answering a published JointState).
"""


def run_ticks(plant, schedule, command, after_step=None):
    """
    Run the ticks of `schedule` on `plant` from its current state; return (Approach, ticks).

    `command(tick, q, dq)` gives the arm torque for a tick from the joint state at its
    start; `after_step(tick)`, if given, runs after the tick's physics steps (viewing).
    The target sensor is evaluated every `schedule.check_every` ticks, and the episode ends
    at the first hit or instability.
    """
    sensor = plant.start_sensing(schedule.steps)
    joint_state, step = plant.joint_state, plant.step
    hold, check_every, last = schedule.hold, schedule.check_every, schedule.count - 1
    tick = 0
    # The hot path of every episode: locals only, the check inlined (a call per tick costs).
    for tick in range(schedule.count):
        q, dq = joint_state()
        step(command(tick, q, dq), hold if tick < last else schedule.hold_steps(tick))
        if after_step is not None:
            after_step(tick)
        if tick % check_every == check_every - 1 and sensor.evaluate():
            break
    return sensor.approach(), tick + 1


def delayed(command):
    """
    `command` with each answer applied one tick later, from tick k + 1.

    Tick 0 applies the answer to its own state (an episode starts from rest with the
    controller's first answer); tick k >= 1 the answer to tick k - 1's state.
    """
    pending = []

    def delayed_command(tick, q, dq):
        answer = command(tick, q, dq)
        applied = pending[0] if pending else answer
        pending[:] = [answer]
        return applied
    return delayed_command
