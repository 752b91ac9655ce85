"""Compiled (numba) loops for the compositor's per-pixel chains, and the switch between them and numpy.

The numpy path (`generator.compositing.compositor`, `generator.sensor.sr300`) makes each chain of
elementwise operations as one pass per operation, each allocating its result: memory-bound
(a 640x480 float32 pass costs 0.07-0.15 ms, several times its arithmetic). These kernels do the
same float32 / float64 operations, in the same order, in one pass per chain, so they give the
same bytes: numba without `fastmath` neither reorders nor fuses floating-point operations (no
FMA contraction), and every constant is cast to the dtype numpy computes in.
`tests/quick/test_compositor_kernel.py` checks the two paths byte for byte on real-ish layers,
and each kernel on its own.

Loops are kept simple on purpose: a loop of arithmetic and selects only (no gather, no early
exit) vectorises, while one that also gathers or scatters runs scalar at 2-10 ns a pixel, no
faster than the numpy passes it replaces. So the splat computes a row's cells in one loop and
scatters in another, the noise looks its levels up in one loop and adds them in another, the
depth edges' 3x3 extremes are separable (three rows per column, then three columns) with the
border columns apart so that the inner loops need no clamps, and lookups that cv2 does as fast
(nearest remaps, bilinear remaps: a loop with cv2's fixed-point weights gives its bytes but runs
3x slower) stay with cv2. The random draws of whole images come from SplitMix64 of the pixel's
index (`sensor._random`), computed where they are used.

Which path runs: `SYNTHHANDS_COMPOSITOR_KERNEL=numba` (the default) or `numpy` (the reference),
read at every call (`enabled`, which lives in `generator.dataset._switch` so that the layers'
validation reads it too), so a test or a benchmark can switch within one process. Compiled
with `cache=True`: the first process compiles (a few seconds, once per machine and numba version,
into `__pycache__`), later ones and a build's workers load the compiled code.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from generator.dataset import _switch

ENV = _switch.ENV
"""Environment variable that selects the path: `numba` (default) or `numpy`."""
enabled = _switch.enabled
"""True when the compiled kernels run (`generator.dataset._switch.enabled`)."""


@nb.njit(cache=True, nogil=True)
def relight(color, lum, m, light, gcol, glight, emission, alb_old, alb_new, lum_new, floor):
    """`compositor._apply_region` in one pass, in place on `color` (h, w, 3) and `lum` (h, w).

    m (h, w) bool: the pixels to change; light, gcol, glight, emission, alb_old, alb_new
    (h, w, 3) float32: the render's diffuse light, glossy colour and light, emission, old and
    new albedo; lum_new (h, w) float32: the new albedo's luminance; floor float32: radiance under
    which the additive change is taken. Per channel, as numpy: rest = gcol * glight + emission,
    old = alb_old * light + rest, new = alb_new * light + rest, then colour * new / old (old
    above floor) or colour + (new - old). lum and lum_new empty (0, 0): the colour only."""
    h, w = m.shape
    with_lum = lum.shape[0] > 0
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
            if with_lum:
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
def _black_out(shadow, out):
    """out[i] = 0 where the projector's shadow falls (1-D views; shadow empty: none)."""
    for i in range(shadow.size):
        if shadow[i]:
            out[i] = 0


@nb.njit(cache=True, nogil=True, inline="always")
def _drops(u, p, keep, chance):
    """Whether a simulated pixel drops out: uniform draw u against its dropout probability p,
    raised to `chance` + (1 - chance) p where a flat chance is given (chance < 0: none)."""
    return u < (p * keep + chance if chance >= 0 else p)


@nb.njit(cache=True, nogil=True)
def _noisy_row(z, idx, table, p, chance, u, shadow, inv_unit, lo, hi, out):
    """One row of `sensor_tail` where every pixel is simulated (1-D views; shadow empty: none);
    the dropped count."""
    one = np.float32(1.0)
    keep = one - chance
    dropped = 0
    for i in range(z.size):
        s = table[idx[i]] * z[i]
        s = s + one
        v = z[i] / s
        if _drops(u[i], p[i], keep, chance):
            v = np.float32(0.0)
            dropped += 1
        out[i] = _quantize(v, inv_unit, lo, hi)
    _black_out(shadow, out)
    return dropped


