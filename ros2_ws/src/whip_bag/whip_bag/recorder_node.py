"""
whip_recorder: record the system's topics into a bag until SIGINT or SIGTERM.

Parameters: `topics` (default: all of the system's), `output_dir` (default runs/ at the
repository root), `bag_name` (default whip-<date>-<time>-<n>; a name, never a path).
"""
from rclpy.node import Node
from whip_common.node_main import run_node
from whip_common.output import runs_directory
from whip_common.parameters import declare_all, Spec

from .bag import bag_path, SYSTEM_TOPICS
from .recorder import Recorder

PARAMETERS = (
    Spec('topics', list(SYSTEM_TOPICS), "topics to record (of the system's)", read_only=True),
    Spec('output_dir', lambda: str(runs_directory()), 'directory of the new bag',
         read_only=True, in_config=False),
    Spec('bag_name', '', 'name of the new bag inside output_dir (a name, not a path; empty: '
         'whip-<date>-<time>-<n>)', read_only=True),
)


class RecorderNode(Node):
    """Records until shut down; log time follows use_sim_time, as ros2 bag record's."""

    def __init__(self, **node_options):
        """Open the bag named by the parameters and start recording."""
        super().__init__('whip_recorder', **node_options)
        declare_all(self, PARAMETERS)
        topics = self.get_parameter('topics').value
        unknown = [t for t in topics if t not in SYSTEM_TOPICS]
        if unknown:
            raise ValueError(f'unknown topics {unknown}: choose from {list(SYSTEM_TOPICS)}')
        output_dir = self.get_parameter('output_dir').value
        name = self.get_parameter('bag_name').value or None
        path = bag_path(output_dir, name)
        self.recorder = Recorder(self, path, {t: SYSTEM_TOPICS[t] for t in topics})
        clock = 'simulation' if self.get_parameter('use_sim_time').value else 'wall'
        self.get_logger().info(f'recording {", ".join(topics)} into {path} '
                               f'(log time: {clock} time)')

    def stop(self):
        """Close the bag."""
        count = self.recorder.stop()
        self.get_logger().info(f'wrote {count} messages to {self.recorder.path}')


def main(args=None):
    """Record until Ctrl-C or SIGTERM, then close the bag."""
    return run_node(RecorderNode, args, stop=RecorderNode.stop)
