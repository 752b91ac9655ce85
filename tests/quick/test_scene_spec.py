"""Scene spec: JSON round trip, strict keys, shape and range checks naming the field."""

import json

import numpy as np
import pytest

from generator.config import ConfigError
from generator.dataset.calibration import SR300_DEPTH
from generator.scene import cameras as cams
from generator.scene.spec import (
    CameraSpec,
    HandSpec,
    LightingSpec,
    LightSpec,
    ObjectSpec,
    RenderSpec,
    SceneSpec,
    hand_frames,
    load_spec,
    object_world_poses,
    save_spec,
    spec_from_dict,
    spec_to_dict,
)
from handmodel import rest_pose_theta


def make_spec(frames=3, with_object=True) -> SceneSpec:
    theta = np.tile(rest_pose_theta((-0.1, 0.4, -0.2), (0.3, -0.2, 0.1)), (frames, 1))
    theta[:, 6] = np.linspace(0, 0.5, frames)
    rig = cams.sample_rig(np.random.default_rng(1), frames, "left")
    obj = None
    if with_object:
        pose = np.eye(4)
        pose[:3, 3] = (0.0, 0.07, 0.03)
        obj = ObjectSpec(mesh_path="/x/bottle.obj", poses=[pose.tolist()] * frames, attached_to_hand=True)
    return SceneSpec(
        hand=HandSpec(mesh_path="/x/left.glb", theta=theta.tolist()),
        object=obj,
        cameras=[
            CameraSpec(n, list(SR300_DEPTH.scaled(320, 240).params), rig[n].tolist())
            for n in cams.CAMERA_NAMES
        ],
        lighting=LightingSpec(hdri_path="/x/studio.exr", rotation=0.5, lights=[LightSpec(power=3.0)]),
        render=RenderSpec(resolution=[320, 240], preset="standard"),
        output="/tmp/out",
        seed=7,
    )


def test_json_round_trip_is_exact(tmp_path):
    spec = make_spec()
    path = save_spec(spec, tmp_path / "s.json")
    again = load_spec(path)
    assert spec_to_dict(again) == spec_to_dict(spec)
    assert np.array_equal(again.hand.theta_array, spec.hand.theta_array)
    assert np.array_equal(again.cameras[2].extrinsics_array, spec.cameras[2].extrinsics_array)
    assert again.object.attached_to_hand and again.lighting.lights[0].power == 3.0
    assert not list(tmp_path.glob(".*tmp*"))  # written under a temp name, then renamed


def test_unknown_key_and_bad_values_name_the_field(tmp_path):
    data = spec_to_dict(make_spec())
    bad = json.loads(json.dumps(data))
    bad["render"]["sample"] = 3
    with pytest.raises(ConfigError, match=r"render\.sample"):
        spec_from_dict(bad)
    bad = json.loads(json.dumps(data))
    bad["render"]["preset"] = "ultra"
    with pytest.raises(ConfigError, match=r"render\.preset"):
        spec_from_dict(bad)
    bad = json.loads(json.dumps(data))
    bad["hand"]["theta"][1] = bad["hand"]["theta"][1][:25]
    with pytest.raises(ConfigError, match=r"hand\.theta"):
        spec_from_dict(bad)
    bad = json.loads(json.dumps(data))
    bad["hand"]["theta"][0][4] = float("nan")
    with pytest.raises(ConfigError, match=r"hand\.theta"):
        spec_from_dict(bad)
    bad = json.loads(json.dumps(data))
    bad["cameras"][1]["extrinsics"] = bad["cameras"][1]["extrinsics"][:2]
    with pytest.raises(ConfigError, match=r"cameras\.head_side\.extrinsics"):
        spec_from_dict(bad)
    bad = json.loads(json.dumps(data))
    bad["cameras"][0]["intrinsics"][1] *= 1.1
    with pytest.raises(ConfigError, match="square"):
        spec_from_dict(bad)
    bad = json.loads(json.dumps(data))
    bad["object"]["poses"][0][3] = [0, 0, 1, 1]
    with pytest.raises(ConfigError, match=r"object\.poses"):
        spec_from_dict(bad)
    (tmp_path / "broken.json").write_text("{ not json")
    with pytest.raises(ConfigError, match="broken.json"):
        load_spec(tmp_path / "broken.json")
    with pytest.raises(ConfigError, match="not found"):
        load_spec(tmp_path / "missing.json")


def test_attached_object_follows_the_hand_frame():
    spec = make_spec()
    world = object_world_poses(spec)
    frames = hand_frames(spec)
    for t in range(spec.frames):
        expected = frames[t, :3, :3] @ np.array([0.0, 0.07, 0.03]) + spec.hand.theta_array[t, :3]
        assert np.allclose(world[t, :3, 3], expected)
    assert np.allclose(np.linalg.det(world[:, :3, :3]), 1.0)


def test_input_files_lists_every_asset():
    files = make_spec().input_files()
    assert files == {
        "hand.mesh_path": "/x/left.glb",
        "object.mesh_path": "/x/bottle.obj",
        "lighting.hdri_path": "/x/studio.exr",
    }


def test_denoise_prefilter_overrides_only_the_prefilter():
    data = spec_to_dict(make_spec())
    assert spec_from_dict(data).render.denoise_settings()["denoise_prefilter"] == "Fast"  # standard
    data["render"]["denoise_prefilter"] = "Accurate"
    settings = spec_from_dict(data).render.denoise_settings()
    assert settings["denoise_prefilter"] == "Accurate" and settings["denoise_quality"] == "Balanced"
    data["render"]["denoise"] = False
    assert spec_from_dict(data).render.denoise_settings() is None
    data["render"]["denoise_prefilter"] = "Best"
    with pytest.raises(ConfigError, match=r"render\.denoise_prefilter"):
        spec_from_dict(data)


def test_denoise_light_quality_overrides_only_the_light_layers():
    data = spec_to_dict(make_spec())
    settings = spec_from_dict(data).render.denoise_settings()
    assert (settings["denoise_quality"], settings["denoise_light_quality"]) == ("Balanced", "Fast")
    data["render"]["denoise_light_quality"] = "None"
    settings = spec_from_dict(data).render.denoise_settings()
    assert (settings["denoise_quality"], settings["denoise_light_quality"]) == ("Balanced", "None")
    data["render"]["denoise_light_quality"] = "Accurate"  # a prefilter, not a quality
    with pytest.raises(ConfigError, match=r"render\.denoise_light_quality"):
        spec_from_dict(data)