@nb.njit(cache=True, nogil=True)
def _masked_row(z, nm, idx, table, p, chance, u, shadow, inv_unit, lo, hi, out):
    """One row of `sensor_tail` with a noise mask `nm` (empty idx: no noise; empty shadow:
    none); the dropped count."""
    one = np.float32(1.0)
    keep = one - chance
    have_noise = idx.shape[0] > 0
    dropped = 0
    for i in range(z.size):
        v = z[i]
        if nm[i]:
            if have_noise:
                s = table[idx[i]] * v
                s = s + one
                v = v / s
            if _drops(u[i], p[i], keep, chance):
                v = np.float32(0.0)
                dropped += 1
        out[i] = _quantize(v, inv_unit, lo, hi)
    _black_out(shadow, out)
    return dropped


@nb.njit(cache=True, nogil=True)
def _quantize_row(z, inv_unit, lo, hi, out):
    for i in range(z.size):
        out[i] = _quantize(z[i], inv_unit, lo, hi)


@nb.njit(cache=True, nogil=True)
def sensor_tail(
    z_all, r0, r1, c0, c1, nm, noise_idx, noise_table, p, chance, u, shadow, inv_unit, lo, hi, out
):
    """The end of `sr300.simulate_depth` in one pass: disparity noise, dropout, projector shadow
    and quantisation to native units, writing `out` (H, W) int32; returns the dropped count.

    z_all (H, W) float32 depth (edges already applied; read only); rows r0:r1, cols c0:c1: the
    rendered pixels' box, where nm (h, w) bool (or an empty (0, 0) array: every pixel) takes
    noise z / (1 + s z) with s = noise_table[noise_idx] (h * w,) (empty: no noise) and is
    dropped where u < p (both (h, w) float32; with chance >= 0 (float32), p is the probability
    before the chance dropout and p (1 - chance) + chance is used); shadow (h1, W) bool over
    rows r0:r1 (or (0, 0): none) zeroes; then k = rint(float64(z) * inv_unit), 0 outside
    lo..hi (as `quantize_native`).
    Each pixel is quantised once, row by row in tight loops (per case): outside the box as it
    is (with a rendered background the box is the whole image), inside with its noise and
    dropout; shadowed pixels are then set to 0 (what 0 m quantises to)."""
    H, W = z_all.shape
    have_nm = nm.shape[0] > 0
    have_noise = noise_idx.shape[0] > 0
    have_shadow = shadow.shape[0] > 0
    no_idx, no_row = noise_idx[:0], np.zeros(0, np.bool_)
    every = np.ones(c1 - c0, np.bool_)
    dropped = 0
    bw = c1 - c0
    for y in range(H):
        if not r0 <= y < r1:
            _quantize_row(z_all[y], inv_unit, lo, hi, out[y])
            continue
        by = y - r0
        _quantize_row(z_all[y, :c0], inv_unit, lo, hi, out[y, :c0])
        _quantize_row(z_all[y, c1:], inv_unit, lo, hi, out[y, c1:])
        idx = noise_idx[by * bw : (by + 1) * bw] if have_noise else no_idx
        sh = shadow[by, c0:c1] if have_shadow else no_row
        zr, outr = z_all[y, c0:c1], out[y, c0:c1]
        if have_nm:
            dropped += _masked_row(
                zr, nm[by], idx, noise_table, p[by], chance, u[by], sh, inv_unit, lo, hi, outr
            )
        elif have_noise:
            dropped += _noisy_row(zr, idx, noise_table, p[by], chance, u[by], sh, inv_unit, lo, hi, outr)
        else:
            dropped += _masked_row(
                zr, every, idx, noise_table, p[by], chance, u[by], sh, inv_unit, lo, hi, outr
            )
        if have_shadow:  # the shadow spans the whole rows
            for x in range(c0):
                if shadow[by, x]:
                    out[y, x] = 0
            for x in range(c1, W):
                if shadow[by, x]:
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


@nb.njit(cache=True, nogil=True)
def _levels(draws, table, out):
    for i in range(draws.size):
        out[i] = table[draws[i]]


@nb.njit(cache=True, nogil=True)
def _add_clip(img, levels, out):
    for i in range(img.size):
        v = np.int32(img[i]) + np.int32(levels[i])
        v = 0 if v < 0 else v
        out[i] = 255 if v > 255 else v


