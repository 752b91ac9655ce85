"""The scene spec: everything one render job needs, as pure data (no bpy), with a JSON round trip.

A spec is built by the generator (scene sampling, or by hand in tests), written as JSON and read
by the Blender job (`python -m blender_scenes.render_job SPEC.json`). Assets are given as resolved
file paths (the generator turns asset ids into paths before launching Blender), the ids are kept
alongside for the annotations.

Frames and coordinates follow the common conventions (DESIGN.md 3 and docs/render.md):
world = body frame (Z up, +Y forward, +X to the body's right, metres, origin between the
shoulders); `hand.theta (T, 26)` is in that world frame; camera extrinsics are 4x4 world ->
camera in the OpenCV convention (x right, y down, z forward).

The dataclasses go through the one config system (`generator.config.from_dict`): unknown keys,
wrong types and out-of-range values raise `ConfigError` naming the dotted key; the shape checks
here do the same for per-frame arrays.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from generator.config import ConfigError, from_dict, to_dict
from generator.scene import arm

SPEC_VERSION = 1

PRESETS: dict[str, dict] = {
    "draft": {
        "samples": 4,
        "max_bounces": 4,
        "denoise_prefilter": "Fast",
        "denoise_quality": "Fast",
        "denoise_light_quality": "Fast",
    },
    "standard": {
        "samples": 16,
        "max_bounces": 8,
        "denoise_prefilter": "Fast",
        "denoise_quality": "Balanced",
        "denoise_light_quality": "Fast",
    },
    "high": {
        "samples": 128,
        "max_bounces": 12,
        "denoise_prefilter": "Accurate",
        "denoise_quality": "High",
        "denoise_light_quality": "High",
    },
}
"""Quality presets: Cycles samples per pixel, light-path bounces, and the OpenImageDenoise settings
used (when `RenderSpec.denoise`): the guides' prefilter and the quality of the combined image's
pass, and the quality of the two light layers' passes. Prefiltering the combined image's
albedo/normal guides "Accurate" costs more than 4 samples of path tracing and gave no better image
than "Fast" (`benchmarks/bench_denoise.py`, docs/render.md), so draft and standard prefilter
"Fast". Standard denoises the light layers at "Fast": a re-skinned hand (the compositor's skin
swap, which reads them) came out as good as with "Balanced" for less CPU (docs/render.md).
`RenderSpec.samples` > 0 overrides the samples."""

LIGHT_QUALITIES = ("None", "Fast", "Balanced", "High")
"""`denoise_light_quality`'s values: OIDN's qualities, or "None" (the light layers as rendered)."""

ARM_SUBSURFACE = ("random_walk", "burley")
"""`RenderSpec.arm_subsurface`'s choices: Cycles' `subsurface_method` names, in lower case."""

DEPTH_VIEWS = ("shaded", "geometry")
"""`RenderSpec.depth_view`'s choices."""

GEOMETRY_VIEW = {"samples": 1, "max_bounces": 0}
"""Cycles' settings of a "geometry" depth view (`RenderSpec.depth_view`): the first sample writes
the depth, object and material index passes (Cycles writes them from sample 0 only, so a shaded
render with the same seed has the same ones), and no bounce is needed for albedo, normals or UV."""

COLOR_VIEW_SUFFIX = "_color"
"""The colour camera's files of a (frame, camera) carry this after the frame's stem (`view_stem`)."""


def view_stem(frame: int, color: bool = False) -> str:
    """File stem of one render of the render job: `{frame:06d}` for the depth camera's view,
    `{frame:06d}_color` for its colour camera's (`RenderSpec.color_camera`)."""
    return f"{frame:06d}" + (COLOR_VIEW_SUFFIX if color else "")


def check_depth_view(depth_view: str, color_camera: bool) -> None:
    """ConfigError when a geometry depth view is asked for without the colour camera's render
    (`RenderSpec.depth_view`): the colour view would then be warped from a one-sample image."""
    if depth_view == "geometry" and not color_camera:
        raise ConfigError(
            "render.depth_view: 'geometry' needs render.color_camera: true (without the colour "
            "camera's render the colour view is warped from the depth view's shaded image)"
        )


