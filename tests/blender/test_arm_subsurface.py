"""`render.arm_subsurface`: the arm's subsurface scattering model, the hand's left as it is.

The demo scene's chest camera (the camera that sees the most of the arm), rendered with the arm's
random walk and with Burley's diffusion profile, same seeds. Burley's profile keeps more of the
green and blue light that the random walk loses inside the skin (docs/render.md, "The arm's
subsurface scattering": the arm's diffuse light 1.03x, 1.10x and 1.14x the random walk's in red,
green and blue at 1,024 samples), so it turns bluer; the geometry, and so every label, stays the
same, and the hand keeps its own light. Undenoised: the light layers' denoiser would blur the arm's
change into the hand's pixels beside it."""

import json
from pathlib import Path

import numpy as np
import pytest

from generator.config import ConfigError, load_config
from generator.pipeline.config import BuildConfig
from generator.render.demo import demo_spec
from generator.render.exr import read_layers
from generator.render.launcher import run_render_job
from generator.scene.spec import load_spec, save_spec, spec_to_dict

ENV = {"OMP_NUM_THREADS": "1"}
CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def render(tmp: Path, arm_subsurface: str) -> dict:
    spec = demo_spec(tmp, frames=1, resolution=(160, 120), camera_names=("chest",),
                     denoise=False, samples=16, arm_subsurface=arm_subsurface)  # fmt: skip
    run_render_job(save_spec(spec, tmp / "spec.json"), env=ENV, timeout=600)
    return read_layers(Path(spec.output) / "chest" / "000000.exr")


@pytest.fixture(scope="module")
def views(tmp_path_factory):
    return {m: render(tmp_path_factory.mktemp(m), m) for m in ("random_walk", "burley")}


def _blue_over_red(layers: dict, mask: np.ndarray) -> float:
    light = layers["diffuse_light"][mask].astype(np.float64).mean(0)
    return float(light[2] / light[0])


def test_burley_turns_the_arms_light_bluer_and_leaves_the_hand_and_labels(views):
    rw, bu = views["random_walk"], views["burley"]
    for k in ("depth", "mask_hand", "mask_forearm", "mask_object", "part"):
        assert np.array_equal(rw[k], bu[k]), k
    arm = rw["mask_forearm"] & (rw["alpha"] >= 1)
    hand = rw["mask_hand"] & (rw["alpha"] >= 1)
    assert arm.sum() > 500 and hand.sum() > 50
    arm_shift = _blue_over_red(bu, arm) / _blue_over_red(rw, arm)
    hand_shift = _blue_over_red(bu, hand) / _blue_over_red(rw, hand)
    assert arm_shift > 1.04
    assert abs(hand_shift - 1) < 0.02


def test_an_unknown_arm_model_is_refused_naming_the_field(tmp_path):
    spec = spec_to_dict(demo_spec(tmp_path, frames=1))
    spec["render"]["arm_subsurface"] = "christensen"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(spec))
    with pytest.raises(ConfigError, match="render.arm_subsurface"):
        load_spec(path)
    with pytest.raises(ConfigError, match="render.arm_subsurface"):
        load_config(CONFIGS / "demo.yaml", BuildConfig, {"render": {"arm_subsurface": "christensen"}})
    assert load_config(CONFIGS / "synthhands.yaml", BuildConfig).render.arm_subsurface == "random_walk"
