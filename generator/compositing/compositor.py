"""Render once, composite many: render layers -> SR300-like RGB-D samples.

`composite(layers, seed=, bank=, config=)` is one stateless call: every draw comes from `seed`
(one independent stream per stage, so switching a stage off leaves the others' draws unchanged),
nothing is kept between calls except the bank's cache of decoded assets, so it runs the same in a
DataLoader worker and in the offline export. Stages, in order:

1. object re-texturing: object pixels take a bank texture looked up through the UV layer
   (scale, rotation, offset, hue rotation drawn), then colour = albedo x diffuse_light +
   glossy_color x glossy_light + emission (the recombination the render layers satisfy);
2. skin swap: hand pixels the same way with a bank skin texture in the hand mesh's UV space;
   forearm pixels keep their albedo scaled by the new/old mean skin colour (the forearm mesh has
   its own UVs);
3. background: a captured RGB-D background from the bank, shifted by a random (u, v) offset in
   [-100, 100] px (at 640x480; the paper's table), composited per pixel: nearer wins;
4. the SR300 depth model (`generator.sensor.sr300`) on the composite depth;
5. the colour camera (`generator.sensor.color`): exposure, white balance, blur, the colour
   camera's own view (warped), noise, and the colormap `color_on_depth` from the sensor depth.

`chroma_export` writes the raw render the way SynthHands ships it: background RGB (14, 255, 14).
The per-pixel chains (texture lookup maps, relighting, the foreground-over-background blend, the
camera's gain table, the render's light, the SR300 model's depth edges, edge jitter and
artefacts, its tail and the rendered background's dropout, the per-pixel random draws, the
colour camera's splat, hole fill, maps and noise) run as compiled loops
(`generator.compositing._kernel`, numba) that give the numpy path's bytes;
`SYNTHHANDS_COMPOSITOR_KERNEL=numpy` runs the numpy reference instead. The first composite of a
process raises glibc's malloc thresholds (`_heap`) so that later ones reuse freed pages.
Layer conventions (the render job's contract): `generator.dataset.layers`; UV (0, 0) is the bottom-left
corner of a texture image (Blender's convention).
"""

from __future__ import annotations

import functools
import json
import math
import time
from dataclasses import dataclass, field, fields

import cv2
import numpy as np

from generator.compositing import _heap, _kernel
from generator.compositing.bank import AugmentationBank
from generator.dataset import _switch
from generator.dataset.calibration import NATIVE_WIDTH, Intrinsics, Rig
from generator.dataset.colorspace import linear_to_srgb, luminance, srgb_to_linear
from generator.dataset.layers import (
    CHROMA_RGB,
    JOINT_PARTS,
    MASK_BACKGROUND,
    PART_ARM,
    LayerError,
    label_map,
    validate_layers,
)
from generator.dataset.seeds import CompositeStage, composite_streams
from generator.sensor._arrays import mask_box
from generator.sensor.color import (
    ColorCameraConfig,
    add_noise,
    camera_gains,
    camera_lut,
    color_camera_view,
    defocus,
    register_in_depth_view,
    register_to_depth,
    sample_color_params,
)
from generator.sensor.sr300 import (
    SR300Config,
    dropout_probability,
    grazing_keep,
    native_to_mm,
    simulate_depth,
)

WRIST_PARTS = sorted(JOINT_PARTS[0] - {PART_ARM})
"""The hand's parts next to the arm (the wrist's skin): the arm's colour follows them."""
_IS_WRIST = np.isin(np.arange(256), WRIST_PARTS)  # part id -> bool: one lookup, not `np.isin`'s sort
_APPEARANCE = ("combined", "albedo", "diffuse_light", "glossy_color", "glossy_light", "emission", "uv")
_APPEARANCE += ("mask_hand", "mask_forearm", "mask_object", "alpha", "part")


# ---------------------------------------------------------------- config


@dataclass
class ObjectTextureConfig:
    """Object re-texturing through the UV layer."""

    enabled: bool = True
    """Re-texture object pixels when the bank has textures."""
    scale: tuple[float, float] = field(default=(0.5, 3.0), metadata=dict(min=0.01, max=100.0))
    """Texture repeats per UV unit, log-uniform in this range."""
    rotation_deg: float = field(default=180.0, metadata=dict(min=0.0, max=180.0))
    """Texture rotation, uniform in [-r, r]."""
    hue_deg: float = field(default=180.0, metadata=dict(min=0.0, max=180.0))
    """Hue rotation about the grey axis, uniform in [-h, h]."""
    random_offset: bool = True
    """Shift the texture by a uniform random fraction of a tile in u and v."""

    def __post_init__(self):
        if self.scale[1] < self.scale[0]:
            raise ValueError(f"scale: upper bound {self.scale[1]} below lower bound {self.scale[0]}")


@dataclass
class SkinConfig:
    """Skin tone swap on hand pixels."""

    enabled: bool = True
    """Swap the skin when the bank has skin textures."""


@dataclass
class BackgroundConfig:
    """Captured RGB-D backgrounds."""

    enabled: bool = True
    """Replace the render's background when the bank has backgrounds."""
    offset_px: int = field(default=100, metadata=dict(min=0, max=320))
    """Largest (u, v) shift, 640-pixel units, uniform integer in [-offset, offset] (paper: 100)."""
    max_hidden_hand: float = field(default=0.15, metadata=dict(min=0.0, max=1.0))
    """Largest share of the hand's rendered pixels a background surface may hide (a desk edge in
    front of the wrist, never the whole hand); 1 = unbounded."""
    tries: int = field(default=4, metadata=dict(min=1, max=100))
    """Offsets drawn before the background is pushed back instead (its depth scaled up until it
    hides at most `max_hidden_hand`)."""


@dataclass
class CompositeConfig:
    """Everything `composite` draws from; a section of data set and training configs."""

    object_texture: ObjectTextureConfig = field(default_factory=ObjectTextureConfig)
    skin: SkinConfig = field(default_factory=SkinConfig)
    background: BackgroundConfig = field(default_factory=BackgroundConfig)
    sensor: SR300Config = field(default_factory=SR300Config)
    color: ColorCameraConfig = field(default_factory=ColorCameraConfig)