@nb.njit(cache=True, nogil=True)
def add_noise(img, draws, table, out):
    """`color.add_noise` over flat uint8 arrays: out = clip(img + table[d], 0, 255) with d the
    uint8 draws and table (256,) int16 the rounded noise levels. The same bytes as its two
    saturating passes (the positive part added, the negative part subtracted): each level is
    either >= 0 or <= 0, so the two saturations never both act on one value. Two loops (the
    lookups, then the sums: that one vectorises)."""
    levels = np.empty(img.size, np.int16)
    _levels(draws, table, levels)
    _add_clip(img, levels, out)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _splat_row(z, ax, bx, ay, by, tz, umax, vmax, stride, cell, zs):
    """One row of `splat_nearest`'s arithmetic (vectorisable: no gather, no branch): each
    pixel's cell index and colour-camera depth (inf where z <= 0 or Z <= 0: nothing lands; its
    cell then 0, as 1 / Z may be inf or NaN there), into cell, zs (W,)."""
    one, zero, inf = np.float32(1.0), np.float32(0.0), np.float32(np.inf)
    for x in range(z.size):
        d = z[x]
        Z = d + tz
        q = one / Z
        u = min(max(bx[x] * q + ax[x], zero), umax)
        v = min(max(by * q + ay, zero), vmax)
        lands = d > zero and Z > zero
        cell[x] = np.int32(v) * stride + np.int32(u) if lands else 0
        zs[x] = Z if lands else inf


@nb.njit(cache=True, nogil=True, error_model="numpy")
def splat_nearest(depth, ax, bx, ay, by, tz, umax, vmax, stride, zbuf):
    """`color.color_view_depth`'s forward splat for R = I, into `zbuf` (flat, inf at first):
    every depth pixel's colour-camera depth Z = z + tz, its cell (u = bx / Z + ax,
    v = by / Z + ay, clipped to 0..umax / 0..vmax, truncated; row stride `stride`) keeps the
    nearest Z (nothing lands for z <= 0 or Z <= 0). depth (H, W) float32; ax, bx (W,), ay, by
    (H,) float32 (the `_map_coefficients` of the guarded colour camera); tz, umax, vmax float32.
    Row by row: the arithmetic in one vectorised loop, the scatter in another."""
    H, W = depth.shape
    cell = np.empty(W, np.int32)
    zs = np.empty(W, np.float32)
    for y in range(H):
        _splat_row(depth[y], ax, bx, ay[y], by[y], tz, umax, vmax, np.int32(stride), cell, zs)
        for x in range(W):
            if zs[x] < zbuf[cell[x]]:
                zbuf[cell[x]] = zs[x]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def shadow_rows(z, fxo, tol, out):
    """`sr300.projector_shadow` of (h, W) float32 depth rows `z` for a projector offset < 0, into
    `out` (h, W) bool: the projector column u_p = fxo / z + u (float32, inf where z = 0), the
    running maximum of it over the valid (z > 0) pixels to the left, less `tol`; a valid pixel
    is hidden when its u_p lies below that."""
    h, W = z.shape
    ninf = np.float32(-np.inf)
    for y in range(h):
        reach = ninf
        for x in range(W):
            d = z[y, x]
            up = fxo / d + np.float32(x)
            if d > 0:
                reach = max(reach, up)
                out[y, x] = up < reach - tol
            else:
                out[y, x] = False


@nb.njit(cache=True, nogil=True)
def fill_holes_far(zc, hole, r0, r1, c0, c1, far_left, out, hv, hu, far, near):
    """`color._fill_holes_far` over rows r0:r1, cols c0:c1 (the holes' box grown by a column),
    in place on `out` (a copy of zc (Hc, Wc) float32; hole (Hc, Wc) bool): each hole pixel takes
    the depth of the nearest known pixel of its row inside the window on the far side (the left
    one when `far_left`), 1 m without one or where that is inf. Writes, per hole in row-major
    order, its row, column and far- and near-side known columns (-1: none) into hv, hu, far,
    near ((n,) intp, n the number of holes)."""
    w = zc.shape[1]
    right = np.empty(c1 - c0, np.intp)
    n = 0
    for y in range(r0, r1):
        nxt = w
        for x in range(c1 - 1, c0 - 1, -1):
            if not hole[y, x]:
                nxt = x
            right[x - c0] = nxt
        last = -1
        for x in range(c0, c1):
            if not hole[y, x]:
                last = x
                continue
            f, o = (last, right[x - c0]) if far_left else (right[x - c0], last)
            ok = 0 <= f < w
            v = zc[y, f] if ok else np.float32(1.0)
            out[y, x] = np.float32(1.0) if np.isinf(v) else v
            hv[n], hu[n] = y, x
            far[n] = f if ok else -1
            near[n] = o if 0 <= o < w else -1
            n += 1


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _register_row(z, ax, bx, ay, by, tz, sx, sy, mx, my, Z):
    """One row of `register_maps`' arithmetic (vectorisable): mx, my, Z (W,) float32."""
    one = np.float32(1.0)
    for x in range(z.size):
        d = z[x] + tz
        q = one / d
        Z[x] = d
        mx[x] = (bx[x] * q + ax[x]) + sx
        my[x] = (by * q + ay) + sy


