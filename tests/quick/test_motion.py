"""Procedural motion, retargeting, BVH, iwer and the motion file: the issue-5 checks."""

from __future__ import annotations

import numpy as np
import pytest

import handmodel
from generator.motion import cli, collision, iwer, taxonomy
from generator.motion.bvh import BVHError, parse_bvh, write_bvh
from generator.motion.retarget import RetargetInputError, read_joints, retarget
from generator.motion.sequence import MotionFileError, MotionSequence, load_npz
from generator.motion.synthesis import (
    PRONATION_RANGE_DEG,
    SPEED_LIMITS,
    WORKSPACE,
    WRIST_CONE_DEG,
    Arm,
    sample_motion,
)

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def free_sequences():
    return [sample_motion(s, 240) for s in SEEDS]


def test_deterministic_for_a_seed():
    a, b, c = sample_motion(7, 60), sample_motion(7, 60), sample_motion(8, 60)
    assert np.array_equal(a.theta, b.theta)
    assert not np.allclose(a.theta, c.theta)


def test_every_frame_inside_limits_and_coupled(free_sequences):
    lo, hi = handmodel.JOINT_LIMITS[:, 0], handmodel.JOINT_LIMITS[:, 1]
    for seq in free_sequences:
        a = seq.theta[:, 6:]
        assert np.all(a >= lo - 1e-12) and np.all(a <= hi + 1e-12)
        pip, dip = a[:, taxonomy.FINGER_PIP], a[:, taxonomy.FINGER_DIP]
        inside = (pip * 2 / 3 >= lo[taxonomy.FINGER_DIP]) & (pip * 2 / 3 <= hi[taxonomy.FINGER_DIP])
        assert np.allclose(dip[inside], pip[inside] * handmodel.DIP_PIP_RATIO)


def test_taxonomy_tables_inside_limits():
    taxonomy.check_tables()


def test_no_finger_passes_through_another(free_sequences):
    for seq in free_sequences:
        assert collision.finger_overlap(seq.joints()).max() <= 0.0
    # the capsule test itself: two fingers pushed into each other overlap
    theta = np.zeros(26)
    theta[6 + 4 * 1 + 1] = np.deg2rad(-15)  # index adducted towards the middle
    theta[6 + 4 * 2 + 1] = np.deg2rad(35)  # middle towards the index
    assert collision.finger_overlap(handmodel.forward_kinematics(theta)).max() > 0.0


def _speeds(seq):
    dt = 1.0 / seq.fps
    finger = np.rad2deg(np.abs(np.diff(seq.theta[:, 6:], axis=0))) / dt
    wrist = np.linalg.norm(np.diff(seq.theta[:, :3], axis=0), axis=1) / dt
    return finger, wrist


def test_joint_speeds_below_bounds(free_sequences):
    tremor_allowance = 20.0  # deg/s: the tremor sinusoids' own peak speed
    for seq in free_sequences:
        finger, wrist = _speeds(seq)
        assert finger.max() <= SPEED_LIMITS.finger_deg_s + tremor_allowance
        assert wrist.max() <= SPEED_LIMITS.wrist_m_s + 0.05


def mean_squared_jerk(angles_deg: np.ndarray, fps: float) -> float:
    return float(((np.diff(angles_deg, n=3, axis=0) * fps**3) ** 2).mean())


def test_smoother_than_a_random_walk(free_sequences):
    rng = np.random.default_rng(0)
    for seq in free_sequences:
        a = np.rad2deg(seq.theta[:, 6:])
        step = np.diff(a, axis=0).std(0)  # random walk with the same per-frame speed
        walk = np.cumsum(rng.normal(size=a.shape) * step, axis=0)
        ratio = mean_squared_jerk(a, seq.fps) / mean_squared_jerk(walk, seq.fps)
        assert ratio < 0.1, ratio
    calm = sample_motion(0, 240, tremor=False)
    a = np.rad2deg(calm.theta[:, 6:])
    walk = np.cumsum(rng.normal(size=a.shape) * np.diff(a, axis=0).std(0), axis=0)
    assert mean_squared_jerk(a, 30) / mean_squared_jerk(walk, 30) < 0.005


