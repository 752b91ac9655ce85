"""SR300 colour camera: exposure, white balance, blur, noise, the colour view and the colormap.

The render camera is the depth camera, so the colour camera's own view (`color`) is WARPED from
the depth view with the published colour-from-depth extrinsic (`color_camera_view`): the
composite depth is splatted into the colour camera with a z-buffer, each colour pixel is traced
back into the depth view at the depth it sees and sampled there, the rendered foreground and the
background as separate layers (so neither bleeds into the other across a depth edge). Colour
pixels the depth view never saw (disocclusions, about f_c t_x (1/z_near - 1/z_far) pixels wide
beside near objects) show the whole background behind the render, or the far side of the row.

`color_on_depth` (the paper's colormap, HALNet's input) is then made as the sensor pipeline makes
it: each depth pixel with a valid SENSOR depth is projected into the colour image and sampled;
samples hidden in the colour view fail a z-test and read black, as do pixels without depth. So it
carries the real colormap's artefacts (noise-driven colour jitter at edges, black holes), and the
optional misregistration shift models colour and depth exposed at different times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np
from scipy.special import ndtri

from generator.dataset import _switch
from generator.dataset.calibration import NATIVE_WIDTH, Intrinsics, Rig, pixel_rays
from generator.dataset.colorspace import gain_table, linear_to_srgb, srgb_to_linear
from generator.sensor._arrays import mask_box, nonzero2d
from generator.sensor._random import counter_bytes, draw_key


@dataclass
class ColorCameraConfig:
    """Colour camera augmentation. Pixel lengths are at 640x480 and scale with the image."""

    exposure_stops: tuple[float, float] = field(default=(-0.6, 0.6), metadata=dict(min=-4.0, max=4.0))
    """Exposure change, uniform in stops (log2 of the gain)."""
    white_balance_jitter: float = field(default=0.08, metadata=dict(min=0.0, max=0.5))
    """Red and blue gains relative to green, uniform in [1 - j, 1 + j]."""
    blur_prob: float = field(default=0.4, metadata=dict(min=0.0, max=1.0))
    """Probability of a Gaussian blur (defocus, motion)."""
    blur_sigma_px: tuple[float, float] = field(default=(0.4, 1.6), metadata=dict(min=0.0, max=10.0))
    """Blur sigma range, 640-pixel units."""
    noise_sigma: tuple[float, float] = field(default=(1.0, 4.0), metadata=dict(min=0.0, max=50.0))
    """Per-channel Gaussian noise std, in 8-bit sRGB levels, uniform in this range."""
    misregistration_prob: float = field(default=0.1, metadata=dict(min=0.0, max=1.0))
    """Probability of a colour-depth misregistration (the paper's fast-motion failure case)."""
    misregistration_px: float = field(default=8.0, metadata=dict(min=0.0, max=100.0))
    """Largest misregistration shift, 640-pixel units, direction uniform."""
    occlusion_test: bool = True
    """Black out colormap samples hidden in the colour view (else the occluder's colour bleeds)."""
    occlusion_tol_m: float = field(default=0.02, metadata=dict(min=0.0, max=1.0))
    """Depth slack of that z-test (sensor noise must not trip it)."""
    auto_white_balance: float = field(default=0.8, metadata=dict(min=0.0, max=1.0))
    """Share of the rendered light's colour cast that the camera's auto white balance removes from
    the rendered pixels (0 = none): a bluish sky fill would otherwise turn skin grey-lavender."""
    auto_exposure: tuple[float, float] = field(default=(0.4, 0.9), metadata=dict(min=0.0, max=4.0))
    """Median light level on the rendered hand after the camera's auto exposure (1 = a white
    surface in full light), uniform in this range; (0, 0) keeps the render's own light level."""
    color_view: bool = True
    """Make the colour camera's own view (`color`) and the colormap from it. False: no `color`
    (None); the colormap is made in the depth view with the same black-out rules (no depth, hidden
    from the colour camera, outside its view), about 1.35x faster at 640x480: for training
    loaders that only use `color_on_depth`."""

    def __post_init__(self):
        for name in ("exposure_stops", "blur_sigma_px", "noise_sigma", "auto_exposure"):
            lo, hi = getattr(self, name)
            if hi < lo:
                raise ValueError(f"{name}: upper bound {hi} below lower bound {lo}")


_K2 = np.ones((2, 2), np.uint8)


def sample_color_params(rng: np.random.Generator, config: ColorCameraConfig, width: int) -> dict:
    """The per-sample colour camera draws (plain floats, for the annotation json)."""
    px = width / NATIVE_WIDTH
    wb = config.white_balance_jitter
    blur = bool(rng.random() < config.blur_prob)
    misreg = bool(rng.random() < config.misregistration_prob)
    ang = rng.uniform(0, 2 * math.pi)
    rad = config.misregistration_px * math.sqrt(rng.random()) * px if misreg else 0.0
    target = float(rng.uniform(*config.auto_exposure)) if config.auto_exposure[1] > 0 else 0.0
    return dict(
        auto_exposure_target=target,
        exposure_stops=float(rng.uniform(*config.exposure_stops)),
        wb_gains=[float(rng.uniform(1 - wb, 1 + wb)), 1.0, float(rng.uniform(1 - wb, 1 + wb))],
        blur_sigma_px=float(rng.uniform(*config.blur_sigma_px) * px) if blur else 0.0,
        noise_sigma=float(rng.uniform(*config.noise_sigma)),
        misregistration_px=[rad * math.cos(ang), rad * math.sin(ang)],
    )


def camera_gains(params: dict) -> np.ndarray:
    """(3,) float64 gains on linear light: the sampled exposure times the white-balance jitter."""
    return (2.0 ** params["exposure_stops"]) * np.asarray(params["wb_gains"], np.float64)


def camera_lut(params: dict) -> np.ndarray:
    """(256, 1, 3) uint8 table: sRGB in -> sRGB out after `camera_gains` (one cv2.LUT pass)."""
    return gain_table(camera_gains(params))


def defocus(img: np.ndarray, params: dict) -> np.ndarray:
    """The sampled Gaussian blur (defocus, motion) of a uint8 image, or the image itself."""
    if params["blur_sigma_px"] > 0:
        return cv2.GaussianBlur(img, (0, 0), params["blur_sigma_px"])
    return img


# 256 equiprobable normal quantiles, rescaled to unit variance (tails end at 2.9 sigma): an
# 8-bit uniform draw through this table is one cv2.LUT pass, cheaper than any Gaussian generator
_Q8 = ndtri((np.arange(256) + 0.5) / 256)
_Q8 /= _Q8.std()


def add_noise(img: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian sensor noise of std `sigma` 8-bit levels on a uint8 image (rounded, saturated)."""
    if sigma <= 0:
        return img
    table = np.rint(_Q8 * sigma).astype(np.int16)
    draws = counter_bytes(draw_key(rng), img.size).reshape(img.shape)  # one byte per value
    if _compiled():  # the two saturating passes in one (the same bytes)
        out = np.empty_like(img)
        _kernel().add_noise(np.ascontiguousarray(img).reshape(-1), draws.reshape(-1), table, out.reshape(-1))
        return out
    # each draw is either >= 0 or <= 0: adding its positive part and subtracting its negative part
    # (both saturating uint8) is exactly the saturated sum, without a 16-bit intermediate image
    out = cv2.add(img, cv2.LUT(draws, np.maximum(table, 0).astype(np.uint8)))
    return cv2.subtract(out, cv2.LUT(draws, np.maximum(-table, 0).astype(np.uint8)), dst=out)


def _kernel():
    """`generator.compositing._kernel` (imported late: it imports numba)."""
    from generator.compositing import _kernel

    return _kernel


def _compiled() -> bool:
    """Whether the compiled kernels run (`generator.dataset._switch`: the numpy path never loads numba)."""
    return _switch.enabled()


def _project(intr: Intrinsics, X, Y, Z) -> tuple[np.ndarray, np.ndarray]:
    inv = np.float32(1.0) / Z
    return (X * inv) * np.float32(intr.fx) + np.float32(intr.cx), (Y * inv) * np.float32(
        intr.fy
    ) + np.float32(intr.cy)


def _map_between(
    src: Intrinsics, dst: Intrinsics, z: np.ndarray, rig: Rig, inverse: bool, with_z: bool = False
):
    """Where every pixel of `src` (depth z, (H, W) f32) lands in `dst`: (map_x, map_y) float32
    (and Z, the depth in `dst`'s frame, with `with_z`).

    inverse=False: src is the depth camera, dst the colour camera; True: the other way round.
    For the rig's R = I case (the published one) u_dst = A + B / Z with Z = z + t_z and per-pixel
    A, B cached per (cameras, rig): five passes over the image.
    """
    if not rig.rotation_is_identity:
        xn, yn = pixel_rays(src)
        X, Y, Z = rig.transform(xn * z, yn * z, z, inverse=inverse)
        mx, my = _project(dst, X, Y, Z)
        return (mx, my, Z) if with_z else (mx, my)
    ax, bx, ay, by, tz = _map_coefficients(src, dst, rig, inverse)
    if with_z and z.dtype == np.float32 and z.ndim == 2 and _compiled():  # one pass, the same values
        mx, my, Z = (np.empty(z.shape, np.float32) for _ in range(3))
        _kernel().pinhole_maps(z, ax[0], bx[0], ay[:, 0], by[:, 0], tz, mx, my, Z)
        return mx, my, Z
    Z = z + tz
    with np.errstate(divide="ignore", invalid="ignore"):  # Z = 0 (z = 0, t_z = 0): inf or NaN maps
        q = np.divide(np.float32(1.0), Z)
        mx = bx * q
        mx += ax
        q *= by
        q += ay
    return (mx, q, Z) if with_z else (mx, q)


@lru_cache(maxsize=32)
def _map_coefficients(src: Intrinsics, dst: Intrinsics, rig: Rig, inverse: bool):
    """A_x, B_x ((1, W) float32), A_y, B_y ((H, 1) float32) and t_z of u_dst = A + B / (z + t_z)
    for R = I.

    With X = x_n z + t_x, Z = z + t_z: X / Z = x_n + (t_x - x_n t_z) / Z, so
    u = (c_x + f_x x_n) + f_x (t_x - x_n t_z) / Z (and the same for v). x_n depends on the column
    only and y_n on the row only, so the coefficients are a row and a column that broadcast: the
    maps then read nothing but 1 / Z from memory (at 640x480 these passes are memory-bound).
    """
    u = (np.arange(src.width, dtype=np.float64) - src.cx) / src.fx
    v = (np.arange(src.height, dtype=np.float64) - src.cy) / src.fy
    sign = -1.0 if inverse else 1.0
    tx, ty, tz = (float(t) * sign for t in rig.t)
    ax = (dst.cx + dst.fx * u)[None, :].astype(np.float32)
    bx = (dst.fx * (tx - u * tz))[None, :].astype(np.float32)
    ay = (dst.cy + dst.fy * v)[:, None].astype(np.float32)
    by = (dst.fy * (ty - v * tz))[:, None].astype(np.float32)
    for a in (ax, bx, ay, by):
        a.flags.writeable = False
    return ax, bx, ay, by, np.float32(tz)


def color_view_depth(depth_m: np.ndarray, rig: Rig, return_forward: bool = False):
    """Z-depth as the colour camera sees it: (Hc, Wc) float32 metres, inf where it sees nothing known.

    Each depth pixel is splatted to the 2x2 colour pixels around its projection with a z-buffer
    (nearest wins). The colour camera magnifies (617 / 476), so a one-cell splat would leave gaps
    in a near surface through which the surface behind it shows; 2x2 covers up to 2x. A 2x2 splat
    is one single-cell z-buffer followed by a 2x2 minimum filter (cheaper than four scatters).
    What stays inf is truly unseen by the depth camera (disocclusions, outside its view).
    return_forward: also return (u_c, v_c, Z_c), where each depth pixel lands in the colour camera.
    """
    c = rig.color
    wc, hc = c.width, c.height
    # cells are shifted by two (two guard rows and columns on each side): truncating u + 2 is then
    # floor(u) + 2 for every u > -2, and whatever lies off the image only reaches guard cells; the
    # shift is folded into the colour camera's principal point (cached maps, no extra pass)
    g = 2
    stride = wc + 2 * g
    guarded = Intrinsics(c.fx, c.fy, c.cx + g, c.cy + g, stride, hc + 2 * g)
    if rig.rotation_is_identity and not return_forward and depth_m.dtype == np.float32 and _compiled():
        zbuf = _splat_compiled(depth_m, rig, guarded, wc + g, hc + g, stride)
    else:
        zbuf, forward = _splat(depth_m, rig, guarded, g, return_forward)
    zbuf = zbuf.reshape(hc + 2 * g, stride)
    # cell (r, c) gets the splats of (r-1..r, c-1..c): the 2x2 footprint of each splat
    zc = cv2.erode(zbuf, _K2, anchor=(1, 1), borderType=cv2.BORDER_CONSTANT, borderValue=np.inf)[g:-g, g:-g]
    return (zc, forward) if return_forward else zc


def _splat_compiled(depth_m, rig: Rig, guarded: Intrinsics, umax: int, vmax: int, stride: int) -> np.ndarray:
    """`_splat`'s z-buffer (flat float32) as one compiled pass (`_kernel.splat_nearest`). A
    strided depth_m (a background's slice of its padded image) is copied first: the kernel's rows
    of a contiguous array vectorise, a strided array's do not (2.0 against 1.5 ms with the copy at
    640x480)."""
    ax, bx, ay, by, tz = _map_coefficients(rig.depth, guarded, rig, False)
    zbuf = np.full(guarded.height * stride, np.inf, np.float32)
    _kernel().splat_nearest(np.ascontiguousarray(depth_m), ax[0], bx[0], ay[:, 0], by[:, 0], tz,
                            np.float32(umax), np.float32(vmax), stride, zbuf)  # fmt: skip
    return zbuf


def _splat(depth_m, rig: Rig, guarded: Intrinsics, g: int, return_forward: bool):
    """The single-cell z-buffer of `color_view_depth` (flat (Hg * Wg,) float32, inf where nothing
    lands) and, with `return_forward`, (u_c, v_c, Z_c) of every depth pixel (else None)."""
    wc, hc, stride = guarded.width - 2 * g, guarded.height - 2 * g, guarded.width
    ui, vi, Z = _map_between(rig.depth, guarded, depth_m, rig, inverse=False, with_z=True)
    forward = (ui - np.float32(g), vi - np.float32(g), Z) if return_forward else None
    np.clip(ui, 0, wc + g, out=ui)
    np.clip(vi, 0, hc + g, out=vi)
    # nothing lands from a pixel without depth or at or behind the colour camera's plane (Z <= 0:
    # 1 / Z is inf or NaN there, a rig with t_z <= 0); its cell is then 0
    invalid = (depth_m <= 0) | ~(Z > 0)
    zs = Z
    if invalid.any():
        ui[invalid] = vi[invalid] = 0
        zs = np.where(invalid, np.float32(np.inf), Z)
    idx = vi.astype(np.int32)
    idx *= stride
    idx += ui.astype(np.int32)
    zbuf = np.full((hc + 2 * g) * stride, np.inf, np.float32)
    np.minimum.at(zbuf, idx.ravel(), zs.ravel())
    return zbuf, forward


def _fill_holes_far(zc: np.ndarray, hole: np.ndarray, rig: Rig, box=None):
    """Depth for colour pixels the depth view never saw: the nearest known depth on the row, taken
    from the side where the uncovered (far) surface lies, else 1 m.

    The colour camera sits at -t_x from the depth camera, so near surfaces move by +t_x f / z and
    uncover what lies behind them on their -t_x side: for t_x > 0 a hole's left neighbour is the
    far surface. Work is confined to the holes' bounding box `box` (grown by the column on either
    side). Returns (filled depth, (rows, cols, far-side and near-side known cols) of the holes; a
    side is -1 where the row has no known pixel there).
    """
    box = box or mask_box(hole)
    if box is None:
        empty = np.zeros(0, np.intp)
        return zc, (empty, empty, empty, empty)
    w = zc.shape[1]
    rows, cols = box
    c0, c1 = max(cols.start - 1, 0), min(cols.stop + 1, w)
    if _compiled():
        return _fill_holes_compiled(zc, hole, rows, c0, c1, rig.t[0] >= 0)
    sub, sub_hole = zc[rows, c0:c1], hole[rows, c0:c1]
    ci = np.arange(c0, c1, dtype=np.int32)[None, :]
    left_src = np.maximum.accumulate(np.where(sub_hole, -1, ci), axis=1)  # nearest known on the left
    right_src = np.minimum.accumulate(np.where(sub_hole, w, ci)[:, ::-1], axis=1)[:, ::-1]
    far_src, near_src = (left_src, right_src) if rig.t[0] >= 0 else (right_src, left_src)
    hv, hu = nonzero2d(sub_hole)
    far, near = far_src[hv, hu], near_src[hv, hu]
    ok = (far >= 0) & (far < w)
    vals = np.full(hv.size, np.float32(1.0))
    vals[ok] = sub[hv[ok], far[ok] - c0]
    vals[np.isinf(vals)] = 1.0
    out = zc.copy()
    hv += rows.start
    hu += c0
    out[hv, hu] = vals
    far = np.where(ok, far, -1).astype(np.intp)
    near = np.where((near >= 0) & (near < w), near, -1).astype(np.intp)
    return out, (hv, hu, far, near)


def _fill_holes_compiled(zc, hole, rows: slice, c0: int, c1: int, far_left: bool):
    """`_fill_holes_far` as one compiled pass (`_kernel.fill_holes_far`): the same values."""
    n = int(np.count_nonzero(hole[rows, c0:c1]))
    hv, hu, far, near = (np.empty(n, np.intp) for _ in range(4))
    out = zc.copy()
    _kernel().fill_holes_far(zc, hole, rows.start, rows.stop, c0, c1, bool(far_left), out, hv, hu, far, near)
    return out, (hv, hu, far, near)


def _gather(img: np.ndarray, u: np.ndarray, v: np.ndarray, interpolation) -> np.ndarray:
    """img sampled at the (N,) float coordinates (u, v): cv2.remap on rows of at most 4096 points
    (its maps are limited to 32767 columns)."""
    n = u.size
    cols = max(min(n, 4096), 1)  # (a full row for a few points would remap 4,096)
    rows = -(-n // cols)
    mu = np.zeros(rows * cols, np.float32)
    mv = np.zeros(rows * cols, np.float32)
    mu[:n], mv[:n] = u, v
    out = cv2.remap(img, mu.reshape(rows, cols), mv.reshape(rows, cols), interpolation,
                    borderMode=cv2.BORDER_REPLICATE)  # fmt: skip
    return out.reshape((rows * cols,) + img.shape[2:])[:n]


EDGE_TOLERANCE_M = 0.01
"""Two neighbouring depth pixels lie on different surfaces when their depths differ by more than
this plus 2 % of the depth."""


def depth_edges(depth: np.ndarray, grow: int = 0) -> np.ndarray:
    """(H, W) bool: pixels with valid depth whose 4-neighbour lies on another surface (or has no
    depth), grown by `grow` pixels (a square)."""
    d = depth.astype(np.float32, copy=False)
    pad = np.pad(d, 1, mode="edge")
    h, w = d.shape
    slack = np.float32(EDGE_TOLERANCE_M) + np.float32(0.02) * d
    edge = np.zeros((h, w), bool)
    for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        n = pad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
        edge |= (n <= 0) | (np.abs(n - d) > slack)
    edge &= d > 0
    if grow:
        k = np.ones((2 * grow + 1, 2 * grow + 1), np.uint8)
        edge = cv2.dilate(edge.view(np.uint8), k).astype(bool)
    return edge


def _sample_at_depth(img, depth, mx, my, Z, tolerance_m: float, edges=None) -> np.ndarray:
    """img (H, W, 3) sampled at the maps (mx, my) bilinearly, except where the four pixels of the
    bilinear footprint do not all lie on the surface seen (their depth in `depth` (H, W), 0
    unknown, differs from `Z` (the traced surface's depth-frame depth) by more than the tolerance):
    there the footprint's pixel nearest in depth to Z. A near surface's edge pixel so never mixes
    in the far surface beside it, which would draw a light or dark line along every depth edge.
    Only pixels tracing onto `edges` (`depth_edges(depth, grow=1)`, computed when None) are checked."""
    out = cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if edges is None:
        edges = depth_edges(depth, grow=1)
    near_edge = cv2.remap(edges.view(np.uint8), mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
    # the pixels tracing onto an edge are few but spread over the whole image: sample the depth
    # at those points only (cv2.remap's value at a point does not depend on its neighbours)
    ev, eu = nonzero2d(near_edge.view(bool))  # 0 / 1 values: a bool view (numpy's faster nonzero)
    if not ev.size:
        return out
    z = Z[ev, eu]
    zl = _gather(depth, mx[ev, eu], my[ev, eu], cv2.INTER_LINEAR)
    bad = np.abs(zl - z) > np.float32(tolerance_m) + np.float32(0.02) * z
    bv, bu = ev[bad], eu[bad]
    if not bv.size:
        return out
    if _compiled() and depth.dtype == np.float32 and Z.dtype == np.float32:
        _kernel().nearest_depth_taps(img, depth, mx, my, Z, bv, bu, out)
        return out
    h, w = depth.shape
    x0, y0 = np.floor(mx[bv, bu]).astype(np.intp), np.floor(my[bv, bu]).astype(np.intp)
    z = Z[bv, bu]
    taps = [(np.clip(y0 + dy, 0, h - 1), np.clip(x0 + dx, 0, w - 1)) for dy in (0, 1) for dx in (0, 1)]
    miss = np.stack([np.where(depth[ty, tx] > 0, np.abs(depth[ty, tx] - z), np.inf) for ty, tx in taps])
    best = miss.argmin(axis=0)
    found = np.isfinite(miss.min(axis=0))
    ty = np.choose(best, [t[0] for t in taps])
    tx = np.choose(best, [t[1] for t in taps])
    out[bv[found], bu[found]] = img[ty[found], tx[found]]
    return out


def _background_at_holes(out, background, rig: Rig, hv, hu, mx, my, rounds: int = 2) -> None:
    """Colour pixels uncovered behind the foreground show the background: trace them back at the
    background's own depth (found by fixed-point iteration from the far side's depth: the
    background is smooth) and sample the background there, in place."""
    color, depth = background[0], background[1]
    if not hv.size or not rig.rotation_is_identity:
        return
    ax, bx, ay, by, _ = _map_coefficients(rig.color, rig.depth, rig, True)
    u, v = mx[hv, hu], my[hv, hu]
    for _ in range(rounds):
        z = _gather(depth, u, v, cv2.INTER_NEAREST)
        ok = z > 0
        if not ok.any():
            break
        q = np.float32(1.0) / np.where(ok, z, np.float32(1.0))  # the depth-frame depth of that surface
        u = np.where(ok, ax[0, hu] + bx[0, hu] * q, u).astype(np.float32)
        v = np.where(ok, ay[hv, 0] + by[hv, 0] * q, v).astype(np.float32)
    out[hv, hu] = _gather(color, u, v, cv2.INTER_LINEAR)


def color_camera_view(
    depth_m: np.ndarray,
    rig: Rig,
    background=None,
    foreground=None,
    tolerance_m: float = 0.01,
):
    """The colour camera's own image of a composite: (colour (Hc, Wc, 3) uint8, z-depth (Hc, Wc)
    float32 of the colour view, inf where nothing known is seen).

    depth_m: (H, W) the composite's true z-depth in the depth view (foreground where it won the
    z-test, background elsewhere). background: None (black), or (colour (H, W, 3) uint8 sRGB,
    depth (H, W) float32 m, 0 unknown[, its `depth_edges(depth, grow=1)`]) of the whole
    background in the depth view, also where the foreground hides it. foreground: None, or
    (premultiplied linear RGB (h, w, 3) float32, coverage (h, w) float32, z-depth (h, w) float32
    with 0 = none, box (rows, cols)): the rendered pixels inside `box` of the depth view.

    Every colour pixel is traced back into the depth view at the depth of the surface it sees (the
    composite depth splatted into the colour camera with a z-buffer) and the background and the
    foreground are sampled there separately; the foreground only where the surface traced to IS
    the foreground (its depth within `tolerance_m` + 2 %). So a background pixel beside the hand
    never mixes in the hand's edge (which would draw a ghost outline one parallax away from the
    hand), while the hand's own edge keeps its anti-aliased coverage. Pixels the depth view never
    saw show the background at its own depth where the whole foreground uncovered them, the
    foreground where they lie between parts of it.
    """
    zc = color_view_depth(depth_m, rig)
    hole = np.isinf(zc)
    box = mask_box(hole)
    zfill, (hv, hu, far, near) = _fill_holes_far(zc, hole, rig, box) if box is not None else (zc, (None,) * 4)
    mx, my, Z = _map_between(rig.color, rig.depth, zfill, rig, inverse=True, with_z=True)
    if background is None:
        out = np.zeros((rig.color.height, rig.color.width, 3), np.uint8)
    else:
        edges = background[2] if len(background) > 2 else None
        out = _sample_at_depth(background[0], background[1], mx, my, Z, tolerance_m, edges)
        if hv is not None:
            _background_at_holes(out, background, rig, hv, hu, mx, my)
    if foreground is None:
        return out, zc
    fg, alpha, fg_depth, (rows, cols) = foreground
    ox, oy = np.float32(cols.start or 0), np.float32(rows.start or 0)
    bx, by = mx - ox, my - oy
    traced = cv2.remap(fg_depth, bx, by, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    is_fg = (traced > 0) & (np.abs(traced - Z) <= np.float32(tolerance_m) + np.float32(0.02) * Z)
    if hv is not None and hv.size:
        # unseen pixels next to the foreground on their far side, tracing back onto it: the
        # foreground stretched over a slope or continuing behind a nearer part of itself; next to
        # the background (or tracing into a gap between fingers): the background
        far_fg = np.zeros(hv.size, bool)
        far_fg[far >= 0] = is_fg[hv[far >= 0], far[far >= 0]]
        is_fg[hv, hu] = far_fg & (traced[hv, hu] > 0)
    cbox = mask_box(is_fg)
    if cbox is not None:
        m = is_fg[cbox]
        f = cv2.remap(fg, bx[cbox], by[cbox], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        a = cv2.remap(alpha, bx[cbox], by[cbox], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        lin = f + (np.float32(1.0) - a)[..., None] * srgb_to_linear(out[cbox])
        np.copyto(out[cbox], linear_to_srgb(lin), where=m[..., None])
    return out, zc


def register_to_depth(
    color: np.ndarray,
    color_depth_m: np.ndarray,
    sensor_depth_m: np.ndarray,
    rig: Rig,
    *,
    shift_px: tuple[float, float] = (0.0, 0.0),
    occlusion_test: bool = True,
    occlusion_tol_m: float = 0.02,
) -> np.ndarray:
    """The colormap: colour sampled for every depth pixel with valid sensor depth, (H, W, 3) uint8.

    color: (Hc, Wc, 3) colour camera image; color_depth_m: (Hc, Wc) its z-depth (inf unknown);
    sensor_depth_m: (H, W) the depth the sensor reports (0 invalid -> black); shift_px: colour
    sampling offset (misregistration), pixels of the colour image. The maps of the sensor depth
    are computed exactly in closed form (`_map_between`).
    """
    z = sensor_depth_m
    if (
        rig.rotation_is_identity
        and z.dtype == np.float32
        and color_depth_m.dtype == np.float32
        and _compiled()
    ):
        mx, my = _register_maps_compiled(z, color_depth_m, rig, shift_px, occlusion_test, occlusion_tol_m)
        return cv2.remap(color, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    bad = z <= 0
    mx, my, Z = _map_between(rig.depth, rig.color, z, rig, inverse=False, with_z=True)
    if shift_px[0] or shift_px[1]:
        mx += np.float32(shift_px[0])
        my += np.float32(shift_px[1])
    if occlusion_test:
        seen = cv2.remap(
            color_depth_m, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0
        )
        seen += np.float32(occlusion_tol_m)
        bad |= Z > seen
    np.copyto(mx, np.float32(-1e4), where=bad)  # off the image: the constant border makes these black
    return cv2.remap(color, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def _register_maps_compiled(z, color_depth_m, rig: Rig, shift_px, occlusion_test: bool, tol: float):
    """`register_to_depth`'s sampling maps ((H, W) float32 each, -1e4 in x where the colormap is
    black) in two compiled passes (`_kernel.register_maps`, `_kernel.register_black`) around
    the same nearest lookup: the same values."""
    k = _kernel()
    ax, bx, ay, by, tz = _map_coefficients(rig.depth, rig.color, rig, False)
    z = np.ascontiguousarray(z)
    mx, my, Z = (np.empty(z.shape, np.float32) for _ in range(3))
    k.register_maps(z, ax[0], bx[0], ay[:, 0], by[:, 0], tz, np.float32(shift_px[0]), np.float32(shift_px[1]),
                    mx, my, Z)  # fmt: skip
    seen = np.zeros((0, 0), np.float32)
    if occlusion_test:
        seen = cv2.remap(
            color_depth_m, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0
        )
    k.register_black(z, Z, seen, np.float32(tol), mx)
    return mx, my


def _color_fov(rig: Rig, ref_depth_m: float = 0.6) -> np.ndarray:
    """(H, W) bool: depth pixels inside the colour camera's image, at a reference depth."""
    key = (rig, ref_depth_m)
    if key not in _FOV:
        z = np.full((rig.depth.height, rig.depth.width), np.float32(ref_depth_m))
        mx, my = _map_between(rig.depth, rig.color, z, rig, inverse=False)
        fov = (mx >= -0.5) & (mx <= rig.color.width - 0.5) & (my >= -0.5) & (my <= rig.color.height - 0.5)
        fov.flags.writeable = False
        _FOV[key] = fov
    return _FOV[key]


