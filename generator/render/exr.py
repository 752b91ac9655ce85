"""Reading the render job's multilayer EXRs into numpy (what the compositor consumes), and previews.

`read_layers(path)` returns exactly the layers of `generator.dataset.layers` (float32 / bool):
Blender's no-geometry depth (about 1e10) becomes 0, normals are renormalised where edge pixels
average them with empty background, masks come from the object-index pass (`PASS_INDEX`).
A windowed render (`RenderSpec.crop`) is put back into its full frame. Recombination holds to
half-float precision without denoising; docs/render.md gives the denoised tolerance.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from generator.dataset._half import to_float32
from generator.dataset.colorspace import encode_srgb8
from generator.dataset.layers import (
    LAYER_NAMES,
    PART_ARM,
    PASS_INDEX,
    RGB_LAYERS,
    WINDOW_NOTE,
    LayerError,
    framed_layers,
    parse_window_note,
)

INVALID_DEPTH_ABOVE = 1e5
"""Depth beyond this many metres is Blender's 'no geometry' value (about 1e10): becomes 0."""


def _channels(path: Path) -> tuple[dict[str, np.ndarray], tuple | None]:
    """(channels by name, the render window `((x0, y0, x1, y1), W, H)` or None for a full frame)."""
    import OpenEXR

    if not path.is_file():
        raise LayerError(f"{path}: layer file not found")
    try:
        f = OpenEXR.File(str(path))
        out = {}
        for part in f.parts:
            for name, ch in part.channels.items():
                out[name] = np.asarray(ch.pixels)
        note = f.parts[0].header.get("Note", "")
    except Exception as err:  # OpenEXR raises plain exceptions for truncated files
        raise LayerError(f"{path}: cannot read EXR: {err}") from None
    return out, (_window(out, note, path) if note.startswith(WINDOW_NOTE) else None)


def _window(ch: dict[str, np.ndarray], note: str, path: Path) -> tuple:
    """The render window that `note` names, `((x0, y0, x1, y1), W, H)`, checked against every channel."""
    window = parse_window_note(note, str(path))
    (x0, y0, x1, y1), _, _ = window
    for name, a in ch.items():
        if a.shape[:2] != (y1 - y0, x1 - x0):
            raise LayerError(
                f"{path}: channel {name!r} is {a.shape[1]}x{a.shape[0]}, "
                f"its render window {x0, y0, x1, y1} is {x1 - x0}x{y1 - y0}"
            )
    return window


def _get(ch: dict, path: Path, name: str, channels: int | None = None) -> np.ndarray:
    """Layer `name` as a new C-contiguous float32 array, its first `channels` channels (None: all)."""
    for key in (name, f"{name}.V"):
        if key in ch:
            return _float32(ch[key], channels)
    for axes in ("XYZ", "RGB"):
        keys = [f"{name}.{c}" for c in axes[:channels]]
        if all(k in ch for k in keys):  # interleaved by cv2: several times numpy's strided stack
            return cv2.merge([_float32(ch[k]) for k in keys])
    raise LayerError(f"{path}: layer {name!r} missing (have: {', '.join(sorted(ch))})")


def _float32(a: np.ndarray, channels: int | None = None) -> np.ndarray:
    """A C-contiguous float32 copy of a channel array, its first `channels` channels (half floats
    through `to_float32`; an RGBA layer's alpha dropped by cv2, several times faster than numpy's
    strided copy of a channel slice)."""
    if channels is not None and a.ndim == 3 and a.shape[-1] != channels:
        if a.shape[-1] == 4 and channels == 3:
            rgba = to_float32(a) if a.dtype == np.float16 else np.ascontiguousarray(a, np.float32)
            return cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)
        a = a[..., :channels]
    return to_float32(a) if a.dtype == np.float16 else np.array(a, np.float32, order="C")


def read_layers(path: str | Path) -> dict[str, np.ndarray]:
    """The layers of one (frame, camera) EXR as float32/bool arrays (keys: `LAYER_NAMES`).

    A windowed render is converted inside its window, validated there and put into its frame
    last (`layers.framed_layers`, which returns validated `Layers`; LayerError names the file):
    every conversion maps the empty film's zeros to zeros, so the result is the same and the work
    shrinks with the window. A full-frame render comes back unvalidated, as a plain dict."""
    path = Path(path)
    ch, window = _channels(path)
    out = _layers(ch, path)
    if window is None:
        return out
    (x0, y0, _, _), width, height = window
    return framed_layers(out, y0, x0, height, width, where=str(path))


