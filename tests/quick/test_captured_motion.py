"""Captured motion in builds without rendering: the config schema, the mix's share, every bad
input refused at config time (file and frame named, nothing written), the content-hash lock, and
the per-scene window (resampled, mirrored, placed, closed onto an object)."""

import json

import numpy as np
import pytest
import yaml

import handmodel
from generator.config import ConfigError, from_dict, load_config
from generator.motion import captured as cap
from generator.motion.retarget import RetargetInputError
from generator.motion.sequence import MotionSequence
from generator.pipeline import build, plan
from generator.pipeline.config import BuildConfig
from tests.fixtures.captured_motion import clip_joints, clip_theta, write_captures, write_csv, write_joint_pos

BASE = {"frames_per_scene": 2, "frame_step": 3, "cameras": ["head_centre"]}


def config_with(motion: dict, **extra) -> dict:
    return {**BASE, "groups": [{"sex": "female", "scenes": 4, "motion": motion}], **extra}


# ---------------------------------------------------------------------------------------------
# the config schema
# ---------------------------------------------------------------------------------------------
def test_procedural_is_the_default_and_captured_lists_load(tmp_path):
    cfg = from_dict(BuildConfig, BASE)
    assert cfg.groups[0].motion.source == "procedural" and cfg.groups[0].motion.share == 0.0
    cfg = from_dict(
        BuildConfig, config_with({"source": "mix", "captured": ["a.csv", "iwer"], "captured_share": 0.25})
    )
    m = cfg.groups[0].motion
    assert (m.source, m.captured, m.share, m.units, m.fps, m.side) == (
        "mix",
        ["a.csv", "iwer"],
        0.25,
        "auto",
        30.0,
        "left",
    )
    assert cfg.captured_window == 4  # (2 - 1) x 3 + 1 motion frames


MOTION = {"source": "captured", "captured": ["a.csv"]}
MIX = {"source": "mix", "captured": ["a.csv"]}
AT = r"groups\[0\]\.motion"


@pytest.mark.parametrize(
    "motion, key, words",
    [
        ({"sorce": "captured"}, rf"{AT}\.sorce", "unknown key"),
        ({"source": "recorded"}, rf"{AT}\.source", "not one of"),
        ({"source": "captured"}, rf"{AT}: captured", "needs at least one"),
        (MIX, rf"{AT}: captured_share", "needs the share"),
        ({**MIX, "captured_share": 1.5}, rf"{AT}\.captured_share", "above the maximum"),
        ({**MOTION, "captured_share": 0.5}, rf"{AT}: captured_share", "only for source 'mix'"),
        ({"captured": ["a.csv"]}, rf"{AT}: captured", "source is 'procedural'"),
        ({**MOTION, "units": "inch"}, rf"{AT}\.units", "not one of"),
        ({**MOTION, "fps": 0}, rf"{AT}\.fps", "below the minimum"),
        ({**MOTION, "captured": ["a.csv", "a.csv"]}, rf"{AT}: captured", "listed twice"),
    ],
)
def test_bad_motion_configs_name_the_field(tmp_path, motion, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config_with(motion)))
    with pytest.raises(ConfigError, match=rf"bad\.yaml: {key}") as err:
        load_config(path, BuildConfig)
    assert words in str(err.value)


def test_a_mix_captures_its_stated_share_spread_through_the_group():
    cfg = from_dict(BuildConfig, {**BASE, "groups": [
        {"scenes": 10, "motion": {"source": "mix", "captured": ["x"], "captured_share": 0.3}},
        {"scenes": 3},
        {"scenes": 2, "motion": {"source": "captured", "captured": ["x"]}},
    ]})  # fmt: skip
    used = [plan.uses_captured_motion(cfg, i) for i in range(cfg.total_scenes)]
    assert sum(used[:10]) == 3 and not any(used[10:13]) and all(used[13:])
    assert used == [plan.uses_captured_motion(cfg, i) for i in range(cfg.total_scenes)]  # seeded
    other = from_dict(BuildConfig, {**cfg_dict(cfg), "seed": 5})
    assert sum(plan.uses_captured_motion(other, i) for i in range(10)) == 3
    catalogue = {
        "skin": ["skin/female-1"],
        "hdri": ["hdri/a"],
        "texture": ["texture/a"],
        "object_family": ["ball"],
    }
    kinds = [plan.plan_scene(cfg, i, catalogue).motion_source for i in range(cfg.total_scenes)]
    assert kinds == ["captured" if u else "procedural" for u in used]


