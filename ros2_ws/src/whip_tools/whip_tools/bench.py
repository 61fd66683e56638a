"""Benchmarks that print ratios measured side by side in one run (not tests)."""
import statistics
import time

from diagnostic_msgs.msg import DiagnosticArray
import mujoco
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_search.episode import EpisodeRunner

from .floor import lockstep_floor, run_floor


class BenchmarkError(RuntimeError):
    """Paths that must agree gave different results: the timing would compare apples and pears."""


def _check(condition: bool, problem: str) -> None:
    if not condition:
        raise BenchmarkError(problem)


def bare_physics_seconds(runner: EpisodeRunner, movement: Movement, target, steps: int) -> float:
    """Return a plain loop of mj_step over `steps` steps from the episode's initial state."""
    plant = runner.plant
    plant.reset(movement.initial, target)
    model, data = plant.model, plant.data
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return time.perf_counter() - start


def episode_vs_bare(repeats: int = 5, target: int = 6, report=print) -> float:
    """Median of (in-process episode wall time / bare mj_step loop) over `repeats` pairs."""
    runner = EpisodeRunner()
    movement = Movement.from_params(TABLE1[target])
    xyz = target_position(target)
    runner.run(movement, xyz)                  # warm up
    ratios = []
    for i in range(repeats):
        result = runner.run(movement, xyz)
        bare = bare_physics_seconds(runner, movement, xyz, result.steps)
        ratios.append(result.wall_s / bare)
        report(f'  run {i + 1}: episode {result.wall_s:.3f} s, bare mj_step {bare:.3f} s '
               f'({result.steps} steps), ratio {ratios[-1]:.3f}')
    median = statistics.median(ratios)
    report(f'in-process episode / bare physics: median ratio {median:.3f} over {repeats} runs')
    return median


NODES_PERIODS = (1e-4, 1e-3)      # s: the study's period and a robot's


def nodes_vs_inprocess(repeats: int = 3, target: int = 6, report=print,
                       periods=NODES_PERIODS) -> dict:
    """
    Distributed episode wall time (client side) / in-process, at each of `periods`.

    With plant and controller free to run on any CPU, and pinned to one CPU.

    Starts its own plant and controller nodes; the in-process runs alternate with the
    distributed ones so that both see the same machine load. Also prints the system's
    messaging per tick beside its floor, measured in turn with them: a bare round trip of
    the system's own messages (whip_tools.floor --lockstep: JointState out, TorqueCommand
    back, the same QoS, take loop and wait strategy, the in-process tick's time burnt as
    CPU instead of physics, no control law).
    """
    import os
    ratios = {}
    for cpu in (None, (os.cpu_count() or 1) - 1):
        ratios[cpu] = _nodes_vs_inprocess(repeats, target, report, cpu, periods)
    return ratios


