"""Camera rig maths: look-at extrinsics, the five mounts and what they see."""

import numpy as np
import pytest

import handmodel as hm
from generator.dataset.calibration import SR300_DEPTH, project
from generator.scene import cameras as cams


def test_look_at_is_a_rigid_opencv_camera():
    pos, target = np.array([0.1, -0.2, 0.3]), np.array([-0.1, 0.4, -0.2])
    E = cams.look_at(pos, target, roll=0.0)
    R = E[:3, :3]
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(cams.to_camera(pos, E), 0.0)
    t_cam = cams.to_camera(target, E)
    assert np.allclose(t_cam[:2], 0.0) and t_cam[2] > 0  # target on the optical axis, in front
    up = cams.to_camera(pos + [0, 0, 0.1], E) - cams.to_camera(pos, E)
    assert up[1] < 0  # world up is image up: OpenCV y points down
    right = cams.to_camera(pos + [0.1, 0, 0], E)
    assert right[0] > 0  # body's right is image right for a camera looking forward
    E_roll = cams.look_at(pos, target, roll=0.3)
    assert np.allclose(cams.to_camera(target, E_roll)[:2], 0.0)  # roll keeps the axis


@pytest.mark.parametrize("side", ["left", "right"])
def test_rig_sees_the_hand_from_all_five_mounts(side):
    rng = np.random.default_rng(3)
    theta = np.tile(hm.rest_pose_theta((-0.12 if side == "left" else 0.12, 0.4, -0.2)), (4, 1))
    joints = hm.forward_kinematics(theta, side=side)
    rig = cams.sample_rig(rng, 4, side, hand_points=joints[:, hm.ROOT])
    assert tuple(rig) == cams.CAMERA_NAMES
    intr = SR300_DEPTH.scaled(320, 240)
    for name, E in rig.items():
        assert E.shape == (4, 4, 4)
        for t in range(4):
            pc = cams.to_camera(joints[t], E[t])
            assert (pc[:, 2] > 0.15).all() and (pc[:, 2] < 1.0).all(), name  # within SR300 range
            uv = project(pc, intr)
            assert (uv >= 0).all() and (uv[:, 0] < 320).all() and (uv[:, 1] < 240).all(), name
    # head cameras sway, torso cameras do not
    assert not np.allclose(rig["head_centre"][0], rig["head_centre"][3])
    assert np.allclose(rig["chest"][0], rig["chest"][3])


def test_mounts_mirror_with_the_side():
    left, right = cams.mounts("left"), cams.mounts("right")
    for name in cams.CAMERA_NAMES:
        assert np.allclose(left[name] * [-1, 1, 1], right[name])
    assert left["shoulder_same"][0] < 0 < right["shoulder_same"][0]  # the hand's own shoulder
    with pytest.raises(ValueError, match="side"):
        cams.mounts("middle")
    with pytest.raises(ValueError, match="unknown camera"):
        cams.sample_rig(np.random.default_rng(0), 1, names=("ceiling",))
