"""The shared hand model: joint table, forward kinematics (numpy and torch), limits, fitting."""

import numpy as np
import pytest
import torch

import handmodel as hm
from handmodel.fitting import limit_energy

PARENTS = np.array(hm.PARENTS)


def random_poses(n, seed=0, margin=0.0):
    rng = np.random.default_rng(seed)
    theta = np.zeros((n, 26))
    theta[:, :3] = rng.normal([0.0, 0.0, 0.5], 0.05, (n, 3))
    theta[:, 3:6] = rng.normal(0.0, 1.0, (n, 3))
    theta[:, 6:] = hm.sample_in_limits(rng, n, margin)
    return theta


def bone_lengths_of(joints):
    return np.linalg.norm(joints[..., 1:, :] - joints[..., PARENTS[1:], :], axis=-1)


# --- joint table -----------------------------------------------------------------------------
def test_joint_table_matches_design():
    assert len(hm.JOINT_NAMES) == 21 and hm.JOINT_NAMES[0] == "W" and hm.JOINT_NAMES[9] == "M0"
    assert hm.PARENTS[0] == -1 and all(hm.PARENTS[f[0]] == 0 for f in hm.FINGER_JOINTS)
    assert all(hm.PARENTS[j] == j - 1 for f in hm.FINGER_JOINTS for j in f[1:])
    assert hm.ROOT == 9 and hm.FINGERTIPS == (4, 8, 12, 16, 20)
    assert len(hm.ANGLE_NAMES) == 20 and len(hm.THETA_NAMES) == 26


def test_webxr_round_trip_and_names():
    joints = hm.forward_kinematics(random_poses(3))
    xr = hm.to_webxr(joints)
    assert xr.shape == (3, 25, 3)
    np.testing.assert_array_equal(hm.from_webxr(xr), joints)
    names = dict(zip(hm.WEBXR_JOINT_NAMES, range(25)))
    np.testing.assert_array_equal(xr[:, names["index-finger-phalanx-proximal"]], joints[:, 5])
    np.testing.assert_array_equal(xr[:, names["thumb-metacarpal"]], joints[:, 1])
    with pytest.raises(ValueError, match="25, 3"):
        hm.from_webxr(np.zeros((21, 3)))


# --- forward kinematics ----------------------------------------------------------------------
def test_rest_pose_gives_configured_bone_lengths():
    joints = hm.forward_kinematics(hm.rest_pose_theta())
    np.testing.assert_allclose(bone_lengths_of(joints), hm.DEFAULT_BONE_LENGTHS, atol=1e-12)
    custom = hm.DEFAULT_BONE_LENGTHS * np.linspace(0.8, 1.2, 20)
    joints = hm.forward_kinematics(random_poses(4), custom)
    np.testing.assert_allclose(bone_lengths_of(joints), np.broadcast_to(custom, (4, 20)), atol=1e-12)


def test_rest_pose_is_flat_and_inside_limits():
    joints = hm.forward_kinematics(hm.rest_pose_theta(translation=(0, 0, 0)), side="right")
    np.testing.assert_allclose(joints[:, 2], 0.0, atol=1e-12)  # all in the palm plane
    assert joints[4, 0] > 0  # right thumb on +x
    lo, hi = hm.JOINT_LIMITS[:, 0], hm.JOINT_LIMITS[:, 1]
    assert np.all(lo <= 0) and np.all(hi >= 0)


def test_left_is_mirror_of_right():
    theta = random_poses(5)
    theta[:, :6] = 0.0
    left = hm.forward_kinematics(theta, side="left")
    right = hm.forward_kinematics(theta, side="right")
    np.testing.assert_allclose(left, right * [-1, 1, 1], atol=1e-12)


def test_flexion_closes_the_hand_towards_the_palm():
    theta = hm.rest_pose_theta(translation=(0, 0, 0))
    theta[6 + 4 * 1 + 0] = np.pi / 2  # index MCP flexion 90 deg
    joints = hm.forward_kinematics(theta, side="right")
    assert joints[8, 2] > 0.05  # the index tip moved to the palmar side (+z)
    straight = hm.rest_pose_theta(translation=(0, 0, 0))
    spread = straight.copy()
    spread[6 + 4 * 1 + 1] = np.deg2rad(20)  # positive abduction: away from the middle finger
    a, b = hm.forward_kinematics(straight, side="right"), hm.forward_kinematics(spread, side="right")
    assert b[8, 0] > a[8, 0] + 0.02  # the index tip moves towards the thumb (+x on a right hand)