def cfg_dict(cfg):
    from generator.config import to_dict

    return to_dict(cfg)


def test_the_example_config_loads():
    from pathlib import Path

    cfg = load_config(Path(__file__).resolve().parents[2] / "configs" / "captured_demo.yaml", BuildConfig)
    assert {g.motion.source for g in cfg.groups} >= {"captured", "mix"}
    assert any(g.with_object and g.motion.share > 0 for g in cfg.groups)


# ---------------------------------------------------------------------------------------------
# bad input: refused by `synthhands build` before anything is written, file and frame named
# ---------------------------------------------------------------------------------------------
def run_build(tmp_path, entry: str, capsys, **motion):
    config = tmp_path / "build.yaml"
    config.write_text(yaml.safe_dump(config_with({"source": "captured", "captured": [entry], **motion})))
    out = tmp_path / "out"
    rc = build.main([str(config), "--out", str(out), "--no-assets-build"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert not out.exists(), "nothing may be written for a refused build"
    return err


def test_nan_is_named_by_file_and_frame(tmp_path, capsys):
    j = clip_joints("csv")
    j[5, 7, 1] = np.nan
    err = run_build(tmp_path, str(write_csv(tmp_path / "nan.csv", j)), capsys)
    assert "nan.csv: frame 5: NaN" in err
    j = clip_joints("joint_pos")
    j[3, 2, 0] = np.nan
    write_joint_pos(tmp_path / "folder", j)
    err = run_build(tmp_path, str(tmp_path / "folder"), capsys)
    assert "00000003_joint_pos.txt: frame 3: NaN" in err


def test_a_missing_joint_is_named_by_file_and_frame(tmp_path, capsys):
    path = write_csv(tmp_path / "short_row.csv", clip_joints("csv"))
    lines = path.read_text().splitlines()
    lines[3] = ",".join(lines[3].split(",")[:-3])  # frame 2 lost its last joint
    path.write_text("\n".join(lines) + "\n")
    err = run_build(tmp_path, str(path), capsys)
    assert "short_row.csv: frame 2 (line 4): 61 values" in err  # the frame index and 20 joints
    j = clip_joints("npz")
    j[6, 8] = 0.0  # not seen: EgoDexter-style zeros
    np.savez(tmp_path / "zeros.npz", joints=j)
    err = run_build(tmp_path, str(tmp_path / "zeros.npz"), capsys)
    assert "zeros.npz: frame 6: joint 8" in err and "missing" in err
    j = clip_joints("joint_pos")
    write_joint_pos(tmp_path / "folder", j)
    bad = tmp_path / "folder/seq01/cam01/01/00000004_joint_pos.txt"
    bad.write_text(",".join(bad.read_text().split(",")[:60]))
    err = run_build(tmp_path, str(tmp_path / "folder"), capsys)
    assert "00000004_joint_pos.txt: 60 numbers" in err


def test_a_clip_shorter_than_a_window_is_named(tmp_path, capsys):
    write_joint_pos(tmp_path / "short", clip_joints("joint_pos", frames=3))
    err = run_build(tmp_path, str(tmp_path / "short"), capsys)
    assert "00000002_joint_pos.txt: frame 2 is the last" in err and "frame_step" in err


def test_units_that_fit_no_hand_are_named(tmp_path, capsys):
    np.savez(tmp_path / "huge.npz", joints=clip_joints("npz") * 1e4)  # a 700 m palm
    err = run_build(tmp_path, str(tmp_path / "huge.npz"), capsys)
    assert "huge.npz: frames 0-11" in err and "no unit" in err
    j = clip_joints("npz")
    j[4] *= 1000.0  # one frame in millimetres among metres
    np.savez(tmp_path / "mixed.npz", joints=j)
    err = run_build(tmp_path, str(tmp_path / "mixed.npz"), capsys)
    assert "mixed.npz: frame 4: wrist to middle MCP" in err
    err = run_build(tmp_path, str(write_csv(tmp_path / "cm.csv", clip_joints("csv"))), capsys, units="mm")
    assert "cm.csv" in err and "wrong units" in err


def test_a_missing_input_and_an_object_group_without_grasps_are_refused(tmp_path, capsys):
    err = run_build(tmp_path, str(tmp_path / "nowhere.csv"), capsys)
    assert "nowhere.csv: captured motion not found" in err
    csv = write_csv(tmp_path / "free.csv", clip_joints("csv"))  # no frame of it is a grasp
    config = tmp_path / "objects.yaml"
    data = config_with({"source": "captured", "captured": [str(csv)]})
    data["groups"][0]["with_object"] = True
    config.write_text(yaml.safe_dump(data))
    rc = build.main([str(config), "--out", str(tmp_path / "out"), "--no-assets-build"])
    err = capsys.readouterr().err
    assert rc == 2 and "groups[0].motion.captured" in err and "grasp" in err
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------------------------
# the content hash: cached clip, locked in the build record
# ---------------------------------------------------------------------------------------------
def test_content_hash_locks_the_build_and_names_the_cache(tmp_path):
    paths = write_captures(tmp_path / "cap")
    cfg = from_dict(
        BuildConfig, config_with({"source": "captured", "captured": [str(p) for p in paths.values()]})
    )
    caps = build.read_captures(cfg)
    again = build.read_captures(cfg)
    assert {e: c.sha256 for e, c in caps.items()} == {e: c.sha256 for e, c in again.items()}
    out = tmp_path / "out"
    clips, clip_paths = build.retarget_captures(cfg, caps, out, log=lambda *_: None)
    assert not out.exists()  # fitted in memory: nothing written before the folder is accepted
    hashes = {e: c.sha256 for e, c in caps.items()}
    build.check_build_dir(out, cfg_dict(cfg), hashes)
    build.write_clip_cache(caps, clips, out)
    assert sorted(p.name for p in (out / "motion").iterdir()) == sorted(
        cap.cache_path(out / "motion", h).name for h in hashes.values()
    )
    assert json.loads((out / "build.json").read_text())["captured_motion"] == hashes
    build.check_build_dir(out, cfg_dict(cfg), hashes)  # the same inputs resume
    # the cached clip is read back instead of fitted again
    cached, _ = build.retarget_captures(cfg, caps, out, log=lambda *_: pytest.fail("fitted again"))
    assert np.allclose(cached[str(paths["csv"])].theta, clips[str(paths["csv"])].theta)
    # a changed capture is noticed on resume
    write_csv(paths["csv"], clip_joints("csv") * 1.01)
    changed = {e: c.sha256 for e, c in build.read_captures(cfg).items()}
    assert changed[str(paths["csv"])] != hashes[str(paths["csv"])]
    with pytest.raises(ConfigError, match=r"captured motion changed.*capture\.csv"):
        build.check_build_dir(out, cfg_dict(cfg), changed)


# ---------------------------------------------------------------------------------------------
# the retarget and a scene's window
# ---------------------------------------------------------------------------------------------
def test_retarget_resamples_to_30_hz(tmp_path):
    j = clip_joints("npz", frames=24)  # read as 60 Hz: 12 frames at 30 Hz
    np.savez(tmp_path / "fast.npz", joints=j)
    c = cap.read_capture(str(tmp_path / "fast.npz"), units="auto", fps=60.0, side="left", min_frames=4)
    seq = cap.retarget_capture(c)
    assert seq.n_frames == 12 and seq.metadata["fps_in"] == 60.0
    assert np.allclose(seq.theta[:, 6:], clip_theta("npz", 24)[::2, 6:], atol=np.deg2rad(0.1))
    R = handmodel.rotation_matrix(seq.theta[:, 3:6])
    R_true = handmodel.rotation_matrix(clip_theta("npz", 24)[::2, 3:6])
    assert np.abs(R - R_true).max() < 1e-3


def test_a_bvh_capture_is_read_at_its_own_frame_rate(tmp_path):
    from generator.motion.bvh import write_bvh

    theta = clip_theta("csv", frames=23)  # 23 frames at 60 Hz -> 12 at 30 Hz
    write_bvh(tmp_path / "take.bvh", theta, fps=60.0)
    c = cap.read_capture(str(tmp_path / "take.bvh"), units="auto", fps=30.0, side="left", min_frames=12)
    assert c.fps == pytest.approx(60.0, rel=1e-5)  # the BVH's Frame Time, rounded
    seq = cap.retarget_capture(c)
    assert seq.n_frames == 12
    assert np.abs(seq.theta[:, 6:] - theta[::2, 6:]).max() < np.deg2rad(0.5)
    with pytest.raises(RetargetInputError, match=r"take\.bvh: frame 22 is the last"):
        cap.read_capture(str(tmp_path / "take.bvh"), units="auto", fps=30.0, side="left", min_frames=13)


def test_mirror_gives_the_other_sides_mirror_image():
    theta = clip_theta("csv")
    left = handmodel.forward_kinematics(theta, side="left")
    right = handmodel.forward_kinematics(cap.mirror(theta), side="right")
    assert np.allclose(right, left @ cap.MIRROR, atol=1e-9)


def local_joints(theta: np.ndarray, side: str) -> np.ndarray:
    th = np.array(theta, float)
    th[..., :6] = 0.0
    return handmodel.forward_kinematics(th, side=side)


def test_a_scene_window_keeps_the_captured_fingers_and_wrist_motion():
    clip = MotionSequence(theta=clip_theta("csv"), metadata={"source": "csv"})
    rng = np.random.default_rng(3)
    motion = cap.scene_motion(rng, [clip], side="right", frames=3, step=2, shape_scale=np.ones(3))
    info = motion.metadata["captured"]
    assert motion.n_frames == 5 and info["mirrored"] is True and motion.side == "right"
    src = clip.theta[info["clip_start"] : info["clip_start"] + 5]
    assert np.allclose(motion.theta[:, 6:], src[:, 6:])
    # the wrist motion relative to the hand: the clip's, mirrored
    R, Rs = handmodel.rotation_matrix(motion.theta[:, 3:6]), handmodel.rotation_matrix(src[:, 3:6])
    M = cap.MIRROR
    assert np.allclose(R[0].T @ R[-1], M @ Rs[0].T @ Rs[-1] @ M, atol=1e-9)
    step_world = R[0].T @ (motion.theta[-1, :3] - motion.theta[0, :3])
    assert np.allclose(step_world, M @ Rs[0].T @ (src[-1, :3] - src[0, :3]), atol=1e-9)
    # in the body's workspace in front of the right shoulder
    assert -0.06 < motion.theta[2, 0] < 0.31 and 0.24 < motion.theta[2, 1] < 0.56


def test_windows_of_object_scenes_are_grasps_and_the_fingers_close_on_the_object():
    from generator.assets import objects
    from generator.motion.grasp import sequence_contact

    assert (cap.grasp_kind(clip_theta("joint_pos")[:, 6:]) == "power").all()
    assert (cap.grasp_kind(clip_theta("csv")[:, 6:]) == "").all()
    grasp_clip = clip_theta("joint_pos")
    free = MotionSequence(theta=clip_theta("csv"), metadata={"source": "csv"})
    theta = np.concatenate([clip_theta("csv")[:6], grasp_clip[6:]])  # a grasp from frame 6 on
    mixed = MotionSequence(theta=theta, metadata={"source": "mixed"})
    assert list(cap.window_starts(12, 2, 3, cap.grasp_kind(theta[:, 6:]))) == [6, 7, 8]
    with pytest.raises(RetargetInputError, match="every rendered frame is a grasp"):
        cap.draw_window(np.random.default_rng(0), [free], "left", 2, 3, grasp=True)
    params = objects.sample_params("can", np.random.default_rng(2))
    mesh = objects.make_object("can", params, seed=2)
    motion = cap.scene_motion(
        np.random.default_rng(1), [free, mixed], side="left", frames=2, step=3, shape_scale=np.ones(3),
        object_mesh=mesh, object_family="can", object_params=params,
    )  # fmt: skip
    info = motion.metadata["captured"]
    assert info["source"] == "mixed" and info["clip_start"] >= 6
    assert motion.grasp_type in ("power_wrap", "power_sphere", "hook") and set(motion.grasp) == {"hold"}
    pen, touch = sequence_contact(motion, mesh)
    assert pen[[0, 3]].max() <= 0.002 and touch[[0, 3]].sum(1).min() >= 3
    # the captured fingers are closed onto the object, not replaced: each finger either flexed
    # further than captured (it was clear of the object) or was opened onto its surface
    src = theta[info["clip_start"] : info["clip_start"] + 4, 6:]
    for t in (0, 3):
        got, want = motion.theta[t, 6:].reshape(5, 4), src[t].reshape(5, 4)
        closed_further = (got[:, [0, 2]] >= want[:, [0, 2]] - np.deg2rad(1)).all(1)
        assert (closed_further | touch[t]).all(), (t, np.rad2deg(got - want).round(1), touch[t])
    assert not np.allclose(motion.theta[0, 6:], motion.theta[3, 6:], atol=np.deg2rad(0.5))  # still moving
