"""One data set sample <-> the bytes of its WebDataset tar entries (docs/dataset_format.md).

The one encoder and decoder of samples: the build, the fixtures, the exporters, `validate` and the
training readers all go through `encode_sample` / `decode_sample` (and the raw-layer pair). The
annotation's schema is `generator.dataset.annotation.Annotation`, which makes the json bytes.

A sample is one (frame, camera). Its key is `{scene}/{camera}/{frame:08d}`; its entries are named
by extension the webdataset way (`{key}.color.png`, `{key}.json`, ...). WebDataset (and the
training reader) split a member name into key and extension at the first dot after the last
slash, so a key must contain no dot at all; `check_key` enforces that.

Encoding is deterministic, so the same sample always gives the same bytes (the resume test of
the build compares shard bytes):
  * PNG through `cv2.imencode` with fixed zlib settings (`PNG_PARAMS`: zlib output depends only
    on the input and the settings);
  * the annotation as JSON with sorted keys, no whitespace, floats rounded to `FLOAT_DIGITS`
    decimals (1 micrometre for metres, 1e-6 px for pixels), NaN/inf refused;
  * raw layers as an `.npz` whose zip entries carry a fixed timestamp (numpy's own `savez`
    stamps the current time).
"""

from __future__ import annotations

import json
import math
import re
from typing import TYPE_CHECKING

import cv2
import numpy as np

from generator.dataset._half import to_float16, to_float32
from generator.dataset.layers import LayerError, framed_layers, validate_layers
from generator.dataset.npz import NpzError, read_npz, write_npz

if TYPE_CHECKING:  # the annotation module builds on this one
    from generator.dataset.annotation import Annotation

FLOAT_DIGITS = 6
"""Decimals kept for every float in an annotation."""

PNG_COMPRESSION = 3
"""zlib level for every PNG (with `PNG_STRATEGY` zlib only tells level 0, stored, from the rest)."""

PNG_STRATEGY = cv2.IMWRITE_PNG_STRATEGY_RLE
"""zlib's run-length strategy for every PNG: a composite's sensor noise leaves the default
strategy's match search little to find; run-length matches (distance one: flat filtered rows,
the empty depth and mask areas) and the Huffman code are most of what compresses, at about 0.6x
the time and 0.9x the bytes of the default strategy at level 3 on production composites at 640x480
(`benchmarks/bench_shards.py`: docs/dataset_format.md, section 9)."""

PNG_PARAMS = (cv2.IMWRITE_PNG_COMPRESSION, PNG_COMPRESSION, cv2.IMWRITE_PNG_STRATEGY, PNG_STRATEGY)
"""`cv2.imencode` parameters of every PNG."""

KEY_PATTERN = re.compile(r"^[A-Za-z0-9_-]+(?:/[A-Za-z0-9_-]+)*$")

IMAGE_SPECS: dict[str, tuple[np.dtype, int]] = {
    "color": (np.dtype(np.uint8), 3),
    "color_on_depth": (np.dtype(np.uint8), 3),
    "depth": (np.dtype(np.uint16), 1),
    "mask": (np.dtype(np.uint8), 1),
}
"""Image entry -> (dtype, channels). Colour is RGB in memory (OpenCV's BGR only inside the PNG)."""

REQUIRED_IMAGES = ("color", "color_on_depth", "depth", "mask")

RAW_LAYERS, RAW_COLOR_LAYERS = "layers.npz", "color_layers.npz"
"""A raw sample's entries: the depth camera's render layers, and the colour camera's of the same
frame where it was rendered (`render.color_camera`)."""

RAW_WINDOW = "window"
"""The array of a raw layers `.npz` that says where its layers lie: (y0, x0, height, width) int64,
the layers being the box at row y0, column x0 of a height x width frame whose every layer is zero
(every bit) outside the box. An `.npz` without it holds full frames (raw shards written before it)."""


class SampleError(ValueError):
    """A sample cannot be encoded or decoded; the message names the key and the entry."""