@nb.njit(cache=True, nogil=True, error_model="numpy")
def register_maps(z, ax, bx, ay, by, tz, sx, sy, mx, my, Z):
    """`color.register_to_depth`'s maps for R = I: for each depth pixel (z (H, W) float32, the
    sensor's) where it lands in the colour camera, mx = bx / Z + ax + sx, my = by / Z + ay + sy
    with Z = z + tz (float32; ax, bx (W,), ay, by (H,) the `_map_coefficients`), into mx, my,
    Z (H, W) float32."""
    for y in range(z.shape[0]):
        _register_row(z[y], ax, bx, ay[y], by[y], tz, sx, sy, mx[y], my[y], Z[y])


@nb.njit(cache=True, nogil=True)
def register_black(z, Z, seen, tol, mx):
    """`color.register_to_depth`'s black-out, in place on mx (H, W) float32: -1e4 (off the
    image) where the sensor depth z <= 0 or, with `seen` (the colour view's depth at each map
    point, or an empty (0, 0) array: no occlusion test), where Z > seen + tol (float32)."""
    H, W = z.shape
    off = np.float32(-1e4)
    occlusion = seen.shape[0] > 0
    for y in range(H):
        for x in range(W):
            bad = z[y, x] <= 0
            if occlusion:
                bad |= Z[y, x] > seen[y, x] + tol
            if bad:
                mx[y, x] = off


@nb.njit(cache=True, nogil=True)
def metered_pixels(hand, arm, alpha, depth, light):
    """`compositor._metered_pixels` in one pass: the pixels of light (h, w, 3) float32 where hand
    or arm (h, w) bool is set, alpha (h, w) float32 >= 1 and depth (h, w) float32 > 0, as (n, 3)
    float32 in row-major order (`light[m]`)."""
    h, w = hand.shape
    out = np.empty((h * w, 3), np.float32)
    n = 0
    for y in range(h):
        for x in range(w):
            if (hand[y, x] or arm[y, x]) and alpha[y, x] >= 1.0 and depth[y, x] > 0:
                for c in range(3):
                    out[n, c] = light[y, x, c]
                n += 1
    return out[:n]


@nb.njit(cache=True, nogil=True)
def jitter_band(z, edge, key, table):
    """`sr300._jitter_edges` in one pass, in place on z (h, w) float32 (any strides): the k-th
    pixel (row-major) of the 1-px band around `edge` (h, w) bool (its 3x3 dilation, cut at the
    border) takes z at (rint(v + table[o & 0xFFFF]), rint(u + table[(o >> 16) & 0xFFFF])), o the
    k-th output of the counter stream `key` (float64 sums, clipped to the box); every lookup
    reads z as it was. table (65536,) float32: the shift's normal quantiles. Returns the band's
    pixel count."""
    h, w = z.shape
    src = z.copy()
    cols = np.empty(w, np.bool_)
    k = 0
    for y in range(h):
        a, b, c = edge[max(y - 1, 0)], edge[y], edge[min(y + 1, h - 1)]
        for x in range(w):
            cols[x] = a[x] | b[x] | c[x]
        for x in range(w):
            if not (cols[max(x - 1, 0)] | cols[x] | cols[min(x + 1, w - 1)]):
                continue
            o = _splitmix(key, k)
            k += 1
            dv, du = table[o & np.uint64(0xFFFF)], table[(o >> np.uint64(16)) & np.uint64(0xFFFF)]
            sv = min(max(np.intp(np.rint(np.float64(y) + np.float64(dv))), 0), h - 1)
            su = min(max(np.intp(np.rint(np.float64(x) + np.float64(du))), 0), w - 1)
            z[y, x] = src[sv, su]
    return k


