"""Visibility on rendered poses whose answer is known, seen by the real render job: an open left
hand and a fist, both with the back of the hand (and the wrist) towards the camera."""

from pathlib import Path

import numpy as np
import pytest

import handmodel as hm
from generator.dataset.annotation import SELF_OCCLUDED, VISIBLE
from generator.dataset.calibration import SR300_DEPTH
from generator.pipeline import annotate
from generator.render.demo import hand_glb
from generator.render.exr import read_layers
from generator.render.launcher import run_render_job
from generator.scene import cameras as cams
from generator.scene.spec import CameraSpec, HandSpec, LightingSpec, RenderSpec, SceneSpec, save_spec

# hand frame -> world: fingers up (+z), the palm towards +y, so a camera at -y sees the back
R_BACK_TO_CAMERA = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
MCPS, TIPS = (5, 9, 13, 17), (8, 12, 16, 20)


def _theta(angles_deg: np.ndarray) -> np.ndarray:
    theta = np.zeros(26)
    theta[3:6] = hm.rotation_log(R_BACK_TO_CAMERA)
    theta[6:] = np.deg2rad(angles_deg)
    return hm.clip_to_limits(theta)


OPEN = np.zeros(20)
FIST = np.array([20, 20, 40, 60] + [90, 0, 100, 80] * 4, float)


@pytest.fixture(scope="module")
def labelled(tmp_path_factory):
    """(open, fist) annotations of the render seen from 0.4 m in front of the back of the hand."""
    tmp = tmp_path_factory.mktemp("poses")
    theta = np.stack([_theta(OPEN), _theta(FIST)])
    centre = hm.forward_kinematics(theta[0], side="left")[hm.ROOT]
    E = cams.look_at(centre + [0.0, -0.4, 0.0], centre)
    spec = SceneSpec(
        hand=HandSpec(mesh_path=hand_glb("left"), theta=theta.tolist()),
        cameras=[CameraSpec("cam", list(SR300_DEPTH.scaled(320, 240).params), [E.tolist()] * 2)],
        lighting=LightingSpec(strength=1.0),
        render=RenderSpec(resolution=[320, 240], preset="draft", raw_preview=False),
        output=str(tmp / "out"),
    )
    run_render_job(save_spec(spec, tmp / "spec.json"), env={"OMP_NUM_THREADS": "1"}, timeout=600)
    out = []
    for t in range(2):
        layers = read_layers(Path(spec.output) / "cam" / f"{t:06d}.exr")
        out.append(
            annotate.sample_annotation(spec, t, "cam", layers, key="x/cam/00000000", seed=0, sex="male")
        )
    return out


def test_open_hand_from_the_back_shows_every_joint(labelled):
    ann = labelled[0]
    assert ann.visible.all(), [hm.JOINT_NAMES[j] for j in np.flatnonzero(~ann.visible)]


def test_fist_from_the_back_shows_the_knuckles_and_wrist_and_hides_the_fingertips(labelled):
    ann = labelled[1]
    assert ann.visible[0]  # the wrist, its back towards the camera
    assert (ann.occlusion[list(MCPS)] == VISIBLE).all()  # the knuckles
    assert (ann.occlusion[list(TIPS)] == SELF_OCCLUDED).all()  # tucked under the curled fingers
