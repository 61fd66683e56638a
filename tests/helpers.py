"""What several test modules share that is not a fixture."""
from whip_optimizer.target_search import SearchSpec, TargetSearch
from whip_optimizer.workers import in_process_episodes


def local_search(target, budget, log_path, control_period=None, spec=SearchSpec(),
                 workers: int = 1, resume: bool = False, should_stop=None):
    """Return the in-process search the nodes' results are compared with."""
    with in_process_episodes(control_period, workers) as episodes:
        return TargetSearch(target=target, episodes=episodes, budget=budget, spec=spec,
                            log_path=log_path, resume=resume).run(should_stop=should_stop)
