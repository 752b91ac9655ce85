"""The annotation of a rendered sample, computed in numpy from the same FK that posed the rig.

Nothing here is read back from Blender: the joints are `handmodel.forward_kinematics` of the
spec's theta (the render job puts every rig joint exactly there), moved into each camera's frame
with the spec's extrinsics and projected with its intrinsics. What the image shows (visibility,
the share of the hand still in view) is read off the final pixels (`generator.compositing.labels`):
the render's own for a raw-layer sample, the composite's for a composited one. `sample_annotation`
is the one place a build's `Annotation` is made; `with_pixel_labels` relabels it for a composite.
"""

from __future__ import annotations

import numpy as np

import handmodel as hm
from generator.compositing.labels import hand_visible_share, joint_occlusion
from generator.dataset.annotation import VISIBLE, Annotation, toolkit_version
from generator.dataset.calibration import Intrinsics, Rig, project
from generator.dataset.layers import label_map
from generator.scene.spec import CameraSpec, SceneSpec, object_world_poses


def world_joints(spec: SceneSpec) -> np.ndarray:
    """FK joints of every frame, (T, 21, 3) metres, world frame."""
    h = spec.hand
    return hm.forward_kinematics(h.theta_array, h.lengths(), side=h.side, shape_scale=h.scale())


def camera_joints(spec: SceneSpec, camera: str) -> tuple[np.ndarray, np.ndarray]:
    """Joints in the camera frame (T, 21, 3) m and their pixels (T, 21, 2) for camera `camera`."""
    cam = spec_camera(spec, camera)
    pw = world_joints(spec)
    E = cam.extrinsics_array  # (T, 4, 4)
    pc = np.einsum("tij,tkj->tki", E[:, :3, :3], pw) + E[:, None, :3, 3]
    return pc, project(pc, camera_rig(spec, cam).depth)


def camera_theta(theta_world: np.ndarray, extrinsic: np.ndarray) -> np.ndarray:
    """A world-frame pose (26,) expressed in a camera frame (extrinsic: 4x4 world -> camera)."""
    out = np.array(theta_world, dtype=float)
    R = extrinsic[:3, :3] @ hm.rotation_matrix(out[3:6])
    out[:3] = extrinsic[:3, :3] @ out[:3] + extrinsic[:3, 3]
    out[3:6] = hm.rotation_log(R)
    return out


def camera_rig(spec: SceneSpec, cam: CameraSpec) -> Rig:
    """The SR300 rig of a render camera: the render's own depth intrinsics, the published colour
    camera and colour-from-depth extrinsic scaled to the same size."""
    w, h = spec.resolution()
    fx, fy, cx, cy = cam.intrinsics
    return Rig.sr300(w, h, depth=Intrinsics(fx, fy, cx, cy, w, h))


def spec_camera(spec: SceneSpec, name: str) -> CameraSpec:
    for cam in spec.cameras:
        if cam.name == name:
            return cam
    raise KeyError(f"camera {name!r} not in the spec (have: {', '.join(c.name for c in spec.cameras)})")


def render_pixels(layers: dict) -> dict:
    """What the render alone shows, in the form `with_pixel_labels` takes (a composite's output
    dict has the same keys): part and mask labels, z-depth."""
    return {"part": layers["part"], "mask": label_map(layers), "depth": layers["depth"]}


def with_pixel_labels(ann: Annotation, pixels: dict, render_hand: np.ndarray, **changes) -> Annotation:
    """`ann` with visibility and the visible share of the hand read off `pixels` (part (H, W), mask
    (H, W), depth or depth_true (H, W)); `render_hand` (H, W) bool: the render's hand pixels."""
    depth = pixels["depth_true"] if "depth_true" in pixels else pixels["depth"]
    codes = joint_occlusion(
        ann.joints_3d, ann.joints_2d, pixels["part"], pixels["mask"], depth, ann.intrinsics
    )
    return ann.replace(
        visible=codes == VISIBLE, occlusion=codes,
        hand_visible_share=hand_visible_share(pixels["part"], render_hand), **changes,
    )  # fmt: skip


def sample_annotation(
    spec: SceneSpec,
    t: int,
    camera: str,
    layers: dict,
    *,
    key: str,
    seed: int,
    sex: str,
    object_params: dict | None = None,
    grasp_type: str | None = None,
    grasp_phase: str | None = None,
    motion_frame: int | None = None,
) -> Annotation:
    """The annotation of frame index t seen by `camera`, with the labels of what the render alone
    shows (`layers`: the render layers). sex, object_params and the grasp come from the scene's
    plan and motion (they are not part of the spec)."""
    cam = spec_camera(spec, camera)
    rig = camera_rig(spec, cam)
    pc, px = camera_joints(spec, camera)
    h = spec.hand
    extrinsic = cam.extrinsics_array[t]
    object_pose = None
    if spec.object is not None:
        object_pose = extrinsic @ object_world_poses(spec)[t]
    ann = Annotation(
        key=key,
        joints_3d=pc[t],
        joints_2d=px[t],
        visible=np.zeros(21, bool),
        theta=camera_theta(h.theta_array[t], extrinsic),
        theta_world=h.theta_array[t],
        bone_lengths=h.lengths() if h.bone_lengths else hm.DEFAULT_BONE_LENGTHS,
        bone_lengths_effective=hm.effective_bone_lengths(h.lengths(), h.scale()),
        shape_scale=h.scale() if h.shape_scale else np.ones(3),
        side=h.side,
        sex=sex,
        skin_id=h.skin_id,
        object_id=spec.object.asset_id if spec.object is not None else None,
        object_params=object_params,
        object_pose=object_pose,
        grasp_type=grasp_type,
        grasp_phase=grasp_phase,
        camera=camera,
        intrinsics=rig.depth,
        color_intrinsics=rig.color,
        color_from_depth=rig.color_from_depth,
        extrinsics=extrinsic,
        scene=spec.name,
        scene_seed=spec.seed,
        frame=spec.frame_numbers()[t],
        motion_frame=motion_frame,
        seed=seed,
        version=toolkit_version(),
    )
    return with_pixel_labels(ann, render_pixels(layers), layers["mask_hand"] & (layers["depth"] > 0))
