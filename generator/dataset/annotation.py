"""The annotation of one sample: the schema of its `json` entry, and its only producer.

Every sample's json comes from `Annotation.to_json` (canonical bytes, `generator.dataset.codec`);
readers get it back with `Annotation.from_dict`. docs/dataset_format.md section 3 states the same
fields (a test checks that the two agree).

Conventions: metres, radians, pixels with integer pixel centres (OpenCV). "Depth camera frame" is
the OpenCV frame of the sample's depth camera: x right, y down, z forward. Joints are in the
SynthHands order (W, T0-T3, I0-I3, M0-M3, R0-R3, L0-L3; `handmodel.JOINT_NAMES`).
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version

import numpy as np

from generator.dataset.calibration import Intrinsics
from generator.dataset.codec import SampleError, decode_annotation, encode_annotation

VISIBLE, OUTSIDE, SELF_OCCLUDED, OBJECT_OCCLUDED, BACKGROUND_OCCLUDED = 0, 1, 2, 3, 4
"""Occlusion codes of `Annotation.occlusion`: visible, outside the image or behind the camera,
hidden by the hand or the arm, hidden by the object, hidden by the background (a background
surface nearer than the hand). `generator.compositing.labels` decides them from the pixels."""

COMPOSITED_ONLY = ("augmentation", "variant")
"""Fields that only composited samples carry (raw-layer samples omit them)."""


def toolkit_version() -> str:
    """The installed synthhands version (every annotation's `version`)."""
    try:
        return version("synthhands")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "0+unknown"


def _required(**meta):
    return field(metadata=dict(required=True, **meta))


def _optional(default=None, **meta):
    return field(default=default, metadata=dict(required=False, **meta))


@dataclass(frozen=True)
class Annotation:
    """One sample's labels and provenance. Arrays are float64 unless said otherwise."""

    key: str = _required()
    """The sample key `{scene}/{camera}/{frame:08d}` (equal to the tar key)."""
    joints_3d: np.ndarray = _required(shape=(21, 3))
    """(21, 3) joints in the depth camera frame, metres."""
    joints_2d: np.ndarray = _required(shape=(21, 2))
    """(21, 2) the same joints projected into the depth image, pixels."""
    visible: np.ndarray = _required(shape=(21,), dtype=bool)
    """(21,) bool: the image shows the joint's own skin at its pixel (`generator.compositing.labels`):
    not hidden by the object, the background or the hand itself."""
    theta: np.ndarray = _required(shape=(26,))
    """(26,) pose in the depth camera frame: wrist position (m), axis-angle hand -> camera, 20 joint
    angles (rad; `handmodel.ANGLE_NAMES`)."""
    theta_world: np.ndarray = _required(shape=(26,))
    """(26,) the same pose in the world (body) frame."""
    bone_lengths: np.ndarray = _required(shape=(20,))
    """(20,) the `bone_lengths` argument of `handmodel.forward_kinematics`, metres."""
    shape_scale: np.ndarray = _required(shape=(3,))
    """(3,) per-axis shape scale of the rest hand (the paper's beta)."""
    side: str = _required()
    """`left` or `right`."""
    sex: str = _required()
    """`female` or `male` (the SynthHands group)."""
    skin_id: str = _required()
    """Asset id of the rendered skin (for example `skin/female-3`)."""
    object_id: str | None = _required()
    """Asset id of the object, or null without one."""
    object_pose: np.ndarray | None = _required(shape=(4, 4))
    """(4, 4) object -> depth camera, or null."""
    camera: str = _required()
    """Camera rig name (`head_centre`, `head_side`, `shoulder_same`, `shoulder_other`, `chest`)."""
    intrinsics: Intrinsics = _required()
    """`fx, fy, cx, cy, width, height` of the depth image (and of `mask.png`, `color_on_depth.png`)."""
    color_intrinsics: Intrinsics = _required()
    """The same for `color.png`, the colour camera's own image."""
    color_from_depth: np.ndarray = _required(shape=(4, 4))
    """(4, 4) X_color = T X_depth, metres."""
    extrinsics: np.ndarray = _required(shape=(4, 4))
    """(4, 4) world -> depth camera."""
    seed: int = _required()
    """The seed of this sample (its composite; the scene seed for a raw-layer sample)."""
    version: str = _required()
    """The toolkit version that wrote the sample."""
    augmentation: dict | None = _optional()
    """The compositor's sampled parameters (composited samples only)."""
    variant: int | None = _optional()
    """Index of the composite among those made from one render (composited samples only)."""
    occlusion: np.ndarray | None = _optional(shape=(21,), dtype=np.int8)
    """(21,) occlusion codes (`VISIBLE`, `OUTSIDE`, `SELF_OCCLUDED`, `OBJECT_OCCLUDED`,
    `BACKGROUND_OCCLUDED`)."""
    hand_visible_share: float | None = _optional()
    """Share of the render's hand pixels the image still shows (the rest is hidden by the
    composited background)."""
    bone_lengths_effective: np.ndarray | None = _optional(shape=(20,))
    """(20,) joint-to-joint lengths after `shape_scale`, metres."""
    object_params: dict | None = _optional()
    """Parameters of the procedural object (`generator.assets.objects`)."""
    grasp_type: str | None = _optional()
    """Grasp taxonomy name of the scene's motion, or null."""
    grasp_phase: str | None = _optional()
    """Phase of the grasp at this frame (approach, close, hold, manipulate, release), or null."""
    scene: str | None = _optional()
    """Scene name."""
    scene_seed: int | None = _optional()
    """The scene's seed (`generator.dataset.seeds.scene_seed`)."""
    frame: int | None = _optional()
    """Rendered frame number."""
    motion_frame: int | None = _optional()
    """Frame of the 30 Hz motion that was rendered."""

    def __post_init__(self):
        where = f"{self.key}.json"
        for f in self.fields():
            object.__setattr__(self, f.name, _parse(f, getattr(self, f.name), where))

    def replace(self, **changes) -> Annotation:
        """A copy with `changes` (field name -> value), each checked as `__init__` checks it; the
        other fields were checked when this one was made and are shared, not checked again
        (`dataclasses.replace` would: a build relabels every composite's annotation)."""
        by_name = {f.name: f for f in self.fields()}
        unknown = sorted(set(changes) - set(by_name))
        if unknown:
            raise TypeError(f"Annotation has no field(s) {', '.join(unknown)}")
        new = copy.copy(self)
        where = f"{changes.get('key', self.key)}.json"
        for name, value in changes.items():
            object.__setattr__(new, name, _parse(by_name[name], value, where))
        return new

    # ------------------------------------------------------------------ schema

    @classmethod
    def fields(cls) -> tuple[dataclasses.Field, ...]:
        return dataclasses.fields(cls)

    @classmethod
    def required_fields(cls, raw: bool = False) -> tuple[str, ...]:
        """Names a reader may rely on (plus `augmentation` for composited samples)."""
        names = tuple(f.name for f in cls.fields() if f.metadata["required"])
        return names if raw else names + ("augmentation",)

    # ------------------------------------------------------------------ json

    def to_dict(self) -> dict:
        """Plain data in the json's layout (Intrinsics as dicts; composited-only fields dropped
        when unset)."""
        out = {}
        for f in self.fields():
            value = getattr(self, f.name)
            if value is None and f.name in COMPOSITED_ONLY:
                continue
            out[f.name] = value.to_dict() if isinstance(value, Intrinsics) else value
        return out

    def to_json(self) -> bytes:
        """The sample's `json` entry: canonical bytes (sorted keys, floats rounded, NaN refused)."""
        return encode_annotation(self.to_dict(), self.key)

    @classmethod
    def from_dict(cls, data: dict) -> Annotation:
        """A decoded json -> Annotation; SampleError naming the key and the field when malformed."""
        if not isinstance(data, dict):
            raise SampleError(f"annotation: expected a JSON object, got {type(data).__name__}")
        where = f"{data.get('key', '?')}.json"
        missing = [f.name for f in cls.fields() if f.metadata["required"] and f.name not in data]
        if missing:
            raise SampleError(f"{where}: field(s) {', '.join(missing)} missing")
        # fields a newer writer added are ignored: readers ignore what they do not know
        return cls(**{f.name: data[f.name] for f in cls.fields() if f.name in data})

    @classmethod
    def from_json(cls, data: bytes | str) -> Annotation:
        return cls.from_dict(decode_annotation(data))


def _parse(f: dataclasses.Field, value, where: str):
    """One field's value normalised (arrays of the stated dtype, Intrinsics), or SampleError."""
    if value is None:
        return None
    if f.name in ("intrinsics", "color_intrinsics"):
        if isinstance(value, Intrinsics):
            return value
        try:
            return Intrinsics.from_dict(value, f"{where} {f.name}")
        except ValueError as err:
            raise SampleError(str(err)) from None
    shape = f.metadata.get("shape")
    if shape is None:
        return value
    dtype = f.metadata.get("dtype", np.float64)
    try:
        a = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise SampleError(f"{where}: field {f.name!r} is not numeric") from None
    if a.shape != shape:
        raise SampleError(f"{where}: field {f.name!r} has shape {a.shape}, expected {shape}")
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        raise SampleError(f"{where}: field {f.name!r} holds NaN or inf")
    return a