def test_wrist_in_workspace_and_rotation_ranges():
    rng = np.random.default_rng(3)
    for side in ("left", "right"):
        arm = Arm(side, np.array([-0.18 if side == "left" else 0.18, 0.04, -0.28]))
        states = np.array([arm.sample(rng) for _ in range(500)])
        x = states[:, 0] * (-1 if side == "left" else 1)
        assert x.min() >= -WORKSPACE["x_medial"] and x.max() <= WORKSPACE["x_lateral"]
        assert np.rad2deg(states[:, 3]).min() >= PRONATION_RANGE_DEG[0]
        assert np.rad2deg(states[:, 3]).max() <= PRONATION_RANGE_DEG[1]
        assert np.rad2deg(np.linalg.norm(states[:, 4:], axis=1)).max() <= WRIST_CONE_DEG + 1e-9
        # the arm range is really used: both palm up and palm down occur
        assert np.rad2deg(states[:, 3]).min() < -80 and np.rad2deg(states[:, 3]).max() > 80
        seq = sample_motion(5, 200, side=side)
        t = seq.theta[:, :3]
        assert np.all(t[:, 1] >= WORKSPACE["y"][0] - 0.01) and np.all(t[:, 1] <= WORKSPACE["y"][1] + 0.01)
        assert np.all(t[:, 2] >= WORKSPACE["z"][0] - 0.01) and np.all(t[:, 2] <= WORKSPACE["z"][1] + 0.01)


def _random_poses(n, seed=0):
    rng = np.random.default_rng(seed)
    theta = np.zeros((n, 26))
    theta[:, :3] = [0.05, -0.02, 0.45]
    theta[:, 3:6] = rng.normal(size=(n, 3)) * 0.4
    theta[:, 6:] = handmodel.sample_in_limits(rng, n, margin=0.1)
    return theta


def test_retarget_round_trip_csv_mm(tmp_path):
    theta = _random_poses(12)
    joints = handmodel.forward_kinematics(theta)
    path = tmp_path / "joints.csv"
    np.savetxt(path, joints.reshape(-1, 63) * 1000.0, delimiter=",", header="x,y,z...", comments="")
    got, info = read_joints(path)
    assert info["units"] == "mm"
    seq, err = retarget(got, sequence=False)
    assert err.max() < 2.0
    assert np.abs(seq.joints() - joints).max() < 0.004


def test_retarget_round_trip_of_a_sampled_sequence():
    motion = sample_motion(4, 60)
    seq, err = retarget(motion.joints())
    assert err.max() < 2.0


def test_retarget_joint_pos_folder(tmp_path):
    theta = _random_poses(4, seed=1)
    joints = handmodel.forward_kinematics(theta) * 1000.0
    for i, j in enumerate(joints):
        folder = tmp_path / "seq01" / "cam01" / "01"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{i:08d}_joint_pos.txt").write_text(",".join(f"{v:.4f}" for v in j.reshape(-1)))
    got, info = read_joints(tmp_path)
    assert info["units"] == "mm" and got.shape == (4, 21, 3)
    _, err = retarget(got, sequence=False)
    assert err.max() < 2.0


def test_retarget_bvh_round_trip(tmp_path):
    theta = _random_poses(6, seed=2)
    path = write_bvh(tmp_path / "hand.bvh", theta)
    got, info = read_joints(path, units="m")
    assert np.abs(got - handmodel.forward_kinematics(theta)).max() < 1e-5
    _, err = retarget(got, sequence=False)
    assert err.max() < 2.0


def test_bad_inputs_name_file_and_frame(tmp_path):
    joints = handmodel.forward_kinematics(_random_poses(3)).reshape(-1, 63) * 1000
    bad = joints.copy()
    bad[1, 5] = np.nan
    p = tmp_path / "nan.csv"
    np.savetxt(p, bad, delimiter=",")
    with pytest.raises(RetargetInputError, match=r"nan.csv: frame 1"):
        read_joints(p)
    p = tmp_path / "short.csv"
    np.savetxt(p, joints[:, :60], delimiter=",")
    with pytest.raises(RetargetInputError, match=r"short.csv: frame 0.*60 values"):
        read_joints(p)
    p = tmp_path / "mm.csv"
    np.savetxt(p, joints, delimiter=",")
    with pytest.raises(RetargetInputError, match=r"mm.csv: --units m but the hand is mm-sized"):
        read_joints(p, units="m")
    p = tmp_path / "huge.csv"
    np.savetxt(p, joints * 1000, delimiter=",")
    with pytest.raises(RetargetInputError, match="no unit"):
        read_joints(p)
    p = write_bvh(tmp_path / "b.bvh", _random_poses(2))
    text = p.read_text().splitlines()
    text[-1] = " ".join(text[-1].split()[:-1])
    p.write_text("\n".join(text))
    with pytest.raises(BVHError, match=r"b.bvh: frame 1"):
        parse_bvh(p)


