"""
Ctrl-C and SIGTERM recorded, never raised, from before a node's imports to its end.

A node's executable (the `main` of each node package) records them before it imports its
node's module (rclpy and MuJoCo: most of a second), so that a signal meanwhile ends the
process quietly with status 0 rather than with a KeyboardInterrupt's traceback;
whip_common.node_main.run_node then spins until `signalled()`. No rclpy here: this module
is what the executable imports first.
"""
import faulthandler
import importlib
import signal

_came = []                      # the signals that came: one process, one node


def record() -> None:
    """Record Ctrl-C and SIGTERM from now on (each is one more `signalled()`)."""
    _on_signals(lambda signum, _: _came.append(signum))


def restore() -> None:
    """Raise Ctrl-C and SIGTERM as KeyboardInterrupt again, as Python does."""
    _on_signals(signal.default_int_handler)


def signalled() -> bool:
    """Whether Ctrl-C or SIGTERM came since they were recorded: a long callback's cue to end."""
    return bool(_came)


def run_main(module: str) -> int:
    """
    Import a node's `module`, the signals recorded; its `main()`, or 0 if one came.

    A crash in C (a segmentation fault in rclpy or MuJoCo) prints every thread's Python
    traceback to stderr, the node's log, before the process dies: otherwise it dies silent.
    """
    faulthandler.enable()
    record()
    main = importlib.import_module(module).main
    return 0 if _came else main()


def _on_signals(handler) -> None:
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, handler)
