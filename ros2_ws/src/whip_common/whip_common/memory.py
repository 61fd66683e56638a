"""
What a node process's heap gives back to the system (glibc's malloc; elsewhere, nothing).

glibc serves a block of its mmap threshold or more with a mapping of its own, unmapped
when it is freed, but it raises that threshold to the largest such block freed (up to
32 MB). After that, large blocks (a strike's 7-15 MB sweeps, a peer's 1.9 MB frames) come
from the heaps of its per-thread arenas and stay there once freed: the optimiser went from
273 to 469 MB over ten one-throw strikes over the nodes. A fixed threshold keeps the
mapping (the optimiser's, whose threads allocate them; not the plant's real-time loop).
With it, and a strike that lets go of its caller's callbacks, the optimiser stayed at
208-220 MB over the same ten strikes.
"""
import ctypes

MMAP_THRESHOLD = 1 << 20        # bytes: a block this large is mapped, and unmapped when freed
M_MMAP_THRESHOLD = -3           # mallopt's parameter (malloc.h)


def _libc():
    try:
        return ctypes.CDLL(None)
    except OSError:
        return None


def map_large_blocks() -> None:
    """Fix malloc's mmap threshold at MMAP_THRESHOLD for this process (see the module)."""
    libc = _libc()
    if libc is not None and hasattr(libc, 'mallopt'):
        libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)


def give_back_freed_memory() -> None:
    """
    Hand the heap freed since to the system (glibc's malloc_trim), after an oversized message.

    The copies rclpy made of a peer's 5 MB movement (100,000 submovements) are freed once
    it is refused, but malloc keeps the pages: the controller stayed about 45 MB above its
    idle RSS after 20 of them.
    """
    libc = _libc()
    if libc is not None and hasattr(libc, 'malloc_trim'):
        libc.malloc_trim(0)
