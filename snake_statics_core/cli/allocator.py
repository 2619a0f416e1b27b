"""Process-wide allocator setting for batched solves (called by the command line and the node, once).

A batched residual of 4096 samples allocates about 30 MB of numpy
temporaries. glibc serves blocks that large by mmap and returns them to the
operating system when they are freed, so the next residual page-faults the
same memory in again: measured here, that was 40 % of a batched residual's
time (22 ms -> 12 ms for 4096 samples of the 12-link robot). Raising
glibc's mmap and trim thresholds keeps freed blocks in the heap for reuse.
The peak resident memory is unchanged (the blocks are reused, not added).

Elsewhere than glibc (macOS, musl) nothing is changed.
"""

from __future__ import annotations

import ctypes
import platform

__all__ = ["keep_freed_memory"]

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_MMAP_THRESHOLD = 256 << 20     # blocks up to this size come from the heap
_TRIM_THRESHOLD = 512 << 20     # free memory at the heap's top returned to the OS beyond this


def keep_freed_memory() -> bool:
    """Keep freed large blocks in the process for reuse (glibc ``mallopt``); True if applied."""
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        return bool(libc.mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD)
                    and libc.mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD))
    except (OSError, AttributeError):
        return False