@nb.njit(cache=True, nogil=True)
def edge_artefacts(z, edge, near, far, key, p_drop, p_drop_fly):
    """`sr300.simulate_depth`'s edge artefacts, in place on z (h, w) float32: the k-th edge pixel
    (row-major where `edge` (h, w) bool is set) draws r0, r1 (`sensor._random.uniform_pairs`:
    output k of the counter stream `key`, its top and its middle 24 bits) and reads 0 where
    r0 < p_drop, else near + r1 (far - near) where r0 < p_drop_fly (a flying pixel), else keeps
    its depth (near, far (h, w) float32: `depth_edges`' maps; the probabilities float32, as
    numpy compares them). Returns the edge pixel count."""
    h, w = z.shape
    scale = np.float32(2.0**-24)
    k = 0
    for y in range(h):
        for x in range(w):
            if not edge[y, x]:
                continue
            o = _splitmix(key, k)
            k += 1
            r0 = np.float32(o >> np.uint64(40)) * scale
            r1 = np.float32((o >> np.uint64(16)) & np.uint64(0xFFFFFF)) * scale
            if r0 < p_drop:
                z[y, x] = np.float32(0.0)
            elif r0 < p_drop_fly:
                z[y, x] = near[y, x] + r1 * (far[y, x] - near[y, x])
    return k


@nb.njit(cache=True, nogil=True)
def _valid_or_inf(d):
    return d if d > 0 else np.float32(np.inf)


@nb.njit(cache=True, nogil=True)
def _column_extremes(a, b, c, cmax, cmin):
    """Per column the max of three rows and the min of their valid (> 0) values (inf: none);
    arithmetic only, so it vectorises."""
    for x in range(b.size):
        cmax[x] = max(max(a[x], b[x]), c[x])
        cmin[x] = min(min(_valid_or_inf(a[x]), _valid_or_inf(b[x])), _valid_or_inf(c[x]))


@nb.njit(cache=True, nogil=True)
def _across(cmax, cmin, near, far):
    """The 3x3 window's extremes of one row from its columns' (`_column_extremes`): the border
    columns apart, so that the interior loop has no clamps (and vectorises)."""
    w = cmax.size
    for x in range(1, w - 1):
        far[x] = max(max(cmax[x - 1], cmax[x]), cmax[x + 1])
        near[x] = min(min(cmin[x - 1], cmin[x]), cmin[x + 1])
    for x in (0, w - 1):
        xa, xc = max(x - 1, 0), min(x + 1, w - 1)
        far[x] = max(max(cmax[xa], cmax[x]), cmax[xc])
        near[x] = min(min(cmin[xa], cmin[x]), cmin[xc])


@nb.njit(cache=True, nogil=True)
def _edge_row(b, near, far, threshold, out):
    for x in range(b.size):
        out[x] = (b[x] > 0) & (far[x] - near[x] > threshold)


@nb.njit(cache=True, nogil=True)
def depth_edges(z, threshold, nm, out, near, far):
    """`sr300.depth_edges` in one pass: far (h, w) float32 the 3x3 window's max, near its min over
    valid (z > 0) values (inf: none), both cut at the border as cv2's dilate / erode take it;
    out (h, w) bool the valid pixels with far - near > threshold (float32, as numpy compares the
    float32 difference), with nm (h, w) bool (or an empty (0, 0) array: none) only where nm is
    set in the 3x3 window (`edge &= dilate(nm)`). z (h, w) float32 (any row stride).
    Separable: the rows' extremes per column, then across three columns; a clamped index
    repeats a pixel, which leaves a max or min unchanged."""
    h, w = z.shape
    have_nm = nm.shape[0] > 0
    cmax = np.empty(w, np.float32)
    cmin = np.empty(w, np.float32)
    for y in range(h):
        ya, yc = max(y - 1, 0), min(y + 1, h - 1)
        b = z[y]
        _column_extremes(z[ya], b, z[yc], cmax, cmin)
        _across(cmax, cmin, near[y], far[y])
        _edge_row(b, near[y], far[y], threshold, out[y])
        if have_nm:
            for x in range(w):
                if out[y, x]:
                    out[y, x] = _window_any(nm, ya, y, yc, max(x - 1, 0), x, min(x + 1, w - 1))