def _as_array(values, key: str) -> np.ndarray:
    try:
        return np.asarray(values, dtype=float)
    except (ValueError, TypeError):
        raise ConfigError(f"{key}: ragged or non-numeric nested list") from None


def _check_matrix_rows(rows, width: int, key: str, frames: int | None = None) -> np.ndarray:
    arr = _as_array(rows, key)
    if arr.ndim != 2 or arr.shape[1] != width or len(arr) == 0:
        raise ConfigError(f"{key}: expected a list of rows with {width} numbers each, got shape {arr.shape}")
    if frames is not None and len(arr) != frames:
        raise ConfigError(f"{key}: expected {frames} rows (one per frame), got {len(arr)}")
    if not np.isfinite(arr).all():
        raise ConfigError(f"{key}: NaN or infinite value at row {int(np.argwhere(~np.isfinite(arr))[0, 0])}")
    return arr


def _check_poses(poses, key: str, frames: int) -> np.ndarray:
    arr = _as_array(poses, key)
    if arr.shape != (frames, 4, 4):
        raise ConfigError(f"{key}: expected {frames} 4x4 matrices (one per frame), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ConfigError(f"{key}: NaN or infinite value")
    if not np.allclose(arr[:, 3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise ConfigError(f"{key}: last row of every matrix must be (0, 0, 0, 1)")
    return arr


@dataclass
class HandSpec:
    mesh_path: str
    """Resolved path of the rigged hand GLB (WebXR generic hand, left.glb or right.glb)."""
    theta: list[list[float]]
    """Per-frame pose (T, 26): wrist position (m, world), axis-angle hand -> world, 20 angles (rad)."""
    asset_id: str = "hand/webxr-generic-left"
    side: str = field(default="left", metadata=dict(choices=("left", "right")))
    bone_lengths: list[float] = field(default_factory=list)
    """20 joint-to-joint lengths in metres (handmodel order); empty = handmodel defaults."""
    shape_scale: list[float] = field(default_factory=list)
    """Per-axis scale (3,) of the rest hand (the paper's beta); empty = none."""
    skin_id: str = "plain"
    skin_texture: str = ""
    """Resolved path of a skin albedo PNG in the GLB's UV space; empty = plain `skin_color`."""
    skin_color: list[float] = field(default_factory=lambda: [0.80, 0.57, 0.47])
    """Linear RGB albedo used when no skin texture is given."""
    roughness: float = field(default=0.45, metadata=dict(min=0.0, max=1.0))
    subsurface_radius_mm: float = field(default=3.0, metadata=dict(min=0.0, max=50.0))
    forearm: bool = True
    """Add the arm (`generator.scene.arm`): a closed tube from inside the palm along the forearm to
    the elbow and up the upper arm to the shoulder (egocentric views see it leave the frame)."""
    forearm_length: float = field(default=arm.FOREARM_LENGTH, metadata=dict(min=0.05, max=0.6))
    """Wrist to elbow (m)."""
    elbows: list[list[float]] = field(default_factory=list)
    """Per-frame elbow (T, 3), world; empty = solved from the shoulder and the wrist (`arm.solve_elbow`)."""
    shoulder: list[float] = field(default_factory=list)
    """Shoulder joint (3,), world; empty = the body's shoulder of the hand's side."""

    def __post_init__(self):
        self.theta_array = _check_matrix_rows(self.theta, 26, "hand.theta")
        if self.bone_lengths and len(self.bone_lengths) != 20:
            raise ConfigError(f"hand.bone_lengths: expected 20 lengths (m), got {len(self.bone_lengths)}")
        if self.bone_lengths and not all(0.0 < v < 0.2 and math.isfinite(v) for v in self.bone_lengths):
            raise ConfigError("hand.bone_lengths: every length must be in (0, 0.2) m")
        if self.shape_scale and (
            len(self.shape_scale) != 3 or not all(0.5 < v < 2.0 for v in self.shape_scale)
        ):
            raise ConfigError("hand.shape_scale: expected 3 scales in (0.5, 2)")
        if len(self.skin_color) != 3 or not all(0.0 <= v <= 1.0 for v in self.skin_color):
            raise ConfigError("hand.skin_color: expected 3 values in [0, 1]")
        if self.elbows:
            _check_matrix_rows(self.elbows, 3, "hand.elbows", frames=len(self.theta_array))
        if self.shoulder and (len(self.shoulder) != 3 or not all(math.isfinite(v) for v in self.shoulder)):
            raise ConfigError("hand.shoulder: expected 3 finite numbers (m)")

    @property
    def frames(self) -> int:
        return len(self.theta_array)

    def lengths(self) -> np.ndarray | None:
        return np.asarray(self.bone_lengths, dtype=float) if self.bone_lengths else None

    def scale(self) -> np.ndarray | None:
        return np.asarray(self.shape_scale, dtype=float) if self.shape_scale else None


@dataclass
class ObjectSpec:
    mesh_path: str
    """Resolved path of the object mesh (OBJ or GLB, with UVs)."""
    poses: list[list[list[float]]]
    """Per-frame 4x4 pose (T, 4, 4): object -> world, or object -> hand frame when attached."""
    asset_id: str = ""
    texture_path: str = ""
    """Resolved path of the albedo texture (PNG/JPG); empty = plain `color`."""
    color: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    scale: float = field(default=1.0, metadata=dict(min=1e-3, max=100.0))
    attached_to_hand: bool = False
    """When true, `poses` are relative to the hand frame (wrist origin, theta's rotation)."""
    roughness: float = field(default=0.5, metadata=dict(min=0.0, max=1.0))


@dataclass
class CameraSpec:
    name: str
    intrinsics: list[float]
    """fx, fy, cx, cy in pixels at the render resolution (OpenCV: pixel centres at integers)."""
    extrinsics: list[list[list[float]]]
    """Per-frame 4x4 world -> camera (OpenCV), (T, 4, 4)."""

    def __post_init__(self):
        if len(self.intrinsics) != 4 or not all(math.isfinite(v) for v in self.intrinsics):
            raise ConfigError(f"cameras.{self.name}.intrinsics: expected 4 finite numbers fx, fy, cx, cy")
        if self.intrinsics[0] <= 0 or self.intrinsics[1] <= 0:
            raise ConfigError(f"cameras.{self.name}.intrinsics: focal lengths must be positive")
        fx, fy = self.intrinsics[:2]
        if abs(fx - fy) > 1e-6 * max(fx, fy):  # Blender's multilayer EXR writer fails on them
            raise ConfigError(
                f"cameras.{self.name}.intrinsics: pixels must be square (fx == fy), got {fx}, {fy}"
            )

    def K(self) -> np.ndarray:
        fx, fy, cx, cy = self.intrinsics
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


@dataclass
class LightSpec:
    type: str = field(default="POINT", metadata=dict(choices=("POINT", "AREA", "SUN", "SPOT")))
    position: list[float] = field(default_factory=lambda: [0.0, 0.5, 0.5])
    """World position (m); for a SUN only its direction towards the origin matters."""
    power: float = field(default=20.0, metadata=dict(min=0.0, max=1e5))
    """Watts (POINT/AREA/SPOT) or irradiance W/m^2 (SUN)."""
    color: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    size: float = field(default=0.1, metadata=dict(min=0.0, max=10.0))


@dataclass
class LightingSpec:
    hdri_path: str = ""
    """Resolved path of an equirectangular HDRI (EXR/HDR); empty = uniform grey world."""
    hdri_id: str = ""
    rotation: float = field(default=0.0, metadata=dict(min=-10.0, max=10.0))
    """Rotation of the HDRI about world Z (rad)."""
    strength: float = field(default=1.0, metadata=dict(min=0.0, max=100.0))
    lights: list[LightSpec] = field(default_factory=list)


@dataclass
class RenderSpec:
    resolution: list[int] = field(default_factory=lambda: [320, 240])
    """Width, height in pixels."""
    preset: str = field(default="draft", metadata=dict(choices=tuple(PRESETS)))
    samples: int = field(default=0, metadata=dict(min=0, max=65536))
    """0 = the preset's samples."""
    denoise: bool = True
    """OpenImageDenoise on the combined image and on the diffuse/glossy light layers."""
    denoise_prefilter: str = field(default="", metadata=dict(choices=("", "None", "Fast", "Accurate")))
    """"" = the preset's; else OIDN's guide prefilter for every denoise pass (benchmarks/bench_denoise.py
    measures what each costs and keeps)."""
    denoise_light_quality: str = field(default="", metadata=dict(choices=("", *LIGHT_QUALITIES)))
    """"" = the preset's; else OIDN's quality for the diffuse and glossy light layers' passes, or
    "None": those layers as rendered (the combined image is still denoised)."""
    engine: str = field(default="cycles", metadata=dict(choices=("cycles",)))
    device: str = field(default="auto", metadata=dict(choices=("auto", "cpu", "gpu")))
    threads: int = field(default=0, metadata=dict(min=0, max=1024))
    """CPU threads for Cycles; 0 = all cores."""
    crop: bool = True
    """Render only the window of the frame that the hand, arm and object project into (plus
    a margin of 16 px, docs/render.md): the film is transparent, so nothing else is there, and
    the denoisers, the compositor graph and the EXR writer then work on the window alone (about
    0.6x a full frame's CPU at 640x480; docs/render.md). The EXR holds the window
    (`generator.dataset.layers.WINDOW_NOTE`); readers and the raw preview give the full frame."""
    exr_half: bool = True
    """Colour layers as half floats (depth, normals, UV and masks stay float32)."""
    raw_preview: bool = True
    """Also write `{frame}_raw.png`: the render over SynthHands green (14, 255, 14); not for a geometry
    depth view, which renders no colour."""
    color_camera: bool = False
    """Also render each camera's SR300 colour camera (its own intrinsics, at the colour-from-depth
    extrinsic of `generator.dataset.calibration.Rig`) into `{frame}_color.exr` (and
    `_color_raw.png`), from which the compositor makes `color.png`. Builds do (the build config's
    `render.color_camera`, default true); without it the colour view is warped from the depth
    view (docs/compositor.md compares both)."""
    depth_view: str = field(default="shaded", metadata=dict(choices=DEPTH_VIEWS))
    """How the depth camera's own view is rendered. "shaded": the preset's samples, bounces and
    denoising, a full image. "geometry": one sample, no light bounces, no denoising: its depth,
    masks, parts, normals, UV, albedo and coverage are what the sensor model and the labels read,
    and its colour layers are not an image (noisy, undenoised). Needs `color_camera`, whose render
    then makes every colour the compositor shows (about 8 % of a shaded render's CPU;
    docs/render.md)."""

    arm_subsurface: str = field(default="random_walk", metadata=dict(choices=ARM_SUBSURFACE))
    """The arm's subsurface scattering (the hand's is always Cycles' random walk). "burley": the
    diffusion profile, about 0.75x the CPU of a render over the five cameras, at a look that differs
    from the random walk's by more than the standard preset's noise (docs/render.md, "The arm's
    subsurface scattering"), so not the default."""

    def __post_init__(self):
        if len(self.resolution) != 2 or not all(8 <= v <= 8192 for v in self.resolution):
            raise ConfigError(
                f"render.resolution: expected [width, height] in 8..8192, got {self.resolution}"
            )
        check_depth_view(self.depth_view, self.color_camera)

    def resolved_samples(self) -> int:
        return self.samples or PRESETS[self.preset]["samples"]

    def view_settings(self, geometry: bool = False) -> dict:
        """Cycles' samples and max bounces of one view: the preset's, or a geometry view's."""
        if geometry:
            return dict(GEOMETRY_VIEW)
        return {"samples": self.resolved_samples(), "max_bounces": PRESETS[self.preset]["max_bounces"]}

    def denoise_settings(self) -> dict | None:
        """The OIDN settings of the denoise passes (None: no denoising): the preset's, with the
        prefilter and the light layers' quality overridden where `denoise_prefilter` and
        `denoise_light_quality` are set."""
        if not self.denoise:
            return None
        overrides = {
            "denoise_prefilter": self.denoise_prefilter,
            "denoise_light_quality": self.denoise_light_quality,
        }
        return {**PRESETS[self.preset], **{k: v for k, v in overrides.items() if v}}


@dataclass
class SceneSpec:
    hand: HandSpec
    cameras: list[CameraSpec]
    output: str
    """Output folder: `{output}/{camera}/{frame:06d}.exr` and `_raw.png`."""
    name: str = "scene"
    seed: int = field(default=0, metadata=dict(min=0, max=2**63 - 1))
    frame_start: int = field(default=0, metadata=dict(min=0))
    """Frame number of the first pose (file names count from here)."""
    version: int = SPEC_VERSION
    object: ObjectSpec | None = None
    lighting: LightingSpec = field(default_factory=LightingSpec)
    render: RenderSpec = field(default_factory=RenderSpec)

    def __post_init__(self):
        if self.version != SPEC_VERSION:
            raise ConfigError(
                f"version: this toolkit reads scene spec version {SPEC_VERSION}, got {self.version}"
            )
        if not self.cameras:
            raise ConfigError("cameras: at least one camera is needed")
        names = [c.name for c in self.cameras]
        if len(set(names)) != len(names):
            raise ConfigError(f"cameras: duplicate camera names {names}")
        T = self.hand.frames
        for cam in self.cameras:
            cam.extrinsics_array = _check_poses(cam.extrinsics, f"cameras.{cam.name}.extrinsics", T)
        if self.object is not None:
            self.object.poses_array = _check_poses(self.object.poses, "object.poses", T)

    @property
    def frames(self) -> int:
        return self.hand.frames

    def frame_numbers(self) -> list[int]:
        return list(range(self.frame_start, self.frame_start + self.frames))

    def resolution(self) -> tuple[int, int]:
        w, h = self.render.resolution
        return int(w), int(h)

    def input_files(self) -> dict[str, str]:
        """Every asset file the job reads, by dotted key (checked before anything renders)."""
        files = {"hand.mesh_path": self.hand.mesh_path}
        if self.hand.skin_texture:
            files["hand.skin_texture"] = self.hand.skin_texture
        if self.object is not None:
            files["object.mesh_path"] = self.object.mesh_path
            if self.object.texture_path:
                files["object.texture_path"] = self.object.texture_path
        if self.lighting.hdri_path:
            files["lighting.hdri_path"] = self.lighting.hdri_path
        return files


def theta_frames(theta: np.ndarray) -> np.ndarray:
    """Hand frame -> world (T, 4, 4) of poses (T, 26): origin at the wrist, rotation from theta."""
    from handmodel import rotation_matrix

    theta = np.asarray(theta, float)
    out = np.tile(np.eye(4), (len(theta), 1, 1))
    out[:, :3, :3] = rotation_matrix(theta[:, 3:6])
    out[:, :3, 3] = theta[:, :3]
    return out


def hand_frames(spec: SceneSpec) -> np.ndarray:
    """Hand frame -> world per frame, (T, 4, 4): origin at the wrist, rotation from theta."""
    return theta_frames(spec.hand.theta_array)


def arm_geometry(spec: SceneSpec) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame elbows (T, 3) and the shoulder (3,) of the spec's arm (world, metres)."""
    h = spec.hand
    shoulder = np.asarray(h.shoulder, float) if h.shoulder else arm.shoulder(h.side)
    if h.elbows:
        return np.asarray(h.elbows, float), shoulder
    return arm.elbow_positions(hand_frames(spec), h.forearm_length, shoulder_pt=shoulder), shoulder


def object_world_poses(spec: SceneSpec) -> np.ndarray | None:
    """Object -> world per frame (T, 4, 4) (without `scale`), resolving `attached_to_hand`."""
    if spec.object is None:
        return None
    poses = spec.object.poses_array
    return hand_frames(spec) @ poses if spec.object.attached_to_hand else poses.copy()


def spec_from_dict(data: dict, source: str | None = None) -> SceneSpec:
    """Validated spec from plain data; `ConfigError` names `source` and the dotted key."""
    try:
        return from_dict(SceneSpec, data, source=source)
    except ConfigError as err:
        msg = str(err)
        if source and not msg.startswith(source):
            msg = f"{source}: {msg}"
        raise ConfigError(msg) from None


def spec_to_dict(spec: SceneSpec) -> dict:
    return to_dict(spec)


def load_spec(path: str | Path) -> SceneSpec:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: scene spec not found")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ConfigError(f"{path}: not valid JSON: {err}") from None
    return spec_from_dict(data, source=str(path))


def save_spec(spec: SceneSpec, path: str | Path) -> Path:
    """Write the spec as JSON (temp name, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(spec_to_dict(spec), indent=1))
    os.replace(tmp, path)
    return path
