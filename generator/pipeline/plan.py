"""Seeded scene sampling: a scene index -> its parameters (pure data) -> its scene spec.

Every scene draws from its own seed, `seeds.scene_seed(build_seed, index)`, which is recorded in
the plan, the spec and every sample's annotation; each stage draws from its own named stream of it
(`generator.dataset.seeds.Stream`), so changing how one stage draws does not shift the others.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from generator.dataset import seeds
from generator.dataset.calibration import SR300_DEPTH
from generator.pipeline.config import BuildConfig
from generator.scene.cameras import sample_rig


@dataclass
class ScenePlan:
    """The sampled parameters of one scene (JSON-able)."""

    index: int
    name: str
    seed: int
    sex: str
    side: str
    with_object: bool
    shape_scale: list[float]
    skin_id: str
    hdri_id: str
    hdri_rotation: float
    hdri_strength: float
    object_family: str | None
    object_params: dict | None
    object_texture_id: str | None
    motion_source: str = "procedural"
    """'procedural' or 'captured' (the group's `motion`; for a mix, `uses_captured_motion`)."""

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)


def scene_name(index: int) -> str:
    return f"s{index:06d}"


def plan_scene(config: BuildConfig, index: int, catalogue: dict[str, list[str]]) -> ScenePlan:
    """Sample scene `index`'s parameters.

    catalogue: asset ids by kind ("skin", "hdri", "texture") and "object_family" names, as the
    build resolved them (sorted, so the draw does not depend on listing order). The grasp type is
    chosen by the motion synthesis to suit the object (generator.motion.suitable_grasps).
    """
    from handmodel import shape_scale_for

    group = config.group_of(index)
    seed = seeds.scene_seed(config.seed, index, config.split)
    rng = seeds.stream(seed, seeds.Stream.SCENE)
    sampling = config.sampling
    side = str(rng.choice(sampling.sides))
    lo, hi = sampling.shape_scale
    beta = rng.uniform(lo, hi, 3)
    skins = [s for s in catalogue["skin"] if f"/{group.sex}-" in s] or catalogue["skin"]
    skin_id = str(rng.choice(skins))
    hdri_id = str(rng.choice(catalogue["hdri"]))
    hdri_rotation = float(rng.uniform(-np.pi, np.pi))
    hdri_strength = float(rng.uniform(*sampling.hdri_strength))
    family = params = texture = None
    if group.with_object:
        from generator.assets import objects

        families = sampling.object_families or catalogue["object_family"]
        family = str(rng.choice(families))
        params = {k: float(v) for k, v in objects.sample_params(family, rng).items()}
        texture = str(rng.choice(catalogue["texture"]))
    return ScenePlan(
        index=index,
        name=scene_name(index),
        seed=seed,
        sex=group.sex,
        side=side,
        with_object=group.with_object,
        shape_scale=[float(v) for v in shape_scale_for(group.sex, beta)],
        skin_id=skin_id,
        hdri_id=hdri_id,
        hdri_rotation=hdri_rotation,
        hdri_strength=hdri_strength,
        object_family=family,
        object_params=params,
        object_texture_id=texture,
        motion_source="captured" if uses_captured_motion(config, index) else "procedural",
    )


def uses_captured_motion(config: BuildConfig, index: int) -> bool:
    """Whether scene `index` moves by captured motion. A mix's captured scenes are spread evenly
    through its group, `share` of them (rounded per scene: scene j of the group is captured when
    floor((j + 1) s + u) > floor(j s + u)), from an offset u drawn once per group, so the count is
    exact to one scene and the scenes do not cluster at the group's start."""
    g, j = config.group_index(index)
    share = config.groups[g].motion.share
    if share in (0.0, 1.0):
        return share == 1.0
    first = index - j  # the group's first scene: its seed gives the group's offset
    group_seed = seeds.scene_seed(config.seed, first, config.split)
    # a child of the MOTION stream (tag 1): the first scene's own motion draws stay independent
    u = np.random.default_rng(np.random.SeedSequence([group_seed, int(seeds.Stream.MOTION), 1])).uniform()
    return bool(np.floor((j + 1) * share + u) > np.floor(j * share + u))


def camera_extrinsics(config: BuildConfig, plan: ScenePlan, root_world: np.ndarray) -> dict[str, np.ndarray]:
    """Per-frame world -> camera extrinsics `(F, 4, 4)` per camera, looking at the hand root path."""
    rng = seeds.stream(plan.seed, seeds.Stream.CAMERAS)
    return sample_rig(rng, len(root_world), plan.side, hand_points=root_world, names=tuple(config.cameras))


def render_intrinsics(config: BuildConfig) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) of the render camera: the SR300 depth camera at the render resolution."""
    width, height = config.render.resolution
    return SR300_DEPTH.scaled(width, height).params


def work_dir(build_dir: Path, plan: ScenePlan) -> Path:
    return Path(build_dir) / "work" / plan.name
