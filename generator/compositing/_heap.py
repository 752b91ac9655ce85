"""Keep freed memory in the process's heap, so that a composite's arrays do not fault in fresh pages.

A composite allocates a few megabytes of full-frame arrays (its outputs and intermediates) and
frees them before the next one. glibc's malloc serves blocks above its mmap threshold with fresh
`mmap`s and gives the top of the heap back to the kernel above its trim threshold (its dynamic
thresholds follow the largest freed block: 1-2 MB arrays keep crossing them), so every composite
faulted in and zeroed its pages again: about 3,600 minor page faults per 640x480 production
composite, a quarter of its time on a loaded 2-core machine (`benchmarks/bench_composite.py
--production`). With an mmap threshold of 32 MB (glibc's largest) and a trim threshold of 1 GiB
the freed blocks are reused: about 50 faults per composite, the same peak memory (the heap holds
what the largest composite needed, as the mapped pages did).

`keep_freed_memory` sets both once per process (the settings are inherited by forked DataLoader
workers); elsewhere than glibc (macOS, musl: no `mallopt`, or one that ignores them) it does
nothing. `SYNTHHANDS_KEEP_HEAP=0` leaves malloc's defaults alone.
"""

from __future__ import annotations

import ctypes
import os

ENV = "SYNTHHANDS_KEEP_HEAP"
"""Environment variable: `0` leaves malloc's settings as they are."""
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's <malloc.h> parameter numbers
MMAP_THRESHOLD = 32 * 2**20  # glibc's upper bound for it on 64-bit systems
TRIM_THRESHOLD = 2**30

_STATE: dict = {}


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds, once per process; True when they were set (False:
    not glibc, refused, or `SYNTHHANDS_KEEP_HEAP=0`)."""
    if "done" not in _STATE:
        _STATE["done"] = _set_thresholds()
    return _STATE["done"]


def _set_thresholds() -> bool:
    if os.environ.get(ENV, "1").strip() == "0":
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # no C library symbol table, or no mallopt (macOS)
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    # the mmap threshold first: setting either one turns glibc's dynamic thresholds off
    return mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1 and mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
