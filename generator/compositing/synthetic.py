"""Synthetic render layers and asset banks, ray-cast in numpy.

Until (and besides) real Blender renders, the compositor is tested and benchmarked on layers that
obey the same contract: a hand made of capsules posed by the shared forward kinematics, a forearm,
a UV-mapped sphere as the object and optionally a wall; Lambert + Phong light passes so that
combined = albedo x diffuse_light + glossy_color x glossy_light + emission holds exactly.
`write_bank` writes procedural textures, skins and RGB-D backgrounds in the asset formats, so the
bank's file path is exercised too.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np

import handmodel
from generator.dataset.calibration import SR300_DEPTH, Intrinsics, pixel_rays
from generator.dataset.layers import PART_ARM, bone_part

_LIGHT = np.array([-0.35, -0.55, -0.76])  # towards the light: up-left, on the camera's side
_LIGHT /= np.linalg.norm(_LIGHT)
SKIN_ALBEDO = (0.55, 0.33, 0.24)
OBJECT_CHROMA_ALBEDO = (0.9, 0.05, 0.6)  # the plain pink the object is rendered with


def _rays(intr: Intrinsics) -> np.ndarray:
    xn, yn = pixel_rays(intr)
    d = np.stack([xn, yn, np.ones_like(xn)], -1).astype(np.float64)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _capsule(rd: np.ndarray, a: np.ndarray, b: np.ndarray, r: float):
    """Ray (origin 0) - capsule hit distance (inf = miss) and the axis parameter in [0, 1]."""
    ba, oa = b - a, -a
    baba = ba @ ba
    bard = rd @ ba
    baoa = oa @ ba
    rdoa = rd @ oa
    oaoa = oa @ oa
    A = baba - bard * bard
    B = baba * rdoa - baoa * bard
    C = baba * oaoa - baoa * baoa - r * r * baba
    h = B * B - A * C
    t = np.full(rd.shape[:-1], np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        tb = (-B - np.sqrt(h)) / A
        y = baoa + tb * bard
        body = (h >= 0) & (y > 0) & (y < baba)
        t[body] = tb[body]
        for end in (a, b):  # spherical caps
            oc = -end
            bb = rd @ oc
            hc = bb * bb - (oc @ oc - r * r)
            tc = -bb - np.sqrt(hc)
            hit = (hc >= 0) & (tc > 0) & (tc < t) & ~body
            t[hit] = tc[hit]
    with np.errstate(invalid="ignore"):
        p = rd * t[..., None]
        s = np.clip(((p - a) @ ba) / baba, 0, 1)
    return t, s


def _sphere(rd: np.ndarray, c: np.ndarray, r: float):
    bb = -(rd @ c)
    h = bb * bb - (c @ c - r * r)
    with np.errstate(invalid="ignore"):
        t = -bb - np.sqrt(h)
    return np.where((h >= 0) & (t > 0), t, np.inf)


def hand_pose(rng: np.random.Generator | None = None) -> np.ndarray:
    """A (26,) left-hand pose in the depth camera frame: wrist low in the image, fingers up, a
    half-closed grasp, back of the hand towards the camera (egocentric)."""
    th = np.zeros(26)
    th[:3] = [-0.02, 0.08, 0.38]
    th[3:6] = [0.0, 0.0, math.pi]
    flex = np.radians([20, 10, 20, 10, 35, 0, 45, 30, 35, 0, 50, 30, 40, 0, 50, 30, 45, 0, 50, 30])
    if rng is not None:
        flex = flex + rng.uniform(-0.15, 0.15, 20)
    th[6:] = flex
    return handmodel.clip_to_limits(th)


def hand_object_layers(
    width: int = 320,
    height: int = 240,
    *,
    theta: np.ndarray | None = None,
    object_albedo=None,
    wall_depth_m: float | None = 0.9,
    intr: Intrinsics | None = None,
) -> dict:
    """Render-layer dict (the `LAYER_SPEC` contract) of a capsule hand holding a sphere.

    object_albedo: None (plain chroma pink), or a callable (u, v) -> (..., 3) linear albedo (the
    object is then "rendered with that texture"). wall_depth_m: a slanted wall behind (render
    background, mask all false) or None (nothing: depth 0).
    """
    intr = intr or SR300_DEPTH.scaled(width, height)
    rd = _rays(intr)
    theta = hand_pose() if theta is None else np.asarray(theta, float)
    joints = handmodel.forward_kinematics(theta, side="left")
    hw = rd.shape[:2]
    best = np.full(hw, np.inf)
    label = np.zeros(hw, np.uint8)  # 1 hand, 2 forearm, 3 object, 4 wall
    part = np.zeros(hw, np.uint8)
    normal = np.zeros(hw + (3,))
    uv = np.zeros(hw + (2,))

    segs = [(handmodel.PARENTS[i], i, 0.0085 if i > 4 else 0.011) for i in range(1, 21)]
    segs += [(0, k, 0.012) for k in (5, 9, 13, 17)] + [(5, 17, 0.014), (0, 9, 0.02), (1, 5, 0.01)]
    seg_parts = [bone_part(i, j) for i, j, _ in segs[:24]] + [
        bone_part(0, 5),
        bone_part(0, 9),
        bone_part(1, 2),
    ]
    for n, (i, j, r) in enumerate(segs):
        a, b = joints[i], joints[j]
        t, s = _capsule(rd, a, b, r)
        hit = t < best
        if not hit.any():
            continue
        best[hit] = t[hit]
        label[hit] = 1
        part[hit] = seg_parts[n]
        p = rd[hit] * t[hit, None]
        axis = a + (b - a) * s[hit, None]
        nrm = (p - axis) / np.linalg.norm(p - axis, axis=-1, keepdims=True)
        normal[hit] = nrm
        ang = np.arctan2(nrm[:, 0], nrm[:, 2])
        uv[hit] = np.stack([(ang / (2 * math.pi)) % 1.0, (n + s[hit]) / len(segs)], -1)

    wrist, mid = joints[0], joints[9]
    back = wrist + (wrist - mid) / np.linalg.norm(wrist - mid) * 0.25
    t, s = _capsule(rd, wrist + (back - wrist) * 0.08, back, 0.03)
    hit = t < best
    best[hit], label[hit], part[hit] = t[hit], 2, PART_ARM
    p = rd[hit] * t[hit, None]
    axis = wrist + (back - wrist) * (0.08 + 0.92 * s[hit, None])
    normal[hit] = (p - axis) / np.linalg.norm(p - axis, axis=-1, keepdims=True)
    uv[hit] = np.stack([np.arctan2(normal[hit, 0], normal[hit, 2]) / (2 * math.pi) % 1.0, s[hit]], -1)

    centre = (joints[3] + joints[7]) / 2 + np.array([0.025, 0.005, 0.04])
    rad = 0.04
    t = _sphere(rd, centre, rad)
    hit = t < best
    best[hit], label[hit], part[hit] = t[hit], 3, 0
    nrm = (rd[hit] * t[hit, None] - centre) / rad
    normal[hit] = nrm
    uv[hit] = np.stack(
        [np.arctan2(nrm[:, 0], -nrm[:, 2]) / (2 * math.pi) + 0.5, np.arccos(-nrm[:, 1]) / math.pi], -1
    )

    if wall_depth_m is not None:
        n_wall = np.array([0.25, -0.2, -1.0])
        n_wall /= np.linalg.norm(n_wall)
        d_wall = -wall_depth_m * n_wall[2]  # plane n.x = -d_wall... passes through (0, 0, z)
        denom = rd @ n_wall
        t = np.where(denom < -1e-6, -d_wall / denom, np.inf)
        hit = t < best
        best[hit], label[hit], part[hit] = t[hit], 4, 0
        normal[hit] = n_wall
        p = rd[hit] * t[hit, None]
        uv[hit] = p[:, :2] * 2.0

    geo = np.isfinite(best)
    depth = np.where(geo, best * rd[..., 2], 0.0)
    albedo = np.zeros(hw + (3,))
    albedo[label == 1] = SKIN_ALBEDO
    albedo[label == 2] = np.array(SKIN_ALBEDO) * 0.95
    if object_albedo is None:
        albedo[label == 3] = OBJECT_CHROMA_ALBEDO
    else:
        m = label == 3
        albedo[m] = object_albedo(uv[m, 0], uv[m, 1])
    albedo[label == 4] = (0.35, 0.35, 0.33)

    ndl = np.clip(normal @ _LIGHT, 0, None)  # _LIGHT points towards the light
    diffuse_light = (0.3 + 1.1 * ndl)[..., None] * np.array([1.0, 0.97, 0.92])
    refl = 2 * (normal @ _LIGHT)[..., None] * normal - _LIGHT  # the light's mirror direction
    spec = np.clip(-(refl * rd).sum(-1), 0, None) ** 24  # towards the camera (-ray)
    glossy_light = (0.9 * spec)[..., None] * np.ones(3)
    glossy_color = np.zeros(hw + (3,))
    glossy_color[(label == 1) | (label == 2)] = 0.05
    glossy_color[label == 3] = 0.12
    for arr in (diffuse_light, glossy_light):
        arr[~geo] = 0
    emission = np.zeros(hw + (3,))
    combined = albedo * diffuse_light + glossy_color * glossy_light + emission
    f = np.float32
    return dict(
        combined=combined.astype(f), albedo=albedo.astype(f), diffuse_light=diffuse_light.astype(f),
        glossy_color=glossy_color.astype(f), glossy_light=glossy_light.astype(f), emission=emission.astype(f),
        depth=depth.astype(f), normal=normal.astype(f), uv=uv.astype(f), mask_hand=label == 1,
        mask_forearm=label == 2, mask_object=label == 3, part=part, alpha=geo.astype(f),
    )  # fmt: skip


# ---------------------------------------------------------------- procedural assets


def _tileable_noise(rng, size: int, cutoff: float) -> np.ndarray:
    """(size, size) tileable smooth noise in [0, 1] (low-pass filtered white noise via FFT)."""
    f = np.fft.fftfreq(size)
    rr = np.sqrt(f[:, None] ** 2 + f[None, :] ** 2)
    spec = np.fft.fft2(rng.standard_normal((size, size))) * np.exp(-((rr / cutoff) ** 2))
    n = np.real(np.fft.ifft2(spec))
    return (n - n.min()) / (np.ptp(n) + 1e-12)


def object_texture(rng: np.random.Generator, size: int = 128) -> np.ndarray:
    """A tileable (size, size, 3) uint8 sRGB texture: checker, stripes, plaid or blotches."""
    kind = rng.integers(4)
    y, x = np.mgrid[0:size, 0:size] / size
    c1, c2 = rng.uniform(0, 255, 3), rng.uniform(0, 255, 3)
    k = int(rng.integers(2, 6))
    if kind == 0:
        w = ((np.floor(x * 2 * k) + np.floor(y * 2 * k)) % 2)[..., None]
    elif kind == 1:
        w = (0.5 + 0.5 * np.sin(2 * math.pi * k * (x + y)))[..., None]
    elif kind == 2:
        w = (0.5 + 0.25 * np.sin(2 * math.pi * k * x) + 0.25 * np.sin(2 * math.pi * (k + 1) * y))[..., None]
    else:
        w = (_tileable_noise(rng, size, 0.05) > 0.5)[..., None].astype(float)
    img = c1 * w + c2 * (1 - w) + 12 * (_tileable_noise(rng, size, 0.3)[..., None] - 0.5)
    return np.clip(img, 0, 255).astype(np.uint8)


SKIN_TONES_SRGB = [
    (246, 215, 190),
    (232, 190, 160),
    (214, 160, 125),
    (184, 126, 90),
    (132, 86, 58),
    (88, 56, 38),
]


def skin_texture(rng: np.random.Generator, tone: int, size: int = 128) -> np.ndarray:
    """(size, size, 3) uint8 sRGB skin atlas: a tone with blotchy redness and fine pores."""
    base = np.array(SKIN_TONES_SRGB[tone % len(SKIN_TONES_SRGB)], float)
    red = _tileable_noise(rng, size, 0.04)[..., None] - 0.5
    pores = _tileable_noise(rng, size, 0.4)[..., None] - 0.5
    img = base * (1 + 0.08 * pores) + red * np.array([18, -6, -8])
    return np.clip(img, 0, 255).astype(np.uint8)


def background_frame(
    rng: np.random.Generator, intr: Intrinsics = SR300_DEPTH, captured: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """A desk scene: (H, W, 3) uint8 sRGB, (H, W) uint16 mm.

    A table plane, a back wall and a few box-like capsules, textured with smooth noise. captured:
    as an SR300 would capture it (depth beyond its range invalid, a few holes); else the exact
    depth of a rendered background (no invalid pixel).
    """
    rd = _rays(intr)
    hw = rd.shape[:2]
    best = np.full(hw, np.inf)
    col = np.zeros(hw + (3,))
    wall_z = rng.uniform(0.9, 1.6)
    tnoise = _tileable_noise(rng, 256, 0.02)
    planes = [
        (np.array([0.0, 0.0, -1.0]), wall_z, rng.uniform(60, 230, 3)),
        (np.array([0.0, -1.0, -0.35]), rng.uniform(0.25, 0.4), rng.uniform(60, 200, 3)),
    ]
    for n, dist, c in planes:
        n = n / np.linalg.norm(n)
        denom = rd @ n
        t = np.where(denom < -1e-6, -dist / denom, np.inf)  # plane n.x + dist = 0
        hit = t < best
        best[hit] = t[hit]
        p = rd[hit] * t[hit, None]
        q = (
            (np.floor(p[:, 0] * 300) % 256).astype(int),
            (np.floor((p[:, 1] + p[:, 2]) * 300) % 256).astype(int),
        )
        col[hit] = c * (0.75 + 0.5 * tnoise[q[1], q[0]])[:, None]
    for _ in range(int(rng.integers(2, 5))):
        a = np.array([rng.uniform(-0.5, 0.5), rng.uniform(0.0, 0.3), rng.uniform(0.6, wall_z)])
        b = a + np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.3, -0.05), 0.0])
        t, _ = _capsule(rd, a, b, rng.uniform(0.03, 0.08))
        hit = t < best
        best[hit] = t[hit]
        col[hit] = rng.uniform(20, 255, 3) * (0.8 + 0.2 * rd[hit, :1])
    shade = 0.7 + 0.3 * (1 - (np.arange(hw[0]) / hw[0]))[:, None, None]
    color = np.clip(col * shade, 0, 255).astype(np.uint8)
    z = np.where(np.isfinite(best), best * rd[..., 2], 0.0)
    holes = _tileable_noise(rng, max(hw), 0.03)[: hw[0], : hw[1]] > 0.93
    if captured:
        z[(z < 0.2) | (z > 1.5)] = 0
        z[holes] = 0
    else:
        z[z <= 0] = 3.0  # rays that miss everything: a far wall
    return color, np.rint(z * 1000).astype(np.uint16)


def _write_png(path: Path, img: np.ndarray) -> None:
    tmp = path.with_name(path.stem + ".tmp.png")
    if img.ndim == 3:
        img = img[..., ::-1]
    if not cv2.imwrite(str(tmp), img):
        raise OSError(f"{path}: cannot write")
    tmp.replace(path)


def write_bank(
    root: str | Path,
    *,
    seed: int = 0,
    textures: int = 6,
    skins: int = 6,
    backgrounds: int = 4,
    captured: bool = True,
) -> dict:
    """Procedural assets in the asset formats under `root`: textures/*.png, skins/*.png,
    backgrounds/NN/{color.png, depth.png, intrinsics.json}; captured: backgrounds look like real
    captures (holes), else like rendered ones (exact depth). Returns the three folders."""
    root = Path(root)
    rng = np.random.default_rng(seed)
    out = {k: root / k for k in ("textures", "skins", "backgrounds")}
    for d in out.values():
        d.mkdir(parents=True, exist_ok=True)
    for i in range(textures):
        _write_png(out["textures"] / f"tex_{i:03d}.png", object_texture(rng))
    for i in range(skins):
        _write_png(out["skins"] / f"skin_{i:02d}.png", skin_texture(rng, i))
    for i in range(backgrounds):
        d = out["backgrounds"] / f"{i:03d}"
        d.mkdir(exist_ok=True)
        color, depth = background_frame(rng, captured=captured)
        _write_png(d / "color.png", color)
        _write_png(d / "depth.png", depth)
        (d / "intrinsics.json").write_text(json.dumps(SR300_DEPTH.to_dict()))
    return out
