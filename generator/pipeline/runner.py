"""One shard task: its scenes -> motion -> scene spec -> Blender render job -> composites -> shard.

`build_shard(context, shard_index)` is what every executor runs. It is idempotent: a finished
shard (tar + sidecar) is returned as is; scene renders already complete in the work folder are
reused; the shard itself is written to a temporary name and renamed only when complete, so a
process killed at any moment leaves either the finished shard or nothing of it.

Work folder layout (inside the build folder): `work/{scene}/spec.json`, `object.obj`,
`render/{camera}/{frame:06d}.exr`; `logs/` holds the Blender job's output of every scene
(`render-{scene}.log`) and one log per shard task (`shard-NNNNNN.log`).
"""

from __future__ import annotations

import contextlib
import errno
import functools
import json
import os
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import handmodel
from generator.config import from_dict
from generator.dataset import seeds
from generator.pipeline import plan as planning
from generator.pipeline.config import BuildConfig
from generator.render.launcher import FAULT_ENV

SHARD_PREFIX = "shard"


def shard_name(index: int) -> str:
    return f"{SHARD_PREFIX}-{index:06d}"


@dataclass
class BuildContext:
    """Everything a shard task needs, picklable (sent to pool workers, Ray or Slurm jobs)."""

    config: dict
    out_dir: str
    catalogue: dict
    asset_paths: dict
    """asset id -> file path, for every asset the build may draw."""
    render_threads: int = 0
    motion_clips: list = field(default_factory=list)
    """Per group, the retargeted captured clips (paths of their cached NPZ files in the build's
    `motion/` folder, `generator.motion.captured`); empty lists for procedural groups."""
    render_timeout_s: float = 3600.0
    python: str = field(default_factory=lambda: sys.executable)

    @property
    def build_config(self) -> BuildConfig:
        return from_dict(BuildConfig, self.config)


_written_by_process = 0


def _fault(point: str, count: int) -> None:
    """Fault injection for the tests ($SYNTHHANDS_FAULT): `after-samples:N` kills the whole build
    (SIGKILL to its process group, like `kill -9`) once this process has encoded N samples (over
    all its shard tasks, so a kill can land after one shard is finished and inside the next);
    `disk-full:N` makes the shard writer fail with ENOSPC after N samples of a shard, as a full
    disk would."""
    spec = os.environ.get(FAULT_ENV, "")
    if spec and spec == f"{point}:{count}":
        os.killpg(os.getpgid(0), signal.SIGKILL)


# ---------------------------------------------------------------------------------------------
# one scene
# ---------------------------------------------------------------------------------------------
GRASP_LEAD_IN = 200
"""Extra motion frames made for object scenes: reaching and closing on an object takes one to two
seconds at physiological speeds, and the rendered frames should show the hand holding it."""


@functools.lru_cache(maxsize=64)
def _load_clip(path: str):
    from generator.motion.sequence import load_npz

    return load_npz(path)


def captured_scene_motion(config: BuildConfig, plan: planning.ScenePlan, object_mesh, clip_paths):
    """A captured scene's motion: one window of one of the group's clips (`clip_paths`), every
    `frame_step`-th frame rendered from its start."""
    from generator.motion import captured

    motion = captured.scene_motion(
        seeds.stream(plan.seed, seeds.Stream.MOTION),
        [_load_clip(str(p)) for p in clip_paths],
        side=plan.side,
        frames=config.frames_per_scene,
        step=config.frame_step,
        shape_scale=np.asarray(plan.shape_scale),
        object_mesh=object_mesh,
        object_family=plan.object_family,
        object_params=plan.object_params,
    )
    return motion, np.arange(config.frames_per_scene) * config.frame_step


