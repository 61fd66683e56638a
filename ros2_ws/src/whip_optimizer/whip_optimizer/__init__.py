"""whip_optimizer: the optimiser; `main` runs its node (`optimiser_node`)."""
from whip_common.signals import run_main


def main() -> int:
    """Run the node, with Ctrl-C and SIGTERM recorded from before its imports."""
    return run_main('whip_optimizer.optimiser_node')
