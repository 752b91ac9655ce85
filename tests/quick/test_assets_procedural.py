"""Procedural assets: deterministic bytes, manifest pins, tileable textures, watertight objects with UVs."""

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from generator.assets import AssetStore, load_manifest
from generator.assets.images import encode_png, read_png, write_png
from generator.assets.objects import (
    OBJECT_FAMILIES,
    PARAM_RANGES,
    load_mesh,
    make_object,
    sample_params,
    write_obj,
)
from generator.assets.textures import FAMILIES, make_texture

GOLDEN = Path(__file__).parent / "golden" / "assets_textures.png"


def test_png_roundtrip(tmp_path):
    rgb = np.random.default_rng(0).integers(0, 256, (7, 5, 3), dtype=np.uint8)
    depth = np.random.default_rng(1).integers(0, 65536, (4, 6), dtype=np.uint16)
    for name, a in (("rgb.png", rgb), ("depth.png", depth)):
        write_png(tmp_path / name, a)
        b = read_png(tmp_path / name)
        assert b.dtype == a.dtype and np.array_equal(a, b)
    with pytest.raises(ValueError, match="unsupported"):
        encode_png(np.zeros((2, 2), np.float32))


@pytest.mark.parametrize("family", FAMILIES)
def test_texture_deterministic_and_tileable(family):
    a = make_texture(family, seed=5, size=64)
    assert a.shape == (64, 64, 3) and a.dtype == np.uint8
    assert encode_png(a) == encode_png(make_texture(family, seed=5, size=64))
    assert not np.array_equal(a, make_texture(family, seed=6, size=64))
    assert a.std() > 3, "a texture should not be flat"
    # tileable: the jump across the wrap seam is no larger than the largest jump between two
    # neighbouring columns (rows) inside the image (a checker's cell edge may sit on the seam)
    f = a.astype(float)
    for axis in (0, 1):
        g = np.moveaxis(f, axis, 0)
        inner = np.abs(np.diff(g, axis=0)).mean(axis=(1, 2))
        seam = np.abs(g[0] - g[-1]).mean()
        assert seam <= 1.05 * inner.max() + 1.0, (axis, seam, inner.max())


def test_texture_families_are_distinct():
    imgs = [make_texture(f, seed=1, size=32).astype(float) for f in FAMILIES]
    for i in range(len(imgs)):
        for j in range(i + 1, len(imgs)):
            assert np.abs(imgs[i] - imgs[j]).mean() > 5


def test_texture_bad_input():
    with pytest.raises(ValueError, match="family"):
        make_texture("lava", 0)
    with pytest.raises(ValueError, match="size"):
        make_texture("noise", 0, size=2)


def test_golden_texture_thumbnail():
    sheet = np.concatenate(
        [make_texture(f, seed=2000 + i, size=32) for i, f in enumerate(FAMILIES[:6])], axis=1
    )
    if os.environ.get("SYNTHHANDS_ACCEPT_GOLDEN") == "1" or not GOLDEN.exists():
        if not os.environ.get("SYNTHHANDS_ACCEPT_GOLDEN") == "1":
            pytest.fail(f"golden {GOLDEN} missing; run with SYNTHHANDS_ACCEPT_GOLDEN=1 to accept")
        write_png(GOLDEN, sheet)
    assert np.array_equal(read_png(GOLDEN), sheet)


def test_manifest_pins_match_regeneration(tmp_path):
    """Pinned procedural entries regenerate to the same bytes (a few of each generator)."""
    m = load_manifest()
    store = AssetStore(tmp_path, m, backgrounds=0)
    ids = m.ids("texture")[::29] + ["texture/skimage-brick"] + m.ids("object")
    built = store.build(ids)
    for asset_id in ids:
        assert built[asset_id] == m.entry(asset_id).sha256, asset_id
    assert store.verify(ids) == []


@pytest.mark.parametrize("family", OBJECT_FAMILIES)
def test_object_bytes_do_not_depend_on_the_last_bits(family, tmp_path):
    """Another CPU's arithmetic differs in the last bits (a sign of a value near zero, above all);
    the OBJ that the manifest pins must not."""
    mesh = make_object(family, seed=0)
    shaken = mesh.copy()
    noise = np.random.default_rng(0).normal(scale=1e-13, size=mesh.vertices.shape)
    shaken.vertices = mesh.vertices + noise  # normals are recomputed from the shaken vertices
    write_obj(mesh, tmp_path / "a.obj")
    write_obj(shaken, tmp_path / "b.obj")
    assert (tmp_path / "a.obj").read_bytes() == (tmp_path / "b.obj").read_bytes()


@pytest.mark.parametrize("family", OBJECT_FAMILIES)
def test_objects_watertight_with_uvs(family):
    for seed in range(3):
        mesh = make_object(family, seed=seed)
        assert mesh.is_watertight and mesh.is_volume, (family, seed)
        uv = np.asarray(mesh.visual.uv)
        assert uv.shape == (len(mesh.vertices), 2)
        assert uv.min() >= 0 and uv.max() <= 1 and uv.std(0).min() > 0.05
        assert np.abs(mesh.center_mass).max() < 1e-6  # origin at the centre of mass
        ext = mesh.extents
        assert 0.01 < ext.max() < 0.35, ext  # metres, hand-held size
        assert mesh.volume > 0