def test_numpy_and_torch_agree_and_autograd_works():
    theta = random_poses(8, seed=1)
    lengths = hm.DEFAULT_BONE_LENGTHS * 1.1
    for side in ("left", "right"):
        for coupling in (False, True):
            ref = hm.forward_kinematics(theta, lengths, side=side, dip_pip_coupling=coupling)
            out = hm.forward_kinematics(
                torch.tensor(theta), torch.tensor(lengths), side=side, dip_pip_coupling=coupling
            )
            assert isinstance(out, torch.Tensor)
            np.testing.assert_allclose(out.numpy(), ref, atol=1e-6)
    th = torch.tensor(theta[:2], requires_grad=True)
    th_zero_rot = torch.tensor(hm.rest_pose_theta()[None], requires_grad=True)  # rotation exactly 0
    for t in (th, th_zero_rot):
        hm.forward_kinematics(t).sum().backward()
        assert torch.isfinite(t.grad).all()
    assert torch.autograd.gradcheck(
        lambda t: hm.forward_kinematics(t), (th.detach().clone().requires_grad_(),)
    )


def test_dip_pip_coupling():
    theta = random_poses(3, seed=2)
    coupled = hm.forward_kinematics(theta, dip_pip_coupling=True)
    explicit = theta.copy()
    for f in range(1, 5):
        explicit[:, 6 + 4 * f + 3] = hm.DIP_PIP_RATIO * theta[:, 6 + 4 * f + 2]
    np.testing.assert_allclose(coupled, hm.forward_kinematics(explicit), atol=1e-12)


def test_shape_scale_stretches_bones_as_documented():
    scale = np.array([0.8, 1.2, 1.0])
    joints = hm.forward_kinematics(random_poses(3, seed=3), shape_scale=scale)
    expected = hm.effective_bone_lengths(None, scale)
    np.testing.assert_allclose(bone_lengths_of(joints), np.broadcast_to(expected, (3, 20)), atol=1e-12)
    female = hm.shape_scale_for("female")
    assert np.all(hm.effective_bone_lengths(None, female) < hm.DEFAULT_BONE_LENGTHS)


def test_joint_frames_are_rotations_along_bones():
    theta = random_poses(4, seed=4)
    for side in ("left", "right"):
        pos, rot = hm.joint_frames(theta, side=side)
        np.testing.assert_allclose(pos, hm.forward_kinematics(theta, side=side), atol=1e-12)
        np.testing.assert_allclose(
            rot @ np.swapaxes(rot, -1, -2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-9
        )
        np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-9)
        child = np.arange(2, 21)
        child = child[PARENTS[child] != 0]
        bone = pos[:, child] - pos[:, PARENTS[child]]
        bone /= np.linalg.norm(bone, axis=-1, keepdims=True)
        np.testing.assert_allclose(rot[:, PARENTS[child]][..., :, 1], bone, atol=1e-9)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match=r"\(\.\.\., 26\)"):
        hm.forward_kinematics(np.zeros(25))
    bad = hm.rest_pose_theta()
    bad[7] = np.nan
    with pytest.raises(ValueError, match="NaN or infinite value at index"):
        hm.forward_kinematics(bad)
    with pytest.raises(ValueError, match="bone_lengths"):
        hm.forward_kinematics(hm.rest_pose_theta(), hm.DEFAULT_BONE_LENGTHS * 1000)
    with pytest.raises(ValueError, match="side"):
        hm.forward_kinematics(hm.rest_pose_theta(), side="up")


# --- limits ----------------------------------------------------------------------------------
def test_every_joint_limit_is_honoured_by_the_limit_term():
    lo, hi = hm.JOINT_LIMITS_DEG[:, 0], hm.JOINT_LIMITS_DEG[:, 1]
    for i in range(20):
        for bound, sign in ((lo[i], -1), (hi[i], 1)):
            theta = hm.rest_pose_theta()
            theta[6 + i] = np.deg2rad(bound)
            assert limit_energy(theta) == pytest.approx(0.0, abs=1e-18), hm.ANGLE_NAMES[i]
            theta[6 + i] = np.deg2rad(bound + sign * 5.0)
            assert limit_energy(theta) == pytest.approx(25.0), hm.ANGLE_NAMES[i]
    # and a fit to joints posed 25 degrees past each upper limit stays near the limit
    theta = hm.rest_pose_theta()
    theta[6:] = np.deg2rad(hi + 25.0)
    joints = hm.forward_kinematics(theta)
    strong = hm.FitWeights(limits=10.0)
    fitted = hm.fit(joints[None], weights=strong, init=hm.clip_to_limits(theta)[None], sequence=False)
    excess = np.rad2deg(fitted.theta[0, 6:]) - hi
    assert np.all(excess < 3.0), dict(zip(hm.ANGLE_NAMES, excess.round(1)))