def check_key(key: str) -> str:
    """A valid sample key: path parts of letters, digits, '_' and '-', joined by '/' (no dots)."""
    if not isinstance(key, str) or not KEY_PATTERN.match(key):
        raise SampleError(
            f"sample key {key!r} is invalid: use parts of [A-Za-z0-9_-] joined by '/' "
            "(no dots: webdataset splits the extension at the first dot)"
        )
    return key


def make_key(scene: str, camera: str, frame: int) -> str:
    """`{scene}/{camera}/{frame:08d}`, checked."""
    if int(frame) < 0:
        raise SampleError(f"frame index must be >= 0, got {frame}")
    return check_key(f"{scene}/{camera}/{int(frame):08d}")


def split_member(name: str) -> tuple[str, str]:
    """Tar member name -> (key, extension), split at the first dot after the last slash."""
    slash = name.rfind("/")
    dot = name.find(".", slash + 1)
    if dot <= slash + 1 or dot == len(name) - 1:
        raise SampleError(f"tar member {name!r} is not named {{key}}.{{extension}}")
    return name[:dot], name[dot + 1 :]


# ---------------------------------------------------------------- annotation JSON


def _plain(value, where: str):
    """numpy/tuple/float values -> JSON-ready Python values, floats rounded; NaN refused."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise SampleError(f"{where}: annotation keys must be strings, got {k!r}")
            out[k] = _plain(v, f"{where}.{k}")
        return out
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), where)
    if isinstance(value, list | tuple):
        return [_plain(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        x = float(value)
        if not math.isfinite(x):
            raise SampleError(f"{where}: {x} is not a finite number")
        x = round(x, FLOAT_DIGITS)
        return 0.0 if x == 0 else x  # no "-0.0": the same value, the same bytes
    if value is None or isinstance(value, str):
        return value
    raise SampleError(f"{where}: cannot store a {type(value).__name__} in the annotation")


def encode_annotation(annotation: dict, key: str = "?") -> bytes:
    """Annotation dict -> canonical JSON bytes (sorted keys, rounded floats, UTF-8)."""
    if not isinstance(annotation, dict):
        raise SampleError(f"{key}.json: the annotation must be a dict, got {type(annotation).__name__}")
    plain = _plain(annotation, f"{key}.json")
    return json.dumps(plain, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def decode_annotation(data: bytes | str, key: str = "?") -> dict:
    try:
        ann = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise SampleError(f"{key}.json: not valid JSON: {err}") from err
    if not isinstance(ann, dict):
        raise SampleError(f"{key}.json: expected a JSON object")
    return ann


# ---------------------------------------------------------------- images


def check_image(name: str, img: np.ndarray, key: str = "?") -> np.ndarray:
    """Check dtype and channel count of image entry `name` (see IMAGE_SPECS)."""
    if name not in IMAGE_SPECS:
        raise SampleError(f"{key}: unknown image entry {name!r} (known: {', '.join(IMAGE_SPECS)})")
    dtype, channels = IMAGE_SPECS[name]
    img = np.asarray(img)
    shape_ok = img.ndim == 2 if channels == 1 else (img.ndim == 3 and img.shape[2] == channels)
    if img.dtype != dtype or not shape_ok or img.size == 0:
        want = "(H, W)" if channels == 1 else f"(H, W, {channels})"
        raise SampleError(f"{key}.{name}.png: expected {want} {dtype}, got {img.shape} {img.dtype}")
    return img


def encode_png(img: np.ndarray, where: str = "?") -> bytes:
    """(H, W) uint8/uint16 or (H, W, 3) uint8 RGB -> PNG bytes (deterministic)."""
    if img.ndim == 3:
        img = cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(img), PNG_PARAMS)
    if not ok:
        raise SampleError(f"{where}: PNG encoding failed")
    return buf.tobytes()


def decode_png(data: bytes, where: str = "?") -> np.ndarray:
    """PNG bytes -> array as stored ((H, W, 3) converted back to RGB)."""
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise SampleError(f"{where}: cannot decode PNG ({len(data)} bytes)")
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    return img


# ---------------------------------------------------------------- samples


def encode_sample(key: str, images: dict[str, np.ndarray], annotation: Annotation) -> dict:
    """A composited sample -> webdataset dict {"__key__", "color.png", ..., "json": bytes}.

    images: "color" (H, W, 3) uint8 RGB, "color_on_depth" (h, w, 3) uint8 RGB, "depth" (h, w)
            uint16 mm (0 invalid), "mask" (h, w) uint8 labels 0..3 -- all four required.
    annotation: its `key` must be `key`.
    """
    check_key(key)
    missing = [n for n in REQUIRED_IMAGES if n not in images]
    if missing:
        raise SampleError(f"{key}: missing image entries {missing}")
    out: dict = {"__key__": key}
    for name in sorted(images):
        img = check_image(name, images[name], key)
        out[f"{name}.png"] = encode_png(img, f"{key}.{name}.png")
    out["json"] = _annotation_json(annotation, key)
    return out


def decode_sample(sample: dict, images=None) -> tuple[dict[str, np.ndarray], dict]:
    """Webdataset dict (bytes values) -> (images by name, annotation dict). Inverse of encode_sample.

    images: names of the image entries to decode (default: all); readers that need two of the
    four skip the cost of the others."""
    key = sample.get("__key__", "?")
    if "json" not in sample:
        raise SampleError(f"{key}: sample has no json entry")
    out = {}
    for ext, data in sample.items():
        name = ext[: -len(".png")]
        if ext.endswith(".png") and (images is None or name in images):
            out[name] = decode_png(data, f"{key}.{ext}")
    missing = [n for n in images or () if n not in out]
    if missing:
        raise SampleError(f"{key}: sample has no {', '.join(f'{n}.png' for n in missing)}")
    return out, decode_annotation(sample["json"], key)


def _annotation_json(annotation: Annotation, key: str) -> bytes:
    if annotation.key != key:
        raise SampleError(f"{key}.json: annotation 'key' is {annotation.key!r}, the sample key is {key!r}")
    return annotation.to_json()


def encode_npz(arrays: dict[str, np.ndarray], where: str = "?") -> bytes:
    """Arrays -> `.npz` bytes (deflated, sorted entries, fixed timestamps; np.load reads it;
    `generator.dataset.npz.write_npz`)."""
    try:
        return write_npz({name: arrays[name] for name in sorted(arrays)})
    except NpzError as err:
        raise SampleError(f"{where}: {err}") from None


def decode_npz(data: bytes, where: str = "?") -> dict[str, np.ndarray]:
    """`.npz` bytes -> its arrays, read-only (`generator.dataset.npz.read_npz`)."""
    try:
        return read_npz(data)
    except NpzError as err:
        raise SampleError(f"{where}: cannot read npz: {err}") from None


def encode_raw_sample(
    key: str, layers: dict[str, np.ndarray], annotation: Annotation, color_layers: dict | None = None
) -> dict:
    """Raw render layers of one sample -> {"__key__", "layers.npz", "json"} (+ "color_layers.npz").

    layers: the render layers of `generator.dataset.layers` (validated here); color_layers: the
    same frame rendered from the colour camera (`render.color_camera`), or None.
    """
    check_key(key)
    out = {"__key__": key, "json": _annotation_json(annotation, key)}
    for entry, value in ((RAW_LAYERS, layers), (RAW_COLOR_LAYERS, color_layers)):
        if value is None:
            continue
        try:
            value = validate_layers(value)
        except LayerError as err:
            raise SampleError(f"{key}.{entry}: {err}") from None
        out[entry] = encode_npz(_as_stored(value), f"{key}.{entry}")
    return out


def _as_stored(layers: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The layers as `layers.npz` stores them, exactly: cut to the box outside which every layer is
    zero, with that box as `RAW_WINDOW`; a float32 layer whose every value is a half float as
    float16, the rest unchanged.

    A render covers about a third of its frame (the hand, the arm, the object; the render job
    crops Cycles to that window), and deflating or inflating the empty rest cost two thirds of
    the time for a few bytes. The render job writes colour layers as half floats
    (`RenderSpec.exr_half`), so storing them as float32 doubled their bytes and the deflate time
    for nothing; the check keeps it lossless for any other input (depth, normals, UV, full-float
    renders stay float32)."""
    (rows, cols), (h, w) = _content_box(layers), layers["depth"].shape
    out = {RAW_WINDOW: np.array([rows.start, cols.start, h, w], np.int64)}
    for name, a in layers.items():
        a = a[rows, cols]
        if a.dtype == np.float32:
            half = to_float16(a)
            if np.array_equal(to_float32(half), a):  # NaNs were refused by validate_layers
                a = half
        out[name] = a
    return out


