"""whip_mocap: the motion capture stand-in; `main` runs its node (`mocap_node`)."""
from whip_common.signals import run_main


def main() -> int:
    """Run the node, with Ctrl-C and SIGTERM recorded from before its imports."""
    return run_main('whip_mocap.mocap_node')
