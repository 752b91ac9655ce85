"""The layers' finiteness check as a compiled (numba) pass (`validate_layers` with the kernels on).

A render's float layers are 30 MB a view at 640x480, read from memory once per render; numpy's
float32 sum (the reference check: NaN and inf propagate into it) does not vectorise as well as
an integer OR-reduction over the bits, which tests the exponents directly, and reading four
layers in one loop keeps four memory streams in flight (on this project's 2-core machine: 59 MB
in 1.8 ms against 3.3 ms one layer after another).
"""

from __future__ import annotations

import numba as nb
import numpy as np

_EXPONENTS = np.uint64(0x7F8000007F800000)  # the exponent bits of two packed float32
_CARRY_IN = np.uint64(0x0080000000800000)  # all-ones exponent + this carries into the sign bit
_SIGNS = np.uint64(0x8000000080000000)


@nb.njit(cache=True, nogil=True)
def _any_all_ones_exponent(v):
    """Whether any of the float32 packed two to a uint64 in v (n,) has an all-ones exponent
    (inf or NaN): the exponent bits plus one exponent step carry into the sign bit exactly then
    (and never past it). Integer OR-reduction: vectorises, which a float sum without fastmath
    does not."""
    acc = np.uint64(0)
    for i in range(v.size):
        acc |= ((v[i] & _EXPONENTS) + _CARRY_IN) & _SIGNS
    return acc != 0


@nb.njit(cache=True, nogil=True)
def _any_all_ones_exponent4(a, b, c, d):
    """`_any_all_ones_exponent` of four arrays of one length, read together."""
    acc = np.uint64(0)
    for i in range(a.size):
        acc |= ((a[i] & _EXPONENTS) + _CARRY_IN) & _SIGNS
        acc |= ((b[i] & _EXPONENTS) + _CARRY_IN) & _SIGNS
        acc |= ((c[i] & _EXPONENTS) + _CARRY_IN) & _SIGNS
        acc |= ((d[i] & _EXPONENTS) + _CARRY_IN) & _SIGNS
    return acc != 0


def all_finite_many(arrays: list[np.ndarray]) -> bool:
    """Whether C-contiguous float32 arrays hold no NaN or inf: those of one (even) length in
    fours (a short group repeats its last array: read again from cache), others one by one."""
    groups: dict[int, list[np.ndarray]] = {}
    for arr in arrays:
        flat = arr.reshape(-1)
        words = None if flat.size % 2 else flat.view(np.uint64)
        if words is None or not words.flags.aligned:  # (`.flags`: `.ctypes` costs 4 us a layer)
            if not all_finite(flat):
                return False
            continue
        groups.setdefault(flat.size, []).append(words)
    for views in groups.values():
        for i in range(0, len(views), 4):
            four = views[i : i + 4]
            four += [four[-1]] * (4 - len(four))
            if _any_all_ones_exponent4(*four):
                return False
    return True


def all_finite(arr: np.ndarray) -> bool:
    """Whether a C-contiguous float32 array holds no NaN or inf (`validate_layers`' check: the
    numpy path sums it, which NaN and inf propagate into); a pass over its bytes as uint64."""
    flat = arr.reshape(-1)
    even = flat.size - flat.size % 2
    if flat.size % 2 and not np.isfinite(flat[-1]):
        return False
    words = flat[:even].view(np.uint64)
    if not words.flags.aligned:  # a view at a 4-byte offset: the packed loads would be unaligned
        return bool(np.isfinite(flat).all())
    return not _any_all_ones_exponent(words)
