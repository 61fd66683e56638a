"""
whip_optimizer: searches and strikes over episodes of the plant and controller nodes.

What it serves, one module each (one search at a time: a goal or a call that comes while
one runs is refused at once, the service answering why):
- action and service `optimise` (optimise_server.py): one target's search, DIRECT-L over
  the study's movement unless a request names another optimiser or primitive; feedback
  per evaluation, progress on `optimise/progress`;
- action `campaign` (campaign_server.py): several targets in one run;
- action `strike` (strike_server.py): a strike planned on this node's model and adapted
  on the plant, throw by throw.
Every episode goes into a JSON-lines log in `output_dir`; cancel stops before the next
episode. The "inprocess" backend of `optimise` runs the same search without the other nodes.
"""
import threading
import time

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from whip_common.liveliness import announce
from whip_common.memory import map_large_blocks
from whip_common.node_main import run_node
from whip_common.output import runs_directory
from whip_common.parameters import accept, check_declared, declare_all, names, refuse, Spec, values
from whip_strike.strike import MAX_WORKERS

from .campaign_server import campaign_server
from .goal_server import SearchSlot
from .node_episodes import NodeEpisodes
from .optimise_server import OptimiseServer
from .strike_server import strike_server

# The optimiser's parameters, read when a search starts (output_dir: at the node's start).
PARAMETERS = (
    Spec('episode_timeout', 300.0, 'wall time (s) one episode may take before the search '
         'fails; applies from the next search', (1.0, 3600.0)),
    Spec('output_dir', lambda: str(runs_directory()), 'where evaluation logs and bags are '
         'written (requests name files inside it, never a path); read only: set at start',
         read_only=True, in_config=False),
    Spec('restart_timeout', 0.0, 'wall time (s) a search waits for a plant or controller that '
         'died during an episode to come back and active (a respawn), then runs the episode '
         'again; 0: the search ends at once; applies from the next search', (0.0, 600.0)),
    Spec('worker_namespaces', [''], 'namespaces of the plant and controller pairs of the '
         'nodes backend: episodes go to the first, a CMA-ES generation is spread over all '
         '([""]: the pair beside this node); applies from the next search'),
    Spec('planning_workers', 1, "processes a strike plans on (a gradient's simulated "
         'episodes, the throws a whip is fitted to, side by side; the plans are the same with '
         'any number); applies from the next strike', (1, MAX_WORKERS)),
)


class OptimiserNode(Node):
    """The optimiser's parameters, its search slot, and the servers that share them."""

    def __init__(self, **node_options):
        """Declare the parameters, then serve (see the module's docstring)."""
        super().__init__('whip_optimizer', **node_options)
        declare_all(self, PARAMETERS)
        self.add_on_set_parameters_callback(_check_parameters)
        check_declared(self, _check_parameters)
        self.callback_group = ReentrantCallbackGroup()
        self.slot = SearchSlot()
        self.shutting_down = threading.Event()
        self._episode_clients = {}
        self.servers = [OptimiseServer(self), campaign_server(self), strike_server(self)]
        self._alive = announce(self)

    def settings(self) -> dict:
        """Return the parameters a search reads when it starts."""
        return values(self, names(PARAMETERS))

    def pair_episodes(self, settings: dict, control_period: float,
                      realtime_factor: float = -1.0) -> NodeEpisodes:
        """
        Return the episodes of the first plant and controller pair, checked active.

        EpisodeFailed naming the node that is not; the control period is the one asked
        for, else the plant's, read once. `realtime_factor` -1 runs them in lockstep (a
        search's), 0 on the plant's own clock (a strike's throws, as a robot's are).
        """
        namespace = next((n for n in settings['worker_namespaces'] if n), '')
        key = (namespace, settings['episode_timeout'])
        if key not in self._episode_clients:
            self._episode_clients[key] = NodeEpisodes(
                self, timeout_s=settings['episode_timeout'], namespace=namespace,
                interrupted=self._stopping, report=lambda line: self.get_logger().warning(line))
        episodes = self._episode_clients[key]
        episodes.check_active()
        episodes.restart_timeout = settings['restart_timeout']
        episodes.realtime_factor = realtime_factor
        episodes.control_period = control_period
        episodes.resolve_control_period()
        return episodes

    def stop_searches(self, timeout_s: float = 3.0) -> None:
        """Stop a running search before its next episode (or pending call) and wait for it."""
        self.shutting_down.set()
        deadline = time.monotonic() + timeout_s
        while self.slot.holder is not None and time.monotonic() < deadline:
            time.sleep(0.01)

    def _stopping(self):
        """Why episode calls must end now (the node shuts down), or None."""
        return 'whip_optimizer is shutting down' if self.shutting_down.is_set() else None


def _check_parameters(parameters):
    """Refuse worker namespaces that are not ROS namespaces (or '' for this node's)."""
    from rclpy.validate_namespace import validate_namespace
    for parameter in parameters:
        if parameter.name == 'worker_namespaces':
            for namespace in parameter.value:
                try:
                    if namespace:
                        validate_namespace(namespace)
                except Exception as error:        # rclpy's InvalidNamespaceException
                    return refuse(f'worker namespace {namespace!r}: {error}')
    return accept()


def main(args=None):
    """
    Run the optimiser node until Ctrl-C or shutdown.

    Ctrl-C (SIGINT) stops a running search before the node goes (its goal aborted, its log
    complete), so nothing is done on a destroyed node. Its strikes' sweeps and any frames
    a peer floods it with are freed back to the system (whip_common.memory).
    """
    map_large_blocks()
    return run_node(OptimiserNode, args, lambda: MultiThreadedExecutor(num_threads=4),
                    stop=OptimiserNode.stop_searches)
