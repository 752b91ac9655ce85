"""Real tiny Cycles renders: z-depth, normals, albedo vs texture, recombination, raw preview, masks."""

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from generator.dataset.calibration import SR300_DEPTH
from generator.dataset.layers import LAYER_NAMES
from generator.render.demo import checker_texture
from generator.render.exr import read_layers, recombine
from generator.render.launcher import run_render_job
from generator.scene import cameras as cams
from generator.scene.spec import (
    CameraSpec,
    HandSpec,
    LightingSpec,
    ObjectSpec,
    RenderSpec,
    SceneSpec,
    save_spec,
)
from handmodel import rest_pose_theta

W, H = 64, 48
DIST = 0.8


def hand_glb():
    from generator.render.demo import hand_glb

    return hand_glb("left")  # built by the session fixture in tests/conftest.py


def write_plane_obj(path: Path, half: float = 1.0) -> Path:
    """A square in the object's x-y plane facing +z, UVs 0..1 over it."""
    path.write_text(
        f"v {-half} {-half} 0\nv {half} {-half} 0\nv {half} {half} 0\nv {-half} {half} 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n"
    )
    return path


def plane_spec(tmp_path: Path, *, denoise: bool, samples: int = 4, half_size: float = 1.0) -> SceneSpec:
    """A camera at the origin looking along +Y at a textured plane DIST away; the hand is behind it."""
    mesh = write_plane_obj(tmp_path / "plane.obj", half_size)
    tex = checker_texture(tmp_path / "checker.png", size=64, squares=4, seed=3)
    E = cams.look_at([0, 0, 0], [0, 1, 0])
    pose = np.eye(4)
    pose[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # plane normal +z -> -y (towards the camera)
    pose[:3, 3] = (0.0, DIST, 0.0)
    theta = rest_pose_theta((0.0, -0.5, 0.0))  # behind the camera: out of view
    return SceneSpec(
        hand=HandSpec(mesh_path=hand_glb(), theta=[theta.tolist()], forearm=False),
        object=ObjectSpec(mesh_path=str(mesh), texture_path=str(tex), poses=[pose.tolist()], roughness=0.3),
        cameras=[CameraSpec("front", list(SR300_DEPTH.scaled(W, H).params), [E.tolist()])],
        lighting=LightingSpec(strength=1.0),
        render=RenderSpec(resolution=[W, H], samples=samples, denoise=denoise),
        output=str(tmp_path / "out"),
        seed=5,
    )


def render(spec: SceneSpec, tmp_path: Path) -> dict:
    path = save_spec(spec, tmp_path / "spec.json")
    run_render_job(path, env={"OMP_NUM_THREADS": "1"}, timeout=300)
    return read_layers(Path(spec.output) / spec.cameras[0].name / "000000.exr")


@pytest.fixture(scope="module")
def plane_noisy(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plane_noisy")
    spec = plane_spec(tmp, denoise=False)
    return spec, render(spec, tmp), tmp


def test_layer_keys_shapes_and_types(plane_noisy):
    _, layers, _ = plane_noisy
    assert tuple(layers) == LAYER_NAMES
    for name, arr in layers.items():
        if name.startswith("mask_"):
            assert arr.dtype == bool and arr.shape == (H, W), name
        elif name == "part":
            assert arr.dtype == np.uint8 and arr.shape == (H, W)
        else:
            assert arr.dtype == np.float32, name
            assert arr.shape[:2] == (H, W), name
    assert layers["uv"].shape == (H, W, 2) and layers["depth"].shape == (H, W)


def test_fronto_parallel_plane_has_constant_z_depth(plane_noisy):
    _, layers, _ = plane_noisy
    depth = layers["depth"]
    assert layers["mask_object"].all()  # the plane fills the view
    assert np.abs(depth - DIST).max() < 1e-3  # z-depth, not ray distance (corners would be ~5% more)
    # its normal faces the camera: -z in the OpenCV camera frame
    n = layers["normal"].reshape(-1, 3)
    assert np.allclose(n, [0, 0, -1], atol=1e-3)
    assert not layers["mask_hand"].any() and not layers["mask_forearm"].any()


def test_tilted_plane_normal_in_opencv_camera_frame(tmp_path):
    spec = plane_spec(tmp_path, denoise=False, samples=1)
    n = np.array([0.3, -1.0, 0.3]) / np.linalg.norm([0.3, -1.0, 0.3])  # world: towards camera, right, up
    x = np.cross([0.0, 0.0, 1.0], n)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(n, x), n], 1)
    pose[:3, 3] = (0.0, DIST, 0.0)
    spec.object.poses = [pose.tolist()]
    layers = render(spec, tmp_path)
    expected = np.array([0.3, -0.3, -1.0]) / np.linalg.norm([0.3, -0.3, -1.0])  # OpenCV: y down
    assert np.allclose(layers["normal"][H // 2, W // 2], expected, atol=1e-3)


def test_albedo_layer_is_the_texture_at_the_uv_layer(plane_noisy):
    spec, layers, _ = plane_noisy
    tex = np.asarray(Image.open(spec.object.texture_path).convert("RGB"), np.float64) / 255.0
    tex = np.where(tex <= 0.04045, tex / 12.92, ((tex + 0.055) / 1.055) ** 2.4)  # sRGB -> linear
    th, tw = tex.shape[:2]
    uv = layers["uv"].reshape(-1, 2)
    # the texture's row 0 is its top: v = 1
    px = np.clip(np.floor(uv[:, 0] * tw).astype(int), 0, tw - 1)
    py = np.clip(np.floor((1.0 - uv[:, 1]) * th).astype(int), 0, th - 1)
    expected = tex[py, px]
    albedo = layers["albedo"].reshape(-1, 3)
    # pixels whose footprint straddles a checker edge mix two colours: compare away from edges
    fu, fv = (uv[:, 0] * 4) % 1.0, (uv[:, 1] * 4) % 1.0
    inner = (np.minimum(fu, 1 - fu) > 0.08) & (np.minimum(fv, 1 - fv) > 0.08)
    assert inner.sum() > 0.5 * len(inner)
    err = np.abs(albedo[inner] - expected[inner])
    assert err.max() < 0.02, err.max()


def test_recombination_is_exact_without_denoising(plane_noisy):
    _, layers, _ = plane_noisy
    again = recombine(layers)
    # half-float colour layers: relative precision 2^-11
    assert np.abs(again - layers["combined"]).max() < 2e-3 * max(1.0, float(layers["combined"].max()))


def test_raw_preview_background_is_synthhands_green(tmp_path):
    # a small plane in the middle: background all around it
    spec = plane_spec(tmp_path, denoise=True, half_size=0.15)
    layers = render(spec, tmp_path)
    raw = np.asarray(Image.open(Path(spec.output) / "front" / "000000_raw.png"))
    assert raw.shape == (H, W, 3) and raw.dtype == np.uint8
    empty = layers["alpha"] == 0
    assert empty.sum() > 0.3 * empty.size
    assert (raw[empty] == (14, 255, 14)).all()
    covered = layers["alpha"] > 0.999
    assert not (raw[covered] == (14, 255, 14)).all(axis=-1).any()
    assert not list((Path(spec.output) / "front").glob(".partial/*"))
    # denoised: combined ~= recombined light layers within a stated tolerance (docs/render.md):
    # the combined image and each light layer go through separate denoiser runs
    diff = np.abs(recombine(layers) - layers["combined"])[covered]
    relative = diff.mean() / layers["combined"][covered].mean()
    print(f"denoised recombination: mean relative difference {relative:.3f}")
    assert relative < 0.15  # measured 0.08-0.10 at draft (docs/render.md)


def _high_pass_noise(img: np.ndarray, where: np.ndarray) -> float:
    """RMS of `img` (h, w, 3) less its 3x3 mean, over the `where` pixels away from the border."""
    import cv2

    detail = img - cv2.blur(img, (3, 3), borderType=cv2.BORDER_REFLECT)
    inner = cv2.erode(where.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    return float(np.sqrt(np.mean(detail[inner] ** 2)))


def test_light_layers_take_their_own_denoise_setting(tmp_path):
    layers = {}
    for quality in ("", "None"):  # the preset's, then the light layers as rendered
        folder = tmp_path / (quality or "preset")
        folder.mkdir()
        spec = plane_spec(folder, denoise=True)
        spec.render.denoise_light_quality = quality
        layers[quality] = render(spec, folder)
    covered = layers[""]["alpha"] > 0.999
    light = {q: _high_pass_noise(L["diffuse_light"], covered) for q, L in layers.items()}
    combined = {q: _high_pass_noise(L["combined"], covered) for q, L in layers.items()}
    print(f"high-pass RMS of the diffuse light {light}, of the combined image {combined}")
    assert light["None"] > 3 * light[""]  # 4 samples undenoised against denoised
    assert combined["None"] < 1.5 * combined[""]  # the combined image is denoised either way


GRAPH_SCRIPT = r"""
import json, sys
import bpy
from blender_scenes.compositor import Outputs, enable_passes
from generator.scene.spec import RenderSpec
spec = RenderSpec(preset=sys.argv[1], denoise_light_quality=sys.argv[2])
bpy.context.scene.render.engine = "CYCLES"
enable_passes(bpy.context.view_layer)
out = Outputs(bpy.context.scene, denoise=spec.denoise_settings(), exr_half=True, raw_preview=False)
nodes = [n for n in out.nt.nodes if n.bl_idname == "CompositorNodeDenoise"]
kinds = ["combined" if n.inputs["Albedo"].is_linked else "light" for n in nodes]
print("RESULT" + json.dumps(sorted((k, n.inputs["Quality"].default_value) for k, n in zip(kinds, nodes))))
"""


@pytest.mark.parametrize(
    "preset, light, want",
    [
        ("standard", "", [["combined", "Balanced"], ["light", "Fast"], ["light", "Fast"]]),
        ("standard", "Balanced", [["combined", "Balanced"], ["light", "Balanced"], ["light", "Balanced"]]),
        ("high", "", [["combined", "High"], ["light", "High"], ["light", "High"]]),
        ("draft", "None", [["combined", "Fast"]]),
    ],
)
def test_denoise_graph_takes_each_passes_quality(preset, light, want):
    import json
    import subprocess
    import sys

    from generator.render.launcher import REPO, job_environment

    proc = subprocess.run(
        [sys.executable, "-c", GRAPH_SCRIPT, preset, light],
        cwd=REPO, env=job_environment(), capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = next(x for x in proc.stdout.splitlines() if x.startswith("RESULT"))
    assert json.loads(line[len("RESULT") :]) == want