# ---------------------------------------------------------------- stages


@functools.lru_cache(maxsize=16)
def hue_matrix(deg: float) -> np.ndarray:
    """(3, 3) float32 rotation of linear RGB about the grey axis by `deg` degrees (read-only, cached:
    both views of a composite rotate by the same draw)."""
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    k = np.array([[0, -1, 1], [1, 0, -1], [-1, 1, 0]], np.float64) / math.sqrt(3)
    m = (c * np.eye(3) + (1 - c) / 3 * np.ones((3, 3)) + s * k).astype(np.float32)
    m.flags.writeable = False
    return m


def sample_texture(
    uv: np.ndarray,
    texture: np.ndarray,
    *,
    scale: float = 1.0,
    rotation_deg: float = 0.0,
    offset: tuple[float, float] = (0.0, 0.0),
    tile: bool = True,
) -> np.ndarray:
    """Texture lookup through UVs: (h, w, 2) uv -> (h, w, 3) float32 (bilinear).

    The UV is scaled, rotated about (0, 0) and offset; (0, 0) is the texture's bottom-left corner.
    `tile` wraps around (tileable object textures), otherwise the border is mirrored (skin atlases).
    """
    mx, my = _texture_maps(uv, texture.shape[:2], scale, rotation_deg, offset, tile)
    return _remap_texture(texture, mx, my, tile)


def _remap_texture(texture: np.ndarray, mx: np.ndarray, my: np.ndarray, tile: bool) -> np.ndarray:
    """The bilinear lookup of `sample_texture` at its maps (h, w) float32: (h, w, 3) float32."""
    border = cv2.BORDER_WRAP if tile else cv2.BORDER_REFLECT_101
    return cv2.remap(texture, mx, my, cv2.INTER_LINEAR, borderMode=border)


def _texture_coefficients(scale: float, rotation_deg: float, offset) -> np.ndarray:
    """(4,) float32 (s cos, s sin, offset u, offset v) of `sample_texture`'s UV transform."""
    c, s = math.cos(math.radians(rotation_deg)), math.sin(math.radians(rotation_deg))
    return np.array([scale * c, scale * s, offset[0], offset[1]], np.float64).astype(np.float32)


def _texture_maps(uv, shape, scale, rotation_deg, offset, tile) -> tuple[np.ndarray, np.ndarray]:
    """`sample_texture`'s remap maps (h, w) float32 of uv (h, w, 2) for a texture of `shape`."""
    th, tw = shape
    c, s = math.cos(math.radians(rotation_deg)), math.sin(math.radians(rotation_deg))
    u, v = uv[..., 0], uv[..., 1]
    uu = (np.float32(scale * c) * u - np.float32(scale * s) * v) + np.float32(offset[0])
    vv = (np.float32(scale * s) * u + np.float32(scale * c) * v) + np.float32(offset[1])
    mx = uu * np.float32(tw) - np.float32(0.5)
    my = (np.float32(1.0) - vv) * np.float32(th) - np.float32(0.5)
    if tile:
        mx = np.mod(mx, np.float32(tw))
        my = np.mod(my, np.float32(th))
    return mx, my


def _lookup(L: dict, region, texture: np.ndarray, scale=1.0, rotation_deg=0.0, offset=(0.0, 0.0), tile=True):
    """`sample_texture` of `texture` through the region's UVs (`_texture_uv`): (looked-up
    albedo (h, w, 3) float32, coverage (h, w, 1) float32); the UVs and maps in one compiled pass
    when the kernels run."""
    if not _kernel.enabled():
        uv, coverage = _texture_uv(L, region)
        return sample_texture(
            uv, texture, scale=scale, rotation_deg=rotation_deg, offset=offset, tile=tile
        ), coverage
    alpha = L["alpha"][region]
    mx, my, coverage = (np.empty(alpha.shape, np.float32) for _ in range(3))
    th, tw = texture.shape[:2]
    k = _texture_coefficients(scale, rotation_deg, offset)
    _kernel.texture_maps(L["uv"][region], alpha, k, np.float32(tw), np.float32(th), tile, mx, my, coverage)
    return _remap_texture(texture, mx, my, tile), coverage[..., None]


_RELIGHT_FLOOR = 1e-3  # linear radiance under which a pixel takes the additive change only
_NO_LUM = np.empty((0, 0), np.float32)  # `_kernel.relight` without a luminance to write


def _apply_region(color, lum, mask, region, albedo, L, rendered):
    """A new (coverage-premultiplied) albedo on the masked rendered pixels of `region`.

    The pixel is the render's own colour times new / old light-pass recombination
    (albedo x diffuse light + glossy + emission). The render's residual against its light passes
    (the denoiser's and the sampler's, a few percent) so scales with the new brightness: a dark
    skin swapped onto a light render keeps the render's relative noise, where adding the albedo's
    change alone would leave the light render's absolute residual as colour speckle (measured by
    tests/blender/test_skin_swap.py). It is exact where nothing changes and keeps the render's
    anti-aliased edges (the albedo and UV passes are averaged over the pixel's samples, empty ones
    included: premultiplied by the coverage). Near-black pixels take the additive change.
    color None: only `lum` changes (a view whose colour is made from another render); lum None:
    only `color` (the colour camera's view: the sensor's reflectance comes from the depth view)."""
    m = mask[region] & rendered[region]
    if color is None:
        np.copyto(lum[region], luminance(albedo), where=m)
        return
    if _kernel.enabled():  # the same chain in one compiled pass (generator.compositing._kernel)
        lum_out, lum_new = (_NO_LUM, _NO_LUM) if lum is None else (lum[region], luminance(albedo))
        _kernel.relight(
            color[region], lum_out, m, L["diffuse_light"][region], L["glossy_color"][region],
            L["glossy_light"][region], L["emission"][region], L["albedo"][region], albedo, lum_new,
            np.float32(_RELIGHT_FLOOR),
        )  # fmt: skip
        return
    light = L["diffuse_light"][region]
    rest = L["glossy_color"][region] * L["glossy_light"][region]
    rest += L["emission"][region]
    old = L["albedo"][region] * light
    old += rest
    new = albedo * light
    new += rest
    c = color[region]
    relit = np.where(old > _RELIGHT_FLOOR, c * new / np.maximum(old, _RELIGHT_FLOOR), c + (new - old))
    np.copyto(c, relit, where=m[..., None])
    if lum is not None:
        np.copyto(lum[region], luminance(albedo), where=m)


