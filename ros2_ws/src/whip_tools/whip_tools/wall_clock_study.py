"""
The second strike study's wall-clock column: its cases thrown over the nodes, as a robot's.

For each whip of the column's cases: `whip up --realtime --mocap --whip` (the plant at
1 kHz of wall time with a driver's setup, the controller, the optimiser planning on two
processes, the motion capture stand-in), then a /strike goal per case into the case's log
in logs/strike2-wall/ (a finished log is skipped, an interrupted one resumed), then the
nodes stopped. beyond_strike.py reads the logs; docs/beyond/strike-protocol-2.md says why.
"""
from pathlib import Path


def run_wall_clock(log_dir: Path, report=print) -> int:
    """Run the column's cases not finished; return how many ran."""
    from whip_analysis import strike_cases
    from whip_analysis.beyond_strike import (
        case_log,
        finished_result,
        reference,
        study2_cases,
        STUDY2_DIRS,
        wall_cases,
    )
    from whip_search.evaluation_log import compress_logs
    cells = reference(log_dir, lambda function, jobs: [function(job) for job in jobs])
    drawn = study2_cases(cells)
    if drawn is None:
        raise RuntimeError('the second study is not drawn yet: freeze its method first '
                           '(docs/beyond/strike-protocol-2.md)')
    directory = log_dir / STUDY2_DIRS['wall']
    directory.mkdir(parents=True, exist_ok=True)
    todo = [(t, label, factors) for t, label, factors in wall_cases(drawn[2])
            if finished_result(case_log(directory, t, label), strike_cases.MAX_THROWS) is None]
    for label in dict.fromkeys(label for _, label, _ in todo):
        factors = next(f for _, name, f in todo if name == label)
        targets = [t for t, name, _ in todo if name == label]
        report(f'wall clock: whip {label}, {len(targets)} cases ...')
        _run_whip(directory, factors, targets, label, report)
    compress_logs(directory)
    return len(todo)


def _run_whip(directory: Path, factors: dict, targets, label: str, report) -> None:
    """Bring the system up with one whip and strike each target on it."""
    from whip_analysis import strike_cases
    from whip_analysis.beyond_strike import case_log, PLANNING_WORKERS
    from whip_common.output import runs_directory
    from whip_msgs.action import Strike
    from whip_search.evaluation_log import log_exists
    from whip_strike.simulator import whip_of

    from .launcher import MOCAP, node_parameters, NodeProcesses, NODES
    from .ros_client import ActionGoal, ros_node
    parameters = node_parameters(control_period=strike_cases.STUDY2_PERIOD, realtime=1.0,
                                 mocap=True, whip=whip_of(factors))
    parameters['whip_optimizer'] = {'output_dir': str(directory),
                                    'planning_workers': PLANNING_WORKERS}
    logs = runs_directory() / f'wall-clock-study-{label}'        # the nodes' output
    with NodeProcesses(parameters, nodes=NODES + (MOCAP,), log_dir=logs) as _, \
            ros_node('whip_wall_study') as node:
        for target in targets:
            log = case_log(directory, target, label)
            goal = Strike.Goal(target=0, target_xyz=list(target.xyz),
                               max_throws=strike_cases.MAX_THROWS, log_name=log.name,
                               resume=log_exists(log))
            action = ActionGoal(node, Strike, 'strike', goal, report=report)
            try:
                answer = action.run()
            finally:
                action.destroy()
            report(f'  {target.name} on {label}: {"hit" if answer.hit else "no hit"} after '
                   f'{answer.throws} throws ({answer.message})')
