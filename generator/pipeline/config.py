"""The data set build config: what `synthhands build CONFIG` and `make dataset` make.

A build is a list of scenes. Each scene is one hand (sex, side, shape, skin) moving for a while,
with or without an object, seen by the egocentric cameras, rendered once and composited
`composites_per_render` times. Scenes come in groups (for example female hands with objects);
every scene's parameters are drawn from its own seed, derived from the build seed and the scene's
index, so any scene or shard can be rebuilt alone with the same bytes (DESIGN.md 5).

Shards hold whole scenes (`scenes_per_shard`), so each shard is an independent task for an
executor and a killed build resumes shard by shard.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from generator.compositing.compositor import CompositeConfig
from generator.config import ConfigError
from generator.scene.cameras import CAMERA_NAMES
from generator.scene.spec import ARM_SUBSURFACE, DEPTH_VIEWS, check_depth_view

MOTION_SOURCES = ("procedural", "captured", "mix")


@dataclass
class MotionSource:
    """Where a group's hand motion comes from (docs/motion.md, "Captured motion in builds")."""

    source: str = field(default="procedural", metadata=dict(choices=MOTION_SOURCES))
    """`procedural` (generator.motion.synthesis), `captured` (every scene cuts a window of one of
    the `captured` clips) or `mix` (a `captured_share` of the scenes captured, the rest procedural)."""
    captured: list[str] = field(default_factory=list)
    """Captured inputs, each one `synthhands motion retarget` reads: a SynthHands folder of
    `*_joint_pos.txt`, a `.csv`, `.npz` or `.bvh` file, or `iwer` (the three iwer poses of the
    asset store as one clip; a folder with relaxed/pinch/point.js works too). Relative paths are
    relative to the current folder, as `--out` is."""
    captured_share: float | None = field(default=None, metadata=dict(min=0.0, max=1.0))
    """`mix` only: the share of the group's scenes with captured motion (spread evenly through the
    group, rounded per scene)."""
    units: str = field(default="auto", metadata=dict(choices=("auto", "m", "cm", "mm")))
    """Units of the captured joints; `auto` detects them from the palm's size."""
    fps: float = field(default=30.0, metadata=dict(min=1.0, max=10_000.0))
    """Frame rate of captures that do not carry one (BVH files carry theirs); clips are resampled
    to the build's 30 Hz motion, of which `frame_step` counts frames."""
    side: str = field(default="left", metadata=dict(choices=("left", "right")))
    """The hand side of the captures (SynthHands captures are left hands); a scene that renders
    the other side mirrors its clip."""

    def __post_init__(self):
        # plain ValueError: from_dict prefixes it with the group's dotted key (groups[1].motion)
        if self.source == "procedural" and self.captured:
            raise ValueError("captured: given, but source is 'procedural' (use 'captured' or 'mix')")
        if self.source != "procedural" and not self.captured:
            raise ValueError(f"captured: source {self.source!r} needs at least one captured input")
        if self.source == "mix" and self.captured_share is None:
            raise ValueError("captured_share: source 'mix' needs the share of captured scenes (0..1)")
        if self.source != "mix" and self.captured_share is not None:
            raise ValueError(f"captured_share: only for source 'mix', not {self.source!r}")
        if len(set(self.captured)) != len(self.captured):
            raise ValueError(f"captured: listed twice in {self.captured}")

    @property
    def share(self) -> float:
        """The share of captured scenes: 0, 1 or the mix's."""
        return {"procedural": 0.0, "captured": 1.0}.get(self.source, self.captured_share or 0.0)


@dataclass
class SceneGroup:
    """A group of scenes that share a hand sex, the presence of an object and a motion source."""

    sex: str = field(default="female", metadata=dict(choices=("female", "male")))
    with_object: bool = False
    """Whether the hand holds (grasps and manipulates) an object."""
    scenes: int = field(default=1, metadata=dict(min=0, max=10_000_000))
    """Number of scenes in this group."""
    motion: MotionSource = field(default_factory=MotionSource)
    """The group's motion: procedural (the default), captured or a mix."""