def test_motion_file_round_trip_and_errors(tmp_path):
    seq = sample_motion(0, 20)
    path = seq.save_npz(tmp_path / "m.npz")
    back = load_npz(path)
    assert np.array_equal(back.theta, seq.theta) and back.metadata["seed"] == 0
    assert list(tmp_path.iterdir()) == [path]  # no temporary left behind
    theta = seq.theta.copy()
    theta[7, 12] = np.inf
    with pytest.raises(MotionFileError, match=r"frame 7: NaN or infinite"):
        MotionSequence(theta=theta)
    theta = seq.theta.copy()
    theta[3, :3] *= 1000.0  # millimetres
    with pytest.raises(MotionFileError, match=r"frame 3: .*metres"):
        MotionSequence(theta=theta)
    np.savez(tmp_path / "wrong.npz", theta=np.zeros((5, 21, 3)), header="{}", grasp=np.array(["none"] * 5),
             bone_lengths=handmodel.DEFAULT_BONE_LENGTHS, shape_scale=np.ones(3))  # fmt: skip
    with pytest.raises(MotionFileError, match="wrong.npz"):
        load_npz(tmp_path / "wrong.npz")


def _iwer_js(name: str, matrices: np.ndarray) -> str:
    body = []
    for j, m in zip(handmodel.WEBXR_JOINT_NAMES, matrices):
        vals = ", ".join(f"{v:.9f}" for v in m.T.reshape(-1))  # column-major like gl-matrix
        body.append(
            f"        '{j}': {{\n            offsetMatrix: [{vals}],\n            radius: 0.01,\n        }},"
        )
    return f"export const {name}HandPose = {{\n    jointTransforms: {{\n" + "\n".join(body) + "\n    },\n};\n"


def test_iwer_parser_and_retarget_on_our_own_pose(tmp_path):
    theta = _random_poses(1, seed=4)[0]
    pos, rot = handmodel.joint_frames(theta)
    pos25 = handmodel.to_webxr(pos)
    mats = np.tile(np.eye(4), (25, 1, 1))
    mats[:, :3, 3] = pos25
    p = tmp_path / "pose.js"
    p.write_text(_iwer_js("test", mats))
    pose = iwer.parse_iwer_pose(p)
    assert np.allclose(pose.positions, pos25, atol=1e-8)
    rt = iwer.retarget_iwer(pose)
    assert rt.error_mm < 1.0 and rt.bone_angle_deg.max() < 1.0
    p.write_text(_iwer_js("test", mats).replace("'wrist'", "'wristx'"))
    with pytest.raises(iwer.IwerParseError, match=r"pose.js: missing joints \['wrist'\]"):
        iwer.parse_iwer_pose(p)


def test_iwer_poses_retarget_with_small_error(motion_assets):
    paths = iwer.iwer_paths(motion_assets)
    for name, path in paths.items():
        rt = iwer.retarget_iwer(iwer.parse_iwer_pose(path))
        assert rt.error_mm < 3.0, name
        assert rt.bone_angle_deg.mean() < 8.0, name


def test_cli_sample_and_retarget(tmp_path, capsys):
    out = tmp_path / "s.npz"
    assert cli.main(["sample", "--out", str(out), "--frames", "30", "--seed", "2"]) == 0
    seq = load_npz(out)
    assert seq.n_frames == 30
    assert cli.main(["sample", "--out", str(tmp_path / "x.npz"), "--grasp", "nope", "--object", "ball"]) == 1
    assert "nope" in capsys.readouterr().err
    csv = tmp_path / "j.csv"
    np.savetxt(csv, seq.joints().reshape(-1, 63), delimiter=",")
    assert cli.main(["retarget", str(csv), "--out", str(tmp_path / "r.npz")]) == 0
    assert "units detected as m" in capsys.readouterr().out
    assert load_npz(tmp_path / "r.npz").metadata["retarget_error_mm"]["max"] < 2.0
    assert cli.main(["retarget", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "r2.npz")]) == 1
