"""Data set tools on small synthetic data sets: validate, preview, stats, export-synthhands, export-usd."""

import json
import shutil
import tarfile

import cv2
import numpy as np
import pytest

from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.annotation import Annotation
from generator.dataset.calibration import SR300_DEPTH, Intrinsics, project
from generator.dataset.readers.synthhands import SynthHandsReader
from generator.pipeline import export_synthhands as export_cli
from generator.pipeline import export_usd as usd_cli
from generator.pipeline import preview as preview_cli
from generator.pipeline import stats as stats_cli
from generator.pipeline import validate as validate_cli
from synthhands import cli
from tests.fixtures.synthetic_dataset import draw_images, sample_annotation, write_synthetic_dataset

KEY = "scene0002/head_side/00000001"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds") / "data"
    write_synthetic_dataset(root, scenes=4, frames=3, cameras=("head_centre", "head_side"), raw=True)
    return root


@pytest.fixture
def copy(dataset, tmp_path):
    dst = tmp_path / "data"
    shutil.copytree(dataset, dst)
    return dst


def _member(tar_path, name):
    with tarfile.open(tar_path) as t:
        m = t.getmember(name)
        return m.offset_data, m.size


def _shard_of(root, key):
    for path in sh.shard_paths(root):
        if key in sh.read_sidecar(path.with_name(path.name + ".json"))["keys"]:
            return path
    raise AssertionError(key)


def _flip(path, offset):
    data = bytearray(path.read_bytes())
    data[offset] ^= 0x10
    path.write_bytes(bytes(data))


def test_validate_passes_on_a_good_data_set(dataset, capsys):
    assert cli.main(["validate", str(dataset)]) == 0
    out = capsys.readouterr().out
    assert "12 shards, 48 samples read: OK" in out


