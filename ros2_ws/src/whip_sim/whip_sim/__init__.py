"""whip_sim: the MuJoCo plant; `main` runs its node (`plant_node`)."""
from whip_common.signals import run_main


def main() -> int:
    """Run the node, with Ctrl-C and SIGTERM recorded from before its imports."""
    return run_main('whip_sim.plant_node')
