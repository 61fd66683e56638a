"""Child processes that do not outlive their parent."""
import ctypes
import signal

PR_SET_PDEATHSIG = 1            # prctl(2): the signal a child gets when its parent dies
_LIBC = ctypes.CDLL(None, use_errno=True)


def die_with_parent(sig=signal.SIGTERM) -> None:
    """Ask Linux to send this process `sig` when its parent dies, even by SIGKILL."""
    _LIBC.prctl(PR_SET_PDEATHSIG, sig)
