"""`seeds.composite_streams` with the kernels on: numpy's SeedSequence spawn, compiled (numba).

A composite spawns five generators from its seed. numpy's `SeedSequence(seed).spawn(5)` and
`default_rng` of each cost about 280 us a composite (each `generate_state` sets and restores the
floating-point error state, each child coerces its entropy through numpy arrays), 3 % of a
production composite at 320x240. The hashing itself is a few hundred 32-bit multiplies: here it
runs in one compiled call, and each PCG64 is seeded from the state words it makes
(`_Fixed`, an `ISeedSequence`), so the generators are those of the reference, state for state
(`test_composite_streams_kernel` compares them over many seeds). The constants and steps are
SeedSequence's (numpy/random/bit_generator.pyx, pool size 4).
"""

from __future__ import annotations

import sys

import numba as nb
import numpy as np
from numpy.random.bit_generator import ISeedSequence

# uint64 throughout, masked to 32 bits after each multiply and subtraction: numba widens uint32
# arithmetic to 64 bits, where SeedSequence's wraps at 32
_M = np.uint64(0xFFFFFFFF)
_INIT_A, _MULT_A = np.uint64(0x43B0D7E5), np.uint64(0x931E8875)
_INIT_B, _MULT_B = np.uint64(0x8B51F9DD), np.uint64(0x58F38DED)
_MIX_L, _MIX_R = np.uint64(0xCA01F9DD), np.uint64(0x4973F715)
_SHIFT = np.uint64(16)


@nb.njit(cache=True, nogil=True, inline="always")
def _hashmix(value, h):
    """SeedSequence's hashmix of a 32-bit value; h (1,) uint64 the hash constant, advanced."""
    value ^= h[0]
    h[0] = (h[0] * _MULT_A) & _M
    value = (value * h[0]) & _M
    return value ^ (value >> _SHIFT)


@nb.njit(cache=True, nogil=True, inline="always")
def _mix(x, y):
    r = (_MIX_L * x - _MIX_R * y) & _M
    return r ^ (r >> _SHIFT)


@nb.njit(cache=True, nogil=True)
def spawn_states(lo, hi, n, out):
    """out (n, 8) uint32: `SeedSequence(seed).spawn(n)[i].generate_state(4, np.uint64)` as its
    uint32 words, for seed = hi * 2**32 + lo (uint64 each, below 2**32). Child i's entropy is
    the seed's words padded to the pool size (4), then i (its spawn key)."""
    entropy = np.zeros(5, np.uint64)
    entropy[0] = lo
    entropy[1] = hi
    h = np.zeros(1, np.uint64)
    pool = np.zeros(4, np.uint64)
    for i in range(n):
        entropy[4] = np.uint64(i)
        h[0] = _INIT_A
        for k in range(4):
            pool[k] = _hashmix(entropy[k], h)
        for s in range(4):
            for d in range(4):
                if s != d:
                    pool[d] = _mix(pool[d], _hashmix(pool[s], h))
        for d in range(4):
            pool[d] = _mix(pool[d], _hashmix(entropy[4], h))
        hb = _INIT_B
        for k in range(8):
            v = pool[k % 4] ^ hb
            hb = (hb * _MULT_B) & _M
            v = (v * hb) & _M
            out[i, k] = np.uint32(v ^ (v >> _SHIFT))


class _Fixed(ISeedSequence):
    """The state words of one spawned child, as PCG64 asks its seed sequence for them."""

    __slots__ = ("state",)

    def __init__(self, state: np.ndarray):
        self.state = state

    def generate_state(self, n_words, dtype=np.uint32):
        if n_words != 4 or np.dtype(dtype) != np.uint64:
            raise ValueError("only PCG64's seeding (4 uint64 words) is precomputed")
        return self.state


def spawned_generators(seed: int, n: int) -> list[np.random.Generator] | None:
    """`[default_rng(c) for c in SeedSequence(seed).spawn(n)]`, the same generators; None for a
    seed outside 0..2**64 - 1 (the caller spawns it with numpy)."""
    if not 0 <= seed < 2**64 or sys.byteorder != "little":  # (numpy swaps the words' bytes there)
        return None
    words = np.empty((n, 8), np.uint32)
    spawn_states(np.uint64(seed & 0xFFFFFFFF), np.uint64(seed >> 32), n, words)
    states = words.view(np.uint64)  # little-endian words, as generate_state views them
    return [np.random.Generator(np.random.PCG64(_Fixed(states[i]))) for i in range(n)]
