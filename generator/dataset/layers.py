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
    part           (H, W)    uint8  hand part the pixel shows (`HAND_PARTS`), 0 for none
    alpha          (H, W)    float  coverage

Recombination: combined ~= albedo * diffuse_light + glossy_color * glossy_light + emission.
The render job writes the masks as an object-index pass with `PASS_INDEX`; a sample's `mask.png`
holds the same numbers (`MASK_LABELS`), 0 for the background. Parts are finer: one per bone of the
WebXR hand mesh (the bone that weighs most on a face's vertices) and one for the arm, written as a
material-index pass; like the object index it comes from one sample per pixel, so a part id is
never a blend of two. `JOINT_PARTS` says which parts surround each joint (what "seen" means).
"""

from __future__ import annotations

import math

import numpy as np

from generator.dataset._half import to_float32
from handmodel.joints import WEBXR_FROM_SYNTHHANDS, WEBXR_JOINT_NAMES, WEBXR_METACARPALS

PASS_INDEX = {"hand": 1, "forearm": 2, "object": 3}
"""Object pass index of each rendered part (the render job's IndexOB pass)."""
MASK_BACKGROUND, MASK_HAND, MASK_FOREARM, MASK_OBJECT = 0, PASS_INDEX["hand"], PASS_INDEX["forearm"], 3
MASK_LABELS = {MASK_BACKGROUND: "background", **{v: k for k, v in PASS_INDEX.items()}}
"""Label -> part name of a sample's `mask.png`."""

HAND_PARTS: tuple[str, ...] = (*WEBXR_JOINT_NAMES, "arm")
"""Part id k (1-based) is HAND_PARTS[k - 1]: the 25 WebXR bones (bone k covers the skin from its
joint to the next one along the finger), then the arm (forearm, elbow, upper arm)."""
PART_NONE, PART_ARM = 0, len(HAND_PARTS)


def part_of_webxr_joint(name: str) -> int:
    """Part id of a WebXR bone / vertex group name; PART_NONE for an unknown name."""
    return WEBXR_JOINT_NAMES.index(name) + 1 if name in WEBXR_JOINT_NAMES else PART_NONE


def _joint_parts() -> tuple[frozenset[int], ...]:
    """Per SynthHands joint: the parts of the skin around it (the bones that meet there)."""
    out = []
    for j, w in enumerate(WEBXR_FROM_SYNTHHANDS):
        if j == 0:  # the wrist: the base of the palm and the arm
            own = {0, 1, *WEBXR_METACARPALS}
            out.append(frozenset({k + 1 for k in own} | {PART_ARM}))
            continue
        before = w - 1 if w not in (1, *WEBXR_METACARPALS) else 0  # chains start at the wrist
        out.append(frozenset({w + 1, before + 1}))
    return tuple(out)


JOINT_PARTS: tuple[frozenset[int], ...] = _joint_parts()
"""Part ids that count as "the joint's own skin" for each of the 21 SynthHands joints."""


def bone_part(parent: int, child: int) -> int:
    """Part id of the skin over the SynthHands bone parent -> child (for drawings of the hand that
    are not the WebXR mesh): the WebXR bone that starts at `parent`, the metacarpal for a bone
    from the wrist to a finger's MCP, the wrist's own for the wrist -> thumb CMC bone."""
    if parent == 0:
        finger = next(
            (f for f, w in enumerate(WEBXR_METACARPALS) if w + 1 == WEBXR_FROM_SYNTHHANDS[child]), None
        )
        return (WEBXR_METACARPALS[finger] + 1) if finger is not None else 1
    return WEBXR_FROM_SYNTHHANDS[parent] + 1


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
    "part": ((), "u"),
    "alpha": ((), "f"),
}
"""Layer name -> (shape after (H, W), dtype kind: 'f' float, 'b' bool, 'u' uint8)."""
LAYER_NAMES: tuple[str, ...] = tuple(LAYER_SPEC)
RGB_LAYERS = ("combined", "albedo", "diffuse_light", "glossy_color", "glossy_light", "emission")
SHADING_LAYERS = ("combined", "diffuse_light", "glossy_color", "glossy_light", "emission")
"""The layers that hold a render's colour and light, and nothing else: a geometry view
(`RenderSpec.depth_view: geometry`) leaves them zero, as only the colour camera's render makes the
colours then (its albedo stays: the sensor's IR reflectance is read off it)."""

WINDOW_NOTE = "synthhands_window"
"""A render may cover only a window of the frame (`RenderSpec.crop`: the box of the geometry's
projection and a margin; nothing is rendered outside it). Its EXR then holds just the window, and
the header's `Note` says where it lies: `synthhands_window X0 Y0 X1 Y1 WIDTH HEIGHT` (pixels,
top-left origin, X1/Y1 exclusive, the full frame's size). Readers put it back into the frame with
every layer empty (0) outside; an EXR without the note is the whole frame."""


def window_note(window: tuple[int, int, int, int], width: int, height: int) -> str:
    """The EXR `Note` of a render of `window` (x0, y0, x1, y1) in a `width` x `height` frame."""
    return " ".join(map(str, (WINDOW_NOTE, *window, width, height)))


def parse_window_note(note: str, where: str) -> tuple[tuple[int, int, int, int], int, int]:
    """(window (x0, y0, x1, y1), width, height) of a `window_note`; LayerError naming `where`."""
    parts = note.split()
    try:
        if parts[0] != WINDOW_NOTE or len(parts) != 7:
            raise ValueError
        x0, y0, x1, y1, w, h = map(int, parts[1:])
    except (ValueError, IndexError):
        raise LayerError(f"{where}: cannot read the render window from Note {note!r}") from None
    if not (0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h):
        raise LayerError(f"{where}: render window {x0, y0, x1, y1} lies outside the {w}x{h} frame")
    return (x0, y0, x1, y1), w, h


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
    out, floats = {}, []
    for name, (tail, kind) in LAYER_SPEC.items():
        try:
            out[name] = _checked_layer(name, np.asarray(layers[name]), hw + tail, kind)
        except LayerError:
            _check_finite({k: out[k] for k in floats})  # layers are checked in order: NaN first
            raise
        if kind == "f":
            floats.append(name)
    _check_finite({k: out[k] for k in floats})
    if float(out["depth"].min()) < 0:
        raise LayerError("layer 'depth': negative depth (0 means no geometry)")
    return Layers(out)


def framed_layers(cut: dict, y0: int, x0: int, height: int, width: int, where: str = "layers") -> Layers:
    """Validated full-frame layers of a render that covers only a box of its frame: `cut` holds
    its layers in the box at row y0, column x0 of a height x width frame, and every layer is
    empty (0, False) outside it (what a cropped render is, `WINDOW_NOTE`, and what a raw sample
    stores, `codec.RAW_WINDOW`). The checks of `validate_layers` run on the box alone (the empty
    frame passes each of them), so they cost what the box costs; then the box is put into the
    frame. LayerError names `where` and the layer."""
    try:
        box = np.shape(cut["depth"])[:2] if "depth" in cut else (0, 0)
        if len(box) != 2 or min(y0, x0) < 0 or y0 + box[0] > height or x0 + box[1] > width:
            raise LayerError(f"a {box} box at row {y0}, column {x0} does not fit the {width}x{height} frame")
        if min(box) < 2:  # too small for validate_layers alone: checked in the frame
            return validate_layers(_into_frame(cut, y0, x0, height, width))
        checked = validate_layers(cut)
    except LayerError as err:
        raise LayerError(f"{where}: {err}") from None
    return Layers(_into_frame(checked, y0, x0, height, width))


def _into_frame(cut: dict, y0: int, x0: int, height: int, width: int) -> dict[str, np.ndarray]:
    """Every (h, w, ...) array of `cut` put at (y0, x0) of a new zero (height, width, ...) array;
    float16 becomes float32, the layer contract's type."""
    out = {}
    for name, a in cut.items():
        a = np.asarray(a)
        if a.dtype == np.float16:
            a = to_float32(a)
        full = np.zeros((height, width) + a.shape[2:], a.dtype)
        full[y0 : y0 + a.shape[0], x0 : x0 + a.shape[1]] = a
        out[name] = full
    return out


def _checked_layer(name: str, arr: np.ndarray, shape: tuple[int, ...], kind: str) -> np.ndarray:
    """One layer of `validate_layers` (its shape and dtype checked, LayerError naming it) as the
    compositor takes it: bool masks, uint8 parts, C-contiguous float32 (not yet checked for NaN)."""
    if arr.shape != shape:
        raise LayerError(f"layer {name!r}: shape {arr.shape} does not match {shape} (from 'depth')")
    if kind == "b":
        if arr.dtype != bool:
            if arr.dtype.kind not in "iu":
                raise LayerError(f"layer {name!r}: expected a bool mask, got {arr.dtype}")
            arr = arr != 0
        return arr
    if kind == "u":
        if arr.dtype.kind not in "iu" or (arr.size and (arr.min() < 0 or arr.max() > PART_ARM)):
            raise LayerError(f"layer {name!r}: expected part ids 0..{PART_ARM}, got {arr.dtype}")
        return np.ascontiguousarray(arr, dtype=np.uint8)
    if arr.dtype.kind != "f":
        raise LayerError(f"layer {name!r}: expected floating point, got {arr.dtype}")
    return to_float32(arr) if arr.dtype == np.float16 else np.ascontiguousarray(arr, dtype=np.float32)


def _check_finite(floats: dict[str, np.ndarray]) -> None:
    """LayerError naming the first float32 layer (in order) with NaN or inf values. One read of
    the layers (30 MB a view at 640x480, from memory): with the compositor's kernels one compiled
    pass over several layers at once (`generator.dataset._finite.all_finite_many`: interleaved
    streams read memory about 1.8x faster than one after another), else a sum per layer (NaN
    and inf propagate into it; a finite but huge layer can overflow it, then it is counted)."""
    from generator.dataset import _switch

    if _switch.enabled():
        from generator.dataset._finite import all_finite_many  # late: it imports numba

        if all_finite_many(list(floats.values())):
            return
    for name, arr in floats.items():
        if not math.isfinite(float(arr.sum())):
            bad = int(np.count_nonzero(~np.isfinite(arr)))
            if bad:
                raise LayerError(f"layer {name!r}: {bad} NaN or infinite value(s)")


def label_map(layers: dict) -> np.ndarray:
    """(H, W) uint8 mask labels of the render alone (`MASK_LABELS`); where masks overlap the later
    label (object) wins."""
    label = np.zeros(np.asarray(layers["depth"]).shape, np.uint8)
    label[layers["mask_hand"]] = MASK_HAND
    label[layers["mask_forearm"]] = MASK_FOREARM
    label[layers["mask_object"]] = MASK_OBJECT
    return label
