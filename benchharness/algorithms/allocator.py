"""``retain_freed_memory``: an opt-in allocator setting for long runs at n >= 10^5.

An iteration allocates a few length-n temporaries (a product's output, the threshold's
scratch) and frees them. glibc returns freed memory at the top of its heap to the system
once it exceeds a trim threshold that it sizes after the blocks it has seen, and the
next iteration's allocation faults the same pages in again: at n = 10^5 that
page-faulting cost as much as a third of the two fast transforms of an iteration.
:func:`retain_freed_memory` fixes glibc's thresholds (``mallopt``: blocks up to 32 MiB
from the heap, up to 256 MiB of free heap kept), so the temporaries are reused instead
(the process keeps its peak memory mapped). Values do not change.

It changes the whole process, so nothing in the library calls it on a caller's behalf:
the runner calls it at the start of each worker process (a process of its own, ended
after its job), the benchmarks at their start; a user's own long run may call it too.
A ``MALLOC_*`` environment setting of the user's, or another C library, is left alone.
"""

from __future__ import annotations

import ctypes
import os
import platform

__all__ = ["retain_freed_memory"]

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters
_done = False


def retain_freed_memory() -> bool:
    """Keep freed heap memory for reuse in this process (glibc only; module notes).

    Returns whether the thresholds are set (False: not glibc, a ``MALLOC_*`` setting of
    the environment wins, or mallopt is not available). Once per process.
    """
    global _done
    if _done:
        return True
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc" or any(
        k in os.environ for k in ("MALLOC_TRIM_THRESHOLD_", "MALLOC_MMAP_THRESHOLD_",
                                  "MALLOC_TOP_PAD_")
    ):
        return False
    try:
        libc = ctypes.CDLL(None)
        # the mmap threshold first: setting either one stops glibc's own sizing of both
        ok = libc.mallopt(_M_MMAP_THRESHOLD, 32 * 2**20) and libc.mallopt(
            _M_TRIM_THRESHOLD, 256 * 2**20)
    except (OSError, AttributeError):
        return False
    _done = bool(ok)
    return _done