def _content_box(layers: dict[str, np.ndarray]) -> tuple[slice, slice]:
    """(rows, cols) of the smallest box outside which every bit of every (H, W, ...) layer is zero
    (bits, so that a -0.0 is kept); empty slices for layers that are all zero."""
    h, w = layers["depth"].shape
    rows, cols = np.zeros(h, bool), np.zeros(w, bool)
    for a in layers.values():
        # OR-reductions of 64-bit words over whole rows and columns: ~10x numpy's any() on values
        b = np.ascontiguousarray(a).reshape(h, -1).view(np.uint8)
        words = b.view(np.uint64) if b.shape[1] % 8 == 0 else b
        rows |= np.bitwise_or.reduce(words, axis=1) != 0
        cols |= np.bitwise_or.reduce(words, axis=0).view(np.uint8).reshape(w, -1).any(axis=1)
    if not rows.any():
        return slice(0, 0), slice(0, 0)
    r, c = np.flatnonzero(rows), np.flatnonzero(cols)
    return slice(int(r[0]), int(r[-1]) + 1), slice(int(c[0]), int(c[-1]) + 1)


def decode_raw_sample(sample: dict) -> tuple[dict[str, np.ndarray], dict]:
    """Inverse of encode_raw_sample: (layers by name, annotation); float16 layers come back as the
    layer contract's float32, exactly. The colour camera's layers: `decode_raw_color_layers`."""
    key = sample.get("__key__", "?")
    for entry in (RAW_LAYERS, "json"):
        if entry not in sample:
            raise SampleError(f"{key}: raw sample has no {entry} entry")
    return _decode_layers(sample, RAW_LAYERS), decode_annotation(sample["json"], key)