def _texture_uv(L: dict, region) -> tuple[np.ndarray, np.ndarray]:
    """The UVs of a region's pixels, un-premultiplied where the coverage is partial, and the
    coverage (h, w, 1) to premultiply the looked-up albedo with."""
    a = L["alpha"][region][..., None]
    uv = L["uv"][region]
    edge = (a[..., 0] > 1e-3) & (a[..., 0] < 1.0)
    if edge.any():
        uv = uv.copy()
        uv[edge] /= a[edge]
    return uv, np.minimum(a, 1.0)


def _object_params(rng, bank, cfg: ObjectTextureConfig) -> dict | None:
    """The object re-texturing draws (texture, scale, rotation, offset, hue), or None when off."""
    if not cfg.enabled or not bank.textures:
        return None
    return dict(
        texture=int(rng.integers(len(bank.textures))),
        scale=float(math.exp(rng.uniform(math.log(cfg.scale[0]), math.log(cfg.scale[1])))),
        rotation_deg=float(rng.uniform(-cfg.rotation_deg, cfg.rotation_deg)),
        offset=[float(x) for x in rng.random(2)] if cfg.random_offset else [0.0, 0.0],
        hue_deg=float(rng.uniform(-cfg.hue_deg, cfg.hue_deg)),
    )


def _retexture_object(L, color, lum, p: dict | None, bank, rendered) -> None:
    """Object pixels take bank texture p["texture"] through their UVs (in place)."""
    region = None if p is None else mask_box(L["mask_object"])
    if region is None:
        return
    tex, coverage = _lookup(
        L, region, bank.texture(p["texture"]), p["scale"], p["rotation_deg"], p["offset"], tile=True
    )
    if p["hue_deg"]:
        tex = cv2.transform(tex, hue_matrix(p["hue_deg"]))
        np.maximum(tex, 0, out=tex)
    _apply_region(color, lum, L["mask_object"], region, tex * coverage, L, rendered)