def _nodes_vs_inprocess(repeats, target, report, cpu, periods) -> dict:
    from whip_optimizer.node_episodes import NodeEpisodes

    from .launcher import LOCKSTEP_PAIR, NodeProcesses
    from .ros_client import ros_node
    movement = Movement.from_params(TABLE1[target])
    xyz = target_position(target)
    ratios = {}
    placement = 'any CPU' if cpu is None else f'both on CPU {cpu}'
    with NodeProcesses(nodes=LOCKSTEP_PAIR, lockstep_cpu=cpu), ros_node('whip_bench') as node:
        for period in periods:
            local = EpisodeRunner(control_period=period)
            remote = NodeEpisodes(node, control_period=period)
            remote.run(movement, xyz)                      # warm up (discovery, caches)
            samples, messaging, floors = [], [], []
            for i in range(repeats):
                start = time.perf_counter()
                far = remote.run(movement, xyz)
                distributed = time.perf_counter() - start
                near = local.run(movement, xyz)
                _check(far.l_star == near.l_star, 'distributed and in-process L* differ')
                samples.append(distributed / near.wall_s)
                ticks = -(-near.steps // round(period / 1e-4))
                messaging.append((distributed - near.wall_s) / ticks * 1e6)
                physics_us = near.wall_s / ticks * 1e6          # the in-process tick
                floors.append(lockstep_floor(period, cpu, physics_us)['per_tick_us'])
                report(f'  {placement}, period {period * 1e3:.1f} ms, run {i + 1}: nodes '
                       f'{distributed:.3f} s, in-process {near.wall_s:.3f} s, ratio '
                       f'{samples[-1]:.2f}, {messaging[-1]:.0f} us messaging per tick, '
                       f'floor {floors[-1]:.0f} us')
            ratios[period] = statistics.median(samples)
            report(f'distributed / in-process at {period * 1e3:.1f} ms ({placement}): median '
                   f'ratio {ratios[period]:.2f} over {repeats} runs; messaging per tick '
                   f"{_spread_us(messaging)} against the floor's {_spread_us(floors)} "
                   f'({statistics.median(messaging) / statistics.median(floors):.2f}x)')
    return ratios


def _spread_us(values) -> str:
    """'median us [min-max]'."""
    return f'{statistics.median(values):.0f} us [{min(values):.0f}-{max(values):.0f}]'


def workers_speedup(episodes: int = 16, report=print) -> dict:
    """Wall time of the same batch of episodes on 1, 2 (... cpu_count) workers."""
    import os

    from whip_search.pool import Pool, run_episode
    jobs = [(TABLE1[1 + i % 6], target_position(1 + i % 6)) for i in range(episodes)]
    pooled = [((), params, xyz) for params, xyz in jobs]
    times, results = {}, {}
    for workers in sorted({1, 2, os.cpu_count() or 1}):
        with Pool(workers) as pool:
            pool.run(run_episode, pooled[:workers])           # warm up every worker
            start = time.perf_counter()
            results[workers] = pool.run(run_episode, pooled)
            times[workers] = time.perf_counter() - start
        speedup = times[1] / times[workers]
        report(f'{workers} worker(s): {episodes} episodes in {times[workers]:.2f} s, '
               f'speedup {speedup:.2f}')
    reference = [r.l_star for r in results[1]]
    _check(all([r.l_star for r in rs] == reference for rs in results.values()),
           'pool results differ between worker counts')
    speedups = {w: times[1] / t for w, t in times.items()}
    speedups['nodes'] = _node_workers_speedup(jobs[:8], report)
    return speedups


def cma_es_speedup(evaluations: int = 30, report=print) -> float:
    """Return a CMA-ES search of target 6 serial and with its generations over 2 workers."""
    from pathlib import Path
    import tempfile

    from whip_search.pool import in_process_episodes
    from whip_search.target_search import SearchSpec, TargetSearch
    spec, times, results = SearchSpec('cma-es', 1), {}, {}
    with tempfile.TemporaryDirectory() as directory:
        for workers in (1, 2):
            start = time.perf_counter()
            with in_process_episodes(workers=workers) as episodes:
                results[workers] = TargetSearch(
                    target=6, episodes=episodes, budget=evaluations, spec=spec,
                    log_path=Path(directory) / f'w{workers}.jsonl').run()
            times[workers] = time.perf_counter() - start
            report(f'CMA-ES, {evaluations} evaluations of target 6 on {workers} worker(s): '
                   f'{times[workers]:.1f} s (pool start included)')
    _check(results[1].params == results[2].params and results[1].l_star == results[2].l_star,
           'the parallel CMA-ES search differs from the serial one')
    report(f'speedup of 2 workers: {times[1] / times[2]:.2f}')
    return times[1] / times[2]


def _node_workers_speedup(jobs, report, period=1e-3) -> float:
    """Return the same with plant and controller pairs in namespaces, pair k pinned to CPU k."""
    from contextlib import ExitStack
    import os

    from whip_optimizer.node_episodes import NodeEpisodePool

    from .launcher import LOCKSTEP_PAIR, NodeProcesses
    from .ros_client import ros_node
    cpus = sorted(os.sched_getaffinity(0))
    runner = EpisodeRunner(control_period=period)
    in_process = [runner.run(Movement.from_params(p), xyz).l_star for p, xyz in jobs]
    times = {}
    with ExitStack() as stack:
        for k in range(2):
            stack.enter_context(NodeProcesses(nodes=LOCKSTEP_PAIR, namespace=f'/worker{k}',
                                              lockstep_cpu=cpus[k % len(cpus)]))
        node = stack.enter_context(ros_node('whip_bench_workers'))
        for pairs in (1, 2):
            pool = NodeEpisodePool(node, [f'/worker{k}' for k in range(pairs)], period)
            pool.run_all(jobs[:pairs])                        # warm up
            start = time.perf_counter()
            results = pool.run_all(jobs)
            times[pairs] = time.perf_counter() - start
            _check([r.l_star for r in results] == in_process,
                   'node workers differ from in-process')
            report(f'{pairs} plant/controller pair(s) at {period * 1e3:.0f} ms: {len(jobs)} '
                   f'episodes in {times[pairs]:.2f} s, speedup {times[1] / times[pairs]:.2f}')
    return times[1] / times[2]


REALTIME_PERIOD = 1e-3         # s: a robot's 1 kHz
SETUPS = ('plain', 'real-time setup', 'real-time setup, mocap')
SETUP_NAMES = dict(zip(('plain', 'driver', 'mocap'), SETUPS))    # whip bench --setup
MOCAP_SETUP = SETUPS[2]       # the four processes of whip up --realtime --mocap


def realtime(repeats: int = 1, setups=SETUPS, targets=tuple(TABLE1), report=print) -> dict:
    """
    Return the real-time loop beside its floor, at 1 kHz and factor 1, in one sitting.

    For each setup (plain; a driver's: plant and controller on CPUs of their own, each
    polling for the other's message, the plant at SCHED_FIFO, locked memory, a frozen
    collector: whip up --realtime's; the same with the motion capture stand-in up beside
    them, fed its camera's states of a 1 kHz whip_state: whip up --realtime --mocap's four
    processes on the machine's CPUs) and command delay (0, 1): the system's real-time
    episodes over the Table 1 movements `targets` (all six by default), then the floor
    (whip_tools.floor: a bare rclpy ping-pong with the same messages, scheduling, polling,
    deadline and miss accounting, the plant burning the physics time the system measured)
    for as many ticks. Prints one row per setup, delay and path, then L* per movement (the
    first of `setups` with a driver's setup, else the first) against lockstep; returns the
    rows.
    """
    rows = {}
    for _ in range(repeats):
        for setup in setups:
            for delay in (0, 1):
                system, episodes = _system_realtime(setup, delay, targets)
                floor = _floor_realtime(setup, delay, system)
                for path, row in (('system', system), ('floor', floor)):
                    rows.setdefault((setup, delay, path), []).append(row)
                rows.setdefault(('episodes', setup, delay), []).append(episodes)
    report('| setup | delay | path | ticks | misses | miss rate | longest run '
           '| latency p50 / p99 / p99.9 / max (us) | plant physics / publish (us/tick) '
           '| controller take / law / publish (us/answer) |')
    report('|---|---|---|---|---|---|---|---|---|---|')
    for setup in setups:
        for delay in (0, 1):
            for path in ('floor', 'system'):
                report(_realtime_row(setup, delay, path, rows[(setup, delay, path)]))
    report('')
    shown = next((s for s in setups if s != SETUPS[0]), setups[0])
    report(f'| target | delay | misses (system, {shown}) | L* real time | L* lockstep |')
    report('|---|---|---|---|---|')
    for delay in (0, 1):
        lockstep = EpisodeRunner(control_period=REALTIME_PERIOD, command_delay_ticks=delay)
        for target, real in rows[('episodes', shown, delay)][-1].items():
            ideal = lockstep.run(Movement.from_params(TABLE1[target]), target_position(target))
            report(f'| {target} | {delay} | {real.deadline_misses} | {real.l_star:.4f} | '
                   f'{ideal.l_star:.4f} |')
    return rows


def _realtime_row(setup, delay, path, runs) -> str:
    ticks = sum(r['ticks'] for r in runs)
    misses = sum(r['misses'] for r in runs)
    worst = {key: max(r[key] for r in runs) for key in
             ('longest_miss_run', 'latency_p99_us', 'latency_p999_us', 'latency_max_us')}
    p50 = statistics.median(r['latency_p50_us'] for r in runs)
    plant = controller = '-'
    if path == 'system':
        plant = f'{statistics.mean(r["physics_us"] for r in runs):.0f} / ' \
                f'{statistics.mean(r["publish_us"] for r in runs):.0f}'
        controller = ' / '.join(f'{statistics.mean(r[k] for r in runs):.0f}' for k in
                                ('take_mean_us', 'law_mean_us', 'publish_mean_us'))
    return (f'| {setup} | {delay} | {path} | {ticks} | {misses} | {misses / ticks:.2%} | '
            f'{worst["longest_miss_run"]} | {p50:.0f} / {worst["latency_p99_us"]:.0f} / '
            f'{worst["latency_p999_us"]:.0f} / {worst["latency_max_us"]:.0f} | {plant} | '
            f'{controller} |')


def _system_realtime(setup, delay, targets):
    """Return Table 1's movements `targets` in real time: a summary row and the episodes."""
    from whip_optimizer.node_episodes import NodeEpisodes

    from .launcher import LOCKSTEP_PAIR, MOCAP, node_parameters, NodeProcesses
    from .ros_client import ros_node
    parameters = node_parameters(realtime=1.0 if setup != 'plain' else None,
                                 command_delay=delay, mocap=setup == MOCAP_SETUP)
    parameters.setdefault('whip_plant', {}).update(max_consecutive_misses=100000)
    nodes = LOCKSTEP_PAIR + ((MOCAP,) if setup == MOCAP_SETUP else ())
    results, diagnostics = {}, []
    with NodeProcesses(parameters, nodes=nodes), ros_node('whip_bench_realtime') as node:
        watch = node.create_subscription(DiagnosticArray, '/diagnostics',
                                         diagnostics.append, 10)
        episodes = NodeEpisodes(node, control_period=REALTIME_PERIOD, realtime_factor=1.0,
                                command_delay_ticks=delay)
        episodes.run(Movement.from_params(TABLE1[3]), target_position(3))     # warm up
        times = []
        for target in targets:
            results[target] = episodes.run(Movement.from_params(TABLE1[target]),
                                           target_position(target))
            diagnostics.clear()
            wait_until(lambda: diagnostics, 3.0)
            times.append(_answer_times(diagnostics))
        node.destroy_subscription(watch)
    row = {'ticks': sum(-(-r.steps // 10) for r in results.values()),
           'misses': sum(r.deadline_misses for r in results.values()),
           'longest_miss_run': max(r.longest_miss_run for r in results.values()),
           'latency_p50_us': statistics.median(r.latency_p50_us for r in results.values()),
           'latency_p99_us': max(r.latency_p99_us for r in results.values()),
           'latency_p999_us': max(r.latency_p999_us for r in results.values()),
           'latency_max_us': max(r.latency_max_us for r in results.values()),
           'physics_us': statistics.mean(r.physics_us for r in results.values()),
           'publish_us': statistics.mean(r.publish_us for r in results.values())}
    for key in ('take_mean_us', 'law_mean_us', 'publish_mean_us'):
        row[key] = statistics.mean(t.get(key, 0.0) for t in times)
    return row, results


def _answer_times(diagnostics) -> dict:
    """Return the controller's times per answer from its latest /diagnostics status."""
    if not diagnostics:
        return {}
    status = diagnostics[-1].status[0]
    return {v.key: float(v.value) for v in status.values if v.key != 'answers'}


def _floor_realtime(setup, delay, system) -> dict:
    """Return the floor for as many ticks as the system ran, with its measured physics time."""
    from .launcher import node_parameters
    parameters = node_parameters(realtime=1.0 if setup != SETUPS[0] else None)
    plant_args = _floor_setup(parameters.get('whip_plant', {}))
    controller_args = _floor_setup(parameters.get('impedance_controller', {}))
    common = ['--period', str(REALTIME_PERIOD), '--delay', str(delay)]
    duration = system['ticks'] * REALTIME_PERIOD
    plant_args += common + ['--duration', f'{duration:.4f}',
                            '--burn-us', f'{system["physics_us"]:.1f}']
    return run_floor(controller_args + common, plant_args)


# The floor's options for the node parameters of a driver's setup (launcher.node_parameters):
# the floor's processes are scheduled, and poll, as the system's nodes.
FLOOR_OPTIONS = {'realtime_priority': '--priority', 'cpu': '--cpu', 'poll_window': '--poll',
                 'realtime_spin': '--spin'}


def _floor_setup(parameters: dict) -> list:
    """Return the floor's options for one node's parameters."""
    return [word for name, option in FLOOR_OPTIONS.items() if name in parameters
            for word in (option, str(parameters[name]))]


def checks_cost(calls: int = 20000, report=print) -> dict:
    """
    Return the per-message checks' cost a lockstep tick (us), each measured over `calls`.

    A tick's checks: the controller's of the joint state (names, lengths, finiteness), the
    command's tag (whip_common.system_key: made by the controller, checked by the plant),
    the plant's of the torque command (length, finiteness) and its writer count (the
    command subscription's matched publishers, asked each tick; the joint states' are
    asked every WRITERS_EVERY ticks), on the system's own messages and a live node.
    """
    import timeit

    from sensor_msgs.msg import JointState
    from whip_common.inbox import effort_problem, joint_state_problem
    from whip_common.study import JOINT_NAMES
    from whip_common.system_key import command_tag, system_key
    from whip_msgs.msg import TorqueCommand

    from .ros_client import ros_node
    names = list(JOINT_NAMES)
    state = JointState(name=names, position=[0.1] * 4, velocity=[0.2] * 4, effort=[0.0] * 4)
    command = TorqueCommand(name=names, effort=[0.3] * 4)

    def per_call(function) -> float:
        return min(timeit.repeat(function, number=calls, repeat=3)) / calls * 1e6
    costs = {
        'joint state (controller)': per_call(lambda: joint_state_problem(
            state.name, state.position, state.velocity, names)),
        'torque command (plant)': per_call(lambda: effort_problem(command.effort, 4)),
    }
    key = system_key()
    costs['command tag (controller, plant)'] = 2 * per_call(
        lambda: command_tag(key, 123_400_000, 1, command.effort))
    with ros_node('whip_bench_checks') as node:
        subscription = node.create_subscription(TorqueCommand, 'torque_command',
                                                lambda message: None, 10)
        costs['command writers (plant)'] = per_call(subscription.get_publisher_count)
    costs['a tick, all of them'] = sum(costs.values())
    for name, cost in costs.items():
        report(f'  {name:<32} {cost:6.2f} us')
    return costs


def atlas_throughput(workers: int = 2, movements: int = 16, report=print) -> dict:
    """
    Atlas building's simulated episodes per second per core, beside bare MuJoCo's.

    In one run: a bare mj_step loop over one episode's steps (the floor, one core), an
    atlas of `movements` built in this process, and the same built on a pool of `workers`
    processes (its start-up included).
    """
    import tempfile

    from whip_search.pool import Pool
    from whip_strike.atlas_build import AtlasBuild
    runner = EpisodeRunner()
    movement = Movement.from_params(TABLE1[1])
    bare = bare_physics_seconds(runner, movement, (1e3, 0.0, 0.0), runner.schedule.steps)
    rates = {'bare MuJoCo (mj_step loop, 1 core)': 1.0 / bare}
    with tempfile.TemporaryDirectory() as directory:
        for label, count in (('atlas build, this process (1 core)', 1),
                             (f'atlas build, {workers} worker processes', workers)):
            start = time.perf_counter()
            with Pool(count) as pool:
                atlas = AtlasBuild(f'{directory}/{count}.npz', movements).run(pool.run)
            wall = time.perf_counter() - start
            rates[label] = atlas.size / wall / count
    floor = rates['bare MuJoCo (mj_step loop, 1 core)']
    report(f'simulated 2.1 s episodes per second per core ({movements} movements, one run):')
    for label, rate in rates.items():
        report(f'  {label:<40} {rate:6.3f}  ({rate / floor:.2f} of bare MuJoCo)')
    return rates