def test_object_params():
    rng = np.random.default_rng(0)
    for family in OBJECT_FAMILIES:
        p = sample_params(family, rng)
        for name, (lo, hi) in PARAM_RANGES[family].items():
            assert lo <= p[name] <= hi
    small = make_object("ball", {"radius": 0.03})
    assert np.isclose(small.extents.max(), 0.06, atol=1e-3)
    with pytest.raises(ValueError, match="radius"):
        make_object("ball", {"radius": 2.0})
    with pytest.raises(ValueError, match="colour"):
        make_object("ball", {"colour": 1.0})
    with pytest.raises(ValueError, match="family"):
        make_object("teapot")


def test_object_obj_deterministic_and_readable(tmp_path):
    a, b = tmp_path / "a.obj", tmp_path / "b.obj"
    write_obj(make_object("mug", seed=3), a)
    write_obj(make_object("mug", seed=3), b)
    assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()
    back = load_mesh(a, units="m")  # UV seams split vertices on import; positions are shared
    assert np.asarray(back.visual.uv).shape == (len(back.vertices), 2)
    welded = trimesh.Trimesh(back.vertices, back.faces)
    assert welded.is_watertight and np.isclose(welded.volume, make_object("mug", seed=3).volume, rtol=1e-4)


@pytest.mark.parametrize("family", OBJECT_FAMILIES)
def test_object_corner_uvs_have_no_seam_spanning_faces(family):
    mesh = make_object(family, seed=2)
    uv = mesh.metadata["corner_uv"]
    assert uv.shape == (len(mesh.faces), 3, 2) and np.isfinite(uv).all()
    span = uv.max(axis=1) - uv.min(axis=1)  # (F, 2): a face wrapping around the seam would span ~1 in u
    assert span[:, 0].max() < 0.55, span[:, 0].max()
    # texel density roughly uniform: UV area per surface area varies by less than 10x over 90 % of faces
    a3 = mesh.area_faces
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    a2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) / 2
    ratio = a2[a3 > 1e-9] / a3[a3 > 1e-9]
    lo, hi = np.percentile(ratio, [5, 95])
    assert hi / max(lo, 1e-12) < 10


def test_user_meshes_with_units(tmp_path):
    box = trimesh.creation.box(extents=[100.0, 50.0, 20.0])  # millimetres
    box.export(tmp_path / "box.ply")
    box.export(tmp_path / "box.glb")
    for name in ("box.ply", "box.glb"):
        mesh = load_mesh(tmp_path / name, units="mm")
        assert np.allclose(sorted(mesh.extents), [0.02, 0.05, 0.1]), name
        assert np.asarray(mesh.visual.uv).shape == (len(mesh.vertices), 2)
    with pytest.raises(ValueError, match="units"):
        load_mesh(tmp_path / "box.ply", units="furlong")
    with pytest.raises(ValueError, match="not found"):
        load_mesh(tmp_path / "nope.obj")
    (tmp_path / "broken.ply").write_text("ply\nthis is not a mesh\n")
    with pytest.raises(ValueError, match="broken.ply"):
        load_mesh(tmp_path / "broken.ply")


def test_user_usd_mesh(tmp_path):
    from pxr import Usd, UsdGeom

    path = tmp_path / "quad.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    mesh = UsdGeom.Mesh.Define(stage, "/quad")
    mesh.CreatePointsAttr([(0, 0, 0), (10, 0, 0), (10, 20, 0), (0, 20, 0)])
    mesh.CreateFaceVertexCountsAttr([4])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
    stage.GetRootLayer().Save()
    loaded = load_mesh(path, units="cm")
    assert len(loaded.faces) == 2 and np.allclose(loaded.extents[:2], [0.1, 0.2])
    with pytest.raises(ValueError, match="metersPerUnit"):
        load_mesh(path, units="m")


def test_user_object_entry_in_manifest(tmp_path):
    from generator.assets.objects import load_asset

    box = trimesh.creation.box(extents=[10.0, 5.0, 2.0])  # centimetres
    box.export(tmp_path / "scan.ply")
    data = {
        "version": 1,
        "assets": [
            {
                "id": "object/scan",
                "kind": "object",
                "licence": "mine",
                "attribution": "me",
                "source": {"type": "user", "path": "scan.ply", "units": "cm"},
            },
            {
                "id": "object/bad",
                "kind": "object",
                "licence": "mine",
                "attribution": "me",
                "source": {"type": "user", "path": "scan.ply", "units": "parsec"},
            },
        ],
    }
    import yaml

    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data))
    from generator.assets import ManifestError

    with pytest.raises(ManifestError, match=r"assets\[1\] \(object/bad\).*units"):
        load_manifest(tmp_path / "m.yaml")
    data["assets"].pop()
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data))
    store = AssetStore(tmp_path / "cache", load_manifest(tmp_path / "m.yaml"))
    store.build()
    assert store.location("object/scan").suffix == ".ply"
    mesh = load_asset(store, "object/scan")
    assert np.allclose(sorted(mesh.extents), [0.02, 0.05, 0.1])
    assert store.verify() == []
