"""whip_controller: the impedance controller; `main` runs its node (`impedance_controller`)."""
from whip_common.signals import run_main


def main() -> int:
    """Run the node, with Ctrl-C and SIGTERM recorded from before its imports."""
    return run_main('whip_controller.controller_node')
