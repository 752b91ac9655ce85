"""SR300 depth model: projector shadow, disparity-space noise, edge artefacts, dropout, range, units.

Everything here works on z-depth maps in the depth camera's view (metres, 0 = invalid) at any
resolution: the intrinsics say which. Sources and the choice of every default are in
docs/sensor.md; in short:

- range 0.2-1.5 m and native unit 1/8 mm: librealsense `camera_specs.md` and the SR300 TPAMI paper
  (Zabatani et al. 2020, "0.125 mm depth resolution"); exported in millimetres (uint16) as the
  SynthHands PNGs are;
- coded light triangulates between the IR projector and the IR camera, so surfaces the projector
  cannot see have no depth (projector shadow) and the noise is a disparity error:
  sigma_z = z^2 sigma_d / (f b), f the native depth focal length, b the projector baseline;
- lateral jitter of 0.5 px and subpixel disparity noise follow Handa et al. (ICL-NUIM / simkinect);
  holes where the 3x3 depth range is large and on dark surfaces follow BlenderProc's Kinect model.

The projector sits at `projector_offset_x_m` along the camera's x axis. The baseline is not
published; -45 mm (on the colour camera's side, 40-50 mm is the usual estimate) is the default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from generator.dataset import _switch
from generator.dataset.calibration import NATIVE_WIDTH, Intrinsics, pixel_rays
from generator.sensor._arrays import mask_box, nonzero2d
from generator.sensor._random import (
    _QUANTILES,
    counter_draws,
    draw_key,
    jitter_table,
    normal_pairs,
    uniform_pairs,
)

_K3 = np.ones((3, 3), np.uint8)
_TOL_PX = 0.25  # projector-column slack: float rounding on smooth surfaces must not self-shadow


@dataclass
class SR300Config:
    """The SR300 depth model. Lengths in metres, angles in degrees, pixels at 640x480."""

    enabled: bool = True
    """Apply the model; off gives the exact render depth, range-gated and quantised."""
    min_depth_m: float = field(default=0.2, metadata=dict(min=0.0, max=10.0))
    """Nearest valid depth (librealsense camera_specs: 0.2 m)."""
    max_depth_m: float = field(default=1.5, metadata=dict(min=0.01, max=20.0))
    """Farthest valid depth (librealsense camera_specs: 1.5 m; Intel's SR300 notes say 1.2 m)."""
    depth_unit_m: float = field(default=0.000125, metadata=dict(min=1e-6, max=0.01))
    """Native depth unit: 1/8 mm (SR300 TPAMI paper)."""
    projector_offset_x_m: float = field(default=-0.045, metadata=dict(min=-0.2, max=0.2))
    """IR projector position on the depth camera's x axis (signed). Unpublished; 40-50 mm estimated."""
    shadow: bool = True
    """Invalidate pixels the projector cannot see."""
    disparity_sigma_px: float = field(default=0.08, metadata=dict(min=0.0, max=5.0))
    """Disparity noise (px at 640x480): 0.08 px gives 0.9 mm at 0.5 m and 3.7 mm at 1 m."""
    lateral_jitter_px: float = field(default=0.5, metadata=dict(min=0.0, max=5.0))
    """Std of the per-pixel lookup shift near depth edges (Handa et al.: 0.5 px)."""
    edge_threshold_m: float = field(default=0.02, metadata=dict(min=0.0, max=1.0))
    """A pixel is on a depth edge when the range of its 3x3 neighbourhood exceeds this."""
    edge_invalid_prob: float = field(default=0.4, metadata=dict(min=0.0, max=1.0))
    """Probability that an edge pixel reads invalid."""
    edge_flying_prob: float = field(default=0.3, metadata=dict(min=0.0, max=1.0))
    """Probability that an edge pixel reads a depth between the near and the far side."""
    grazing_start_deg: float = field(default=70.0, metadata=dict(min=0.0, max=90.0))
    """Incidence angle where grazing dropout starts (probability 0)."""
    grazing_end_deg: float = field(default=87.0, metadata=dict(min=0.0, max=90.0))
    """Incidence angle where every pixel drops out."""
    dark_threshold: float = field(default=0.03, metadata=dict(min=0.0, max=1.0))
    """Linear albedo luminance below which the IR return gets too weak."""
    dark_dropout_max: float = field(default=0.8, metadata=dict(min=0.0, max=1.0))
    """Dropout probability of a black (albedo 0) surface."""
    random_dropout_prob: float = field(default=0.002, metadata=dict(min=0.0, max=1.0))
    """Dropout probability of any simulated pixel."""

    def __post_init__(self):
        if self.max_depth_m <= self.min_depth_m:
            raise ValueError(f"max_depth_m ({self.max_depth_m}) must exceed min_depth_m ({self.min_depth_m})")
        if self.grazing_end_deg < self.grazing_start_deg:
            raise ValueError("grazing_end_deg must not be below grazing_start_deg")
        if self.edge_invalid_prob + self.edge_flying_prob > 1.0:
            raise ValueError("edge_invalid_prob + edge_flying_prob must not exceed 1")
        if self.enabled and self.disparity_sigma_px > 0 and abs(self.projector_offset_x_m) < 1e-3:
            raise ValueError("projector_offset_x_m must be at least 1 mm away from 0 (it is the baseline)")


def native_focal(intr: Intrinsics) -> float:
    """The focal length in 640x480 pixels, in which the disparity noise is defined."""
    return intr.fx * NATIVE_WIDTH / intr.width


def axial_sigma(z_m: np.ndarray | float, config: SR300Config, intr: Intrinsics) -> np.ndarray | float:
    """Model std of the depth noise at depth z: z^2 sigma_d / (f b), metres."""
    fb = native_focal(intr) * abs(config.projector_offset_x_m)
    return np.asarray(z_m) ** 2 * config.disparity_sigma_px / fb


def projector_shadow(
    depth_m: np.ndarray,
    intr: Intrinsics,
    offset_x_m: float,
    tol_px: float = 0.25,
    occluded: np.ndarray | None = None,
) -> np.ndarray:
    """Pixels the projector cannot see: (H, W) bool.

    The projector, shifted by `offset_x_m` along x, sees depth pixel (u, z) at column
    u_p = u - fx * offset / z of the same row. Warping a row into the projector with a z-buffer
    keeps, for each projector column, the nearest surface; along a row that is exactly the rule
    "a pixel is hidden when a pixel on the projector's side has already reached a larger u_p"
    (for offset < 0; mirrored for offset > 0), i.e. a running maximum, which is exact in continuous
    u (no splat gaps) and vectorised. `projector_shadow_zbuffer` is the explicit z-buffer.
    `occluded`: depth of the pixels to test when the occluders (`depth_m`) are only some of them.
    """
    if offset_x_m == 0:
        return np.zeros(depth_m.shape, bool)
    if occluded is None and offset_x_m < 0 and depth_m.dtype == np.float32 and _compiled():
        return _projector_shadow_compiled(depth_m, intr, offset_x_m, tol_px)
    target = depth_m if occluded is None else occluded
    tp = _projector_columns(target, intr, offset_x_m)
    up = tp if occluded is None else _projector_columns(depth_m, intr, offset_x_m)
    valid = depth_m > 0
    return _hidden(up, valid, tp, valid if occluded is None else target > 0, offset_x_m, tol_px)


def _projector_shadow_compiled(depth_m: np.ndarray, intr: Intrinsics, offset_x_m: float, tol_px: float):
    """`projector_shadow` (offset < 0, no separate targets) as one compiled pass per row
    (`generator.compositing._kernel.shadow_rows`): the same bits."""
    from generator.compositing import _kernel

    z = np.ascontiguousarray(depth_m, dtype=np.float32)
    out = np.empty(z.shape, bool)
    _kernel.shadow_rows(z, np.float32(-intr.fx * offset_x_m), np.float32(tol_px), out)
    return out


def _projector_columns(z: np.ndarray, intr: Intrinsics, offset_x_m: float) -> np.ndarray:
    """u_p = u - fx offset / z for every pixel (inf where z = 0), float32."""
    with np.errstate(divide="ignore"):
        up = np.float32(-intr.fx * offset_x_m) / z
    up += np.arange(z.shape[1], dtype=np.float32)[None, :]
    return up


def _hidden(up, occluder, tp, target, offset_x_m: float, tol_px: float) -> np.ndarray:
    """Targets (projector columns tp) hidden by occluders (columns up where `occluder`)."""
    every = occluder.all()  # a rendered or ideal scene: no pass to mask out invalid occluders
    if offset_x_m < 0:
        masked = up if every else np.where(occluder, up, np.float32(-np.inf))
        reach = np.maximum.accumulate(masked, axis=1)
        reach -= np.float32(tol_px)
        hidden = tp < reach
    else:  # near surfaces shift left: scan from the right
        masked = up if every else np.where(occluder, up, np.float32(np.inf))
        reach = np.minimum.accumulate(masked[:, ::-1], axis=1)[:, ::-1]
        reach += np.float32(tol_px)
        hidden = tp > reach
    hidden &= target
    return hidden


def projector_shadow_zbuffer(
    depth_m: np.ndarray, intr: Intrinsics, offset_m: tuple[float, float, float], rel_tol: float = 0.01
) -> np.ndarray:
    """Reference projector shadow for any projector offset (x, y, z): an explicit z-buffer, (H, W) bool.

    Every valid pixel is moved into the projector (same intrinsics, parallel axes) and splatted to
    the 2x2 cells around it, which closes gaps where the warp stretches a surface by up to 2 px;
    a pixel is shadowed when a nearer surface owns any of its cells. Slower than
    `projector_shadow` (sorting-free but 4 scatters); used to check it and for 3-D offsets.
    """
    h, w = depth_m.shape
    xn, yn = pixel_rays(intr)
    valid = depth_m > 0
    z = depth_m[valid].astype(np.float64)
    X = xn[valid] * z - offset_m[0]
    Y = yn[valid] * z - offset_m[1]
    Z = z - offset_m[2]
    up = intr.fx * X / Z + intr.cx
    vp = intr.fy * Y / Z + intr.cy
    pad = w  # the projector image is made wide enough for every pixel
    iu = np.floor(up).astype(np.int64) + pad
    iv = np.floor(vp).astype(np.int64) + pad
    ww, hh = w + 2 * pad + 2, h + 2 * pad + 2
    iu = np.clip(iu, 0, ww - 2)
    iv = np.clip(iv, 0, hh - 2)
    zbuf = np.full(hh * ww, np.inf)
    cells = [(iv + dv) * ww + (iu + du) for dv in (0, 1) for du in (0, 1)]
    for c in cells:
        np.minimum.at(zbuf, c, Z)
    nearest = np.min(np.stack([zbuf[c] for c in cells]), axis=0)
    out = np.zeros((h, w), bool)
    out[valid] = Z > nearest * (1 + rel_tol)
    return out


def depth_edges(depth_m: np.ndarray, threshold_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth discontinuities: (edge (H, W) bool, near (H, W) f32, far (H, W) f32) over 3x3 windows.

    Invalid neighbours are ignored (holes do not make edges).
    """
    valid = depth_m > 0
    far = cv2.dilate(depth_m, _K3)
    near = cv2.erode(np.where(valid, depth_m, np.float32(np.inf)).astype(np.float32, copy=False), _K3)
    edge = valid & ((far - near) > threshold_m)
    return edge, near, far


def quantize_native(depth_m: np.ndarray, config: SR300Config) -> np.ndarray:
    """Depth in native units (int32, 0 invalid) after the range gate (applied to the quantised value)."""
    # float64: z * 8000 is exact for any float32 z, so the rounding is the true nearest unit
    kf = np.multiply(depth_m, 1.0 / config.depth_unit_m, dtype=np.float64)
    np.rint(kf, out=kf)
    lo = math.ceil(config.min_depth_m / config.depth_unit_m - 1e-6)
    hi = math.floor(config.max_depth_m / config.depth_unit_m + 1e-6)
    k = kf.astype(np.int32)
    np.copyto(k, 0, where=cv2.inRange(k, lo, hi).reshape(k.shape) == 0)
    return k


def native_to_mm(k: np.ndarray, config: SR300Config) -> np.ndarray:
    """Native units -> uint16 millimetres, rounded half up, exact in integers (0 stays 0)."""
    per_mm = config.depth_unit_m * 1000.0
    if abs(per_mm - 0.125) < 1e-12:  # the SR300 unit: exact integer arithmetic
        return ((k + 4) >> 3).astype(np.uint16)  # k >= 0: the shift is the floor division
    return np.rint(k * per_mm).astype(np.uint16)


def dropout_probability(
    intr: Intrinsics,
    config: SR300Config,
    normals: np.ndarray | None,
    albedo_lum: np.ndarray | None,
    chance: bool = True,
    grazing: np.ndarray | None = None,
) -> np.ndarray:
    """Per-pixel dropout probability from grazing incidence, dark albedo and (chance) random
    dropout, (H, W) f32 for an image with intrinsics `intr` (normals (H, W, 3), albedo_lum (H, W)).
    grazing: `grazing_keep(intr, config, normals)` computed beforehand (normals are then unused)."""
    keep = np.full((intr.height, intr.width), np.float32(1.0 - config.random_dropout_prob * chance))
    if grazing is None and normals is not None:
        grazing = grazing_keep(intr, config, normals)
    if grazing is not None:
        keep *= grazing
    if albedo_lum is not None and config.dark_threshold > 0 and config.dark_dropout_max > 0:
        dark = np.clip(1.0 - albedo_lum * np.float32(1.0 / config.dark_threshold), 0.0, 1.0)
        keep *= 1.0 - np.float32(config.dark_dropout_max) * dark
    return 1.0 - keep


def grazing_keep(
    intr: Intrinsics, config: SR300Config, normals: np.ndarray, box: tuple[slice, slice] | None = None
) -> np.ndarray:
    """Probability that a pixel survives grazing incidence, (H, W) f32: 1 below
    `grazing_start_deg`, falling linearly in cos(incidence) to 0 at `grazing_end_deg`. It depends
    on the geometry only, so a render composited many times computes it once. box: (rows, cols)
    of the image `intr` describes that `normals` (h, w, 3) cover (the result is then (h, w))."""
    if _compiled():
        return _grazing_keep_compiled(intr, config, normals, box)
    rx, ry, rz = _unit_rays(intr, box)
    cos = np.abs(normals[..., 0] * rx + normals[..., 1] * ry + normals[..., 2] * rz)
    c0, c1 = (
        math.cos(math.radians(config.grazing_start_deg)),
        math.cos(math.radians(config.grazing_end_deg)),
    )
    span = max(c0 - c1, 1e-6)
    return np.clip((cos - np.float32(c1)) * np.float32(1.0 / span), 0.0, 1.0)


def _grazing_keep_compiled(intr: Intrinsics, config: SR300Config, normals: np.ndarray, box) -> np.ndarray:
    """`grazing_keep` as one compiled pass (`generator.compositing._kernel.grazing_keep`)."""
    from generator.compositing import _kernel

    rx, ry, rz = _unit_rays(intr, box)
    c0, c1 = (
        math.cos(math.radians(config.grazing_start_deg)),
        math.cos(math.radians(config.grazing_end_deg)),
    )
    span = max(c0 - c1, 1e-6)
    out = np.empty(normals.shape[:2], np.float32)
    _kernel.grazing_keep(normals, rx, ry, rz, np.float32(c1), np.float32(1.0 / span), out)
    return out


_UNIT_RAYS: dict = {}


def _unit_rays(intr: Intrinsics, box=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit rays (x, y, z components, (H, W) each) of every pixel of `intr`, cached; views of
    the (rows, cols) `box` when one is given."""
    if intr not in _UNIT_RAYS:
        xn, yn = pixel_rays(intr)
        norm = np.sqrt(xn * xn + yn * yn + 1.0)
        _UNIT_RAYS[intr] = (xn / norm, yn / norm, (1.0 / norm).astype(np.float32))
    rays = _UNIT_RAYS[intr]
    return rays if box is None else tuple(r[box] for r in rays)


def _shadow_rows(
    z: np.ndarray, rendered: np.ndarray | None, intr: Intrinsics, config: SR300Config
) -> np.ndarray:
    """Projector shadow of rows `z` (full width). With `rendered` given, rendered pixels are hidden
    by anything nearer, other (captured) pixels only by rendered ones: a captured background
    already holds its own shadows."""
    o = config.projector_offset_x_m
    if rendered is None or o == 0:
        return projector_shadow(z, intr, o)
    valid = z > 0
    tp = _projector_columns(z, intr, o)  # one division serves both passes
    rendered_valid = rendered & valid
    hidden_by_render = _hidden(tp, rendered_valid, tp, valid, o, _TOL_PX)
    captured = z[valid & ~rendered]
    if captured.size == 0 or captured.min() >= z[rendered_valid].max(initial=0.0):
        return hidden_by_render  # only a nearer surface occludes: no captured pixel can hide a rendered one
    hidden_by_any = _hidden(tp, valid, tp, valid, o, _TOL_PX)
    return np.where(rendered, hidden_by_any, hidden_by_render)


def simulate_depth(
    depth_m: np.ndarray,
    *,
    intr: Intrinsics,
    rng: np.random.Generator,
    config: SR300Config,
    normals: np.ndarray | None = None,
    albedo_lum: np.ndarray | None = None,
    noise_mask: np.ndarray | None = None,
    dropout_p: np.ndarray | None = None,
    grazing: np.ndarray | None = None,
) -> tuple[np.ndarray, dict]:
    """Ideal z-depth -> SR300 depth in native units.

    depth_m: (H, W) float32 metres, 0 = nothing; normals: (H, W, 3) camera-frame unit normals or
    None (no grazing dropout); albedo_lum: (H, W) linear albedo luminance or None (no dark
    dropout); noise_mask: (H, W) bool, the rendered pixels (None = all pixels are rendered). A
    captured background is real sensor data already, so only rendered pixels get noise, dropout,
    lateral jitter and edge artefacts (edges that touch a rendered pixel), and captured pixels are
    shadowed only where a rendered surface hides them from the projector. Work is confined to the
    rendered pixels' bounding box (rows, for the shadow). dropout_p: (H, W) grazing and dark
    dropout probability computed beforehand (`dropout_probability(..., chance=False)`), used
    instead of normals and albedo_lum. grazing: (H, W) `grazing_keep` of the normals computed
    beforehand (a render composited many times), used instead of normals.
    Returns (native (H, W) int32, 0 invalid; pixel counts of shadow, edges and dropout).
    """
    z_all = np.array(depth_m, dtype=np.float32, copy=True)
    if not config.enabled:
        return quantize_native(z_all, config), {}
    box = (slice(None), slice(None)) if noise_mask is None else mask_box(noise_mask, 2)
    if box is None:  # nothing rendered: the captured depth as it is
        return quantize_native(z_all, config), dict(shadow_px=0, edge_px=0, dropout_px=0)
    rows, cols = box
    sub_intr = intr if noise_mask is None else _crop_intrinsics(intr, rows, slice(None))
    shadow = None
    if config.shadow:
        nm_rows = None if noise_mask is None else noise_mask[rows]
        shadow = _shadow_rows(z_all[rows], nm_rows, sub_intr, config)

    z = z_all[rows, cols]  # a view: edits land in z_all
    nm = None if noise_mask is None else noise_mask[rows, cols]
    crop = _crop_intrinsics(intr, rows, cols)
    px = intr.width / NATIVE_WIDTH  # 640-pixel lengths -> this image's pixels
    compiled = _compiled()
    edge_px = (_edges_compiled if compiled else _edges)(z, nm, rng, config, px)
    if compiled:
        return _simulate_tail_compiled(z_all, box, nm, shadow, rng, intr, config, crop, edge_px,
                                       normals, albedo_lum, dropout_p, grazing)  # fmt: skip
    idx, u = counter_draws(draw_key(rng), z.size)  # the box's per-pixel draws, row-major
    if config.disparity_sigma_px > 0:
        # d = fb / z; d' = d + sigma_d n; z' = fb / d' = z / (1 + sigma_d n z / fb)
        s = np.take(_noise_table(intr, config), idx).reshape(z.shape)
        s *= z
        s += np.float32(1.0)
        if nm is None:
            np.divide(z, s, out=z)
        else:
            np.copyto(z, z / s, where=nm)

    if dropout_p is not None:  # precomputed grazing / dark probability; chance added here
        # 1 - (1 - p) (1 - r) = p (1 - r) + r
        r = np.float32(config.random_dropout_prob)
        p = dropout_p[rows, cols] * (np.float32(1.0) - r)
        p += r
    else:
        nrm = None if normals is None else normals[rows, cols]
        lum = None if albedo_lum is None else albedo_lum[rows, cols]
        graze = None if grazing is None else grazing[rows, cols]
        p = dropout_probability(crop, config, nrm, lum, grazing=graze)
    dropped = np.less(u.reshape(z.shape), p)
    if nm is not None:
        dropped &= nm
    np.copyto(z, np.float32(0.0), where=dropped)
    if shadow is not None:
        np.copyto(z_all[rows], np.float32(0.0), where=shadow)
    k = quantize_native(z_all, config)
    stats = dict(
        shadow_px=int(np.count_nonzero(shadow)) if shadow is not None else 0,
        edge_px=edge_px,
        dropout_px=int(np.count_nonzero(dropped)),
    )
    return k, stats


def _jitter_box(edge: np.ndarray, config: SR300Config, px: float) -> tuple[slice, slice] | None:
    """The edges' box, grown so that every jitter lookup (tails at 4.3 sigma, from the 1-px band)
    stays inside it: edges (and their band) are sparse, so they are indexed inside it only."""
    return mask_box(edge, 2 + math.ceil(4.3 * config.lateral_jitter_px * px))


def _edges(z: np.ndarray, nm, rng, config: SR300Config, px: float) -> int:
    """`simulate_depth`'s lateral jitter and edge artefacts (dropped and flying pixels) on the
    box's depth z (h, w) float32, in place, for edges that touch a rendered pixel of nm (h, w)
    bool (None: all); returns the number of edge pixels. px: this image's pixels per 640-px.
    Their draws come from two counter streams (`_random`), one for the jitter band's pixels and
    one for the edge pixels, in row-major order."""
    edge, near, far = depth_edges(z, config.edge_threshold_m)
    if nm is not None:
        edge &= cv2.dilate(nm.view(np.uint8), _K3).view(bool)
    ebox = _jitter_box(edge, config, px)
    if ebox is None:
        return 0
    jitter_key, edge_key = draw_key(rng), draw_key(rng)
    _jitter_edges(z[ebox], edge[ebox], jitter_key, config.lateral_jitter_px * px)
    ev, eu = nonzero2d(edge[ebox])
    ev += ebox[0].start
    eu += ebox[1].start
    r0, r1 = uniform_pairs(edge_key, ev.size)
    drop = r0 < config.edge_invalid_prob
    fly = ~drop & (r0 < config.edge_invalid_prob + config.edge_flying_prob)
    ze = np.where(fly, near[ev, eu] + r1 * (far[ev, eu] - near[ev, eu]), z[ev, eu])
    ze[drop] = 0.0
    z[ev, eu] = ze
    return int(ev.size)


def _edges_compiled(z: np.ndarray, nm, rng, config: SR300Config, px: float) -> int:
    """`_edges` with compiled kernels (the edge map and the near and far depths in one pass, the
    jitter and the artefacts each in one pass with their draws): the same values."""
    from generator.compositing import _kernel

    edge = np.empty(z.shape, bool)
    near, far = np.empty(z.shape, np.float32), np.empty(z.shape, np.float32)
    no_mask = np.zeros((0, 0), bool)
    thr = np.float32(config.edge_threshold_m)
    _kernel.depth_edges(z, thr, no_mask if nm is None else nm, edge, near, far)
    ebox = _jitter_box(edge, config, px)
    if ebox is None:
        return 0
    jitter_key, edge_key = draw_key(rng), draw_key(rng)
    sigma = config.lateral_jitter_px * px
    if sigma > 0:
        _kernel.jitter_band(z[ebox], edge[ebox], jitter_key, jitter_table(sigma))
    p_drop = np.float32(config.edge_invalid_prob)
    p_fly = np.float32(config.edge_invalid_prob + config.edge_flying_prob)
    return _kernel.edge_artefacts(z[ebox], edge[ebox], near[ebox], far[ebox], edge_key, p_drop, p_fly)


def _compiled() -> bool:
    """Whether the compiled kernels run (`generator.dataset._switch`: the numpy path never loads numba)."""
    return _switch.enabled()


def _dropout_p(rows, cols, intr, crop, config, normals, albedo_lum, dropout_p, grazing) -> np.ndarray:
    """The dropout probability over the box (rows, cols), as `simulate_depth` computes it."""
    if dropout_p is not None:  # precomputed grazing / dark probability; chance added here
        # 1 - (1 - p) (1 - r) = p (1 - r) + r
        r = np.float32(config.random_dropout_prob)
        p = dropout_p[rows, cols] * (np.float32(1.0) - r)
        p += r
        return p
    nrm = None if normals is None else normals[rows, cols]
    lum = None if albedo_lum is None else albedo_lum[rows, cols]
    graze = None if grazing is None else grazing[rows, cols]
    return dropout_probability(crop, config, nrm, lum, grazing=graze)


def _simulate_tail_compiled(z_all, box, nm, shadow, rng, intr, config, crop, edge_px, normals,
                            albedo_lum, dropout_p, grazing) -> tuple[np.ndarray, dict]:  # fmt: skip
    """`simulate_depth` from the disparity noise on, with the same draws in the same order, as one
    compiled pass (`generator.compositing._kernel.sensor_tail`): the same bytes."""
    from generator.compositing import _kernel

    rows, cols = box
    r0, r1, _ = rows.indices(z_all.shape[0])
    c0, c1, _ = cols.indices(z_all.shape[1])
    shape = (r1 - r0, c1 - c0)
    idx, u = counter_draws(draw_key(rng), shape[0] * shape[1])  # as the numpy path draws them
    u = u.reshape(shape)
    table = np.zeros(1, np.float32)
    if config.disparity_sigma_px > 0:
        table = _noise_table(intr, config)
    else:
        idx = idx[:0]  # no noise
    if dropout_p is not None:  # the chance dropout is added in the kernel (the same float32 steps)
        p, chance = dropout_p[rows, cols], np.float32(config.random_dropout_prob)
    else:
        p = _dropout_p(rows, cols, intr, crop, config, normals, albedo_lum, dropout_p, grazing)
        chance = np.float32(-1.0)
    lo = math.ceil(config.min_depth_m / config.depth_unit_m - 1e-6)
    hi = math.floor(config.max_depth_m / config.depth_unit_m + 1e-6)
    out = np.empty(z_all.shape, np.int32)
    no_mask = np.zeros((0, 0), bool)
    dropped = _kernel.sensor_tail(
        z_all, r0, r1, c0, c1, no_mask if nm is None else nm, idx, table, p, chance, u,
        no_mask if shadow is None else shadow, 1.0 / config.depth_unit_m, lo, hi, out,
    )  # fmt: skip
    stats = dict(
        shadow_px=int(np.count_nonzero(shadow)) if shadow is not None else 0,
        edge_px=int(edge_px),
        dropout_px=int(dropped),
    )
    return out, stats


def _noise_table(intr: Intrinsics, config: SR300Config) -> np.ndarray:
    """(65536,) float32: the disparity noise's sigma_d / (f b) times the normal quantile of each
    16-bit draw (`_random._QUANTILES`)."""
    fb = native_focal(intr) * abs(config.projector_offset_x_m)
    return _QUANTILES * np.float32(config.disparity_sigma_px / fb)


def _crop_intrinsics(intr: Intrinsics, rows: slice, cols: slice) -> Intrinsics:
    """Intrinsics of a crop (principal point moved, size = the crop)."""
    r0, r1, _ = rows.indices(intr.height)
    c0, c1, _ = cols.indices(intr.width)
    return Intrinsics(intr.fx, intr.fy, intr.cx - c0, intr.cy - r0, c1 - c0, r1 - r0)


def _jitter_edges(z: np.ndarray, edge: np.ndarray, key: np.uint64, sigma_px: float) -> np.ndarray:
    """Nearest-neighbour lookup shifted by N(0, sigma) px, in a 1-px band around depth edges, in
    place (z is returned); the shifts of the band's pixels (row-major) from the counter stream
    `key` (`_random.normal_pairs`).

    On smooth surfaces a sub-pixel lookup shift changes depth by far less than the axial noise, so
    only the band where it matters (ragged silhouettes) is resampled; the rest is left untouched.
    """
    if sigma_px <= 0:
        return z
    band = cv2.dilate(edge.view(np.uint8), _K3).view(bool)
    bv, bu = nonzero2d(band)
    dv, du = normal_pairs(key, bv.size, sigma_px)
    sv = np.clip(np.rint(bv + dv).astype(np.intp), 0, z.shape[0] - 1)
    su = np.clip(np.rint(bu + du).astype(np.intp), 0, z.shape[1] - 1)
    z[bv, bu] = z[sv, su]  # the gather completes before the scatter: every lookup reads the input
    return z