def _masked_mean(img: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Per-channel mean of (h, w, 3) `img` over bool `mask`, (3,) float64."""
    return np.array(cv2.mean(img, mask=mask.view(np.uint8))[:3])


def _skin_params(rng, bank, cfg: SkinConfig) -> dict | None:
    if not cfg.enabled or not bank.skins:
        return None
    return dict(skin=int(rng.integers(len(bank.skins))))


def _swap_skin(L, color, lum, p: dict | None, bank, rendered, arm_ratio=None):
    """The hand takes bank skin p["skin"] through its UVs; the arm (its own UVs) keeps its albedo
    scaled by the new over the old skin colour where the hand meets it (the wrist's part), so the
    two match. Returns that ratio (3,) (pass it back for another view of the same render, which
    then does not measure it again)."""
    if p is None:
        return None
    hand, arm = mask_box(L["mask_hand"]), mask_box(L["mask_forearm"])
    tex = coverage = None
    if hand is not None:
        tex, coverage = _lookup(L, hand, bank.skin(p["skin"]), tile=False)
    if arm is not None and arm_ratio is None:
        arm_ratio = _arm_ratio(L, hand, arm, tex, coverage, bank.skin_mean(p["skin"]))
    if hand is not None:
        _apply_region(color, lum, L["mask_hand"], hand, tex * coverage, L, rendered)
    if arm is not None:
        alb = _scale_channels(L["albedo"][arm], arm_ratio)
        _apply_region(color, lum, L["mask_forearm"], arm, alb, L, rendered)
    return arm_ratio


def _arm_ratio(L, hand, arm, tex, coverage, skin_mean) -> np.ndarray:
    """(3,) float32 new over old skin colour for the arm: the means of the looked-up skin `tex`
    (h, w, 3) and the render's albedo over the hand's box `hand` where it meets the arm (its
    wrist parts, fully covered; else the hand's covered or all pixels, when 8 or more), else
    the skin's mean `skin_mean` (3,) over the arm's own albedo in its box `arm`."""
    new_mean, old_mean = skin_mean, None
    if hand is not None:
        full = L["mask_hand"][hand] & (coverage[..., 0] >= 1.0)  # unpremultiplied albedo there
        for near_arm in (full & _IS_WRIST[L["part"][hand]], full, L["mask_hand"][hand]):
            if np.count_nonzero(near_arm) >= 8:
                new_mean = _masked_mean(tex, near_arm)
                old_mean = _masked_mean(L["albedo"][hand], near_arm)
                break
    if old_mean is None:
        old_mean = _masked_mean(L["albedo"][arm], L["mask_forearm"][arm])
    return (new_mean / np.maximum(old_mean, 1e-4)).astype(np.float32)


def _scale_channels(img: np.ndarray, k: np.ndarray) -> np.ndarray:
    """img (h, w, 3) float32 times k (3,) float32 per channel, as `img * k` gives it: on a
    contiguous copy, rows against the tiled gains (numpy broadcasts a strided (h, w, 3) view
    against a (3,) vector several times slower)."""
    h, w, c = img.shape
    rows = np.ascontiguousarray(img).reshape(h, w * c)
    return np.multiply(rows, np.tile(np.asarray(k, np.float32), w), dtype=np.float32).reshape(h, w, c)


def _background(L, rng, bank, cfg: BackgroundConfig, intr: Intrinsics):
    """Sampled background: (params, PreparedBackground sliced to the render's (H, W)) or (None, None).

    Up to `cfg.tries` offsets are drawn until one hides at most `cfg.max_hidden_hand` of the hand's
    rendered pixels; if none does, the least hiding one is pushed back (its depth scaled up) until
    it does. The params record the draws, the share of the hand hidden and the depth scale."""
    if not cfg.enabled or not bank.backgrounds:
        return None, None
    h, w = L["depth"].shape
    p = dict(background=int(rng.integers(len(bank.backgrounds))))
    scale = w / NATIVE_WIDTH
    pad = int(math.ceil(cfg.offset_px * scale))
    bg = bank.background(p["background"], intr, pad)
    hand, box = _render_hand(L)
    best, tries = None, 0
    while tries < cfg.tries:
        tries += 1
        du, dv = (int(x) for x in rng.integers(-cfg.offset_px, cfg.offset_px + 1, size=2))
        su, sv = round(du * scale), round(dv * scale)
        # content moves by (+su, +sv): out[v, u] = bg[v - sv, u - su]
        view = bg.slice(slice(pad - sv, pad - sv + h), slice(pad - su, pad - su + w))
        share = _hidden_share(view.depth, L["depth"], hand, box)
        if best is None or share < best[0]:
            best = (share, [du, dv], view)
        if share <= cfg.max_hidden_hand:
            break
    share, p["offset_px"], view = best
    p.update(tries=tries, simulated=bool(bg.ideal), depth_scale=1.0)
    if share > cfg.max_hidden_hand:
        k = _push_back(view.depth, L["depth"], hand, box, cfg.max_hidden_hand)
        view = bg.slice(view.rows, view.cols, depth_scale=k)
        p["depth_scale"], share = k, _hidden_share(view.depth, L["depth"], hand, box)
    p["hidden_hand_share"] = share
    return p, view


def _render_hand(L: dict):
    """The render's hand pixels (mask and depth) and their box; cached on `Layers`."""
    cache = getattr(L, "cache", None)
    if cache is not None and "hand" in cache:
        return cache["hand"]
    hand = L["mask_hand"] & (L["depth"] > 0)
    out = (hand, mask_box(hand))
    if cache is not None:
        cache["hand"] = out
    return out


def _hidden_share(bg_depth: np.ndarray, depth: np.ndarray, hand: np.ndarray, box) -> float:
    """Share of the hand's pixels that a background surface nearer than the render hides."""
    if box is None:
        return 0.0
    b, d, m = bg_depth[box], depth[box], hand[box]
    n = int(np.count_nonzero(m))
    return float(np.count_nonzero(m & (b > 0) & (b < d))) / max(n, 1)


def _push_back(bg_depth: np.ndarray, depth: np.ndarray, hand: np.ndarray, box, max_share: float) -> float:
    """The smallest depth scale k >= 1 with which the background hides at most `max_share` of the hand."""
    b, d, m = bg_depth[box], depth[box], hand[box]
    ratio = np.sort((d[m & (b > 0)] / b[m & (b > 0)]).astype(np.float64))[::-1]  # hidden while k < ratio
    allowed = int(math.floor(max_share * np.count_nonzero(m)))
    if allowed >= ratio.size:
        return 1.0
    return max(1.0, float(ratio[allowed]) * 1.0001)


def _ideal_background_dropout(bg, L, lum, rendered, intr: Intrinsics, cfg: SR300Config, box) -> np.ndarray:
    """Grazing / dark dropout probability over a rendered background (cached per background and
    config, in its own padded pixels, then sliced) with the render's in the rendered pixels' box
    `box` (the render's grazing term cached per render and config)."""
    key = _config_key(cfg)
    if key not in bg.cache:
        full = bg.parent
        pad_intr = Intrinsics(
            intr.fx, intr.fy, intr.cx + full.pad, intr.cy + full.pad, full.depth.shape[1], full.depth.shape[0]
        )
        pmap = dropout_probability(pad_intr, cfg, full.normals, full.lum, chance=False)
        pmap.flags.writeable = False
        bg.cache[key] = pmap
    if box is not None and _kernel.enabled():
        p = np.empty(L["depth"].shape, np.float32)
        graze = _render_grazing(L, intr, cfg, key)[box]
        dark = cfg.dark_threshold > 0 and cfg.dark_dropout_max > 0
        inv = np.float32(1.0 / cfg.dark_threshold) if dark else np.float32(0.0)
        _kernel.ideal_dropout(bg.cache[key][bg.rows, bg.cols], graze, lum[box], rendered[box], box[0].start,
                              box[1].start, inv, np.float32(cfg.dark_dropout_max), dark, p)  # fmt: skip
        return p
    p = bg.cache[key][bg.rows, bg.cols].copy()
    if box is not None:
        crop = Intrinsics(intr.fx, intr.fy, intr.cx - box[1].start, intr.cy - box[0].start,
                          box[1].stop - box[1].start, box[0].stop - box[0].start)  # fmt: skip
        graze = _render_grazing(L, intr, cfg, key)[box]
        pr = dropout_probability(crop, cfg, None, lum[box], chance=False, grazing=graze)
        np.copyto(p[box], pr, where=rendered[box])
    return p


def _config_key(cfg: SR300Config) -> tuple:
    """A hashable key of the sensor config's values (its fields are scalars), for the caches of
    what is derived from it: (name, value) pairs in field order."""
    return tuple((f.name, getattr(cfg, f.name)) for f in fields(cfg))


def _render_grazing(L: dict, intr: Intrinsics, cfg: SR300Config, key: tuple) -> np.ndarray:
    """The render's grazing keep-probability (`grazing_keep`), (H, W) f32, inside the render's
    foreground box (`_render_box`; 0 outside: only rendered pixels read it); cached on `Layers`."""
    cache = getattr(L, "cache", None)
    ck = ("grazing", intr, key)
    if cache is not None and ck in cache:
        return cache[ck]
    box = _render_box(L, _render_foreground(L))
    g = np.zeros(L["depth"].shape, np.float32)
    if box is not None:
        g[box] = grazing_keep(intr, cfg, L["normal"][box], box=box)
    if cache is not None:
        g.flags.writeable = False
        cache[ck] = g
    return g


def z_composite(L: dict, bg_depth: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-pixel depth test of the rendered foreground against a background depth map.

    Returns (depth (H, W) f32 m, label (H, W) uint8 0 bg / 1 hand / 2 forearm / 3 object,
    rendered (H, W) bool: pixels whose value comes from the render). Masks should be disjoint;
    where they overlap the later label (object) wins. bg_depth None keeps the render's background.
    """
    d = L["depth"]
    if bg_depth is None:
        return d, _render_labels(L)[0].copy(), d > 0
    fg0 = _render_foreground(L)
    # outside the render's foreground box the background wins everywhere: test inside it only
    depth = np.array(bg_depth, dtype=np.float32, copy=True)
    label = np.zeros(d.shape, np.uint8)
    fg = np.zeros(d.shape, bool)
    box = _render_box(L, fg0)
    if box is not None:
        bgb, db = bg_depth[box], d[box]
        fgb = fg0[box] & ~((bgb > 0) & (bgb < db))  # a nearer background surface hides the render
        fg[box] = fgb
        np.copyto(depth[box], db, where=fgb)
        np.copyto(label[box], _render_labels_in(L, box), where=fgb)
    return depth, label, fg


def _render_box(L: dict, fg0: np.ndarray) -> tuple[slice, slice] | None:
    """Bounding box of the render's foreground; cached on `Layers`."""
    cache = getattr(L, "cache", None)
    if cache is not None and "fg_box" in cache:
        return cache["fg_box"]
    box = mask_box(fg0)
    if cache is not None:
        cache["fg_box"] = box
    return box


def _render_labels(L: dict) -> tuple[np.ndarray, np.ndarray]:
    """The render's own label map and foreground (label > 0 with depth); cached on `Layers`."""
    cache = getattr(L, "cache", None)
    if cache is not None and "labels" in cache:
        return cache["labels"]
    label = label_map(L)
    out = (label, _render_foreground(L))
    if cache is not None:
        cache["labels"] = out
    return out


def _render_foreground(L: dict) -> np.ndarray:
    """(H, W) bool: the render's foreground (a mask set, with depth; `_render_labels`' second
    array, without the label map: bool passes only); cached on `Layers`."""
    cache = getattr(L, "cache", None)
    if cache is not None and "labels" in cache:
        return cache["labels"][1]
    if cache is not None and "fg" in cache:
        return cache["fg"]
    fg = L["mask_hand"] | L["mask_forearm"]
    fg |= L["mask_object"]
    fg &= L["depth"] > 0
    if cache is not None:
        cache["fg"] = fg
    return fg


def _render_labels_in(L: dict, box) -> np.ndarray:
    """The render's label map (`label_map`) inside `box` only, (h, w) uint8."""
    cache = getattr(L, "cache", None)
    if cache is not None and "labels" in cache:
        return cache["labels"][0][box]
    return label_map({k: L[k][box] for k in ("depth", "mask_hand", "mask_forearm", "mask_object")})


class _Clock:
    """Adds each stage's seconds to `out` (a dict) when one is given; else does nothing."""

    def __init__(self, out: dict | None):
        self.out = out
        self.t = time.perf_counter() if out is not None else 0.0

    def lap(self, name: str) -> None:
        if self.out is not None:
            now = time.perf_counter()
            self.out[name] = self.out.get(name, 0.0) + now - self.t
            self.t = now


def _render_light(L: dict) -> tuple[np.ndarray, float] | None:
    """The light on the rendered hand and arm: per-channel median of the diffuse light (3,) and the
    median of its luminance, over fully covered pixels; None without such pixels. Cached on `Layers`."""
    cache = getattr(L, "cache", None)
    if cache is not None and "light" in cache:
        return cache["light"]
    # the pixels lie inside the render's foreground box: the same pixels in the same order there
    box = _render_box(L, _render_foreground(L))
    out = None
    pixels = None if box is None else _metered_pixels(L, box)
    if pixels is not None and len(pixels) >= 16:
        # (4, n) rows: the luminance, then the channels (a median down the columns of the (n, 3)
        # pixels takes the same values)
        rows = np.vstack([luminance(pixels[None])[0], pixels.T])
        medians = _row_medians(rows)
        out = (medians[1:].astype(np.float64), float(medians[0]))
    if cache is not None:
        cache["light"] = out
    return out


def _row_medians(rows: np.ndarray) -> np.ndarray:
    """`np.median(rows, axis=1)` of finite (k, n) float32 rows (n >= 1), partitioned in place in
    one call: (k,) float32. An even n takes the mean of the middle two as numpy's median does
    (their float32 sum halved); np.median's own overhead (about 25 us a call) is a tenth of a
    small composite's metering."""
    n = rows.shape[1]
    h = n // 2
    if n % 2:
        rows.partition(h, axis=1)
        return rows[:, h].copy()
    rows.partition((h - 1, h), axis=1)
    return (rows[:, h - 1] + rows[:, h]) / np.float32(2)


def _metered_pixels(L: dict, box) -> np.ndarray:
    """The diffuse light (n, 3) float32 of the fully covered hand and arm pixels with depth inside
    `box`, in row-major order: what the exposure is metered on."""
    hand, arm, alpha, depth = (L[k][box] for k in ("mask_hand", "mask_forearm", "alpha", "depth"))
    if _kernel.enabled():
        return _kernel.metered_pixels(hand, arm, alpha, depth, L["diffuse_light"][box])
    m = (hand | arm) & (alpha >= 1.0) & (depth > 0)
    return L["diffuse_light"][box][m]


def foreground_gains(L: dict, cfg: ColorCameraConfig, cp: dict) -> np.ndarray:
    """(3,) gains on the rendered pixels' linear colour: the colour camera's auto white balance and
    auto exposure for the render's light (`_render_light`), times the sampled camera gains.

    White balance divides out `cfg.auto_white_balance` of the light's colour cast (keeping its
    luminance); exposure scales the light's median luminance to `cp["auto_exposure_target"]`
    (within 1/8..8). The background is a photograph of its own: it gets the camera gains only."""
    gains = np.ones(3)
    light = _render_light(L)
    if light is not None:
        rgb, lum = light
        rgb = np.maximum(rgb, 1e-6)
        y = float(luminance(rgb[None, None].astype(np.float32))[0, 0])
        gains = (y / rgb) ** cfg.auto_white_balance
        if cp.get("auto_exposure_target", 0.0) > 0 and lum > 1e-6:
            gains *= min(max(cp["auto_exposure_target"] / lum, 1 / 8), 8.0)  # (np.clip: 10 us a scalar)
    cp["foreground_gains"] = [float(g) for g in gains]
    return gains * camera_gains(cp)


@_switch.pinned()  # one read of the kernel switch for the whole composite
def composite(
    layers: dict,
    *,
    seed: int,
    bank: AugmentationBank,
    config: CompositeConfig | None = None,
    rig: Rig | None = None,
    color_layers: dict | None = None,
    timings: dict | None = None,
    appearance_seed: int | None = None,
) -> dict:
    """One augmented SR300 sample from one set of render layers.

    layers: `generator.dataset.layers` (the render camera is the depth camera); seed: this sample's
    seed; rig: cameras (default: the published SR300 rig at the layers' size); color_layers: the
    same render from the rig's colour camera (`render.color_camera`), which then makes every colour
    of the sample (the colour view, its registration into the depth view, the exposure metering):
    of `layers` only the geometry, the albedo and the coverage are read, so they may come from a
    geometry view (`RenderSpec.depth_view`); timings: a dict that collects seconds per stage (for
    the benchmark); appearance_seed: draw what a video keeps from frame to frame (object texture,
    skin, background and its offset, the colour camera's exposure, white balance, blur and
    misregistration) from this seed instead of `seed`, which then draws only the sensor's and the
    colour camera's noise: the frames of one sequence share it (`BuildConfig.sequence_augmentation`).
    Returns dict: color (Hc, Wc, 3) uint8 colour camera view (composited from `color_layers`, else
    warped from the depth view, `generator.sensor.color.color_camera_view`; None with
    `color.color_view: false`);
    color_on_depth (H, W, 3) uint8 colormap (black where the sensor has no depth);
    color_depth_view (H, W, 3) uint8 the augmented colour in the depth camera's own pixels before
    the colour camera's geometry and noise (an ideal, artefact-free registration); None with
    `color_layers`;
    depth (H, W) uint16 mm (0 invalid); depth_m (H, W) float32 m (native 1/8 mm steps);
    depth_true (H, W) float32 m: the composite's z-depth before the sensor model;
    mask (H, W) uint8 (0 background, 1 hand, 2 forearm, 3 object); part (H, W) uint8 the hand part
    each pixel shows (`generator.dataset.layers.HAND_PARTS`, 0 where the render does not show);
    params (plain data: every draw).
    """
    _heap.keep_freed_memory()  # once per process: the next composite reuses this one's pages
    clock = _Clock(timings)
    config = config or CompositeConfig()
    L = validate_layers(layers)
    h, w = L["depth"].shape
    rig = rig or Rig.sr300(w, h)
    if (rig.depth.width, rig.depth.height) != (w, h):
        raise LayerError(
            f"layers are {w}x{h} but the rig's depth camera is {rig.depth.width}x{rig.depth.height}"
        )
    Lc = None if color_layers is None else _color_render_layers(color_layers, rig)
    if Lc is None:
        _require_shading(L)
    r = composite_streams(seed)
    look = r if appearance_seed is None else composite_streams(appearance_seed)
    params: dict = {"seed": int(seed)}
    if appearance_seed is not None:
        params["appearance_seed"] = int(appearance_seed)
    clock.lap("setup")  # validation (skipped for Layers), rig, seed streams

    bg_rng = look[CompositeStage.BACKGROUND]
    params["background"], bg = _background(L, bg_rng, bank, config.background, rig.depth)
    depth_true, label, rendered = z_composite(L, None if bg is None else bg.depth)
    clock.lap("background")

    # appearance work is confined to the rendered pixels' box (all of it without a background)
    box = (slice(None), slice(None)) if bg is None else mask_box(rendered)
    lum = np.zeros((h, w), np.float32)
    part = np.zeros((h, w), np.uint8)
    fg = None
    if box is None:  # the background hides every rendered pixel
        params["object_texture"] = params["skin"] = None
    else:
        Lb = {k: L[k][box] for k in _APPEARANCE}
        rb = rendered[box]
        # with the colour camera's render the depth view's colour is never shown: only the new
        # albedo's luminance (the sensor's IR reflectance) is made here
        color_b = None if Lc is not None else Lb["combined"].copy()
        lum_b = luminance(Lb["albedo"])
        params["object_texture"] = _object_params(look[CompositeStage.OBJECT], bank, config.object_texture)
        params["skin"] = _skin_params(look[CompositeStage.SKIN], bank, config.skin)
        _retexture_object(Lb, color_b, lum_b, params["object_texture"], bank, rb)
        arm_ratio = _swap_skin(Lb, color_b, lum_b, params["skin"], bank, rb)
        lum[box] = lum_b
        np.copyto(part[box], L["part"][box], where=rb)
        if color_b is not None:
            alpha_b = np.where(rb, np.minimum(Lb["alpha"], 1.0), np.float32(0))
            fg = (color_b, alpha_b, np.where(rb, depth_true[box], np.float32(0)), box)
    clock.lap("retexture")

    if bg is not None and bg.ideal:  # a rendered background: the sensor sees it like the render
        p = _ideal_background_dropout(bg, L, lum, rendered, rig.depth, config.sensor, box)
        native, params["sensor"] = simulate_depth(
            depth_true, intr=rig.depth, rng=r[CompositeStage.SENSOR], config=config.sensor, dropout_p=p
        )
    else:
        native, params["sensor"] = simulate_depth(
            depth_true, intr=rig.depth, rng=r[CompositeStage.SENSOR], config=config.sensor,
            normals=L["normal"], albedo_lum=lum, noise_mask=rendered,
            grazing=_render_grazing(L, rig.depth, config.sensor, _config_key(config.sensor)),
        )  # fmt: skip
    depth_m, depth_mm = _native_outputs(native, config.sensor)
    clock.lap("sensor_depth")

    cp = sample_color_params(look[CompositeStage.COLOR], config.color, w)
    params["color"] = cp
    # auto white balance and exposure: metered on the render the colour camera's image comes from
    gains = foreground_gains(L if Lc is None else Lc, config.color, cp).astype(np.float32)
    view = None
    if Lc is None:
        background = None if bg is None else _camera_lut(bg.color, cp)
        view = _over(fg, background, (h, w), gains, owned=True)
        if fg is not None and config.color.color_view:  # the warped colour view: with the gains
            fg = (fg[0] * gains, *fg[1:])
    clock.lap("color_exposure")
    if Lc is None and not config.color.color_view:
        color = None
        color_on_depth = register_in_depth_view(
            defocus(view, cp), depth_m, depth_true, rig, noise_sigma=cp["noise_sigma"],
            rng=r[CompositeStage.COLOR], shift_px=tuple(cp["misregistration_px"]),
            occlusion_test=config.color.occlusion_test,
        )  # fmt: skip
        clock.lap("colormap")
    else:
        # the colour camera sees the background from 24.7 mm away: its depth edges without the
        # depth view's anti-aliased mix of near and far (bank.edge_clean_color)
        bg_layer = None if bg is None else (_camera_lut(bg.edge_clean_color, cp), bg.depth, bg.edges)
        if Lc is None:
            color, zc = color_camera_view(depth_true, rig, bg_layer, fg)
        else:
            ratio = arm_ratio if box is not None else None
            color, zc = _rendered_color_view(Lc, rig, bg_layer, params, bank, gains, ratio)
        color = defocus(color, cp)
        clock.lap("color_view")
        color = add_noise(color, cp["noise_sigma"], r[CompositeStage.COLOR])
        clock.lap("color_noise")
        color_on_depth = register_to_depth(
            color, zc, depth_m, rig, shift_px=tuple(cp["misregistration_px"]),
            occlusion_test=config.color.occlusion_test, occlusion_tol_m=config.color.occlusion_tol_m,
        )  # fmt: skip
        if not config.color.color_view:  # registered into the depth view, not returned itself
            color = None
    out = dict(
        color=color,
        color_on_depth=color_on_depth,
        color_depth_view=None if view is None else defocus(view, cp),
        depth=depth_mm,
        depth_m=depth_m,
        depth_true=depth_true,
        mask=label,
        part=part,
        params=params,
    )
    clock.lap("colormap")
    return out


def _require_shading(L: dict) -> None:
    """LayerError when a render's foreground carries no colour at all: a geometry view's
    `SHADING_LAYERS` are zero, and only the colour camera's render can colour its composite."""
    box = _render_box(L, _render_foreground(L))
    if box is not None and not L["combined"][box].any():
        raise LayerError(
            "layers: no colour was rendered (a geometry view, render.depth_view: geometry, leaves "
            "its colour and light layers zero): composite it with the colour camera's render "
            "(color_layers= or --color-layers: the {frame}_color.exr beside it)"
        )


def _color_render_layers(color_layers: dict, rig: Rig):
    """The colour camera's render layers, validated, at the rig's colour camera size."""
    Lc = validate_layers(color_layers)
    if Lc["depth"].shape != (rig.color.height, rig.color.width):
        raise LayerError(f"color layers are {Lc['depth'].shape[::-1]}, the colour camera "
                         f"{rig.color.width}x{rig.color.height}")  # fmt: skip
    return Lc


def _rendered_color_view(Lc, rig: Rig, bg_layer, params: dict, bank, gains, arm_ratio):
    """The colour view from the colour camera's own render `Lc` (validated layers): the background
    warped into the colour camera on its own (`color_camera_view`), the render z-tested against it
    there, and the same augmentation as the depth view (texture, skin, the arm's colour, the
    camera's gains). Returns (colour (Hc, Wc, 3) uint8, z-depth of the colour view (Hc, Wc) f32,
    inf unknown)."""
    hw = Lc["depth"].shape
    if bg_layer is None:
        background, zbg = None, np.full(hw, np.inf, np.float32)
    else:
        background, zbg = color_camera_view(bg_layer[1], rig, bg_layer)
    rendered, zc, box = _color_view_render(Lc, zbg)
    if box is None:
        return (background if background is not None else np.zeros(hw + (3,), np.uint8)), zc
    Lb = {k: Lc[k][box] for k in _APPEARANCE}
    rb = rendered[box]
    color_b = Lb["combined"].copy()
    _retexture_object(Lb, color_b, None, params["object_texture"], bank, rb)
    _swap_skin(Lb, color_b, None, params["skin"], bank, rb, arm_ratio)
    alpha_b = np.where(rb, np.minimum(Lb["alpha"], 1.0), np.float32(0))
    fg = (color_b, alpha_b, np.where(rb, Lc["depth"][box], np.float32(0)), box)
    return _over(fg, background, hw, gains, owned=True), zc


def _color_view_render(Lc: dict, zbg: np.ndarray):
    """Where the colour view shows the render: (rendered (Hc, Wc) bool: the render's foreground
    unless a nearer background surface hides it; the view's z-depth (Hc, Wc) float32: the
    render's there, else the background's `zbg` (written into it, inf unknown); the rendered
    pixels' box or None). Nothing outside the render's foreground box is rendered: the work is
    confined to it."""
    rendered = np.zeros(zbg.shape, bool)
    fg = _render_foreground(Lc)
    box0 = _render_box(Lc, fg)
    if box0 is None:
        return rendered, zbg, None
    d = Lc["depth"][box0]
    rb = fg[box0] & ~(zbg[box0] < d)
    rendered[box0] = rb
    np.copyto(zbg[box0], d, where=rb)
    box = mask_box(rb)
    if box is None:
        return rendered, zbg, None
    rows, cols = box
    return rendered, zbg, (_shift(rows, box0[0].start), _shift(cols, box0[1].start))


def _shift(s: slice, by: int) -> slice:
    return slice(s.start + by, s.stop + by)


def _camera_lut(img: np.ndarray, cp: dict) -> np.ndarray:
    """img (H, W, 3) uint8 through the camera's gains (`camera_lut`): a new array."""
    table = camera_lut(cp)
    if not _kernel.enabled():
        return cv2.LUT(img, table)
    out = np.empty(img.shape, np.uint8)
    _kernel.lut3(img, np.ascontiguousarray(table[:, 0, :].T), out)
    return out


def _native_outputs(native: np.ndarray, cfg: SR300Config) -> tuple[np.ndarray, np.ndarray]:
    """(depth_m (H, W) float32 metres, depth (H, W) uint16 mm) of the sensor's native units."""
    unit = np.float32(cfg.depth_unit_m)
    if _kernel.enabled() and abs(cfg.depth_unit_m * 1000.0 - 0.125) < 1e-12:  # one pass, the same values
        depth_m, mm = np.empty(native.shape, np.float32), np.empty(native.shape, np.uint16)
        _kernel.native_outputs(native, unit, depth_m, mm)
        return depth_m, mm
    return np.multiply(native, unit, dtype=np.float32), native_to_mm(native, cfg)


def _over(
    fg,
    background: np.ndarray | None,
    hw: tuple[int, int],
    gains: np.ndarray | None = None,
    owned: bool = False,
) -> np.ndarray:
    """A view's composite, (H, W, 3) uint8 sRGB: the premultiplied foreground (colour, coverage,
    depth, box) times `gains` ((3,) float32, the camera's; None: 1) over the background (black
    without one), blended in linear light at partly covered pixels, so the render's anti-aliased
    edge meets the background it now stands on. owned: the background is the caller's to give
    away (composited in place, not copied)."""
    if background is None:
        view = np.zeros(hw + (3,), np.uint8)
    else:
        view = background if owned else background.copy()
    if fg is None:
        return view
    color, alpha, depth, box = fg
    if _kernel.enabled():  # gains, blend and sRGB encoding in one compiled pass
        g = np.ones(3, np.float32) if gains is None else np.asarray(gains, np.float32)
        _kernel.over(view[box], color, g, alpha, depth, *_kernel_srgb_tables())
        return view
    if gains is not None:
        color = color * gains
    m = depth > 0
    lin = color + (np.float32(1.0) - alpha)[..., None] * srgb_to_linear(view[box])
    np.copyto(view[box], linear_to_srgb(lin), where=m[..., None])
    return view


def _kernel_srgb_tables():
    """(decode (256,) f32, encode16 (65536,) uint8, 4095.0): `colorspace`'s sRGB tables."""
    from generator.dataset import colorspace as cs

    return cs._SRGB_DECODE, cs._SRGB_ENCODE16, float(cs._ENC_N - 1)


@_switch.pinned()
def chroma_export(
    layers: dict,
    *,
    seed: int,
    config: CompositeConfig | None = None,
    rig: Rig | None = None,
    color_layers: dict | None = None,
) -> dict:
    """The raw render as SynthHands ships it, for users who bring their own augmentation.

    color_on_depth: the render in the depth view, background exactly RGB (14, 255, 14); color: the
    same warped into the colour camera (background and disocclusions chroma); depth: the
    foreground's depth through the sensor model (config.sensor; background 0), uint16 mm; mask.
    No texture, skin, background or colour-camera augmentation.
    color_layers: the colour camera's render of the same frame (as `composite` takes it), which
    then makes every colour: `color` is that render over chroma, `color_on_depth` its colour
    registered into the depth view at the foreground's true depth (black where the colour camera
    does not see the depth view's foreground: hidden behind a nearer part, or outside its view);
    the depth view's own colour layers are not read (a geometry view leaves them zero).
    """
    config = config or CompositeConfig()
    L = validate_layers(layers)
    h, w = L["depth"].shape
    rig = rig or Rig.sr300(w, h)
    if color_layers is None:
        _require_shading(L)
    label, fg, layer = _chroma_layer(L)
    depth_fg = layer[2]
    rng = composite_streams(seed)[CompositeStage.SENSOR]
    native, _ = simulate_depth(
        depth_fg, intr=rig.depth, rng=rng, config=config.sensor, normals=L["normal"],
        albedo_lum=luminance(L["albedo"]), noise_mask=fg,
    )  # fmt: skip
    chroma = np.full((h, w, 3), CHROMA_RGB, np.uint8)
    if color_layers is None:
        view = _over(layer, chroma, (h, w))
        color = color_camera_view(depth_fg, rig, (chroma, np.zeros((h, w), np.float32)), layer)[0]
    else:
        Lc = _color_render_layers(color_layers, rig)
        _, _, layer_c = _chroma_layer(Lc)
        color = _over(layer_c, chroma, Lc["depth"].shape)
        zc = np.where(layer_c[2] > 0, layer_c[2], np.float32(np.inf))
        view = register_to_depth(
            color, zc, depth_fg, rig, occlusion_test=True, occlusion_tol_m=config.color.occlusion_tol_m
        )
        view[~fg] = CHROMA_RGB
    return dict(
        color=color,
        color_on_depth=view,
        depth=native_to_mm(native, config.sensor),
        depth_m=np.multiply(native, np.float32(config.sensor.depth_unit_m), dtype=np.float32),
        mask=label,
    )


def _chroma_layer(L: dict):
    """A render's labelled foreground as `_over` lays it over chroma green: (label map (H, W)
    uint8 with the background `MASK_BACKGROUND`, foreground (H, W) bool, the premultiplied layer
    (colour, coverage, depth 0 off the foreground, whole-frame box)). A surface no mask labels (a
    wall behind the hand) is background."""
    _, label, _ = z_composite(L, None)
    fg = (label > 0) & (L["depth"] > 0)
    label[~fg] = MASK_BACKGROUND
    coverage = np.where(fg, np.minimum(L["alpha"], 1), np.float32(0))
    layer = (np.where(fg[..., None], L["combined"], np.float32(0)), coverage,
             np.where(fg, L["depth"], np.float32(0)), (slice(None), slice(None)))  # fmt: skip
    return label, fg, layer


def params_json(params: dict) -> str:
    """The sampled parameters as the annotation json text."""
    return json.dumps(params, sort_keys=True)


__all__ = [
    "BackgroundConfig",
    "CompositeConfig",
    "ObjectTextureConfig",
    "SkinConfig",
    "chroma_export",
    "composite",
    "hue_matrix",
    "sample_texture",
    "z_composite",
]
