"""Annotation maths against known geometry: joints placed on known pixels, joints behind known
occluders, and the annotation's json round trip."""

import numpy as np
import pytest
from test_scene_spec import make_spec

import handmodel as hm
from generator.compositing import labels
from generator.dataset.annotation import (
    BACKGROUND_OCCLUDED,
    OBJECT_OCCLUDED,
    OUTSIDE,
    SELF_OCCLUDED,
    VISIBLE,
    Annotation,
)
from generator.dataset.calibration import SR300_DEPTH, project
from generator.dataset.layers import HAND_PARTS, JOINT_PARTS, MASK_HAND, MASK_OBJECT, PART_ARM, PART_NONE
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


def _scene(intr, z=0.5):
    """Joint M1 (middle PIP) on the optical axis at depth z, the others far outside the image."""
    pts = np.tile([5.0, 5.0, z], (21, 1))
    pts[10] = [0.0, 0.0, z]
    H, W = intr.height, intr.width
    return pts, project(pts, intr), np.zeros((H, W), np.uint8), np.zeros((H, W), np.uint8), np.zeros((H, W))


def test_a_joint_is_seen_where_its_own_skin_is():
    intr = SR300_DEPTH.scaled(320, 240)
    pts, px, part, mask, depth = _scene(intr)
    u, v = np.rint(px[10]).astype(int)
    own = sorted(JOINT_PARTS[10])  # the middle finger's proximal and intermediate segments
    other = HAND_PARTS.index("ring-finger-phalanx-proximal") + 1

    def code(p, m, d):
        return int(labels.joint_occlusion(pts, px, p, m, d, intr)[10])

    patch = (slice(v - 3, v + 4), slice(u - 3, u + 4))
    part[patch], mask[patch], depth[patch] = own[0], MASK_HAND, 0.49  # its skin, 1 cm in front
    assert code(part, mask, depth) == VISIBLE
    part[patch] = other  # another finger right in front of it
    assert code(part, mask, depth) == SELF_OCCLUDED
    part[patch], mask[patch] = PART_NONE, MASK_OBJECT
    assert code(part, mask, depth) == OBJECT_OCCLUDED
    part[patch], mask[patch] = PART_NONE, 0  # a background surface composited in front
    assert code(part, mask, depth) == BACKGROUND_OCCLUDED
    part[patch], mask[patch], depth[patch] = own[1], MASK_HAND, 0.44  # own skin, but 6 cm in front
    assert code(part, mask, depth) == SELF_OCCLUDED
    # a tip on its silhouette: nothing in front of it (the background behind), its own skin 3 mm
    # beside it counts; 10 mm beside it does not; another finger at its pixel hides it whatever
    # lies beside it
    part[:], mask[:], depth[:] = PART_NONE, 0, 0.9
    dx = int(round(0.003 * intr.fx / 0.5))
    part[v, u + dx], depth[v, u + dx] = own[0], 0.49
    assert code(part, mask, depth) == VISIBLE
    part[v, u], depth[v, u] = other, 0.45
    assert code(part, mask, depth) == SELF_OCCLUDED
    part[v, u], depth[v, u] = PART_NONE, 0.9
    part[v, u + dx] = PART_NONE
    part[v, u + int(round(0.010 * intr.fx / 0.5))] = own[0]
    assert code(part, mask, depth) == BACKGROUND_OCCLUDED
    # the window is metric: at 640x480 the same 3 mm is twice the pixels
    big = SR300_DEPTH.scaled(640, 480)
    p2, x2, part2, mask2, depth2 = _scene(big)
    u2, v2 = np.rint(x2[10]).astype(int)
    depth2[:] = 0.9
    part2[v2, u2 + int(round(0.003 * big.fx / 0.5))] = own[0]
    depth2[v2, u2 + int(round(0.003 * big.fx / 0.5))] = 0.49
    assert int(labels.joint_occlusion(p2, x2, part2, mask2, depth2, big)[10]) == VISIBLE
    # joints outside the image or behind the camera
    codes = labels.joint_occlusion(pts * [1, 1, -1], px, part, mask, depth, intr)
    assert (codes == OUTSIDE).all()


def test_the_wrist_counts_the_arm_and_the_palm_as_its_skin():
    assert PART_ARM in JOINT_PARTS[0] and HAND_PARTS.index("wrist") + 1 in JOINT_PARTS[0]
    tip_parts = {HAND_PARTS[k - 1] for k in JOINT_PARTS[8]}
    assert tip_parts == {"index-finger-phalanx-distal", "index-finger-tip"}


def test_hand_visible_share_counts_what_the_composite_still_shows():
    hand = np.zeros((10, 10), bool)
    hand[2:8, 2:8] = True
    part = np.where(hand, 7, 0).astype(np.uint8)
    assert labels.hand_visible_share(part, hand) == 1.0
    part[2:5, 2:8] = 0  # the top half hidden by the background
    assert labels.hand_visible_share(part, hand) == 0.5
    part[5:8, 2:8] = PART_ARM  # the arm does not count as the hand
    assert labels.hand_visible_share(part, hand) == 0.0


def _empty_layers(h=240, w=320):
    m = np.zeros((h, w), bool)
    return {"depth": np.zeros((h, w), np.float32), "part": np.zeros((h, w), np.uint8), "mask_hand": m,
            "mask_forearm": m, "mask_object": m}  # fmt: skip


def test_sample_annotation_round_trips_through_its_json():
    spec = make_spec(frames=2)
    layers = _empty_layers()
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
    layers = _empty_layers()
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


def test_replace_checks_what_it_changes_and_keeps_the_rest():
    """`Annotation.replace` (how a build relabels each composite) gives what `dataclasses.replace`
    gives, and refuses a malformed or unknown field, naming it."""
    import dataclasses

    spec = make_spec(frames=1)
    key = "s/chest/00000000"
    ann = annotate.sample_annotation(spec, 0, "chest", _empty_layers(), key=key, seed=3, sex="male")
    codes = np.full(21, SELF_OCCLUDED, np.int64)
    visible = [True] * 10 + [False] * 11
    changes = dict(visible=visible, occlusion=codes, hand_visible_share=0.5, seed=9)
    got, want = ann.replace(**changes), dataclasses.replace(ann, **changes)
    assert got.to_json() == want.to_json() and got.visible.dtype == bool and got.seed == 9
    assert ann.seed == 3 and got.joints_3d is ann.joints_3d  # a copy; what did not change is shared
    with pytest.raises(ValueError, match="s/chest/00000000.json.*occlusion.*shape"):
        ann.replace(occlusion=codes[:20])
    with pytest.raises(ValueError, match="joints_3d.*NaN"):
        ann.replace(joints_3d=np.full((21, 3), np.nan))
    with pytest.raises(TypeError, match="no field.*occluded"):
        ann.replace(occluded=codes)
