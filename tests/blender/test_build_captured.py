"""A tiny real build whose motion is captured: SynthHands joint_pos folder, CSV and NPZ clips
written by the tests (tests/fixtures/captured_motion.py) and the three iwer poses. The build
validates, and every annotated hand is the captured one: its joints in the hand's own frame are
the retargeted source's (mirrored to the right hand the build renders, through the camera
transform), and its wrist turns as the capture's did."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

import handmodel
from generator.dataset import shards
from generator.dataset.codec import decode_annotation
from generator.motion import captured as cap
from tests.blender.test_build import annotations, build
from tests.fixtures.captured_motion import clip_joints, clip_theta, write_captures, write_csv

FREE_KINDS = ("joint_pos", "csv", "npz", "iwer")
STEP = 3


def tiny_config(paths: dict) -> dict:
    entry = {**{k: str(v) for k, v in paths.items()}, "iwer": "iwer"}
    groups = [
        {"sex": "female", "scenes": 1, "motion": {"source": "captured", "captured": [entry[k]]}}
        for k in FREE_KINDS
    ]
    # the joint_pos clip is a power grasp in every frame: the object scene holds its object
    groups.append({"sex": "male", "with_object": True, "scenes": 1,
                   "motion": {"source": "captured", "captured": [entry["joint_pos"]]}})  # fmt: skip
    return {
        "name": "captured",
        "seed": 5,
        "groups": groups,
        "frames_per_scene": 2,
        "frame_step": STEP,
        "cameras": ["head_centre"],
        "render": {"resolution": [64, 48], "preset": "draft", "samples": 2, "color_camera": False},
        # the captures are left hands: every scene mirrors its clip
        "sampling": {"sides": ["right"]},
        "composites_per_render": 1,
        "scenes_per_shard": 5,
        "backgrounds": "2",
    }


@pytest.fixture(scope="module")
def captured_build(tmp_path_factory):
    root = tmp_path_factory.mktemp("captured")
    paths = write_captures(root / "captures")
    config = root / "captured.yaml"
    config.write_text(yaml.safe_dump(tiny_config(paths)))
    build(config, root / "data")
    return config, root / "data", paths


def source_theta(kind: str) -> np.ndarray:
    """(T, 26) at 30 Hz: the clip's known poses (fixtures), or the iwer clip's retarget."""
    if kind != "iwer":
        return clip_theta(kind)
    capture = cap.read_capture("iwer", units="auto", fps=30.0, side="left", min_frames=1)
    return cap.retarget_capture(capture).theta


def hand_local(joints: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Joints (21, 3) in the hand's own frame (wrist origin, theta's rotation)."""
    return (joints - theta[:3]) @ handmodel.rotation_matrix(theta[3:6])


def relative_turn(theta_a, theta_b) -> np.ndarray:
    return handmodel.rotation_matrix(theta_a[3:6]).T @ handmodel.rotation_matrix(theta_b[3:6])


def by_scene(data) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for raw in annotations(data).values():
        a = decode_annotation(raw)
        out.setdefault(a["scene"], []).append(a)
    return {k: sorted(v, key=lambda a: a["motion_frame"]) for k, v in sorted(out.items())}


def match_window(anns: list[dict], source: np.ndarray, fingers: bool) -> tuple[int, float, float]:
    """The clip start that best explains a scene's samples: (start, joint error mm, turn error deg).

    Joint error: the annotated joints in the hand frame against the source's angles posed on
    the annotation's skeleton as a right hand (the mirror keeps the joint angles). Turn error:
    the wrist's rotation between the rendered frames against the clip's, mirrored."""
    M = cap.MIRROR
    best = None
    for start in range(len(source) - (anns[-1]["motion_frame"])):
        err_mm, err_deg = 0.0, 0.0
        for a in anns:
            src = source[start + a["motion_frame"]].copy()
            if fingers:
                src[:6] = 0.0
                want = handmodel.forward_kinematics(
                    src, np.array(a["bone_lengths"]), side=a["side"], shape_scale=np.array(a["shape_scale"])
                )
                got = hand_local(np.array(a["joints_3d"]), np.array(a["theta"]))
                err_mm = max(err_mm, float(np.linalg.norm(got - want, axis=-1).max() * 1000))
        first, last = anns[0], anns[-1]
        got = relative_turn(np.array(first["theta_world"]), np.array(last["theta_world"]))
        s0, s1 = source[start + first["motion_frame"]], source[start + last["motion_frame"]]
        want = M @ relative_turn(s0, s1) @ M
        cos = np.clip((np.trace(got.T @ want) - 1) / 2, -1.0, 1.0)
        err_deg = float(np.rad2deg(np.arccos(cos)))
        if best is None or (err_mm, err_deg) < best[1:]:
            best = (start, err_mm, err_deg)
    return best


def test_captured_build_validates_and_follows_the_captures(captured_build):
    _, data, paths = captured_build
    proc = subprocess.run(
        [sys.executable, "-m", "synthhands", "validate", str(data)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    manifest = shards.read_manifest(data)
    assert manifest["complete"] is True and manifest["samples"] == 5 * 2
    hashes = manifest["captured_motion"]
    assert set(hashes) == {str(p) for p in paths.values()} | {"iwer"}
    assert json.loads((data / "build.json").read_text())["captured_motion"] == hashes
    assert len(list((data / "motion").glob("*.npz"))) == 4  # retargeted once each, cached

    scenes = by_scene(data)
    assert len(scenes) == 5
    for g, (scene, anns) in enumerate(scenes.items()):
        kind = FREE_KINDS[g] if g < 4 else "joint_pos"
        assert [a["motion_frame"] for a in anns] == [0, STEP]
        assert {a["side"] for a in anns} == {"right"}
        start, err_mm, err_deg = match_window(anns, source_theta(kind), fingers=g < 4)
        assert err_deg < 0.5, (scene, kind, start, err_deg)
        if g < 4:  # free hands: the captured pose itself, mm for mm
            assert err_mm < 1.0, (scene, kind, start, err_mm)
            assert all(a["object_id"] is None and a["grasp_phase"] == "none" for a in anns)
        else:  # the object scene: held rigidly in the hand through the window
            assert all(a["object_id"] and a["grasp_phase"] == "hold" for a in anns)
            held = [np.linalg.inv(hand_matrix(a["theta"])) @ np.array(a["object_pose"]) for a in anns]
            assert np.allclose(held[0], held[1], atol=1e-4)


def hand_matrix(theta) -> np.ndarray:
    H = np.eye(4)
    H[:3, :3] = handmodel.rotation_matrix(np.array(theta[3:6]))
    H[:3, 3] = theta[:3]
    return H


def test_a_changed_capture_is_refused_on_resume(captured_build, tmp_path):
    config, data, paths = captured_build
    copy = tmp_path / "data"
    subprocess.run(["cp", "-a", str(data), str(copy)], check=True)
    original = paths["csv"].read_bytes()
    try:
        write_csv(paths["csv"], clip_joints("csv") * 1.02)
        proc = build(config, copy, check=False)
    finally:
        paths["csv"].write_bytes(original)
    assert proc.returncode == 2 and "captured motion changed" in proc.stderr and "capture.csv" in proc.stderr
    proc = build(config, copy)  # restored: the finished build resumes (nothing left to do)
    assert "0 to build" in proc.stdout
