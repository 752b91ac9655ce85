"""The render layers of one (frame, camera) and the labels of a sample's mask: the contract between
the render job, the compositor and the raw-layer shards.

Every layer is (H, W) or (H, W, C) at the render size; the render camera is the depth camera.

    combined       (H, W, 3) float  linear, denoised render (transparent film: 0 where no geometry)
    albedo         (H, W, 3) float  Diffuse Color
    diffuse_light  (H, W, 3) float  Diffuse Direct + Indirect, denoised as one layer
    glossy_color   (H, W, 3) float
    glossy_light   (H, W, 3) float  Glossy Direct + Indirect, denoised as one layer
    emission       (H, W, 3) float  zeros when nothing emits
    depth          (H, W)    float  z-depth in metres, 0 where no geometry
    normal         (H, W, 3) float  unit normals in the OpenCV camera frame (0 where no geometry)
    uv             (H, W, 2) float  UV of the visible surface; (0, 0) = a texture's bottom-left
    mask_hand, mask_forearm, mask_object  (H, W) bool
    alpha          (H, W)    float  coverage

Recombination: combined ~= albedo * diffuse_light + glossy_color * glossy_light + emission.
The render job writes the masks as an object-index pass with `PASS_INDEX`; a sample's `mask.png`
holds the same numbers (`MASK_LABELS`), 0 for the background.
"""

from __future__ import annotations

import math

import numpy as np

PASS_INDEX = {"hand": 1, "forearm": 2, "object": 3}
"""Object pass index of each rendered part (the render job's IndexOB pass)."""
MASK_BACKGROUND, MASK_HAND, MASK_FOREARM, MASK_OBJECT = 0, PASS_INDEX["hand"], PASS_INDEX["forearm"], 3
MASK_LABELS = {MASK_BACKGROUND: "background", **{v: k for k, v in PASS_INDEX.items()}}
"""Label -> part name of a sample's `mask.png`."""

CHROMA_RGB = (14, 255, 14)
"""SynthHands' background colour (8-bit sRGB): the raw previews and the chroma export use it."""

LAYER_SPEC: dict[str, tuple[tuple[int, ...], str]] = {
    "combined": ((3,), "f"),
    "albedo": ((3,), "f"),
    "diffuse_light": ((3,), "f"),
    "glossy_color": ((3,), "f"),
    "glossy_light": ((3,), "f"),
    "emission": ((3,), "f"),
    "depth": ((), "f"),
    "normal": ((3,), "f"),
    "uv": ((2,), "f"),
    "mask_hand": ((), "b"),
    "mask_forearm": ((), "b"),
    "mask_object": ((), "b"),
    "alpha": ((), "f"),
}
"""Layer name -> (shape after (H, W), dtype kind: 'f' float, 'b' bool)."""
LAYER_NAMES: tuple[str, ...] = tuple(LAYER_SPEC)
RGB_LAYERS = ("combined", "albedo", "diffuse_light", "glossy_color", "glossy_light", "emission")


class LayerError(ValueError):
    """Render layers are missing, unreadable or break the contract; the message names the layer."""


class Layers(dict):
    """Render layers that passed `validate_layers` (float32 / bool, shapes checked, no NaN).

    `validate_layers` checks a plain dict on every call; code that composites one render many
    times validates once and passes this (do not modify its arrays afterwards: things derived
    from them, like the label map, are cached in `.cache`).
    """

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.cache: dict = {}


def validate_layers(layers: dict) -> Layers:
    """Check render layers against `LAYER_SPEC`; float32/bool contiguous arrays back.

    Raises LayerError naming the layer for a missing layer, a wrong shape or type, NaN/inf values,
    or negative depth. Returns `Layers` (a dict), which is passed through without re-checking.
    """
    if isinstance(layers, Layers):
        return layers
    if not isinstance(layers, dict):
        raise LayerError(f"layers: expected a dict of arrays, got {type(layers).__name__}")
    missing = [k for k in LAYER_SPEC if k not in layers]
    if missing:
        raise LayerError(f"missing layer(s): {', '.join(missing)} (needed: {', '.join(LAYER_SPEC)})")
    depth = np.asarray(layers["depth"])
    if depth.ndim != 2 or depth.shape[0] < 2 or depth.shape[1] < 2:
        raise LayerError(f"layer 'depth': expected (H, W), got shape {depth.shape}")
    hw = depth.shape
    out = {}
    for name, (tail, kind) in LAYER_SPEC.items():
        arr = np.asarray(layers[name])
        if arr.shape != hw + tail:
            raise LayerError(f"layer {name!r}: shape {arr.shape} does not match {hw + tail} (from 'depth')")
        if kind == "b":
            if arr.dtype != bool:
                if arr.dtype.kind not in "iu":
                    raise LayerError(f"layer {name!r}: expected a bool mask, got {arr.dtype}")
                arr = arr != 0
            out[name] = arr
            continue
        if arr.dtype.kind != "f":
            raise LayerError(f"layer {name!r}: expected floating point, got {arr.dtype}")
        arr = np.ascontiguousarray(arr, dtype=np.float32)
        if not math.isfinite(float(arr.sum())):  # one cheap pass: NaN and inf propagate into the sum
            bad = int(np.count_nonzero(~np.isfinite(arr)))
            if bad:  # (a finite but huge layer can overflow the float32 sum: not an error)
                raise LayerError(f"layer {name!r}: {bad} NaN or infinite value(s)")
        out[name] = arr
    if float(out["depth"].min()) < 0:
        raise LayerError("layer 'depth': negative depth (0 means no geometry)")
    return Layers(out)


def label_map(layers: dict) -> np.ndarray:
    """(H, W) uint8 mask labels of the render alone (`MASK_LABELS`); where masks overlap the later
    label (object) wins."""
    label = np.zeros(np.asarray(layers["depth"]).shape, np.uint8)
    label[layers["mask_hand"]] = MASK_HAND
    label[layers["mask_forearm"]] = MASK_FOREARM
    label[layers["mask_object"]] = MASK_OBJECT
    return label
