"""The heap kept between builds and frames (viewer.memory)."""

from __future__ import annotations

import platform

import pytest

from viewer import memory

GLIBC = platform.libc_ver()[0] == "glibc"


def test_keep_heap_is_set_once_under_glibc_and_told_to_child_processes():
    assert memory.keep_heap() is GLIBC and memory.keep_heap() is GLIBC
    env = memory.heap_environment()
    if GLIBC:
        assert env == {"MALLOC_MMAP_THRESHOLD_": str(memory.HEAP_MMAP_THRESHOLD),
                       "MALLOC_TRIM_THRESHOLD_": str(memory.HEAP_TRIM_THRESHOLD), "MALLOC_MMAP_MAX_": "0"}
    else:
        assert env == {}


ROUNDS = """
import resource, sys
import numpy as np
if sys.argv[1] == "kept":
    from viewer.memory import keep_heap
    assert keep_heap()
n = int(sys.argv[2])   # float64 elements of each of two arrays
faults = []
for _ in range(3):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    a = np.empty(n)
    a.fill(1.0)
    b = np.empty(n)
    b.fill(2.0)
    del a, b
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(faults[1] + faults[2])
"""


@pytest.mark.skipif(not GLIBC, reason="the heap is set under glibc only")
def test_memory_freed_by_one_build_is_not_faulted_in_again_by_the_next():
    """Arrays freed and allocated again, in a fresh process each: with the heap kept, the later
    rounds find their pages mapped; with glibc's own settings they fault them in again."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    env.pop("MALLOC_TRIM_THRESHOLD_", None)
    env.pop("MALLOC_MMAP_THRESHOLD_", None)

    env.pop("MALLOC_MMAP_MAX_", None)

    def later_faults(mode: str, n: int) -> int:
        out = subprocess.run([sys.executable, "-c", ROUNDS, mode, str(n)], capture_output=True, text=True, env=env,
                             timeout=120, check=True)
        return int(out.stdout.split()[-1])

    # two arrays of 24 MiB (under glibc's largest mmap threshold), and of 96 MiB (over it: a
    # level-4 build's largest)
    for n in (3 << 20, 12 << 20):
        plain, kept = later_faults("plain", n), later_faults("kept", n)
        assert plain > 200, plain          # (the test could tell a difference)
        assert kept < 0.1 * plain, (n, kept, plain)
