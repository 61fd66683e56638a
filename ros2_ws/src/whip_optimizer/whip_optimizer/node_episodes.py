"""
Episodes run by the plant and controller nodes, called through their services.

The calling node must be spun by an executor in another thread (the optimiser node's
multi-threaded executor, or a background thread in the `whip` command): calls wait on an
event, not by spinning. Names are relative (`whip_plant/run_episode`), so they resolve in
the caller's namespace or the one given, and can be remapped.
"""
import threading
import time

from rcl_interfaces.srv import GetParameters
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.parameter import parameter_value_to_python
from whip_common.episodes import EpisodeFailed, GUARD_TRIPPED, GuardTripped, PLANT_KEYS
from whip_common.liveliness import CONFIRMED_IN_ANY_CASE, PeerWatch
from whip_common.movement import Movement
from whip_common.movement_message import to_message
from whip_common.services import call, lifecycle_state, resolve, ServiceFailed
from whip_common.system_key import sign_movement, system_key, SystemKeyError
from whip_msgs.srv import RunEpisode, SetMovement
from whip_search.episode_result import EpisodeResult, l_star

PLANT = 'whip_plant'
CONTROLLER = 'impedance_controller'
SET_MOVEMENT_TIMEOUT = 10.0   # s: a trivial call, re-sent every 0.5 s until answered
# EpisodeResult fields copied from the message as they are.
RESULT_FIELDS = ('hit', 'closest_node', 'closest_time', 'unstable', 'steps', 'wall_s',
                 'end_time', 'dropped_messages', 'deadline_misses', 'longest_miss_run',
                 'latency_p50_us', 'latency_p99_us', 'latency_p999_us', 'latency_max_us',
                 'real_time_factor', 'physics_us', 'publish_us')


class NodeEpisodes:
    """`run(movement, xyz)` like EpisodeRunner.run, over the distributed system."""

    backend = 'nodes'

    def __init__(self, node, control_period: float = 0.0, duration: float = 0.0,
                 timeout_s: float = 300.0, namespace: str = '', realtime_factor: float = -1.0,
                 command_delay_ticks: int = -1, restart_timeout: float = 0.0, report=None,
                 interrupted=None):
        """
        Clients of the pair in `namespace` (default: the caller's, e.g. '/worker1').

        `control_period` 0 is the plant's parameter, read once (`resolve_control_period`)
        so that a search records the period its episodes run at. `realtime_factor`: -1
        lockstep (deterministic: searches use it), 0 the plant's parameter, > 0 the wall
        clock at that factor. `command_delay_ticks` -1 is the plant's parameter.
        The pair's liveliness is watched: an episode whose plant or controller dies fails
        within a second, naming it; with `restart_timeout` > 0 the episode waits that long
        for the node to come back (a respawn) and active, and runs again (episodes are
        deterministic, so the search goes on as if uninterrupted). `report(line)` hears of
        deaths and returns; `interrupted()`, if given, gives a reason to end a pending call
        now (the caller shuts down).
        """
        self.realtime_factor, self.command_delay_ticks = realtime_factor, command_delay_ticks
        self.restart_timeout, self._report = restart_timeout, report or (lambda line: None)
        self._interrupted = interrupted or (lambda: None)
        group = ReentrantCallbackGroup()
        self._node, self.namespace = node, namespace
        self._names = {name: name if not namespace else resolve(name, namespace)
                       for name in (PLANT, CONTROLLER)}
        self._watch = PeerWatch(node, list(self._names.values()))
        self._deaths = {}
        self._plant = node.create_client(RunEpisode, f'{self._names[PLANT]}/run_episode',
                                         callback_group=group)
        self._controller = node.create_client(
            SetMovement, f'{self._names[CONTROLLER]}/set_movement', callback_group=group)
        self.control_period, self.duration, self.timeout_s = control_period, duration, timeout_s

    def check_active(self, timeout_s: float = 10.0) -> None:
        """
        Raise EpisodeFailed naming the plant or controller that is not active.

        Each must also be heard alive by the watch: a death before its announcement is
        heard would go unnoticed (the watch is new at a first search).
        """
        for name in self._names.values():
            try:
                state = lifecycle_state(self._node, name, timeout_s)
            except ServiceFailed as error:
                raise EpisodeFailed(f'{name} is not running ({error})') from None
            if state == 'finalized':
                raise EpisodeFailed(f'{name} is finalized (shut down): start it again '
                                    '(`whip up --respawn` does)')
            if state != 'active':
                raise EpisodeFailed(f'{name} is {state}, not active: activate it (`whip up` '
                                    f'does; or ros2 lifecycle set {name} activate)')
            if self._watch.wait_alive([name], timeout_s):
                raise EpisodeFailed(f'{name} is active but its announcement ({name}/alive) '
                                    f'was not heard within {timeout_s:g} s')

    def plant_parameter(self, name: str, timeout_s: float = 10.0):
        """Return the current value of one of the plant's parameters."""
        client = self._node.create_client(GetParameters,
                                          f'{self._names[PLANT]}/get_parameters')
        try:
            answer = _call(client, GetParameters.Request(names=[name]), timeout_s)
        finally:
            self._node.destroy_client(client)
        return parameter_value_to_python(answer.values[0])

    def resolve_control_period(self) -> float:
        """Return the control period episodes run at: the one asked for, else the plant's."""
        if not self.control_period:
            self.control_period = self.plant_parameter('control_period')
        return self.control_period

    def run(self, movement, xyz) -> EpisodeResult:
        """
        One episode: the movement to the controller, then the plant's episode.

        Run again once a plant or controller that died during it is back (restart_timeout).
        """
        while True:
            self._deaths = self._watch.deaths()
            try:
                return self._run_once(movement, xyz)
            except EpisodeFailed as failure:
                if not self.restart_timeout:
                    raise
                # The plant's command timeout can end the episode before the dead
                # controller's liveliness lapse is confirmed: wait for it that long.
                dead = self._watch.wait_for_death(self._deaths, CONFIRMED_IN_ANY_CASE + 0.5)
                if not dead:
                    raise
                self._report(f'{", ".join(dead)} stopped during an episode ({failure}); '
                             f'waiting up to {self.restart_timeout:g} s for a restart')
                self._wait_for_restart(dead)

    def _run_once(self, movement, xyz) -> EpisodeResult:
        set_movement = SetMovement.Request()
        to_message(movement, set_movement.movement)
        try:
            stamp_ns, signature = sign_movement(system_key(), movement)
        except SystemKeyError as error:
            raise EpisodeFailed(str(error)) from None
        set_movement.stamp_ns, set_movement.signature = stamp_ns, list(signature)
        answer = _call(self._controller, set_movement, SET_MOVEMENT_TIMEOUT, resend_every=0.5,
                       gone=self._gone)
        if not answer.success:
            raise EpisodeFailed(f'controller refused the movement: {answer.message}')
        controller_sha256 = answer.controller_sha256
        request = RunEpisode.Request(target=[float(v) for v in xyz], duration=self.duration,
                                     control_period=self.control_period,
                                     realtime_factor=self.realtime_factor,
                                     command_delay_ticks=self.command_delay_ticks)
        to_message(movement, request.movement)
        answer = _call(self._plant, request, self.timeout_s, gone=self._gone)
        if answer.message.startswith(GUARD_TRIPPED):
            tripped = GuardTripped(answer.message)
            tripped.result = result_of(answer.result, controller_sha256)
            raise tripped
        if not answer.success:
            raise EpisodeFailed(f'plant episode failed: {answer.message}')
        return result_of(answer.result, controller_sha256)

    @property
    def node(self):
        """Return the node the clients belong to."""
        return self._node

    def _gone(self):
        """Why a pending call will get no answer: the plant or controller died; or None."""
        reason = self._interrupted()
        if reason:
            return reason
        dead = self._watch.died_since(self._deaths)
        return f'{" and ".join(dead)} stopped (its liveliness lapsed)' if dead else None

    def _wait_for_restart(self, names) -> None:
        """Until the dead nodes are alive and active again; EpisodeFailed after the timeout."""
        deadline = time.monotonic() + self.restart_timeout
        missing = self._watch.wait_alive(names, self.restart_timeout)
        if missing:
            raise EpisodeFailed(f'{missing[0]} stopped and did not come back within '
                                f'{self.restart_timeout:g} s')
        while True:
            try:
                self.check_active(timeout_s=max(deadline - time.monotonic(), 0.5))
                break
            except EpisodeFailed:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        # A request sent before the new node's service matched this client is lost (the dead
        # one still counts as matched until its participant lease ends): a dry run, re-sent
        # until answered, makes sure the next episode's request arrives.
        probe = RunEpisode.Request(target=[0.0, 0.0, 0.0], dry_run=True)
        _call(self._plant, probe, max(deadline - time.monotonic(), 1.0), resend_every=0.5)
        self._report(f'{", ".join(names)} back and active: running the episode again')


