"""Annotation maths against known geometry: joints placed on known pixels, joints behind known
occluders, and the annotation's json round trip."""

import numpy as np
import pytest
from test_scene_spec import make_spec

import handmodel as hm
from generator.compositing import labels
from generator.dataset.annotation import OBJECT_OCCLUDED, OUTSIDE, SELF_OCCLUDED, VISIBLE, Annotation
from generator.dataset.calibration import SR300_DEPTH, Intrinsics, project
from generator.pipeline import annotate
from generator.scene import cameras as cams
from generator.scene.spec import CameraSpec, HandSpec, RenderSpec, SceneSpec


def _spec_with_root_at(target, cameras: dict[str, np.ndarray], frames: int = 1) -> SceneSpec:
    """A hand whose root joint (middle MCP) sits exactly at world point `target`."""
    theta = hm.rest_pose_theta((0.0, 0.0, 0.0), (0.4, -0.3, 0.2))
    theta[:3] -= hm.forward_kinematics(theta, side="left")[hm.ROOT]
    theta[:3] += target
    K = list(SR300_DEPTH.scaled(320, 240).params)
    return SceneSpec(
        hand=HandSpec(mesh_path="/x/left.glb", theta=np.tile(theta, (frames, 1)).tolist()),
        cameras=[CameraSpec(n, K, [E.tolist()] * frames) for n, E in cameras.items()],
        render=RenderSpec(resolution=[320, 240]),
        output="/tmp/out",
    )


def test_a_joint_on_the_optical_axis_lands_on_the_principal_point():
    target = np.array([-0.1, 0.45, -0.2])
    ahead = cams.look_at(target - [0, 0.5, 0], target)  # 0.5 m in front of the root
    beside = cams.look_at(target - [0.1, 0.5, 0], target - [0.1, 0, 0])  # the same, 10 cm to the left
    spec = _spec_with_root_at(target, {"ahead": ahead, "beside": beside})
    intr = SR300_DEPTH.scaled(320, 240)
    pc, px = annotate.camera_joints(spec, "ahead")
    np.testing.assert_allclose(pc[0, hm.ROOT], [0, 0, 0.5], atol=1e-12)
    np.testing.assert_allclose(px[0, hm.ROOT], [intr.cx, intr.cy], atol=1e-9)
    pc, px = annotate.camera_joints(spec, "beside")
    # the root is 10 cm to the camera's right at 0.5 m: fx * 0.2 pixels right of the centre
    np.testing.assert_allclose(px[0, hm.ROOT], [intr.cx + intr.fx * 0.2, intr.cy], atol=1e-9)
    # a rigid camera transform keeps the hand's own distances
    pw = annotate.world_joints(spec)[0]
    assert np.allclose(np.linalg.norm(pc[0] - pc[0, 0], axis=1), np.linalg.norm(pw - pw[0], axis=1))


def test_camera_theta_reproduces_the_camera_frame_joints():
    spec = make_spec(frames=2)
    cam = spec.cameras[1]
    pc, _ = annotate.camera_joints(spec, cam.name)
    theta_cam = annotate.camera_theta(spec.hand.theta_array[1], cam.extrinsics_array[1])
    np.testing.assert_allclose(hm.forward_kinematics(theta_cam, side="left"), pc[1], atol=1e-9)


def _depth_map(H=60, W=80, value=0.5):
    return np.full((H, W), value, np.float32)


def test_occlusion_codes():
    intr = Intrinsics(100.0, 100.0, 40.0, 30.0, 80, 60)
    pts = np.zeros((21, 3))
    pts[:, 2] = 0.5
    pts[:, 0] = np.linspace(-0.1, 0.1, 21)  # spread along x
    px = project(pts, intr)
    depth = _depth_map()
    mask_obj = np.zeros_like(depth, bool)
    codes = labels.occlusion(pts, px, depth, mask_obj)
    assert (codes == VISIBLE).all()  # on the surface
    depth[:, 40:] = 0.40  # something 10 cm in front of the right half
    mask_obj[:, 60:] = True  # the right quarter of it is the object
    codes = labels.occlusion(pts, px, depth, mask_obj)
    u = np.rint(px[:, 0]).astype(int)
    assert (codes[u < 39] == VISIBLE).all()
    assert (codes[(u > 41) & (u < 59)] == SELF_OCCLUDED).all()
    assert (codes[u > 61] == OBJECT_OCCLUDED).all()
    # the object hides a joint even when its surface is within the tolerance
    depth[:] = 0.495
    codes = labels.occlusion(pts, px, depth, mask_obj)
    assert (codes[u > 61] == OBJECT_OCCLUDED).all() and (codes[u < 59] == VISIBLE).all()
    # within the tolerance counts as visible (joints lie inside the finger)
    depth[:] = 0.485
    assert (labels.occlusion(pts, px, depth) == VISIBLE).all()
    depth[:] = 0.475
    assert (labels.occlusion(pts, px, depth) == SELF_OCCLUDED).all()
    assert (labels.occlusion(pts, px, depth, tolerance=0.03) == VISIBLE).all()
    # empty background (0) never hides; outside the image and behind the camera are flagged
    depth[:] = 0.0
    assert (labels.occlusion(pts, px, depth) == VISIBLE).all()
    far = pts.copy()
    far[:, 0] += 1.0
    assert (labels.occlusion(far, project(far, intr), depth) == OUTSIDE).all()
    behind = pts * [1, 1, -1]
    assert (labels.occlusion(behind, project(behind, intr), depth) == OUTSIDE).all()


def test_sample_annotation_round_trips_through_its_json():
    spec = make_spec(frames=2)
    layers = {"depth": np.zeros((240, 320), np.float32), "mask_object": np.zeros((240, 320), bool)}
    ann = annotate.sample_annotation(spec, 1, "chest", layers, key="s/chest/00000001", seed=3, sex="female")
    back = Annotation.from_json(ann.to_json())
    np.testing.assert_allclose(back.joints_3d, ann.joints_3d, atol=5e-7)
    assert back.camera == "chest" and back.side == "left" and back.sex == "female" and back.seed == 3
    assert back.intrinsics == SR300_DEPTH.scaled(320, 240)  # six decimals keep these numbers exactly
    pose = back.object_pose
    assert np.allclose(pose[3], [0, 0, 0, 1]) and np.isclose(np.linalg.det(pose[:3, :3]), 1.0)
    assert "augmentation" not in ann.to_dict() and "variant" not in ann.to_dict()  # a raw annotation


def test_annotation_refuses_malformed_fields():
    spec = make_spec(frames=1)
    layers = {"depth": np.zeros((240, 320), np.float32)}
    ann = annotate.sample_annotation(spec, 0, "chest", layers, key="s/chest/00000000", seed=3, sex="male")
    data = ann.to_dict()
    with pytest.raises(ValueError, match="joints_3d.*shape"):
        Annotation.from_dict({**data, "joints_3d": [[0.0, 0.0, 0.5]] * 20})
    with pytest.raises(ValueError, match="theta.*NaN"):
        Annotation.from_dict({**data, "theta": [float("nan")] * 26})
    with pytest.raises(ValueError, match="intrinsics"):
        Annotation.from_dict({**data, "intrinsics": {"fx": 1.0}})
    with pytest.raises(ValueError, match="field.*side.*missing"):
        Annotation.from_dict({k: v for k, v in data.items() if k != "side"})