@pytest.mark.parametrize("entry", ["depth.png", "json"])
def test_validate_names_the_sample_with_a_flipped_byte(copy, capsys, entry):
    tar = _shard_of(copy, KEY)
    offset, size = _member(tar, f"{KEY}.{entry}")
    _flip(tar, offset + size // 2)
    assert validate_cli.main([str(copy)]) == 1
    out = capsys.readouterr().out
    assert f"PROBLEM {tar}: sha256 differs" in out
    assert f"PROBLEM {tar} [{KEY}]: sample bytes differ" in out
    assert out.count("PROBLEM") >= 2 and "[scene0000" not in out  # only the damaged sample is named


def test_validate_names_the_sample_with_a_damaged_member_header(copy, capsys):
    tar = _shard_of(copy, KEY)
    with tarfile.open(tar) as t:
        header = t.getmember(f"{KEY}.depth.png").offset
    _flip(tar, header + 10)  # tarfile alone would stop here silently, as at the end of the archive
    assert validate_cli.main([str(copy)]) == 1
    out = capsys.readouterr().out
    assert f"[{KEY}]: cannot read on" in out and f"damaged member header at byte {header}" in out
    assert f"samples of the sidecar not in the tar, first '{KEY}'" in out
    with pytest.raises(sh.ShardError, match="damaged member header"):
        list(sh.iter_tar(tar))


def test_validate_names_a_truncated_shard_and_the_first_lost_sample(copy, capsys):
    tar = _shard_of(copy, KEY)
    offset, _ = _member(tar, f"{KEY}.depth.png")
    tar.write_bytes(tar.read_bytes()[: offset + 100])
    assert validate_cli.main([str(copy)]) == 1
    out = capsys.readouterr().out
    assert f"PROBLEM {tar}: size {offset + 100} bytes" in out and "truncated" in out
    assert f"PROBLEM {tar} [{KEY}]: cannot read on" in out
    assert f"first '{KEY}'" in out


def test_validate_finds_missing_extra_and_leftover_files(copy, capsys):
    (copy / "shards" / "shard-000001.tar").unlink()
    (copy / "raw" / "notes.txt").write_text("x")
    (copy / "shards" / ".shard-000009.tar.partial").write_bytes(b"")
    assert validate_cli.main([str(copy)]) == 1
    out = capsys.readouterr().out
    assert "shard-000001.tar: shard listed in the manifest is missing" in out
    assert "raw/notes.txt: extra file" in out
    assert ".shard-000009.tar.partial: leftover temp file" in out


def _rewrite_one(root, key, change):
    """Re-encode sample `key` with change(images, ann) and rewrite shard, sidecar and manifest."""
    tar = _shard_of(root, key)
    samples = []
    for raw in sh.iter_tar(tar):
        raw.pop("__shard__")
        if raw["__key__"] == key:
            images, ann = codec.decode_sample(raw)
            change(images, ann)
            raw = codec.encode_sample(key, images, Annotation.from_dict(ann))
        samples.append(raw)
    with sh.ShardWriter(tar.parent, tar.name[: -len(".tar")]) as w:
        for s in samples:
            w.write(s)
    m = sh.read_manifest(root)
    sh.write_manifest(root, m["config"], m["seed"])
    return tar


def test_validate_checks_annotation_ranges(copy, capsys):
    def shift_2d(images, ann):
        ann["joints_2d"][3][0] += 2.5

    def bad_depth(images, ann):
        images["depth"][0, :5] = 1700
        images["mask"][1, 1] = 7

    def behind(images, ann):
        ann["joints_3d"][0][2] = -0.1

    tar = _rewrite_one(copy, KEY, shift_2d)
    tar2 = _rewrite_one(copy, "scene0000/head_centre/00000000", bad_depth)
    tar3 = _rewrite_one(copy, "scene0003/head_side/00000002", behind)
    assert validate_cli.main([str(copy), "--quiet"]) == 1
    out = capsys.readouterr().out
    assert f"{tar} [{KEY}]: joints_2d disagrees with the projection of joints_3d by 2.50 px (joint T2" in out
    assert "[scene0000/head_centre/00000000]: depth.png: 5 pixels outside 200-1500 mm" in out
    assert "[scene0000/head_centre/00000000]: mask.png holds label 7" in out
    assert f"{tar3} [scene0003/head_side/00000002]: joints behind the camera (z <= 0): W" in out
    assert str(tar2) in out and "samples read" not in out  # --quiet: no summary line
    assert validate_cli.main([str(copy), "--quiet", "--workers", "2"]) == 1
    assert capsys.readouterr().out == out  # the same lines in the same order from two processes


def test_validate_names_a_sample_whose_images_moved_under_its_labels(copy, capsys):
    """The labels of a sample stay; its images shift by 6 pixels (as a misaligned export or a
    wrong crop would leave them). Every label is still self-consistent, only the pixels disagree."""

    def shift(images, ann):
        for name in ("color_on_depth", "depth", "mask"):
            images[name] = np.roll(images[name], (6, 6), axis=(0, 1))

    assert validate_cli.main([str(copy), "--quiet"]) == 0
    tar = _rewrite_one(copy, KEY, shift)
    assert validate_cli.main([str(copy), "--quiet"]) == 1
    out = capsys.readouterr().out
    named = {line.split("]")[0] for line in out.splitlines()}
    assert named == {f"PROBLEM {tar} [{KEY}"}  # that sample and no other
    assert "is labelled visible but the mask shows background there" in out


def test_validate_checks_the_depth_at_visible_joints(copy, capsys):
    def deeper(images, ann):  # the surface at every joint 5 cm behind it: the joints float in front
        images["depth"][(images["mask"] > 0) & (images["depth"] > 0)] += 50

    tar = _rewrite_one(copy, KEY, deeper)
    assert validate_cli.main([str(copy), "--quiet"]) == 1
    out = capsys.readouterr().out
    assert f"{tar} [{KEY}]: joint" in out and "but the depth at its pixel is" in out


def test_validate_checks_kinematic_consistency(copy, capsys):
    def move_tip(images, ann):  # 2D still consistent, 3D no longer the skeleton's
        j = np.asarray(ann["joints_3d"])
        j[8] *= 1.01
        ann["joints_3d"] = j
        ann["joints_2d"] = project(j, Intrinsics.from_dict(ann["intrinsics"]))

    _rewrite_one(copy, KEY, move_tip)
    assert validate_cli.main([str(copy)]) == 1
    assert "joints_3d differ from forward_kinematics(theta)" in capsys.readouterr().out


def test_validate_reports_an_incomplete_build(copy, capsys):
    m = sh.read_manifest(copy)
    sh.write_manifest(copy, m["config"], m["seed"], {"complete": False, "shards_expected": 7})
    assert validate_cli.main([str(copy)]) == 1
    assert "the build is incomplete: 6 of 7 shards" in capsys.readouterr().out


def test_validate_bad_input(tmp_path, capsys):
    assert validate_cli.main([str(tmp_path / "nope")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert validate_cli.main([str(tmp_path)]) == 1
    assert "manifest.json: not found" in capsys.readouterr().out


def test_preview_sheet(dataset, tmp_path):
    out = tmp_path / "sheet.png"
    assert preview_cli.main([str(dataset), str(out), "--n", "4", "--width", "160"]) == 0
    img = cv2.imread(str(out))
    # 4 samples, 2 per row: 2 rows of (120 + 8) px, 2 cells of (3 * 160 + 8) px
    assert img.shape == (2 * 128, 2 * 488, 3)
    cell = img[4:124, 4 + 160 : 4 + 320]  # depth panel of the first sample
    assert len(np.unique(cell.reshape(-1, 3), axis=0)) > 5  # colour-mapped, not blank
    assert preview_cli.main([str(dataset), str(tmp_path / "sheet.gif")]) == 2
    # the colour camera's own images at full size (160x120 here), as they are
    assert preview_cli.main([str(dataset), str(tmp_path / "c.jpg"), "--n", "4", "--panels", "color",
                             "--width", "160"]) == 0  # fmt: skip
    assert cv2.imread(str(tmp_path / "c.jpg")).shape == (2 * 128, 2 * 168, 3)
    assert preview_cli.main([str(tmp_path), str(out)]) == 1


def test_preview_draws_the_skeleton_where_the_joints_are():
    rng = np.random.default_rng(3)
    ann = sample_annotation(
        rng, "s/c/00000000", "c", width=160, height=120, sex="male", with_object=False, seed=0
    )
    images = draw_images(ann, rng)
    images["color_on_depth"][:] = 0
    row = preview_cli.sample_row(images, codec.decode_annotation(ann.to_json()), width=160)
    u, v = np.round(ann.joints_2d[9]).astype(int)
    assert row[v - 1 : v + 2, u - 1 : u + 2].max() > 0  # middle MCP drawn at its pixel
    assert row[110:, :20].max() == 0  # far corner empty


def test_stats(dataset, tmp_path, capsys):
    out = tmp_path / "stats.json"
    assert stats_cli.main([str(dataset), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "samples: 24 in 6 shards, 4 scenes" in text and "per camera: head_centre 12, head_side 12" in text
    st = json.loads(out.read_text())
    assert st["per_object"] == {"ball": 12, "none": 12} and st["per_sex"] == {"female": 12, "male": 12}
    assert st["visibility"]["per_joint"]["W"] == 1.0 and 0 < st["visibility"]["per_joint"]["I3"] <= 1
    assert 200 <= st["depth_mm"]["min"] < st["depth_mm"]["max"] <= 1500
    assert sum(st["mask_fraction"].values()) == pytest.approx(1.0)
    assert stats_cli.main([str(tmp_path)]) == 1


def test_export_synthhands_reads_back(dataset, tmp_path, capsys):
    out = tmp_path / "SynthHands"
    args = [str(dataset), str(out), "--chunk-frames", "2", "--size", "native"]
    assert cli.main(["export-synthhands", *args]) == 0
    reader = SynthHandsReader(out)
    assert len(reader) == 24
    info = json.loads((out / "synthhands_export.json").read_text())
    assert info["cameras"] == {"head_centre": "cam01", "head_side": "cam02"}
    assert info["scenes"] == {
        "scene0000": "female_noobject/seq01",
        "scene0001": "male_noobject/seq01",
        "scene0002": "female_object/seq01",
        "scene0003": "male_object/seq01",
    }
    by_path = {v: k for k, v in info["frames"].items()}
    originals = {k: (imgs, ann) for k, imgs, ann in sh.iter_samples(dataset)}
    for i in range(len(reader)):
        frame = reader[i]
        rel = frame["ref"].stem.relative_to(out).as_posix()
        key = by_path[rel]
        imgs, ann = originals[key]
        assert frame["ref"].chunk == int(key[-8:]) // 2 + 1 and frame["ref"].frame == int(key[-8:])
        assert frame["ref"].sex == ann["sex"] and frame["ref"].with_object == (ann["object_id"] is not None)
        np.testing.assert_allclose(frame["joints_3d"], ann["joints_3d"], atol=1e-7)
        assert np.array_equal(frame["depth"], imgs["depth"]) and frame["depth"].dtype == np.uint16
        assert np.array_equal(frame["color_on_depth"], imgs["color_on_depth"])
        assert np.array_equal(frame["color"], imgs["color"])
    assert export_cli.main([str(dataset), str(out)]) == 1  # refuses to overwrite
    assert "already exists" in capsys.readouterr().err
    assert not (tmp_path / "SynthHands.partial").exists()


def test_export_synthhands_refuses_other_sizes_or_resamples_with_true_labels(dataset, tmp_path, capsys):
    """A 160x120 data set: refused without --size (public loaders assume 640x480 intrinsics); with
    --size 640x480 each joint's depth pixel under the 640x480 SR300 intrinsics holds the depth that
    the 160x120 image holds at the joint's 160x120 pixel."""
    out = tmp_path / "SynthHands"
    assert export_cli.main([str(dataset), str(out)]) == 1
    err = capsys.readouterr().err
    assert "160x120" in err and "--size 640x480" in err and "--size native" in err
    assert not out.exists() and not (tmp_path / "SynthHands.partial").exists()

    assert export_cli.main([str(dataset), str(out), "--size", "640x480"]) == 0
    info = json.loads((out / "synthhands_export.json").read_text())
    assert info["resampled_to"] == "640x480"
    assert info["intrinsics"]["head_centre"]["depth"] == SR300_DEPTH.to_dict()
    originals = {k: (imgs, ann) for k, imgs, ann in sh.iter_samples(dataset)}
    reader, stems = SynthHandsReader(out), {v: k for k, v in info["frames"].items()}
    checked = 0
    for i in range(len(reader)):
        frame = reader[i]
        imgs, ann = originals[stems[frame["ref"].stem.relative_to(out).as_posix()]]
        assert frame["depth"].shape == (480, 640) and frame["color"].shape == (480, 640, 3)
        np.testing.assert_allclose(frame["joints_3d"], ann["joints_3d"], atol=1e-7)
        j = np.asarray(ann["joints_3d"])
        small = project(j, Intrinsics.from_dict(ann["intrinsics"]))
        big = project(j, SR300_DEPTH)
        for (u, v), (U, V) in zip(small, big):
            if min(abs(u % 1 - 0.5), abs(v % 1 - 0.5)) < 0.2 or not (0 <= u < 159 and 0 <= v < 119):
                continue  # near a pixel boundary the nearest source pixel is ambiguous
            src = imgs["depth"][int(round(v)), int(round(u))]
            assert frame["depth"][int(round(V)), int(round(U))] == src
            checked += src > 0
    assert checked > 100


def test_export_synthhands_leaves_nothing_on_failure(copy, tmp_path, capsys):
    tar = _shard_of(copy, KEY)
    tar.write_bytes(tar.read_bytes()[:-2000])  # the tar still reads (zero padding), the size is wrong
    out = tmp_path / "exp"
    assert export_cli.main([str(copy), str(out)]) == 1
    assert "(truncated?)" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "exp.partial").exists()
    m = sh.read_manifest(copy)
    for e in m["shards"]:  # the same damage with the manifest patched to agree: the tar itself breaks
        if e["name"] == tar.name:
            e["size"] = tar.stat().st_size
    offset, _ = _member(tar, f"{KEY}.depth.png")
    tar.write_bytes(tar.read_bytes()[: offset + 100])
    for e in m["shards"]:
        if e["name"] == tar.name:
            e["size"] = tar.stat().st_size
    (copy / "manifest.json").write_text(json.dumps(m))
    assert export_cli.main([str(copy), str(out)]) == 1
    assert "unreadable tar" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "exp.partial").exists()


def _project_usd(stage, points, width, height):
    from pxr import Gf, Usd, UsdGeom

    cam = UsdGeom.Camera(stage.GetPrimAtPath("/World/DepthCamera")).GetCamera(Usd.TimeCode.Default())
    view, proj = cam.frustum.ComputeViewMatrix(), cam.frustum.ComputeProjectionMatrix()
    out = []
    for p in points:
        q = proj.Transform(view.Transform(Gf.Vec3d(*map(float, p))))
        out.append(((q[0] + 1) / 2 * width - 0.5, (1 - q[1]) / 2 * height - 0.5))
    return np.array(out)


def test_export_usd_opens_and_reproduces_the_camera(dataset, tmp_path):
    from pxr import Usd, UsdGeom

    out = tmp_path / "scene.usda"
    # the skinned hand needs a Blender job and the hand asset: tests/blender/test_export_usd.py
    assert cli.main(["export-usd", str(dataset), KEY, str(out), "--stride", "4", "--no-hand-mesh"]) == 0
    stage = Usd.Stage.Open(str(out))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    _, ann = codec.decode_sample(sh.find_sample(dataset, KEY))
    joints = UsdGeom.Points(stage.GetPrimAtPath("/World/Hand/Joints")).GetPointsAttr().Get()
    assert len(joints) == 21
    uv = _project_usd(stage, joints, ann["intrinsics"]["width"], ann["intrinsics"]["height"])
    np.testing.assert_allclose(uv, ann["joints_2d"], atol=0.01)  # intrinsics and pose reproduced
    bones = UsdGeom.BasisCurves(stage.GetPrimAtPath("/World/Hand/Bones"))
    assert list(bones.GetCurveVertexCountsAttr().Get()) == [2] * 20
    cloud = UsdGeom.Points(stage.GetPrimAtPath("/World/DepthPoints")).GetPointsAttr().Get()
    assert 0 < len(cloud) <= 30 * 40
    # the back-projected depth lands on its own pixel grid again
    uvc = _project_usd(stage, list(cloud)[:50], ann["intrinsics"]["width"], ann["intrinsics"]["height"])
    np.testing.assert_allclose(uvc - 4 * np.round(uvc / 4), 0, atol=0.01)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Object"))  # rebuilt from object_params
    assert "object_params" in mesh.GetPrim().GetDocumentation()
    radius = np.linalg.norm(np.asarray(mesh.GetPointsAttr().Get()), axis=1)
    np.testing.assert_allclose(radius, 0.03, rtol=0.02)  # the ball's radius, in its own frame


def test_export_usd_object_placeholder_without_mesh_or_params(copy, tmp_path):
    from pxr import Usd

    _rewrite_one(copy, KEY, lambda images, ann: ann.pop("object_params"))
    out = tmp_path / "scene.usda"
    assert usd_cli.main([str(copy), KEY, str(out), "--no-hand-mesh"]) == 0
    stage = Usd.Stage.Open(str(out))
    placeholder = stage.GetPrimAtPath("/World/ObjectPlaceholder")
    assert placeholder.IsValid() and "no mesh" in placeholder.GetDocumentation()
    assert not stage.GetPrimAtPath("/World/Object")


def test_export_usd_uses_the_object_mesh_when_present(copy, tmp_path):
    import trimesh
    from pxr import Usd, UsdGeom

    (copy / "objects").mkdir()
    trimesh.creation.icosphere(subdivisions=1, radius=0.03).export(copy / "objects" / "ball.obj")
    out = tmp_path / "scene.usda"
    assert usd_cli.main([str(copy), KEY, str(out), "--no-hand-mesh"]) == 0
    stage = Usd.Stage.Open(str(out))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Object"))
    assert len(mesh.GetPointsAttr().Get()) == 42 and "ball.obj" in mesh.GetPrim().GetDocumentation()


def test_export_usd_bad_input(dataset, tmp_path, capsys):
    assert usd_cli.main([str(dataset), "scene0099/head_side/00000001", str(tmp_path / "a.usda")]) == 1
    assert "no sample with key" in capsys.readouterr().err
    assert usd_cli.main([str(dataset), KEY, str(tmp_path / "a.usd")]) == 1
    assert usd_cli.main([str(dataset), "bad.key", str(tmp_path / "a.usda")]) == 1
    assert usd_cli.main([str(dataset), KEY, str(tmp_path / "a.usda"), "--object-mesh", "/nope.obj"]) == 1
    assert not list(tmp_path.iterdir())