@dataclass
class RenderSettings:
    """How every scene is rendered (see generator/scene_spec.py for the presets)."""

    resolution: list[int] = field(default_factory=lambda: [320, 240])
    """Render size [width, height] in pixels (the SR300 depth camera, scaled)."""
    preset: str = field(default="draft", metadata=dict(choices=("draft", "standard", "high")))
    samples: int = field(default=0, metadata=dict(min=0, max=65536))
    """Cycles samples per pixel; 0 = the preset's."""
    device: str = field(default="auto", metadata=dict(choices=("auto", "cpu", "gpu")))
    threads: int = field(default=0, metadata=dict(min=0, max=1024))
    """Cycles render threads per job; 0 = the cores divided among the local workers."""
    color_camera: bool = True
    """Render the SR300 colour camera too (twice the render time) and composite `color.png` from
    it; false warps the colour view from the depth view, which misses what only the colour
    camera sees (an arm within 25 cm at the image's edge): docs/compositor.md."""
    depth_view: str = field(default="auto", metadata=dict(choices=("auto", *DEPTH_VIEWS)))
    """How the depth camera's view is rendered (`generator.scene.spec.RenderSpec.depth_view`):
    "geometry" (one sample, no denoising: about 8 % of a shaded render) needs `color_camera`,
    whose render then makes every colour; "auto" is "geometry" with the colour camera, else
    "shaded"."""

    arm_subsurface: str = field(default="random_walk", metadata=dict(choices=ARM_SUBSURFACE))
    """The arm's subsurface scattering (`generator.scene.spec.RenderSpec.arm_subsurface`):
    "burley": about 0.88-0.94x the CPU-s per sample end to end, with the arm's look changed
    (docs/render.md, docs/dataset.md)."""

    def __post_init__(self):
        if len(self.resolution) != 2 or not all(16 <= v <= 4096 for v in self.resolution):
            raise ConfigError(
                f"render.resolution: expected [width, height] in 16..4096, got {self.resolution}"
            )
        check_depth_view(self.depth_view, self.color_camera)

    def resolved_depth_view(self) -> str:
        if self.depth_view == "auto":
            return "geometry" if self.color_camera else "shaded"
        return self.depth_view


@dataclass
class SceneSampling:
    """Ranges the per-scene parameters are drawn from (the paper's appendix table)."""

    sides: list[str] = field(default_factory=lambda: ["left"])
    """Hand sides to draw from; SynthHands has left hands only."""
    shape_scale: list[float] = field(default_factory=lambda: [0.8, 1.2])
    """Per-axis shape scale range (the paper's beta)."""
    object_families: list[str] = field(default_factory=list)
    """Object families to draw from; empty = all of generator.assets.objects."""
    hdri_strength: list[float] = field(default_factory=lambda: [0.6, 1.6])
    """Range of the HDRI's strength."""
    object_texture_for_render: bool = True
    """Render objects with a sampled texture (else their plain albedo, to be re-textured later)."""

    def __post_init__(self):
        for side in self.sides:
            if side not in ("left", "right"):
                raise ConfigError(f"sampling.sides: {side!r} is not 'left' or 'right'")
        if not self.sides:
            raise ConfigError("sampling.sides: needs at least one side")
        for name in ("shape_scale", "hdri_strength"):
            lo_hi = getattr(self, name)
            if len(lo_hi) != 2 or not 0 < lo_hi[0] <= lo_hi[1]:
                raise ConfigError(f"sampling.{name}: expected [low, high] with 0 < low <= high, got {lo_hi}")


