"""Benchmarks that print ratios measured side by side in one run (not tests)."""
import statistics
import time

import mujoco

from whip_common.movement import Movement

from whip_optimizer.episode import EpisodeRunner
from whip_common.study import TABLE1
from whip_common.targets import target_position


class BenchmarkError(RuntimeError):
    """Paths that must agree gave different results: the timing would compare apples and pears."""


def _check(condition: bool, problem: str) -> None:
    if not condition:
        raise BenchmarkError(problem)


def bare_physics_seconds(runner: EpisodeRunner, movement: Movement, target, steps: int) -> float:
    """A plain loop of mj_step over `steps` steps from the episode's initial state."""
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


def nodes_vs_inprocess(repeats: int = 3, target: int = 6, report=print) -> dict:
    """Distributed episode wall time (client side) / in-process, at 0.1 ms and 1 ms.

    With plant and controller free to run on any CPU, and pinned to one CPU.

    Starts its own plant and controller nodes; the in-process runs alternate with the
    distributed ones so that both see the same machine load. Also prints the per-tick
    messaging overhead, to compare with the bare DDS round trip.
    """
    import os
    ratios = {}
    for cpu in (None, (os.cpu_count() or 1) - 1):
        ratios[cpu] = _nodes_vs_inprocess(repeats, target, report, cpu)
    return ratios


def _nodes_vs_inprocess(repeats, target, report, cpu) -> dict:
    from .launcher import LOCKSTEP_PAIR, NodeProcesses
    from whip_optimizer.node_episodes import NodeEpisodes
    from .ros_client import ros_node
    movement = Movement.from_params(TABLE1[target])
    xyz = target_position(target)
    ratios = {}
    placement = 'any CPU' if cpu is None else f'both on CPU {cpu}'
    with NodeProcesses(nodes=LOCKSTEP_PAIR, lockstep_cpu=cpu), ros_node('whip_bench') as node:
        for period in (1e-4, 1e-3):
            local = EpisodeRunner(control_period=period)
            remote = NodeEpisodes(node, control_period=period)
            remote.run(movement, xyz)                      # warm up (discovery, caches)
            samples = []
            for i in range(repeats):
                start = time.perf_counter()
                far = remote.run(movement, xyz)
                distributed = time.perf_counter() - start
                near = local.run(movement, xyz)
                _check(far.l_star == near.l_star, 'distributed and in-process L* differ')
                samples.append(distributed / near.wall_s)
                ticks = -(-near.steps // round(period / 1e-4))
                overhead = (distributed - near.wall_s) / ticks * 1e6
                report(f'  {placement}, period {period * 1e3:.1f} ms, run {i + 1}: nodes '
                       f'{distributed:.3f} s, in-process {near.wall_s:.3f} s, ratio '
                       f'{samples[-1]:.2f}, {overhead:.0f} us messaging per tick')
            ratios[period] = statistics.median(samples)
            report(f'distributed / in-process at {period * 1e3:.1f} ms ({placement}): median '
                   f'ratio {ratios[period]:.2f} over {repeats} runs')
    return ratios


def workers_speedup(episodes: int = 16, report=print) -> dict:
    """Wall time of the same batch of episodes on 1, 2 (... cpu_count) workers."""
    import os
    from whip_optimizer.workers import EpisodePool
    jobs = [(TABLE1[1 + i % 6], target_position(1 + i % 6)) for i in range(episodes)]
    times, results = {}, {}
    for workers in sorted({1, 2, os.cpu_count() or 1}):
        with EpisodePool(workers) as pool:
            pool.map(jobs[:workers])                      # warm up every worker
            start = time.perf_counter()
            results[workers] = pool.map(jobs)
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
    """A CMA-ES search of target 6 serial and with its generations over 2 workers."""
    import tempfile
    from pathlib import Path
    from whip_optimizer.target_search import SearchSpec, TargetSearch
    from whip_optimizer.workers import in_process_episodes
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
    """The same with plant and controller pairs in namespaces, pair k pinned to CPU k."""
    import os
    from contextlib import ExitStack
    from .launcher import LOCKSTEP_PAIR, NodeProcesses
    from whip_optimizer.node_episodes import NodeEpisodePool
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
            pool.map(jobs[:pairs])                        # warm up
            start = time.perf_counter()
            results = pool.map(jobs)
            times[pairs] = time.perf_counter() - start
            _check([r.l_star for r in results] == in_process,
                   'node workers differ from in-process')
            report(f'{pairs} plant/controller pair(s) at {period * 1e3:.0f} ms: {len(jobs)} '
                   f'episodes in {times[pairs]:.2f} s, speedup {times[1] / times[pairs]:.2f}')
    return times[1] / times[2]


def realtime(report=print) -> dict:
    """Real-time mode over the six Table 1 movements at 1 kHz and 500 Hz, factor 1.0.

    Miss rate, command latency percentiles and L* against lockstep (in-process, which
    equals the lockstep nodes bit for bit); then the highest factor (of 1, 2, 4, 8, 16) at
    which a target-6 episode at 1 kHz keeps its misses under 1%.
    """
    from .launcher import LOCKSTEP_PAIR, NodeProcesses
    from whip_optimizer.node_episodes import NodeEpisodes
    from .ros_client import ros_node
    rows = {}
    with NodeProcesses(nodes=LOCKSTEP_PAIR), ros_node('whip_bench_realtime') as node:
        report('| period | target | misses | miss rate | latency p50 / p99 / max (us) '
               '| real-time factor | L* real time | L* lockstep |')
        report('|---|---|---|---|---|---|---|---|')
        for period in (1e-3, 2e-3):
            episodes = NodeEpisodes(node, control_period=period, realtime_factor=1.0)
            episodes.run(Movement.from_params(TABLE1[3]), target_position(3))   # warm up
            lockstep = EpisodeRunner(control_period=period)
            for target in range(1, 7):
                movement, xyz = Movement.from_params(TABLE1[target]), target_position(target)
                real, ideal = episodes.run(movement, xyz), lockstep.run(movement, xyz)
                ticks = -(-real.steps // round(period / 1e-4))
                rows[(period, target)] = real
                report(f'| {period * 1e3:.0f} ms | {target} | {real.deadline_misses} | '
                       f'{real.deadline_misses / ticks:.1%} | {real.latency_p50_us:.0f} / '
                       f'{real.latency_p99_us:.0f} / {real.latency_max_us:.0f} | '
                       f'{real.real_time_factor:.3f} | {real.l_star:.4f} | {ideal.l_star:.4f} |')
        best = None
        for factor in (1.0, 2.0, 4.0, 8.0, 16.0):
            episodes = NodeEpisodes(node, control_period=1e-3, realtime_factor=factor)
            result = episodes.run(Movement.from_params(TABLE1[6]), target_position(6))
            rate = result.deadline_misses / 2101
            report(f'factor {factor:g} at 1 ms: {rate:.1%} misses, achieved '
                   f'x{result.real_time_factor:.2f}')
            if rate >= 0.01:
                break
            best = factor
        report(f'highest factor with misses under 1% at 1 ms: {best}')
    return rows
