"""
Every node's main: one order of start, spin and stop for all of the system's nodes.

rclpy runs without its own signal handler, and SIGTERM is taken as Ctrl-C: rclpy's handler
shuts the context down first, under a running callback, and destroying a service after
that crashed a process now and then on a loaded machine (a segmentation fault). The node
is made from its parameters (`make_node`: a refused value ends the start with status 2),
the executor is spun in slices of WAKE_EVERY (Python runs a signal's handler when the main
thread leaves the executor's wait), and on Ctrl-C, SIGTERM or a failure the node's own
`stop` runs (a search ended, a bag closed), then the executor is shut down, the node
destroyed, and only then the context.

A signal is recorded, never raised (whip_common.signals: each node package's executable
records them before its imports): the spin loop ends on it, and a callback that runs long
(the plant's episode) asks `signalled()` and ends. Raised as KeyboardInterrupt it came
wherever the main thread was, often inside rclpy, and came out as something else: through a
pybind11 cast a RuntimeError, which the plant's episode service answered as a failed episode
(the plant went on serving until it was killed); out of a C function a SystemError (a
controller's traceback and status 1); in a Task's constructor a half-made Task (an
optimiser's traceback). Recorded, a signal cannot cut a node's constructor short (a recorder
that had opened its bag would exit without closing it), nor its `stop`.
"""
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .parameters import make_node
from .signals import record, restore, signalled

# s: how soon a node spun in slices, without rclpy's signal handler, sees a signal
WAKE_EVERY = 0.2
SHUT_DOWN_STATUS = 3            # the exit status of a node ended by its lifecycle's shutdown


def run_node(make, args=None, make_executor=SingleThreadedExecutor, stop=None) -> int:
    """
    Run the node `make()` returns until Ctrl-C, SIGTERM or its failure; its exit status.

    `make_executor()` makes the executor once rclpy is initialised; `stop(node)` runs
    before the node is destroyed. The status is the node's `exit_status` (1 after a
    failure, SHUT_DOWN_STATUS after a lifecycle shutdown; 0 for a node without one), or 2
    when its parameters are refused. A node with an `ends_at` (time.monotonic) is spun
    until then.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    record()    # the executable already has: a signal that came since ends the node at once
    node = make_node(make)
    if node is None:
        rclpy.try_shutdown()
        return 2
    executor = make_executor()
    executor.add_node(node)
    try:
        while not signalled() and rclpy.ok(context=node.context) and not _ended(node):
            executor.spin_once(timeout_sec=WAKE_EVERY)       # a failure shuts the context down
    except ExternalShutdownException:
        pass
    finally:
        try:
            if stop is not None:
                stop(node)
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
            restore()
    return getattr(node, 'exit_status', 0)


def _ended(node) -> bool:
    ends_at = getattr(node, 'ends_at', None)
    return ends_at is not None and time.monotonic() >= ends_at
