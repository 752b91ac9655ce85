"""The posed GLB rig in Blender puts every joint on handmodel's forward kinematics."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def hand_glb(side):
    from generator.render.demo import hand_glb

    return hand_glb(side)  # built by the session fixture in tests/conftest.py


@pytest.mark.parametrize("side", ["left", "right"])
def test_posed_rig_joints_equal_fk(side):
    env = dict(os.environ, PYTHONPATH=str(REPO), OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "blender_scenes.rig_check", hand_glb(side), "--side", side, "--poses", "6"]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["max_error_mm"] < 0.5
    assert result["fit_error_mm"] < 5.0  # our skeleton describes the GLB's own joints
    # no vertex flies off: the whole skin stays within a hand's reach of the root joint
    assert result["max_vertex_reach_m"] < 0.2
    # with an arm the hand ends at the wrist, inside the tube: no stub turns out of the forearm
    assert result["beyond_wrist_m"] < 0.005 and result["cut_in_tube"] < 1.0, result


def test_labelled_joints_sit_at_the_rendered_mesh_landmarks():
    """Tips at the ends of the rendered fingers, the other joints in the middle of their finger's
    cross-section (blender_scenes/landmark_check.py gives the figures per joint)."""
    env = dict(os.environ, PYTHONPATH=str(REPO), OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "blender_scenes.landmark_check", hand_glb("left"), "--poses", "6"]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-2000:]
    worst = json.loads(proc.stdout.strip().splitlines()[-1])["max_mm"]
    tips = {k: v for k, v in worst.items() if k.endswith("3")}
    assert max(tips.values()) < 2.5, tips  # the tip label is the end of the rendered finger
    for k in ("I1", "I2", "M1", "M2", "R1", "R2", "L1", "L2"):  # PIPs and DIPs: inside the finger
        assert worst[k] < 6.0, (k, worst[k])
    assert all(v < 12.0 for k, v in worst.items() if k.endswith("0") and v == v)  # MCPs: in the knuckle
