"""`generator.compositing._heap`: after `keep_freed_memory`, freed blocks are reused instead of
being faulted in again (the pattern of a composite: several megabyte arrays alive together,
then freed)."""

import os
import platform
import subprocess
import sys

import pytest

from generator.compositing import _heap

CODE = """
import resource
import numpy as np
from generator.compositing._heap import keep_freed_memory

applied = keep_freed_memory()
def composite_like():
    arrays = [np.ones(3 * 2**18, np.float32) for _ in range(3)]  # 3 MB each, alive together
    del arrays
composite_like()
composite_like()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    composite_like()
print(applied, (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 20)
"""


def faults_per_round(keep: bool) -> tuple[bool, float]:
    """(whether the thresholds were set, minor page faults per round) in a fresh process."""
    env = dict(os.environ, **{_heap.ENV: "1" if keep else "0"})
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True, env=env)
    applied, faults = out.stdout.split()
    return applied == "True", float(faults)


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="not glibc: malloc's settings are left alone")
def test_freed_blocks_are_reused():
    applied, kept = faults_per_round(keep=True)
    off, default = faults_per_round(keep=False)
    assert applied and not off
    # glibc's defaults give the 9 MB back after every round (about 2,300 page faults); kept: none
    assert kept < 50 < default, (kept, default)