@nb.njit(cache=True, nogil=True)
def _window_any(m, ya, y, yc, xa, x, xc):
    """Whether m (bool) is set at any of rows (ya, y, yc) x columns (xa, x, xc)."""
    for r in (ya, y, yc):
        if m[r, xa] or m[r, x] or m[r, xc]:
            return True
    return False


@nb.njit(cache=True, nogil=True)
def _mod(a, b):
    """numpy's float32 `np.mod(a, b)` (b > 0): fmod, moved into [0, b) by one float32 add."""
    m = np.float32(np.fmod(a, b))
    if m == 0:
        return np.float32(0.0)
    if m < 0:
        m = m + b
    return m


@nb.njit(cache=True, nogil=True)
def texture_maps(uv, alpha, k, tw, th, tile, mx, my, coverage):
    """`compositor._texture_uv` and `sample_texture`'s maps in one pass: uv (h, w, 2) float32
    (un-premultiplied by alpha (h, w) where 1e-3 < alpha < 1), then with k = (s cos, s sin,
    offset u, offset v) float32: uu = (k0 u - k1 v) + k2, vv = (k1 u + k0 v) + k3, mx = uu tw -
    0.5, my = (1 - vv) th - 0.5 (wrapped into [0, tw) / [0, th) when `tile`), into mx, my
    (h, w) float32; coverage (h, w) float32 = min(alpha, 1)."""
    h, w = alpha.shape
    lo, one, half = np.float32(1e-3), np.float32(1.0), np.float32(0.5)
    for y in range(h):
        for x in range(w):
            a = alpha[y, x]
            u, v = uv[y, x, 0], uv[y, x, 1]
            if lo < a < one:
                u, v = u / a, v / a
            uu = (k[0] * u - k[1] * v) + k[2]
            vv = (k[1] * u + k[0] * v) + k[3]
            px = uu * tw - half
            py = (one - vv) * th - half
            if tile:
                px, py = _mod(px, tw), _mod(py, th)
            mx[y, x], my[y, x] = px, py
            coverage[y, x] = min(a, one)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def pinhole_maps(z, ax, bx, ay, by, tz, mx, my, Z):
    """`color._map_between` for R = I in one pass: Z = z + tz, mx = bx / Z + ax, my = by / Z + ay
    (float32) into mx, my, Z (H, W); z (H, W) float32, ax, bx (W,), ay, by (H,) float32."""
    H, W = z.shape
    one = np.float32(1.0)
    for y in range(H):
        for x in range(W):
            d = z[y, x] + tz
            q = one / d
            Z[y, x] = d
            mx[y, x] = bx[x] * q + ax[x]
            my[y, x] = by[y] * q + ay[y]


@nb.njit(cache=True, nogil=True)
def ideal_dropout(pbg, graze, lum, rendered, r0, c0, inv_threshold, dark_max, dark, out):
    """`compositor._ideal_background_dropout` in one pass into out (H, W) float32: the
    background's dropout probability pbg (H, W), except at the rendered pixels of the box at
    (r0, c0) (graze, lum, rendered (h, w)): 1 - graze (1 - dark_max clip(1 - lum inv_threshold,
    0, 1)) (the dark term only with `dark`), as `sr300.dropout_probability` computes it."""
    H, W = out.shape
    h, w = rendered.shape
    zero, one = np.float32(0.0), np.float32(1.0)
    for y in range(H):
        for x in range(W):
            out[y, x] = pbg[y, x]
    for y in range(h):
        for x in range(w):
            if rendered[y, x]:
                keep = graze[y, x]
                if dark:
                    d = min(max(one - lum[y, x] * inv_threshold, zero), one)
                    keep = keep * (one - dark_max * d)
                out[r0 + y, c0 + x] = one - keep


