"""Compiled (numba) loops for the compositor's per-pixel chains, and the switch between them and numpy.

The numpy path (`generator.compositing.compositor`, `generator.sensor.sr300`) makes each chain of
elementwise operations as one pass per operation, each allocating its result: memory-bound
(a 640x480 float32 pass costs 0.07-0.15 ms, several times its arithmetic). These kernels do the
same float32 / float64 operations, in the same order, in one pass per chain, so they give the
same bytes: numba without `fastmath` neither reorders nor fuses floating-point operations (no
FMA contraction), and every constant is cast to the dtype numpy computes in.
`tests/quick/test_compositor_kernel.py` checks the two paths byte for byte on real-ish layers.

Which path runs: `SYNTHHANDS_COMPOSITOR_KERNEL=numba` (the default) or `numpy` (the reference),
read at every call (`enabled`), so a test or a benchmark can switch within one process. Compiled
with `cache=True`: the first process compiles (a few seconds, once per machine and numba version,
into `__pycache__`), later ones and a build's workers load the compiled code.
"""

from __future__ import annotations

import os

import numba as nb
import numpy as np

ENV = "SYNTHHANDS_COMPOSITOR_KERNEL"
"""Environment variable that selects the path: `numba` (default) or `numpy`."""


def enabled() -> bool:
    """True when the compiled kernels run (`SYNTHHANDS_COMPOSITOR_KERNEL`, default numba)."""
    value = os.environ.get(ENV, "numba").strip().lower()
    if value not in ("numba", "numpy"):
        raise ValueError(f"{ENV}={value!r}: expected 'numba' or 'numpy'")
    return value == "numba"


@nb.njit(cache=True, nogil=True)
def relight(color, lum, m, light, gcol, glight, emission, alb_old, alb_new, lum_new, floor):
    """`compositor._apply_region` in one pass, in place on `color` (h, w, 3) and `lum` (h, w).

    m (h, w) bool: the pixels to change; light, gcol, glight, emission, alb_old, alb_new
    (h, w, 3) float32: the render's diffuse light, glossy colour and light, emission, old and
    new albedo; lum_new (h, w) float32: the new albedo's luminance; floor float32: radiance under
    which the additive change is taken. Per channel, as numpy: rest = gcol * glight + emission,
    old = alb_old * light + rest, new = alb_new * light + rest, then colour * new / old (old
    above floor) or colour + (new - old)."""
    h, w = m.shape
    for y in range(h):
        for x in range(w):
            if not m[y, x]:
                continue
            for c in range(3):
                li = light[y, x, c]
                rest = gcol[y, x, c] * glight[y, x, c]
                rest = rest + emission[y, x, c]
                old = alb_old[y, x, c] * li
                old = old + rest
                new = alb_new[y, x, c] * li
                new = new + rest
                v = color[y, x, c]
                if old > floor:
                    color[y, x, c] = v * new / old
                else:
                    color[y, x, c] = v + (new - old)
            lum[y, x] = lum_new[y, x]


@nb.njit(cache=True, nogil=True)
def over(view, color, gains, alpha, depth, decode, encode16, enc_scale):
    """`compositor._over` in one pass, in place on `view` (h, w, 3) uint8 sRGB (the box).

    color (h, w, 3) float32 premultiplied linear foreground, gains (3,) float32 applied to it
    first (the camera's), alpha (h, w) float32 coverage, depth (h, w) float32 (> 0: the
    foreground shows); decode (256,) float32 sRGB -> linear; encode16 (65536,) uint8 and
    enc_scale float64 (4095): `colorspace.linear_to_srgb`'s table, indexed as cv2.multiply(x,
    4095, CV_16U) does (the product in float64, rounded half to even, saturated to 0..65535;
    a float32 product differs at about 1 in 10,000 values)."""
    h, w = depth.shape
    one = np.float32(1.0)
    for y in range(h):
        for x in range(w):
            if not depth[y, x] > 0:
                continue
            t = one - alpha[y, x]
            for c in range(3):
                lin = color[y, x, c] * gains[c] + t * decode[view[y, x, c]]
                q = np.rint(np.float64(lin) * enc_scale)  # cv2 scales in double
                if not q > 0:  # negative and NaN saturate to 0 (cv2's saturate_cast)
                    k = 0
                elif q > 65535:
                    k = 65535
                else:
                    k = int(q)
                view[y, x, c] = encode16[k]


@nb.njit(cache=True, nogil=True)
def _quantize(z, inv_unit, lo, hi):
    """`sr300.quantize_native` of one float32 depth: nearest native unit (float64), 0 outside lo..hi."""
    k = np.int32(np.rint(np.float64(z) * inv_unit))
    return k if lo <= k <= hi else np.int32(0)


@nb.njit(cache=True, nogil=True)
def sensor_tail(z_all, r0, r1, c0, c1, nm, noise_idx, noise_table, p, u, shadow, inv_unit, lo, hi, out):
    """The end of `sr300.simulate_depth` in one pass: disparity noise, dropout, projector shadow
    and quantisation to native units, writing `out` (H, W) int32; returns the dropped count.

    z_all (H, W) float32 depth (edges already applied; read only); rows r0:r1, cols c0:c1: the
    rendered pixels' box, where nm (h, w) bool (or an empty (0, 0) array: every pixel) takes
    noise z / (1 + s z) with s = noise_table[noise_idx] (h * w,) (empty: no noise) and is
    dropped where u < p (both (h, w) float32); shadow (h1, W) bool over rows r0:r1 (or (0, 0):
    none) zeroes; then k = rint(float64(z) * inv_unit), 0 outside lo..hi (as `quantize_native`).
    The whole image is quantised first in a branch-free loop (it vectorises); the box is then
    redone with its noise and dropout, and shadowed pixels set to 0 (what 0 m quantises to)."""
    H, W = z_all.shape
    for y in range(H):
        for x in range(W):
            out[y, x] = _quantize(z_all[y, x], inv_unit, lo, hi)
    have_nm = nm.shape[0] > 0
    have_noise = noise_idx.shape[0] > 0
    one = np.float32(1.0)
    dropped = 0
    bw = c1 - c0
    for y in range(r0, r1):
        by = y - r0
        for x in range(c0, c1):
            bx = x - c0
            if have_nm and not nm[by, bx]:
                continue
            z = z_all[y, x]
            if have_noise:
                s = noise_table[noise_idx[by * bw + bx]] * z
                s = s + one
                z = z / s
            if u[by, bx] < p[by, bx]:
                z = np.float32(0.0)
                dropped += 1
            out[y, x] = _quantize(z, inv_unit, lo, hi)
    if shadow.shape[0] > 0:
        for y in range(r0, r1):
            for x in range(W):
                if shadow[y - r0, x]:
                    out[y, x] = 0
    return dropped


@nb.njit(cache=True, nogil=True)
def grazing_keep(normals, rx, ry, rz, c1, inv_span, out):
    """`sr300.grazing_keep` in one pass: out (H, W) float32 = clip((|n . r| - c1) * inv_span, 0, 1)
    for normals (H, W, 3) and unit rays rx, ry, rz (H, W) float32, summed left to right as numpy."""
    H, W = out.shape
    zero, one = np.float32(0.0), np.float32(1.0)
    for y in range(H):
        for x in range(W):
            d = normals[y, x, 0] * rx[y, x] + normals[y, x, 1] * ry[y, x]
            d = d + normals[y, x, 2] * rz[y, x]
            v = (abs(d) - c1) * inv_span
            out[y, x] = min(max(v, zero), one)