def result_of(message, controller_sha256: str) -> EpisodeResult:
    """Return the EpisodeResult of a whip_msgs/EpisodeResult and the controller's gains hash."""
    provenance = {key: getattr(message, key) for key in PLANT_KEYS}
    provenance['controller_sha256'] = controller_sha256
    return EpisodeResult(l_star=l_star(message.hit, message.closest_distance),
                         **{name: getattr(message, name) for name in RESULT_FIELDS},
                         provenance=provenance)


def _call(client, request, timeout_s, resend_every=None, gone=None):
    try:
        return call(client, request, timeout_s, resend_every, gone)
    except ServiceFailed as error:
        raise EpisodeFailed(str(error)) from None


class NodeEpisodePool:
    """
    Spread independent episodes over plant and controller pairs in `namespaces`.

    One thread per pair; `map(jobs)` returns results in job order, as a serial run would.
    """

    def __init__(self, node, namespaces, control_period: float = 0.0):
        self._workers = [NodeEpisodes(node, control_period=control_period, namespace=ns)
                         for ns in namespaces]

    def check_active(self) -> None:
        """Raise EpisodeFailed naming the first pair whose plant or controller is not active."""
        for worker in self._workers:
            worker.check_active()

    def run_all(self, jobs):
        from concurrent.futures import ThreadPoolExecutor
        jobs = list(jobs)
        results = [None] * len(jobs)
        queue = list(enumerate(jobs))
        lock = threading.Lock()

        def work(episodes):
            while True:
                with lock:
                    if not queue:
                        return
                    index, (movement, xyz) = queue.pop(0)
                if not isinstance(movement, Movement):
                    movement = Movement.from_params(movement)
                results[index] = episodes.run(movement, xyz)

        with ThreadPoolExecutor(len(self._workers)) as threads:
            for future in [threads.submit(work, w) for w in self._workers]:
                future.result()
        return results
