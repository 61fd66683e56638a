"""
A driver's real-time setup: SCHED_FIFO, CPU affinity, locked memory, a frozen collector.

As ros2_control's controller_manager does for its loop (thread priority 50, cpu_affinity,
lock_memory). Scheduling and affinity are inherited by threads created afterwards, so the
launcher sets them in a node's process before it starts (the middleware's threads inherit
them); a node applies them again at configure to every thread it already has (when started
by `ros2 run` or a launch file). Where the process may not (no CAP_SYS_NICE, a container's
limits), the step is skipped with a warning and normal scheduling stays.
"""
import ctypes
import gc
import os

from .parameters import names, Spec, values

MCL_CURRENT, MCL_FUTURE = 1, 2
_LIBC = ctypes.CDLL(None, use_errno=True)
# A driver's setup, applied at configure: the parameters of the plant and the controller.
SETUP = (
    Spec('realtime_priority', 0, 'SCHED_FIFO priority set at configure for every thread of the '
         'process (0: normal scheduling); a warning where not permitted', (0, 99),
         at_configure=True),
    Spec('cpu', -1, 'the CPU the process runs on, set at configure (-1: any)', (-1, 1023),
         at_configure=True),
    Spec('lock_memory', False, 'lock the process memory at configure (mlockall)',
         at_configure=True),
    Spec('freeze_gc', False, 'freeze the garbage collector after configure and keep it from '
         'collecting while serving', at_configure=True),
)
SETUP_PARAMETERS = names(SETUP)


def _threads() -> list:
    """Return the ids of this process's threads."""
    try:
        return [int(tid) for tid in os.listdir('/proc/self/task')]
    except OSError:
        return [0]


def set_scheduling(priority: int = 0, cpu: int = -1, all_threads: bool = True) -> list:
    """
    SCHED_FIFO at `priority` (0: leave it) and affinity to `cpu` (-1: leave it).

    Applied to every thread of the process (or the calling one only); returns warnings.
    """
    warnings = []
    threads = _threads() if all_threads else [0]
    if cpu >= 0:
        try:            # the calling thread first: the kernel says whether the CPU may be used
            os.sched_setaffinity(0, {cpu})
        except OSError:
            warnings.append(f'CPU {cpu} is not available to this process '
                            f'({sorted(os.sched_getaffinity(0))}): affinity unchanged')
        else:
            place_threads({cpu}, threads)
    if priority > 0:
        try:
            for tid in threads:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
        except PermissionError:
            warnings.append(f'SCHED_FIFO priority {priority} is not permitted here (needs '
                            'CAP_SYS_NICE or an rtprio limit): normal scheduling')
        except OSError as error:
            warnings.append(f'SCHED_FIFO priority {priority} refused ({error.strerror}): '
                            'normal scheduling')
    return warnings


def place_threads(cpus, threads=None) -> None:
    """Run the process's threads (every one, or `threads`) on the CPUs `cpus`."""
    for tid in _threads() if threads is None else threads:
        _quietly(os.sched_setaffinity, tid, cpus)


def lock_memory() -> list:
    """mlockall: no page of the process is paged out (or faulted in later); warnings."""
    if _LIBC.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        errno = ctypes.get_errno()
        return [f'locking memory failed ({os.strerror(errno)}; RLIMIT_MEMLOCK?): not locked']
    return []


def _quietly(function, *args):
    try:
        function(*args)
    except OSError:
        pass                        # a thread that ended meanwhile


class FrozenCollector:
    """
    The garbage collector frozen after configure and kept from collecting in episodes.

    `freeze()` moves every object alive after configure out of the collector's sight;
    `with collector.paused():` around an episode disables collection, which runs again
    (and catches up) between episodes.
    """

    def __init__(self):
        """Not frozen: the collector runs as usual."""
        self.enabled = False

    def freeze(self) -> None:
        """Collect once, then freeze what is left."""
        gc.collect()
        gc.freeze()
        self.enabled = True

    def pause(self) -> None:
        """No collection until `resume` (an episode starts)."""
        if self.enabled:
            gc.disable()

    def resume(self) -> None:
        """Collect again (an episode ended)."""
        if self.enabled:
            gc.enable()


def apply_setup(node, collector: FrozenCollector) -> None:
    """
    Apply the node's real-time setup parameters; log a warning for each step refused.

    The collector is frozen last (call it at the end of configure).
    """
    setup = values(node, SETUP_PARAMETERS)
    warnings = set_scheduling(setup['realtime_priority'], setup['cpu'])
    if setup['lock_memory']:
        warnings += lock_memory()
    for warning in warnings:
        node.get_logger().warning(warning)
    if setup['freeze_gc']:
        collector.freeze()