def scene_motion(config: BuildConfig, plan: planning.ScenePlan, object_mesh, clip_paths=()):
    """The scene's motion (world frame) at 30 Hz and the motion frames that are rendered.

    Captured scenes (`plan.motion_source`) cut a window of a captured clip
    (`captured_scene_motion`). Free-hand scenes render every `frame_step`-th frame from the start.
    Object scenes make `GRASP_LEAD_IN` more frames and start rendering where the fingers close on
    the object, so the rendered frames show closing, holding, manipulating and (for long scenes)
    releasing.
    """
    from generator.motion.synthesis import sample_motion

    if plan.motion_source == "captured":
        return captured_scene_motion(config, plan, object_mesh, clip_paths)
    span = config.frames_per_scene * config.frame_step
    motion = sample_motion(
        seeds.stream_seed(plan.seed, seeds.Stream.MOTION),
        span + (GRASP_LEAD_IN if object_mesh is not None else 0),
        side=plan.side,
        object_mesh=object_mesh,
        object_family=plan.object_family,
        object_params=plan.object_params,
        shape_scale=np.asarray(plan.shape_scale),
    )
    start = 0
    if object_mesh is not None:
        grasping = np.flatnonzero(np.isin(motion.grasp, ("close", "hold", "manipulate")))
        start = int(grasping[0]) if len(grasping) else 0
        start = min(start, motion.n_frames - span)
    return motion, start + np.arange(config.frames_per_scene) * config.frame_step


def make_scene_spec(ctx: BuildContext, config: BuildConfig, plan: planning.ScenePlan, work: Path):
    """Sample the scene's motion and cameras; returns (spec, motion, rendered motion frames)."""
    from generator.assets import objects
    from generator.scene import arm
    from generator.scene.spec import (
        CameraSpec,
        HandSpec,
        LightingSpec,
        ObjectSpec,
        RenderSpec,
        SceneSpec,
        theta_frames,
    )

    work.mkdir(parents=True, exist_ok=True)
    mesh = None
    if plan.object_family:
        mesh = objects.make_object(
            plan.object_family, plan.object_params, seed=seeds.object_mesh_seed(plan.seed)
        )
        objects.write_obj(mesh, work / "object.obj")
    clips = ctx.motion_clips[config.group_index(plan.index)[0]] if ctx.motion_clips else ()
    motion, frames = scene_motion(config, plan, mesh, clips)
    theta = motion.theta[frames]
    joints = handmodel.forward_kinematics(
        theta, motion.bone_lengths, side=plan.side, shape_scale=motion.shape_scale
    )
    extrinsics = planning.camera_extrinsics(config, plan, joints[:, handmodel.ROOT])
    intr = planning.render_intrinsics(config)
    cams = [
        CameraSpec(name=name, intrinsics=list(intr), extrinsics=extrinsics[name].tolist())
        for name in config.cameras
    ]
    # the forearm along the motion's own forearm axis (about which it turned the hand)
    elbows = arm.elbow_positions(
        theta_frames(theta), arm.FOREARM_LENGTH, motion.metadata.get("elbow"), arm.shoulder(plan.side)
    )
    hand = HandSpec(
        mesh_path=ctx.asset_paths[f"hand/webxr-generic-{plan.side}"],
        theta=theta.tolist(),
        elbows=elbows.tolist(),
        asset_id=f"hand/webxr-generic-{plan.side}",
        side=plan.side,
        bone_lengths=[float(v) for v in motion.bone_lengths],
        shape_scale=[float(v) for v in motion.shape_scale],
        skin_id=plan.skin_id,
        skin_texture=ctx.asset_paths[plan.skin_id],
    )
    obj = None
    if mesh is not None:
        obj = ObjectSpec(
            mesh_path=str(work / "object.obj"),
            poses=motion.object_pose[frames].tolist(),
            asset_id=f"object/{plan.object_family}",
            texture_path=ctx.asset_paths[plan.object_texture_id]
            if config.sampling.object_texture_for_render
            else "",
            attached_to_hand=False,  # motion.object_pose is object -> world
        )
    r = config.render
    spec = SceneSpec(
        hand=hand,
        cameras=cams,
        output=str(work / "render"),
        name=plan.name,
        seed=plan.seed,
        object=obj,
        lighting=LightingSpec(
            hdri_path=ctx.asset_paths[plan.hdri_id],
            hdri_id=plan.hdri_id,
            rotation=plan.hdri_rotation,
            strength=plan.hdri_strength,
        ),
        render=RenderSpec(
            resolution=list(r.resolution),
            preset=r.preset,
            samples=r.samples,
            device=r.device,
            threads=r.threads or ctx.render_threads,
            color_camera=r.color_camera,
            depth_view=r.resolved_depth_view(),
            arm_subsurface=r.arm_subsurface,
            raw_preview=False,  # a build composites from the EXRs; the previews would be deleted unread
        ),
    )
    return spec, motion, frames


