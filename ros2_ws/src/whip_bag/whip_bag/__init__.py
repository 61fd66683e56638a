"""whip_bag: the bag recorder; `main` runs its node (`recorder`)."""
from whip_common.signals import run_main


def main() -> int:
    """Run the node, with Ctrl-C and SIGTERM recorded from before its imports."""
    return run_main('whip_bag.recorder_node')
