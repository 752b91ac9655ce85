"""Fast seeded per-pixel draws: normal quantiles and uniforms from counter-based streams.

`numpy.random.Generator.standard_normal` costs about 10 ns a value on this class of CPU, which
alone would take a quarter of the per-composite budget at 320x240. Inverse-CDF sampling from
16-bit uniform integers is exact up to a 65,536-level quantisation of the normal quantile (tails
truncated at 4.3 sigma; the standard deviation of the table `_QUANTILES` is 0.99999).

The per-pixel draws of an image (the SR300 model's disparity noise and dropout, its edge band's
lateral jitter and its edge pixels' artefacts, the colour camera's noise: about a million values
a 640x480 composite) come from counter-based streams: one 64-bit key drawn from the stage's
Generator (`draw_key`, so the sample's seed still fixes every draw), then SplitMix64 (Steele, Lea
and Flood 2014; the generator that seeds xoshiro, passes BigCrush) of the pixel's index, row by
row. The Generator's `bytes` and float32 `random` cost 1-4 ns a value on this machine; the stream
is computed inside the compiled kernels (or in one compiled pass), several times faster, and by
numpy on the reference path: the same uint64 arithmetic, the same values. Each output's bits are
used as the Generator's draws were: 16-bit words for normal quantiles, 24 bits x 2^-24 for a
float32 uniform in [0, 1) (as `Generator.random` makes one), bytes for the colour noise.
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.special import ndtri

from generator.dataset import _switch

_QUANTILES = ndtri((np.arange(65536, dtype=np.float64) + 0.5) / 65536).astype(np.float32)
_QUANTILES.flags.writeable = False


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_U24 = np.float32(2.0**-24)


def draw_key(rng: np.random.Generator) -> np.uint64:
    """One 64-bit key of a counter-based stream, drawn from `rng` (the stream is then fixed by it)."""
    return rng.integers(0, 2**64, dtype=np.uint64)


def splitmix64(key: np.uint64, n: int) -> np.ndarray:
    """SplitMix64's first n outputs from state `key`, (n,) uint64: output i mixes key + (i + 1)
    golden (numpy's uint64 arithmetic wraps, as the generator's does)."""
    x = np.arange(1, n + 1, dtype=np.uint64)
    x *= _GOLDEN
    x += np.uint64(key)
    x ^= x >> np.uint64(30)
    x *= _MIX1
    x ^= x >> np.uint64(27)
    x *= _MIX2
    x ^= x >> np.uint64(31)
    return x


def counter_draws(key: np.uint64, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(noise quantile index (n,) uint16, uniform (n,) float32 in [0, 1)) of the stream `key`:
    draw i takes output i's low 16 bits and its top 24 bits (as `Generator.random` makes a float32
    of 24 bits). A compiled pass with the compositor's kernels, else numpy: the same values."""
    idx, u = np.empty(n, np.uint16), np.empty(n, np.float32)
    if _switch.enabled():
        from generator.compositing import _kernel  # late: it imports numba

        _kernel.counter_draws(np.uint64(key), idx, u)
        return idx, u
    h = splitmix64(key, n)
    idx[:] = h & np.uint64(0xFFFF)
    np.multiply((h >> np.uint64(40)).astype(np.float32), _U24, out=u)
    return idx, u


def uniform_pairs(key: np.uint64, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Two (n,) float32 uniforms in [0, 1) of the stream `key` (numpy; the sensor's edge kernel
    computes them in place): output i's top 24 bits and its bits 16..39, each x 2^-24."""
    h = splitmix64(key, n)
    first = (h >> np.uint64(40)).astype(np.float32) * _U24
    second = ((h >> np.uint64(16)) & np.uint64(0xFFFFFF)).astype(np.float32) * _U24
    return first, second


def normal_pairs(key: np.uint64, n: int, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Two (n,) float32 normal draws of std `scale` of the stream `key` (numpy; the sensor's jitter
    kernel computes them in place): the quantiles (`jitter_table`) of output i's low two 16-bit
    words."""
    h = splitmix64(key, n)
    table = jitter_table(scale)
    return table[h & np.uint64(0xFFFF)], table[(h >> np.uint64(16)) & np.uint64(0xFFFF)]


def jitter_table(scale: float) -> np.ndarray:
    """(65536,) float32: the normal quantile of each 16-bit draw times `scale`."""
    return _QUANTILES * np.float32(scale)


def counter_bytes(key: np.uint64, n: int) -> np.ndarray:
    """(n,) uint8 of the stream `key`: output i's 8 bytes, least significant first, are bytes
    8i..8i+7 (compiled with the compositor's kernels on a little-endian machine, else numpy: the
    same values)."""
    words = -(-n // 8)
    if _switch.enabled() and sys.byteorder == "little":  # the native uint64 view is then '<u8'
        from generator.compositing import _kernel

        out = np.empty(words, np.uint64)
        _kernel.counter_words(np.uint64(key), out)
    else:
        out = splitmix64(key, words).astype("<u8", copy=False)
    return out.view(np.uint8)[:n]