def _frame_files(spec, work: Path) -> list[Path]:
    from generator.scene.spec import view_stem

    views = (False, True) if spec.render.color_camera else (False,)
    return [
        work / "render" / c.name / f"{view_stem(f, color)}.exr"
        for f in spec.frame_numbers()
        for c in spec.cameras
        for color in views
    ]


def render_scene(ctx: BuildContext, spec, work: Path) -> None:
    """Run the Blender job for `spec` unless every frame is already on disk (resume)."""
    from generator.render.launcher import run_render_job
    from generator.scene.spec import save_spec

    if all(p.exists() for p in _frame_files(spec, work)):
        return
    spec_path = work / "spec.json"
    save_spec(spec, spec_path)
    log = Path(ctx.out_dir) / "logs" / f"render-{spec.name}.log"  # kept after work/ is cleaned
    run_render_job(spec_path, what=f"render job for {spec.name}", log=log, timeout=ctx.render_timeout_s)
    missing = [str(p) for p in _frame_files(spec, work) if not p.exists()]
    if missing:
        raise RuntimeError(
            f"render job for {spec.name} finished without {len(missing)} frames, e.g. {missing[0]}"
        )


def scene_samples(ctx: BuildContext, config: BuildConfig, plan: planning.ScenePlan, bank, timing: dict):
    """Render (or reuse) one scene; yields (encoded sample, encoded raw sample or None).

    timing gets "render_s": the seconds spent in the Blender job (0 when reused)."""
    from generator.compositing.compositor import composite
    from generator.dataset.codec import encode_raw_sample, encode_sample, make_key
    from generator.dataset.layers import validate_layers
    from generator.pipeline.annotate import camera_rig, sample_annotation, with_pixel_labels
    from generator.render.exr import read_layers
    from generator.scene.spec import view_stem

    work = planning.work_dir(Path(ctx.out_dir), plan)
    spec, motion, motion_frames = make_scene_spec(ctx, config, plan, work)
    if "captured" in motion.metadata:  # which clip, window and mirroring: into the shard's log
        timing["captured"] = motion.metadata["captured"]
    start = time.perf_counter()
    render_scene(ctx, spec, work)
    timing["render_s"] = time.perf_counter() - start
    for t, frame in enumerate(spec.frame_numbers()):
        motion_frame = int(motion_frames[t])
        for ci, cam in enumerate(spec.cameras):
            # validated once: the K composites reuse the checked arrays and their per-render caches
            layers = validate_layers(read_layers(work / "render" / cam.name / f"{view_stem(frame)}.exr"))
            color_layers = None
            if spec.render.color_camera:
                color_layers = validate_layers(
                    read_layers(work / "render" / cam.name / f"{view_stem(frame, color=True)}.exr")
                )
            rig = camera_rig(spec, cam)
            base = sample_annotation(
                spec, t, cam.name, layers, key=make_key(plan.name, cam.name, frame), seed=plan.seed,
                sex=plan.sex, object_params=plan.object_params, grasp_type=motion.grasp_type,
                grasp_phase=str(motion.grasp[motion_frame]), motion_frame=motion_frame,
            )  # fmt: skip
            raw = encode_raw_sample(base.key, layers, base, color_layers) if config.raw_layers else None
            render_hand = layers["mask_hand"] & (layers["depth"] > 0)
            for k in range(config.composites_per_render):
                seed = seeds.sample_seed(plan.seed, frame, ci, k)
                look = seeds.sequence_seed(plan.seed, ci, k) if config.sequence_augmentation else None
                out = composite(layers, seed=seed, bank=bank, config=config.composite, rig=rig,
                                color_layers=color_layers, appearance_seed=look)  # fmt: skip
                key = make_key(f"{plan.name}-a{k}", cam.name, frame)
                # the labels are facts about the final pixels: read them off the composite
                annotation = with_pixel_labels(
                    base, out, render_hand, key=key, seed=seed, augmentation=named_draws(out["params"], ctx),
                    variant=k,
                )  # fmt: skip
                images = {n: out[n] for n in ("color", "color_on_depth", "depth", "mask")}
                yield encode_sample(key, images, annotation), (raw if k == 0 else None)