def _layers(ch: dict[str, np.ndarray], path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name in RGB_LAYERS:
        out[name] = _get(ch, path, name, 3)
    depth = _get(ch, path, "depth")
    depth = np.where(np.isfinite(depth) & (depth < INVALID_DEPTH_ABOVE), depth, 0.0).astype(np.float32)
    out["depth"] = depth
    normal = _get(ch, path, "normal", 3)
    length = np.linalg.norm(normal, axis=-1, keepdims=True)
    # edge pixels average normals with empty background: renormalise what has coverage
    out["normal"] = np.where(length > 1e-6, normal / np.maximum(length, 1e-6), 0.0).astype(np.float32)
    out["uv"] = _get(ch, path, "uv", 2)
    index = np.rint(_get(ch, path, "index")).astype(np.int32)
    for part, value in PASS_INDEX.items():
        out[f"mask_{part}"] = index == value
    part = np.rint(_get(ch, path, "part"))
    out["part"] = np.where((part >= 0) & (part <= PART_ARM), part, 0).astype(np.uint8)
    out["alpha"] = _get(ch, path, "alpha")
    # OpenImageDenoise leaks faint colour into empty pixels of the combined image; nothing is there
    out["combined"][out["alpha"] <= 0] = 0.0
    return {k: out[k] for k in LAYER_NAMES}


def recombine(layers: dict[str, np.ndarray]) -> np.ndarray:
    """albedo * diffuse_light + glossy_color * glossy_light + emission, (H, W, 3)."""
    return (
        layers["albedo"] * layers["diffuse_light"]
        + layers["glossy_color"] * layers["glossy_light"]
        + layers["emission"]
    )


def preview_tiles(layers: dict[str, np.ndarray], depth_range=(0.2, 1.2)) -> dict[str, np.ndarray]:
    """8-bit RGB tiles (H, W, 3) of every layer, for contact sheets."""
    tiles = {}
    for name in RGB_LAYERS:
        img = layers[name]
        if name.endswith("_light"):  # light can exceed 1: show it at half exposure
            img = img * 0.5
        tiles[name] = encode_srgb8(img)
    d = layers["depth"]
    lo, hi = depth_range
    g = np.where(d > 0, 1.0 - np.clip((d - lo) / (hi - lo), 0, 1), 0.0)
    tiles["depth"] = np.rint(np.repeat(g[..., None], 3, -1) * 255).astype(np.uint8)
    tiles["normal"] = np.rint((layers["normal"] * 0.5 + 0.5) * (layers["alpha"][..., None] > 0) * 255).astype(
        np.uint8
    )
    uv = np.concatenate([layers["uv"] % 1.0, np.zeros(layers["uv"].shape[:-1] + (1,), np.float32)], -1)
    tiles["uv"] = np.rint(uv * 255).astype(np.uint8)
    masks = np.zeros(layers["depth"].shape + (3,), np.uint8)
    masks[layers["mask_hand"]] = (230, 170, 140)
    masks[layers["mask_forearm"]] = (120, 120, 255)
    masks[layers["mask_object"]] = (255, 220, 40)
    tiles["masks"] = masks
    tiles["alpha"] = np.rint(np.repeat(np.clip(layers["alpha"], 0, 1)[..., None], 3, -1) * 255).astype(
        np.uint8
    )
    return tiles


def contact_sheet(
    rows: list[dict[str, np.ndarray]], columns: list[str] | None = None, gap: int = 2
) -> np.ndarray:
    """Grid (rows x columns) of 8-bit tiles, (H', W', 3) uint8; every row is a dict of tiles."""
    columns = columns or list(rows[0])
    h, w = rows[0][columns[0]].shape[:2]
    sheet = np.full((len(rows) * (h + gap) - gap, len(columns) * (w + gap) - gap, 3), 40, np.uint8)
    for r, row in enumerate(rows):
        for c, name in enumerate(columns):
            sheet[r * (h + gap) : r * (h + gap) + h, c * (w + gap) : c * (w + gap) + w] = row[name]
    return sheet