# --- fitting ---------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["lm", "gd"])
def test_fit_recovers_poses_from_their_own_joints(method):
    theta = random_poses(30, seed=5, margin=0.02)
    joints = hm.forward_kinematics(theta)
    result = hm.fit(joints, method=method, sequence=False)
    assert result.error_mm.mean() < 1.0
    theta_out, joints_out = result  # tuple-style unpacking
    assert theta_out.shape == (30, 26) and joints_out.shape == (30, 21, 3)
    np.testing.assert_allclose(hm.forward_kinematics(theta_out), joints_out, atol=1e-12)


def test_fit_converges_from_a_perturbed_start():
    theta = random_poses(30, seed=6, margin=0.1)
    joints = hm.forward_kinematics(theta)
    rng = np.random.default_rng(7)
    init = theta + np.concatenate([rng.normal(0, 0.01, (30, 3)), rng.normal(0, 0.1, (30, 23))], 1)
    result = hm.fit(joints, init=init, sequence=False, iterations=50)
    assert np.median(result.error_mm) < 1.0
    assert result.error_mm.mean() < 3.0


def test_fit_error_is_below_the_noise():
    theta = random_poses(40, seed=8)
    joints = hm.forward_kinematics(theta)
    noisy = joints + np.random.default_rng(9).normal(0, 0.010, joints.shape)
    for mode in ("batch", "sequential"):
        result = hm.fit(noisy, sequence=False, mode=mode)
        err = np.linalg.norm(result.joints - joints, axis=-1).mean()
        noise = np.linalg.norm(noisy - joints, axis=-1).mean()
        assert err < 0.8 * noise, (mode, err, noise)


def test_lm_reaches_lower_energy_than_gradient_descent():
    theta = random_poses(40, seed=10)
    noisy = hm.forward_kinematics(theta) + np.random.default_rng(11).normal(0, 0.01, (40, 21, 3))
    lm = hm.fit(noisy, method="lm", sequence=False, tol=0)
    gd = hm.fit(noisy, method="gd", sequence=False, tol=0)
    assert lm.energy.mean() < gd.energy.mean()
    # with the default early stop, frame by frame, both still get close to the optimum
    start = hm.fitting.fitting_energy(hm.fitting.initial_theta(noisy, hm.rest_geometry()), noisy)
    for method, ref in (("lm", lm), ("gd", gd)):
        early = np.array([hm.fit(frame, method=method).energy for frame in noisy[:15]])
        gap = early - ref.energy[:15]
        assert np.all(gap < 0.05 * (start[:15] - ref.energy[:15]) + 1e-9), (method, gap.round(3))


def smooth_sequence(n=60):
    t = np.linspace(0, 2, n)[:, None]
    theta = np.zeros((n, 26))
    theta[:, 2] = 0.5
    theta[:, 0] = 0.05 * np.sin(t[:, 0])
    theta[:, 3] = 0.3 * np.sin(t[:, 0])
    theta[:, 6:] = hm.clip_to_limits(
        np.concatenate([np.zeros((n, 6)), 0.6 + 0.4 * np.sin(2 * t + np.arange(20))], 1)
    )[:, 6:]
    return theta


def jitter_mm(joints):
    return np.linalg.norm(np.diff(joints, 2, axis=0), axis=-1).mean() * 1000


@pytest.mark.parametrize("mode", ["batch", "sequential"])
def test_temporal_term_lowers_jitter(mode):
    truth = hm.forward_kinematics(smooth_sequence())
    noisy = truth + np.random.default_rng(12).normal(0, 0.01, truth.shape)
    without = hm.fit(noisy, weights=hm.FitWeights(temporal=0.0), mode=mode)
    default = hm.fit(noisy, mode=mode)
    strong = hm.fit(noisy, weights=hm.FitWeights(temporal=0.1), mode=mode)
    assert jitter_mm(default.joints) < 0.95 * jitter_mm(without.joints)
    assert jitter_mm(strong.joints) < 0.5 * jitter_mm(without.joints)
    # smoothing also brings the fit closer to the truth here
    err = lambda r: np.linalg.norm(r.joints - truth, axis=-1).mean()  # noqa: E731
    assert err(strong) < err(without)