# ---------------------------------------------------------------------------------------------
# one shard
# ---------------------------------------------------------------------------------------------
def named_draws(params: dict, ctx: BuildContext) -> dict:
    """The compositor's draws with the asset id beside each bank index (`id`), so an annotation
    names the background, texture and skin it shows (the bank is `make_bank`'s, in catalogue order)."""
    out = dict(params)
    for stage, kind in (("background", "background"), ("object_texture", "texture"), ("skin", "skin")):
        if out.get(stage) is not None:  # the index is under the kind's own name
            out[stage] = {**out[stage], "id": ctx.catalogue[kind][out[stage][kind]]}
    return out


def make_bank(ctx: BuildContext):
    from generator.compositing.bank import AugmentationBank

    cat = ctx.catalogue
    return AugmentationBank(
        textures=[ctx.asset_paths[i] for i in cat["texture"]],
        skins=[ctx.asset_paths[i] for i in cat["skin"]],
        backgrounds=[ctx.asset_paths[i] for i in cat["background"]],
    )


def build_shard(ctx: BuildContext, shard_index: int) -> dict:
    """Build shard `shard_index` (and its raw-layer shard); returns its sidecar."""
    from generator.dataset.shards import RAW_DIR, SHARDS_DIR, ShardWriter, completed_shards

    config = ctx.build_config
    out = Path(ctx.out_dir)
    name = shard_name(shard_index)
    done = completed_shards(out / SHARDS_DIR)
    if name in done and (not config.raw_layers or name in completed_shards(out / RAW_DIR)):
        return done[name]
    log_path = out / "logs" / f"{name}.log"
    log_path.parent.mkdir(parents=True, exist_ok=True)
    bank = make_bank(ctx)
    start = time.time()
    count = 0
    # samples stream into the shard as they are made (a 640x480 shard of two 40-frame scenes is
    # hundreds of MB); the writers keep them under temporary names until the shard is complete
    with open(log_path, "a") as log, contextlib.ExitStack() as stack:
        log.write(f"{time.strftime('%F %T')} shard {name}: scenes {list(config.shard_scenes(shard_index))}\n")
        writer = stack.enter_context(ShardWriter(out / SHARDS_DIR, name))
        raw_writer = stack.enter_context(ShardWriter(out / RAW_DIR, name)) if config.raw_layers else None
        for scene_index in config.shard_scenes(shard_index):
            plan = planning.plan_scene(config, scene_index, ctx.catalogue)
            log.write(f"  {plan.name} {plan.to_json()}\n")
            log.flush()
            timing = {"scene": plan.name, "render_s": 0.0}
            scene_start = time.perf_counter()
            for sample, raw in scene_samples(ctx, config, plan, bank, timing):
                if os.environ.get(FAULT_ENV) == f"disk-full:{count}":
                    raise OSError(errno.ENOSPC, "No space left on device (injected)", str(writer.tmp_path))
                writer.write(sample)
                if raw is not None:
                    raw_writer.write(raw)
                count += 1
                global _written_by_process
                _written_by_process += 1
                _fault("after-samples", _written_by_process)
            timing["total_s"] = time.perf_counter() - scene_start
            log.write(f"  timing {json.dumps(timing)}\n")
        stack.close()  # finish (rename) both shards before the renders are removed
        if not config.keep_renders:
            for scene_index in config.shard_scenes(shard_index):
                shutil.rmtree(out / "work" / planning.scene_name(scene_index), ignore_errors=True)
        log.write(f"{time.strftime('%F %T')} shard {name}: {count} samples in {time.time() - start:.1f} s\n")
    return completed_shards(out / SHARDS_DIR)[name]
