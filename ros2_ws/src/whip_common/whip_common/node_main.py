"""
Every node's main: one order of start, spin and stop for all of the system's nodes.

rclpy runs without its own signal handler, and SIGTERM is taken as Ctrl-C: rclpy's handler
shuts the context down first, under a running callback, and destroying a service after
that crashed a process now and then on a loaded machine (a segmentation fault). The node
is made from its parameters (`make_node`: a refused value ends the start with status 2),
the executor is spun in slices of WAKE_EVERY (Python runs a signal's handler when the main
thread leaves the executor's wait), and on Ctrl-C, SIGTERM (held while the node starts) or
a failure the node's own `stop` runs (a search ended, a bag closed), then the executor is
shut down, the node destroyed, and only then the context.

A signal is also recorded, not only raised: a KeyboardInterrupt raised inside rclpy's C++
(a pybind11 cast calling back into Python) comes out as a RuntimeError ("Unable to convert
call argument"), which a callback answering its caller whatever went wrong takes. A plant
signalled mid-episode went on serving until it was killed.
"""
from contextlib import contextmanager
import signal
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .parameters import make_node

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
    with _held_signals() as came:       # a node that exists is always stopped by its `stop`
        node = make_node(make)
        if node is not None:
            executor = make_executor()
            executor.add_node(node)
    if node is None:
        rclpy.try_shutdown()
        return 2
    try:
        while not came and rclpy.ok(context=node.context) and not _ended(node):
            executor.spin_once(timeout_sec=WAKE_EVERY)       # a failure shuts the context down
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        try:
            if stop is not None:
                stop(node)
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
            _on_signals(signal.default_int_handler)
    return getattr(node, 'exit_status', 0)


@contextmanager
def _held_signals():
    """
    Hold Ctrl-C and SIGTERM while a node starts; yield the list of those that came.

    Raised in the middle of a node's constructor, KeyboardInterrupt would leave work it had
    started (a recorder's thread, an open bag) with no `stop`: a recorder signalled while
    still starting, on a loaded machine, exited without closing its bag. Once it has
    started, a signal interrupts the node and is still recorded in the list.
    """
    came = []
    _on_signals(lambda signum, _: came.append(signum))
    try:
        yield came
    finally:
        _on_signals(lambda signum, _: _interrupt(came, signum))


def _interrupt(came, signum):
    """Record the signal for the spin loop, then interrupt what the main thread runs."""
    came.append(signum)
    raise KeyboardInterrupt


def _on_signals(handler):
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, handler)


def _ended(node) -> bool:
    ends_at = getattr(node, 'ends_at', None)
    return ends_at is not None and time.monotonic() >= ends_at