@pytest.mark.parametrize("mode", ["batch", "sequential"])
def test_temporal_term_is_smooth_through_a_half_turn(mode):
    """A hand turning through 180 degrees (its axis-angle vector flips sign there, as egocentric
    views of the back of a hand often do): the constant-velocity term must follow the rotation,
    not the vectors, or it drags every frame after the flip towards a wrong pose."""
    n = 30
    theta = np.zeros((n, 26))
    theta[:, :3] = [0.0, 0.0, 0.45]
    angle = np.linspace(np.pi - 0.3, np.pi + 0.3, n)
    axis = np.array([1.0, 0.3, 0.1]) / np.linalg.norm([1.0, 0.3, 0.1])
    theta[:, 3:6] = hm.rotation_log(hm.rotation_matrix(axis[None] * angle[:, None]))
    theta[:, 6:] = 0.3
    truth = hm.forward_kinematics(theta)
    noisy = truth + np.random.default_rng(3).normal(0, 0.005, truth.shape)
    err = lambda r: np.linalg.norm(r.joints - truth, axis=-1).mean() * 1000  # noqa: E731
    without = hm.fit(noisy, weights=hm.FitWeights(temporal=0.0), mode=mode)
    strong = hm.fit(noisy, weights=hm.FitWeights(temporal=0.1), mode=mode)
    assert err(strong) < err(without) < 6.0, (err(strong), err(without))


def test_2d_term_pulls_projections_onto_their_targets():
    theta = random_poses(10, seed=13)
    joints = hm.forward_kinematics(theta)
    K = (475.62, 475.62, 311.125, 245.965)
    u = joints[..., :2] / joints[..., 2:] * K[0] + np.array(K[2:])
    depth_noise = np.zeros_like(joints)
    depth_noise[..., 2] = np.random.default_rng(14).normal(0, 0.02, joints.shape[:2])
    noisy = joints + depth_noise * (joints / joints[..., 2:])  # noise along the viewing ray
    noisy[..., :2] += np.random.default_rng(15).normal(0, 0.01, joints[..., :2].shape)

    def reprojection(result):
        p = result.joints
        return np.linalg.norm(p[..., :2] / p[..., 2:] * K[0] + np.array(K[2:]) - u, axis=-1).mean()

    plain = hm.fit(noisy, sequence=False)
    with_2d = hm.fit(noisy, joints_2d=u, camera=K, weights=hm.FitWeights(pos2d=0.05), sequence=False)
    assert reprojection(with_2d) < 0.5 * reprojection(plain)


def test_fit_rejects_bad_input_clearly():
    joints = hm.forward_kinematics(random_poses(3))
    with pytest.raises(ValueError, match=r"\(T, 21, 3\)"):
        hm.fit(joints[:, :20])
    bad = joints.copy()
    bad[1, 4, 2] = np.nan
    with pytest.raises(ValueError, match="frame 1, joint 4"):
        hm.fit(bad)
    with pytest.raises(ValueError, match="[Mm]illimetres"):
        hm.fit(joints * 1000)
    with pytest.raises(ValueError, match="camera"):
        hm.fit(joints, joints_2d=np.zeros((3, 21, 2)))
    with pytest.raises(ValueError, match="method"):
        hm.fit(joints, method="newton")
    with pytest.raises(ValueError, match="pos3d"):
        hm.FitWeights(pos3d=-1.0)


def test_fit_single_frame_and_right_hand():
    theta = random_poses(1, seed=16)[0]
    joints = hm.forward_kinematics(theta, side="right")
    result = hm.fit(joints, side="right")
    assert result.theta.shape == (26,) and result.error_mm < 1e-3


def test_calibration_recovers_bone_lengths():
    rng = np.random.default_rng(17)
    lengths = hm.DEFAULT_BONE_LENGTHS * rng.uniform(0.85, 1.15, 20)
    theta = random_poses(25, seed=18)
    joints = hm.forward_kinematics(theta, lengths)
    noisy = joints + rng.normal(0, 0.002, joints.shape)
    calibrated = hm.calibrate_bone_lengths(noisy)
    assert np.abs(calibrated - lengths).max() < 0.003
    # with the calibrated skeleton the fit is much closer than with the default one
    good = hm.fit(joints, bone_lengths=calibrated, sequence=False).error_mm.mean()
    default = hm.fit(joints, sequence=False).error_mm.mean()
    assert good < 0.5 * default
