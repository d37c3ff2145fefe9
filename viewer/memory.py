"""The process's heap: memory freed by one plan build or frame kept for the next (glibc).

Building a plan allocates and frees arrays of tens to hundreds of MB (catmark_car at level 4: about
650 MB at its peak), and a frame drawn by Mesa's software rasteriser frees about 13 MB of binned
triangles.  glibc hands large blocks to the system with mmap and returns the free top of its heap
once more than its trim threshold (128 KiB at first, adapting only up to the largest block it has
unmapped so far) lies there; the next build or frame then faults every page in again, which is
zero-filled by the kernel.  Measured on the 2-core development machine (medians of repeated builds
in one process): a catmark_car plan at level 3 builds in 111 ms under glibc's own settings, 112 ms
with a 64 MiB trim threshold, 89 ms with the settings below; at level 4 in 408, 417 and 314 ms.  A
Suzanne L3 frame on llvmpipe took 45 ms where it faulted, 34 ms without.

So the command line sets the heap once, at start (``keep_heap``): every block comes from the heap
(no mmap of its own for large blocks: glibc's mmap threshold goes no higher than 32 MiB, and a
level-4 build allocates arrays of up to ~115 MB), and up to ``HEAP_TRIM_THRESHOLD`` of free memory
stays mapped.  Taking the largest blocks from the heap too made catmark_car's level-4 build 3-4%
faster again (medians 266 and 256 ms against 274 and 267, one process each); OpenSubdiv's timing
tool, given the same, did not change (274-287 against 275-280 ms).  The cost is memory: after a
large build the process keeps up to that much more than it uses until the next one.  The peak is
unchanged.  Other C libraries are left alone.
"""

from __future__ import annotations

import ctypes
import platform

HEAP_MMAP_THRESHOLD = 32 << 20     # glibc's largest (DEFAULT_MMAP_THRESHOLD_MAX on 64-bit systems)
HEAP_TRIM_THRESHOLD = 1 << 30      # free memory kept mapped: a level-4 build of a 2k-face model
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD, _M_MMAP_MAX = -1, -3, -4      # glibc's mallopt parameters (malloc.h)
_kept: list = []                                   # [True] once set in this process


def keep_heap() -> bool:
    """Set this process's heap as the module docstring says (glibc only; once per process).
    Whether it is set so now."""
    if _kept:
        return True
    if platform.libc_ver()[0] != "glibc":
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    # (M_MMAP_MAX 0: no block mmapped by itself; glibc still maps more heap with mmap where its
    # heap cannot grow)
    if (mallopt(_M_MMAP_THRESHOLD, HEAP_MMAP_THRESHOLD) and mallopt(_M_TRIM_THRESHOLD, HEAP_TRIM_THRESHOLD)
            and mallopt(_M_MMAP_MAX, 0)):
        _kept.append(True)
    return bool(_kept)


def heap_environment() -> dict:
    """The same settings as glibc's environment variables, for a child process measured beside this
    one (the bench's OpenSubdiv timing tool); empty where this process's heap is not set."""
    if not _kept:
        return {}
    return {"MALLOC_MMAP_THRESHOLD_": str(HEAP_MMAP_THRESHOLD), "MALLOC_TRIM_THRESHOLD_": str(HEAP_TRIM_THRESHOLD),
            "MALLOC_MMAP_MAX_": "0"}