def decode_raw_color_layers(sample: dict) -> dict[str, np.ndarray] | None:
    """The colour camera's layers of a raw sample (as `decode_raw_sample` gives the depth
    camera's), or None when the render had no colour camera."""
    return _decode_layers(sample, RAW_COLOR_LAYERS) if RAW_COLOR_LAYERS in sample else None


def _decode_layers(sample: dict, entry: str) -> dict[str, np.ndarray]:
    """A raw layers entry -> full-frame layers (new, writable arrays; float16 back to float32);
    validated `Layers` when the entry holds a `RAW_WINDOW` (checked on the box alone)."""
    where = f"{sample.get('__key__', '?')}.{entry}"
    stored = decode_npz(sample[entry], where)
    window = stored.pop(RAW_WINDOW, None)
    if window is None:  # written before the window: full frames, checked by the caller
        return {k: to_float32(a) if a.dtype == np.float16 else a.copy() for k, a in stored.items()}
    if window.shape != (4,) or window.dtype.kind not in "iu":
        raise SampleError(f"{where}: {RAW_WINDOW} is {window.dtype} {window.shape}, not 4 integers")
    try:
        return framed_layers(stored, *(int(v) for v in window), where=f"{RAW_WINDOW} {window.tolist()}")
    except LayerError as err:
        raise SampleError(f"{where}: {err}") from None


def decode_any(sample: dict, images=None) -> tuple[dict[str, np.ndarray], dict]:
    """A composited or a raw sample -> (images or layers, annotation dict); images as decode_sample."""
    return decode_raw_sample(sample) if RAW_LAYERS in sample else decode_sample(sample, images)