_FOV: dict = {}


def register_in_depth_view(
    view: np.ndarray,
    sensor_depth_m: np.ndarray,
    true_depth_m: np.ndarray,
    rig: Rig,
    *,
    noise_sigma: float,
    rng: np.random.Generator,
    shift_px: tuple[float, float] = (0.0, 0.0),
    occlusion_test: bool = True,
) -> np.ndarray:
    """The colormap without the colour camera's own view (`color_view: false`), (H, W, 3) uint8.

    view: the augmented colour in the depth camera's pixels. It gets the colour noise and the
    misregistration shift (colour pixels converted to depth pixels) and is blacked out where the
    sensor has no depth, where the true surface is hidden from the colour camera (the projector
    shadow rule with the colour camera's x offset, -t_x: exact for the x baseline, the 3.7 mm z
    offset is ignored) and outside the colour camera's image (taken at 0.6 m). Differs from
    `register_to_depth` by the colour camera's resampling only.
    """
    out = view
    if shift_px[0] or shift_px[1]:
        k = rig.depth.fx / rig.color.fx
        M = np.float32([[1, 0, shift_px[0] * k], [0, 1, shift_px[1] * k]])
        out = cv2.warpAffine(
            out, M, (out.shape[1], out.shape[0]), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
        )
    out = add_noise(out, noise_sigma, rng)
    if out is view:
        out = view.copy()
    bad = ~_color_fov(rig) | (sensor_depth_m <= 0)
    if occlusion_test:
        from generator.sensor.sr300 import projector_shadow

        center_x = -(np.asarray(rig.R, np.float64).T @ np.asarray(rig.t))[0]
        bad |= projector_shadow(true_depth_m, rig.depth, center_x)
    np.copyto(out, np.uint8(0), where=bad[..., None])
    return out