@nb.njit(cache=True, nogil=True)
def mask_extent(m):
    """(r0, r1, c0, c1): the rows r0:r1 and columns c0:c1 holding the set pixels of a
    C-contiguous bool mask, or (-1, -1, -1, -1) when none is set. m: its (h, w) uint8 view, or
    where the rows are whole words its (h, w / 8) uint64 view (8 pixels an OR; the columns are
    then the words' bytes, little-endian). Per row an OR into a per-column accumulator and one
    into the row's flag, loops of ORs only (they vectorise); then the first and last column."""
    cols = np.zeros(m.shape[1], m.dtype)
    r0, r1 = -1, -1
    for y in range(m.shape[0]):
        for x in range(m.shape[1]):
            cols[x] |= m[y, x]
        acc = m[y, 0] & 0
        for x in range(m.shape[1]):
            acc |= m[y, x]
        if acc:
            if r0 < 0:
                r0 = y
            r1 = y
    if r0 < 0:
        return -1, -1, -1, -1
    pixels = cols.view(np.uint8)
    c0, c1 = 0, pixels.size - 1
    while not pixels[c0]:
        c0 += 1
    while not pixels[c1]:
        c1 -= 1
    return r0, r1 + 1, c0, c1 + 1


@nb.njit(cache=True, nogil=True)
def lut3(img, table, out):
    """cv2.LUT with a per-channel table: out[y, x, c] = table[c, img[y, x, c]]; img (h, w, 3)
    uint8 (any strides), table (3, 256) uint8, out (h, w, 3) uint8."""
    h, w, _ = img.shape
    t0, t1, t2 = table[0], table[1], table[2]
    for y in range(h):
        for x in range(w):
            out[y, x, 0] = t0[img[y, x, 0]]
            out[y, x, 1] = t1[img[y, x, 1]]
            out[y, x, 2] = t2[img[y, x, 2]]


@nb.njit(cache=True, nogil=True)
def native_outputs(native, unit, depth_m, mm):
    """`composite`'s two depth outputs of the sensor's native units k (H, W) int32 >= 0 in one
    pass: depth_m = float32(k) * unit (float32) and, for the SR300's 1/8 mm unit, mm =
    (k + 4) >> 3 as uint16 (`sr300.native_to_mm`)."""
    H, W = native.shape
    for y in range(H):
        for x in range(W):
            k = native[y, x]
            depth_m[y, x] = np.float32(k) * unit
            mm[y, x] = np.uint16((k + 4) >> 3)


@nb.njit(cache=True, nogil=True)
def nearest_depth_taps(img, depth, mx, my, Z, bv, bu, out):
    """`color._sample_at_depth`'s fallback, in place on out (Hc, Wc, 3) uint8: each colour pixel
    (bv[i], bu[i]) takes the pixel of img (H, W, 3) among the four of its bilinear footprint at
    (mx, my) (clipped to the image; in the order (0, 0), (0, 1), (1, 0), (1, 1), the first of
    equals) whose depth (H, W) float32 > 0 lies nearest to Z, and keeps its value without one."""
    h, w = depth.shape
    inf = np.float32(np.inf)
    for i in range(bv.size):
        v, u = bv[i], bu[i]
        y0, x0 = np.intp(np.floor(my[v, u])), np.intp(np.floor(mx[v, u]))
        z = Z[v, u]
        best, by, bx = inf, 0, 0
        for dy in range(2):
            ty = min(max(y0 + dy, 0), h - 1)
            for dx in range(2):
                tx = min(max(x0 + dx, 0), w - 1)
                d = depth[ty, tx]
                miss = abs(d - z) if d > 0 else inf
                if miss < best:
                    best, by, bx = miss, ty, tx
        if best < inf:
            for c in range(img.shape[2]):
                out[v, u, c] = img[by, bx, c]


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


@nb.njit(cache=True, nogil=True)
def _splitmix(key, i):
    """SplitMix64's output i (uint64) from state key (`sensor._random.splitmix64`): all in uint64
    (numba turns a mix of int64 and uint64 into float64)."""
    x = key + (np.uint64(i) + np.uint64(1)) * _GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _MIX1
    x = (x ^ (x >> np.uint64(27))) * _MIX2
    return x ^ (x >> np.uint64(31))


@nb.njit(cache=True, nogil=True)
def counter_draws(key, idx, u):
    """`sensor._random.counter_draws` into idx (n,) uint16 and u (n,) float32."""
    scale = np.float32(2.0**-24)
    for i in range(idx.size):
        h = _splitmix(key, i)
        idx[i] = np.uint16(h & np.uint64(0xFFFF))
        u[i] = np.float32(h >> np.uint64(40)) * scale


@nb.njit(cache=True, nogil=True)
def counter_words(key, out):
    """SplitMix64's outputs 0..n-1 from state key into out (n,) uint64 (`sensor._random.counter_bytes`
    views them as bytes)."""
    for i in range(out.size):
        out[i] = _splitmix(key, i)