@dataclass
class BuildConfig:
    """A data set build."""

    name: str = "dataset"
    seed: int = field(default=0, metadata=dict(min=0, max=2**63 - 1))
    """The build seed; every scene's seed derives from it and the scene index."""
    split: str = field(default="all", metadata=dict(choices=("all", "train", "test")))
    """Which part of the world the build draws from (`generator.dataset.splits`): `train` and
    `test` use disjoint backgrounds and object textures, and scene seeds from disjoint streams, so a
    test set never shares a background, texture, object instance or motion with a training set
    (whatever their build seeds); `all` draws from everything (the default)."""
    groups: list[SceneGroup] = field(default_factory=lambda: [SceneGroup()])
    """The scene groups, in order (scene indices run through the groups)."""
    frames_per_scene: int = field(default=4, metadata=dict(min=1, max=100_000))
    """Rendered frames per scene."""
    frame_step: int = field(default=5, metadata=dict(min=1, max=1000))
    """Motion frames (30 Hz) between rendered frames; SynthHands sampled every 5th frame."""
    cameras: list[str] = field(default_factory=lambda: list(CAMERA_NAMES))
    """Egocentric cameras to render (generator.scene.cameras.CAMERA_NAMES)."""
    render: RenderSettings = field(default_factory=RenderSettings)
    sampling: SceneSampling = field(default_factory=SceneSampling)
    composite: CompositeConfig = field(default_factory=CompositeConfig)
    """Texture, skin, background and SR300 sensor augmentation (generator/compositor.py)."""
    sequence_augmentation: bool = False
    """One augmentation draw (object texture, skin, background, colour camera) per camera and
    composite variant for all frames of a scene, as in a recorded video (the sensor noise stays
    per frame); false draws anew every frame (training sets: more variety)."""
    composites_per_render: int = field(default=1, metadata=dict(min=1, max=1000))
    """Training samples made from every rendered (frame, camera): different textures, skin tones,
    backgrounds and sensor noise ("render once, composite many")."""
    scenes_per_shard: int = field(default=1, metadata=dict(min=1, max=100_000))
    """Scenes per shard: a shard is one independent task of the executor."""
    raw_layers: bool = False
    """Also write raw-layer shards (render layers + annotations) for compositing while training."""
    keep_renders: bool = False
    """Keep every scene's EXR layers in the build's work folder after its shard is written."""
    backgrounds: str = "default"
    """Size of the procedural RGB-D background bank drawn from: "default" (20), "full" (10,000)
    or a count; user capture folders listed in the asset manifest are always included."""
    retries: int = field(default=2, metadata=dict(min=0, max=100))
    """How often a failed shard task is retried before the build reports it."""

    def __post_init__(self):
        unknown = [c for c in self.cameras if c not in CAMERA_NAMES]
        if unknown or not self.cameras:
            raise ConfigError(f"cameras: unknown {unknown} (known: {', '.join(CAMERA_NAMES)})")
        if len(set(self.cameras)) != len(self.cameras):
            raise ConfigError(f"cameras: listed twice in {self.cameras}")
        if self.total_scenes == 0:
            raise ConfigError("groups: the build has no scenes")
        if self.backgrounds not in ("default", "full") and not (
            self.backgrounds.isdigit() and int(self.backgrounds) > 0
        ):
            raise ConfigError(
                f"backgrounds: expected 'default', 'full' or a positive count, got {self.backgrounds!r}"
            )

    @property
    def captured_window(self) -> int:
        """30 Hz motion frames one scene spans: a captured clip must be at least this long."""
        return (self.frames_per_scene - 1) * self.frame_step + 1

    def group_index(self, scene_index: int) -> tuple[int, int]:
        """(group number, index of the scene within its group)."""
        start = 0
        for g, group in enumerate(self.groups):
            if scene_index < start + group.scenes:
                return g, scene_index - start
            start += group.scenes
        raise IndexError(f"scene {scene_index} is beyond the build's {self.total_scenes} scenes")

    @property
    def total_scenes(self) -> int:
        return sum(g.scenes for g in self.groups)

    @property
    def num_shards(self) -> int:
        return -(-self.total_scenes // self.scenes_per_shard)

    @property
    def samples_per_scene(self) -> int:
        return self.frames_per_scene * len(self.cameras) * self.composites_per_render

    def group_of(self, scene_index: int) -> SceneGroup:
        """The group that scene `scene_index` belongs to."""
        return self.groups[self.group_index(scene_index)[0]]

    def shard_scenes(self, shard_index: int) -> range:
        """Scene indices of shard `shard_index`."""
        if not 0 <= shard_index < self.num_shards:
            raise IndexError(f"shard {shard_index} outside 0..{self.num_shards - 1}")
        start = shard_index * self.scenes_per_shard
        return range(start, min(start + self.scenes_per_shard, self.total_scenes))
