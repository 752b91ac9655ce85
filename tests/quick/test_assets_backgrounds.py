"""Background bank without Blender: layouts, EXR conversion maths, user captures and folders."""

import json

import numpy as np
import pytest
import yaml

from generator.assets import AssetError, AssetStore, load_manifest
from generator.assets.backgrounds import (
    auto_expose,
    depth_to_mm,
    layout_sha256,
    load_background,
    scene_layout,
)
from generator.assets.images import write_png
from generator.assets.manifest import SCENE_FAMILIES
from generator.dataset.colorspace import encode_srgb8


def test_layouts_deterministic_and_distinct():
    a = scene_layout("kitchen", 3, seed=7)
    assert layout_sha256(a) == layout_sha256(scene_layout("kitchen", 3, seed=7))
    assert layout_sha256(a) != layout_sha256(scene_layout("kitchen", 4, seed=7))
    assert layout_sha256(a) != layout_sha256(scene_layout("kitchen", 3, seed=8))
    with pytest.raises(ValueError, match="scene"):
        scene_layout("beach", 0, 0)


@pytest.mark.parametrize("scene", SCENE_FAMILIES)
def test_layout_camera_is_egocentric(scene):
    for i in range(5):
        lay = scene_layout(scene, i, seed=1)
        e = np.array(lay["extrinsic"])
        assert np.allclose(e[:3, :3] @ e[:3, :3].T, np.eye(3), atol=1e-6)
        eye = -e[:3, :3].T @ e[:3, 3]
        forward = e[2, :3]  # camera z axis in world
        assert 0.1 <= eye[2] <= 0.26 and abs(eye[0]) <= 0.06  # head height above the shoulders
        assert forward[1] > 0.3 and forward[2] <= 0.01  # looking forward and (mostly) down
        assert len(lay["primitives"]) >= 5 and lay["hdri"]
        for p in lay["primitives"]:
            assert min(p["size"]) > 0


def test_depth_and_colour_conversion():
    z = np.array([[0.5, 1.2344, 1e10], [np.nan, -1.0, 70.0]], np.float32)
    assert depth_to_mm(z).tolist() == [[500, 1234, 0], [0, 0, 0]]
    assert depth_to_mm(z).dtype == np.uint16
    rgb = np.array([[[0.0, 0.0031308, 1.0], [0.5, 2.0, np.nan]]], np.float32)
    out = encode_srgb8(rgb)
    assert out.tolist() == [[[0, 10, 255], [188, 255, 0]]]
    grey = np.full((4, 4, 3), 0.01, np.float32)
    lum = auto_expose(grey, 0.2)[..., 1].mean()
    assert np.isclose(lum, 0.16)  # gain capped at 16


def _capture_folder(tmp_path, n=2, intr=None):
    root = tmp_path / "captures"
    root.mkdir()
    rng = np.random.default_rng(0)
    for i in range(n):
        write_png(root / f"f{i}_color.png", rng.integers(0, 256, (48, 64, 3), dtype=np.uint8))
        write_png(root / f"f{i}_depth.png", rng.integers(0, 3000, (48, 64), dtype=np.uint16))
    intr = intr or {"fx": 47.5, "fy": 47.5, "cx": 31.5, "cy": 23.5, "width": 64, "height": 48}
    (root / "intrinsics.json").write_text(json.dumps(intr))
    return root


def _user_manifest(tmp_path, folders):
    data = yaml.safe_load(load_manifest().path.read_text())
    data["assets"] = [a for a in data["assets"] if a["kind"] == "hand"]
    data.pop("background_bank", None)
    data["user_folders"] = folders
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_manifest(path)


def test_user_capture_folder_builds_and_verifies(tmp_path):
    root = _capture_folder(tmp_path)
    tex = tmp_path / "tex"
    tex.mkdir()
    write_png(tex / "Brick Wall.png", np.full((20, 30, 3), 100, np.uint8))
    m = _user_manifest(
        tmp_path,
        [{"kind": "background", "path": str(root), "prefix": "lab"}, {"kind": "texture", "path": str(tex)}],
    )
    store = AssetStore(tmp_path / "cache", m)
    assert store.ids("background") == ["background/lab-f0", "background/lab-f1"]
    assert store.ids("texture") == ["texture/user-brick-wall"]
    store.build(store.ids("background") + store.ids("texture"))
    colour, depth, intr = load_background(store.path("background/lab-f1"))
    # re-imaged into the SR300 depth camera at 640x480 (backgrounds.reproject_rgbd)
    assert colour.shape == (480, 640, 3) and depth.dtype == np.uint16 and intr["fx"] == 475.62
    assert store.verify(store.ids("background") + store.ids("texture")) == []
    (store.location("background/lab-f0") / "depth.png").write_bytes(b"broken")
    assert "mismatch" in store.verify(["background/lab-f0"])[0]


def test_user_capture_errors_name_the_file(tmp_path):
    root = _capture_folder(tmp_path, intr={"fx": 47.5, "fy": 47.5, "cx": 31.5, "cy": 23.5, "width": 64})
    m = _user_manifest(tmp_path, [{"kind": "background", "path": str(root)}])
    store = AssetStore(tmp_path / "cache", m)
    with pytest.raises(AssetError, match="intrinsics.json: missing keys"):
        store.build(store.ids("background"))
    assert not list((tmp_path / "cache").rglob("color.png"))
    with pytest.raises(AssetError, match="not a directory"):
        AssetStore(
            tmp_path / "c2", _user_manifest(tmp_path, [{"kind": "texture", "path": str(tmp_path / "nope")}])
        )


def test_default_bank_sizes(tmp_path):
    m = load_manifest()
    assert len(AssetStore(tmp_path, m).ids("background")) == m.background_bank.default_count
    full = AssetStore(tmp_path, m, backgrounds="full").ids("background")
    assert len(full) == 10000 and len(set(full)) == 10000
    assert len(AssetStore(tmp_path, m, backgrounds=7).ids("background")) == 7
    with pytest.raises(ValueError, match="backgrounds"):
        AssetStore(tmp_path, m, backgrounds="huge")
    e = AssetStore(tmp_path, m).entry("background/desk-000")
    assert e.pin == "build" and e.sha256 is None


def test_unrecorded_asset_is_rebuilt(tmp_path):
    """A folder left without a recorded hash (a build killed mid-way) counts as not built."""
    root = _capture_folder(tmp_path, n=1)
    m = _user_manifest(tmp_path, [{"kind": "background", "path": str(root), "prefix": "lab"}])
    store = AssetStore(tmp_path / "cache", m)
    store.build(["background/lab-f0"])
    (tmp_path / "cache" / ".hashes.json").write_text("{}")
    assert store.unrecorded(["background/lab-f0"]) == ["background/lab-f0"]
    assert list(store.build(["background/lab-f0"])) == ["background/lab-f0"]
    assert store.verify(["background/lab-f0"]) == []
