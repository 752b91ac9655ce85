"""Shard format: sample codec round trips, deterministic bytes, atomic writer, manifest."""

import dataclasses
import json
import os
import tarfile
from pathlib import Path

import numpy as np
import pytest
import webdataset as wds

from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.annotation import Annotation
from tests.fixtures.synthetic_dataset import draw_images, raw_layers, sample_annotation


def _sample(seed=0, key="scene0000/head_centre/00000000", with_object=True):
    rng = np.random.default_rng(seed)
    ann = sample_annotation(rng, key, key.split("/")[1], width=96, height=72, sex="female",
                            with_object=with_object, seed=seed)  # fmt: skip
    return ann, draw_images(ann, rng)


def _samples(n, seed=0):
    out = []
    for i in range(n):
        key = codec.make_key("scene0001", "chest", i)
        ann, images = _sample(seed + i, key)
        out.append(codec.encode_sample(key, images, ann))
    return out


def test_sample_round_trip_is_exact_for_images_and_rounded_for_floats():
    ann, images = _sample()
    enc = codec.encode_sample(ann.key, images, ann)
    assert set(enc) == {"__key__", "color.png", "color_on_depth.png", "depth.png", "mask.png", "json"}
    dec_images, dec_ann = codec.decode_sample(enc)
    for name, img in images.items():
        assert dec_images[name].dtype == img.dtype and np.array_equal(dec_images[name], img), name
    np.testing.assert_allclose(dec_ann["joints_3d"], ann.joints_3d, atol=0.6e-6)
    np.testing.assert_allclose(dec_ann["extrinsics"], ann.extrinsics, atol=0.6e-6)
    assert dec_ann["visible"] == ann.visible.tolist() and dec_ann["object_id"] == "ball"
    assert dec_ann["key"] == ann.key
    assert Annotation.from_dict(dec_ann).intrinsics == ann.intrinsics


def test_encoding_is_deterministic_and_independent_of_dict_order():
    ann, images = _sample()
    a = codec.encode_sample(ann.key, images, ann)
    shuffled = Annotation(**dict(reversed(list(dataclasses.asdict(ann).items()))))
    b = codec.encode_sample(ann.key, dict(reversed(list(images.items()))), shuffled)
    assert a == b
    assert b"-0.0," not in a["json"]  # negative zero normalised
    assert json.loads(a["json"]) == json.loads(codec.encode_annotation(json.loads(a["json"])))


@pytest.mark.parametrize("key", ["a.b/cam/00000001", "scene/cam/", "/scene", "scene//x", "sc ene/x", ""])
def test_bad_keys_are_refused(key):
    with pytest.raises(codec.SampleError, match="key"):
        codec.check_key(key)


def test_bad_annotation_and_images_name_the_field():
    ann, images = _sample()
    with pytest.raises(codec.SampleError, match="joints_3d.*NaN"):
        dataclasses.replace(ann, joints_3d=np.full((21, 3), np.nan))
    bad = dataclasses.replace(ann, augmentation={"noise": {"sigma": float("inf")}})
    with pytest.raises(codec.SampleError, match=r"json.augmentation.noise.sigma"):
        codec.encode_sample(ann.key, images, bad)
    with pytest.raises(codec.SampleError, match="depth.png: expected"):
        codec.encode_sample(ann.key, dict(images, depth=images["depth"].astype(np.float32)), ann)
    with pytest.raises(codec.SampleError, match="missing image entries"):
        codec.encode_sample(ann.key, {"depth": images["depth"]}, ann)
    with pytest.raises(codec.SampleError, match="sample key"):
        codec.encode_sample("other/cam/00000000", images, ann)


def test_raw_sample_round_trip_and_deterministic_npz():
    ann, images = _sample()
    layers = raw_layers(images)
    a = codec.encode_raw_sample(ann.key, layers, ann)
    b = codec.encode_raw_sample(ann.key, layers, ann)
    assert a["layers.npz"] == b["layers.npz"]
    back, dec_ann = codec.decode_raw_sample(a)
    assert set(back) == set(layers)
    for k, v in layers.items():  # stored as the layer contract's float32 / bool / uint8
        want = {"f": np.float32, "b": bool, "u": np.uint8}[v.dtype.kind]
        assert back[k].dtype == want and np.array_equal(back[k], v.astype(want)), k
    with np.load(__import__("io").BytesIO(a["layers.npz"])) as z:  # plain numpy reads it too
        stored = {k: z[k].dtype for k in z.files}
    # half-float layers (what the render job writes) are stored as float16; layers with values a
    # half float cannot hold (depth in metres, the fixture's combined = k/255) stay float32
    assert stored["albedo"] == np.float16 and stored["diffuse_light"] == np.float16, stored
    assert stored["depth"] == np.float32 and stored["combined"] == np.float32, stored
    with pytest.raises(codec.SampleError, match="mask_hand"):
        codec.encode_raw_sample(ann.key, dict(layers, mask_hand=layers["mask_hand"].astype(np.float32)), ann)
    with pytest.raises(codec.SampleError, match="missing layer"):
        codec.encode_raw_sample(ann.key, {"albedo": layers["albedo"]}, ann)
    assert codec.decode_raw_color_layers(a) is None


def test_raw_sample_keeps_the_colour_cameras_render():
    """A render with the colour camera keeps its layers in `color_layers.npz`, exactly, beside the
    depth camera's; a bad or cut entry is refused naming it."""
    ann, images = _sample()
    layers = raw_layers(images)
    color = {k: (v[::-1].copy() if v.ndim >= 2 else v) for k, v in layers.items()}  # another view
    s = codec.encode_raw_sample(ann.key, layers, ann, color)
    back, _ = codec.decode_raw_sample(s)
    got = codec.decode_raw_color_layers(s)
    for k in layers:
        assert np.array_equal(back[k], layers[k].astype(back[k].dtype)), k
        assert np.array_equal(got[k], color[k].astype(got[k].dtype)) and got[k].dtype == back[k].dtype, k
    with pytest.raises(codec.SampleError, match="color_layers.npz.*mask_hand"):
        codec.encode_raw_sample(ann.key, layers, ann, dict(color, mask_hand=color["alpha"]))
    cut = dict(s, **{"color_layers.npz": s["color_layers.npz"][:200]})
    with pytest.raises(codec.SampleError, match="color_layers.npz"):
        codec.decode_raw_color_layers(cut)


def _boxed_layers(rows=slice(10, 40), cols=slice(20, 70)):
    """The fixture's raw layers with every layer zero outside (rows, cols) of the 96x72 frame."""
    ann, images = _sample()
    layers = raw_layers(images)
    for k, v in layers.items():
        keep = np.zeros(v.shape[:2], bool)
        keep[rows, cols] = True
        layers[k] = np.where(keep.reshape(keep.shape + (1,) * (v.ndim - 2)), v, np.zeros((), v.dtype))
    return ann, layers


def test_raw_layers_are_stored_cut_to_their_content_and_come_back_bit_for_bit():
    ann, layers = _boxed_layers()
    layers["normal"][5, 80, 1] = -0.0  # a sign bit alone, outside the box: it must survive
    s = codec.encode_raw_sample(ann.key, layers, ann)
    with np.load(__import__("io").BytesIO(s["layers.npz"])) as z:  # plain numpy reads the cut layers
        assert z["window"].tolist() == [5, 20, 72, 96]
        assert z["albedo"].shape == (35, 61, 3) and z["mask_hand"].shape == (35, 61)
    back, _ = codec.decode_raw_sample(s)
    for k, v in layers.items():
        want = v.astype(np.float32) if v.dtype == np.float16 else v
        assert back[k].shape == v.shape and back[k].dtype == want.dtype, k
        assert back[k].tobytes() == np.ascontiguousarray(want).tobytes(), k
        assert back[k].flags.writeable, k
    assert np.signbit(back["normal"][5, 80, 1])
    empty = {k: np.zeros_like(v) for k, v in layers.items()}  # nothing rendered at all
    back, _ = codec.decode_raw_sample(codec.encode_raw_sample(ann.key, empty, ann))
    assert all(back[k].shape == v.shape and not back[k].any() for k, v in empty.items())


def test_raw_layers_written_before_the_window_still_decode():
    ann, layers = _boxed_layers()
    full = {k: v.astype(np.float32) if v.dtype == np.float16 else v for k, v in layers.items()}
    old = {"__key__": ann.key, "layers.npz": codec.encode_npz(full), "json": ann.to_json()}
    back, _ = codec.decode_raw_sample(old)
    for k, v in full.items():
        assert back[k].dtype == v.dtype and np.array_equal(back[k], v) and back[k].flags.writeable, k


def test_a_raw_window_that_does_not_fit_is_refused_naming_it():
    ann, layers = _boxed_layers()
    stored = codec._as_stored(codec.validate_layers(layers))
    for window in ([50, 20, 72, 96], [5, 20, 72], [-1, 0, 72, 96]):
        bad = {"__key__": ann.key, "layers.npz": codec.encode_npz(dict(stored, window=np.array(window))),
               "json": ann.to_json()}  # fmt: skip
        with pytest.raises(codec.SampleError, match="layers.npz.*window"):
            codec.decode_raw_sample(bad)


def test_validate_names_a_broken_colour_render_in_a_raw_sample():
    from generator.pipeline.validate import sample_problems

    ann, images = _sample()
    layers = raw_layers(images)
    good = codec.encode_raw_sample(ann.key, layers, ann, layers)
    assert sample_problems(good) == []
    bad = dict(layers, alpha=np.full_like(layers["alpha"], np.nan))
    broken = dict(good, **{"color_layers.npz": codec.encode_npz(bad)})
    assert any(p.startswith("color_layers.npz") and "alpha" in p for p in sample_problems(broken))
    cut = dict(good, **{"color_layers.npz": good["color_layers.npz"][:200]})
    assert any("color_layers.npz" in p for p in sample_problems(cut))


def test_shard_write_read_round_trip_through_webdataset(tmp_path):
    samples = _samples(3)
    with sh.ShardWriter(tmp_path, "shard-000000") as w:
        for s in samples:
            w.write(s)
    tar = tmp_path / "shard-000000.tar"
    side = json.loads((tmp_path / "shard-000000.tar.json").read_text())
    assert side["name"] == "shard-000000.tar" and side["samples"] == 3 and side["size"] == tar.stat().st_size
    assert side["keys"] == [s["__key__"] for s in samples]
    assert sh.completed_shards(tmp_path) == {"shard-000000": side}
    # webdataset splits member names into keys with slashes and extensions, as we wrote them
    got = list(wds.WebDataset(str(tar), shardshuffle=False))
    assert [g["__key__"] for g in got] == side["keys"]
    for g, s in zip(got, samples):
        assert {k: g[k] for k in s if k != "__key__"} == {k: v for k, v in s.items() if k != "__key__"}
    # and our own reader
    decoded = list(sh.iter_samples(tar))
    assert [d[0] for d in decoded] == side["keys"]
    with tarfile.open(tar) as t:
        members = t.getmembers()
    assert {(m.mtime, m.uid, m.gid, m.uname, m.gname, m.mode) for m in members} == {(0, 0, 0, "", "", 0o644)}
    assert members[0].name == "scene0001/chest/00000000.color.png"  # sorted within a sample


@pytest.mark.parametrize("cut", ["at_last_header", "inside_last_header", "before_end_marker"])
def test_a_tar_cut_short_between_members_is_named(tmp_path, cut):
    """tarfile's iteration stops silently where a file cut short lacks a member's header: the
    readers must still refuse it (else the last sample comes back without its later entries)."""
    with sh.ShardWriter(tmp_path, "s") as w:
        for sample in _samples(2):
            w.write(sample)
    tar = tmp_path / "s.tar"
    with tarfile.open(tar) as t:
        last = t.getmembers()[-1]
    end = last.offset_data + -(-last.size // tarfile.BLOCKSIZE) * tarfile.BLOCKSIZE
    at = {"at_last_header": last.offset, "inside_last_header": last.offset + 100, "before_end_marker": end}
    tar.write_bytes(tar.read_bytes()[: at[cut]])
    named = f"{tar}: unreadable tar: " + (
        "a damaged member header" if cut == "inside_last_header" else "cut short"
    )
    with pytest.raises(sh.ShardError, match=named):
        list(sh.iter_tar(tar))
    with pytest.raises(sh.ShardError, match=named):
        sh.IndexedShards._index(tar)


def test_same_samples_give_the_same_shard_bytes(tmp_path):
    for d in ("a", "b"):
        with sh.ShardWriter(tmp_path / d, "s") as w:
            for s in _samples(2, seed=5):
                w.write(s)
    assert (tmp_path / "a/s.tar").read_bytes() == (tmp_path / "b/s.tar").read_bytes()
    assert (tmp_path / "a/s.tar.json").read_bytes() == (tmp_path / "b/s.tar.json").read_bytes()


def test_interrupted_writer_leaves_nothing_and_keeps_an_older_shard(tmp_path):
    with pytest.raises(RuntimeError):
        with sh.ShardWriter(tmp_path, "s") as w:
            w.write(_samples(1)[0])
            raise RuntimeError("render job died")
    assert list(tmp_path.iterdir()) == []
    with sh.ShardWriter(tmp_path, "s") as w:
        w.write(_samples(1)[0])
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(sh.ShardError, match="written twice"):
        with sh.ShardWriter(tmp_path, "s") as w:
            w.write(_samples(1)[0])
            w.write(_samples(1)[0])
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_completed_shards_and_remove_partials(tmp_path):
    with sh.ShardWriter(tmp_path, "good") as w:
        w.write(_samples(1)[0])
    (tmp_path / ".next.tar.partial").write_bytes(b"half")
    (tmp_path / "orphan.tar").write_bytes(b"renamed, no sidecar yet")
    (tmp_path / "short.tar").write_bytes(b"x")
    (tmp_path / "short.tar.json").write_text(json.dumps({**sh.read_sidecar(tmp_path / "good.tar.json"),
                                                         "name": "short.tar"}))  # fmt: skip
    (tmp_path / "broken.tar.json").write_text("{")
    assert list(sh.completed_shards(tmp_path)) == ["good"]
    # a run owning only some shards leaves the others' files alone (another job may be writing)
    assert [p.name for p in sh.remove_partials(tmp_path, names=["orphan", "good"])] == ["orphan.tar"]
    (tmp_path / "orphan.tar").write_bytes(b"renamed, no sidecar yet")
    removed = sorted(p.name for p in sh.remove_partials(tmp_path))
    assert removed == [".next.tar.partial", "broken.tar.json", "orphan.tar", "short.tar", "short.tar.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.tar", "good.tar.json"]


def test_manifest_aggregates_sidecars(tmp_path):
    for i in range(2):
        with sh.ShardWriter(tmp_path / "shards", f"shard-{i:06d}") as w:
            for s in _samples(2, seed=10 * i):
                w.write({**s, "__key__": s["__key__"].replace("scene0001", f"scene{i:04d}")})
    m = sh.write_manifest(tmp_path, {"quality": "draft"}, 7, {"versions": {"bpy": "5.0.1"}})
    assert m["samples"] == 4 and [e["name"] for e in m["shards"]] == ["shard-000000.tar", "shard-000001.tar"]
    assert sh.read_manifest(tmp_path) == m and m["seed"] == 7 and m["config"] == {"quality": "draft"}
    assert [k for k, _, _ in sh.iter_samples(tmp_path)][-1] == "scene0001/chest/00000001"
    assert sh.find_sample(tmp_path, "scene0001/chest/00000000")["__key__"] == "scene0001/chest/00000000"
    with pytest.raises(sh.ShardError, match="no sample with key"):
        sh.find_sample(tmp_path, "scene0009/chest/00000000")
    with pytest.raises(sh.ShardError, match="clash"):
        sh.write_manifest(tmp_path, {}, 0, {"seed": 1})
    with pytest.raises(sh.ShardError, match="manifest.json: cannot write as JSON"):
        sh.write_manifest(tmp_path, {"x": float("nan")}, 0)
    assert sh.read_manifest(tmp_path) == m and not list(tmp_path.glob(".*.partial"))
    with pytest.raises(sh.ShardError, match="manifest.json: not found"):
        sh.read_manifest(tmp_path / "nowhere")
    (tmp_path / "manifest.json").write_text("[")
    with pytest.raises(sh.ShardError, match="not valid JSON"):
        sh.read_manifest(tmp_path)


def test_bad_shard_name_is_refused(tmp_path):
    with pytest.raises(sh.ShardError, match="shard name"):
        sh.ShardWriter(tmp_path, "a.b")


def test_data_set_files_are_readable_by_others(tmp_path):
    old = os.umask(0o077)  # even a strict umask leaves the data set readable
    try:
        with sh.ShardWriter(tmp_path / "shards", "shard-000000") as w:
            w.write(_samples(1)[0])
        sh.write_manifest(tmp_path, {"x": 1}, 0)
    finally:
        os.umask(old)
    for path in (tmp_path / "shards/shard-000000.tar", tmp_path / "shards/shard-000000.tar.json",
                 tmp_path / "manifest.json"):  # fmt: skip
        assert path.stat().st_mode & 0o777 == 0o644, path


_SLOW_MANIFEST_JOB = """
import sys, time
from generator.dataset import shards as sh
from tests.quick.test_shards import _samples
root, name, delay, slow = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4] == "slow"
time.sleep(delay)
with sh.ShardWriter(root + "/shards", name) as w:
    w.write(_samples(1)[0])
if slow:  # a slow file system: the manifest is written half a second after the shards were listed
    real = sh.write_json_atomic
    sh.write_json_atomic = lambda *a, **k: (time.sleep(0.5), real(*a, **k))
sh.write_manifest(root, {"x": 1}, 0)
"""


def test_concurrent_shard_jobs_never_drop_each_others_shards(tmp_path):
    """Job A lists the finished shards, then takes long to write the manifest; job B finishes its
    shard meanwhile and writes its manifest first. A's manifest must still list B's shard."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    run = [sys.executable, "-c", _SLOW_MANIFEST_JOB, str(tmp_path)]
    a = subprocess.Popen([*run, "shard-000000", "0", "slow"], cwd=root)
    b = subprocess.Popen([*run, "shard-000001", "0.25", "fast"], cwd=root)
    assert a.wait(60) == 0 and b.wait(60) == 0
    names = [s["name"] for s in sh.read_manifest(tmp_path)["shards"]]
    assert names == ["shard-000000.tar", "shard-000001.tar"]


def test_the_annotation_table_of_the_docs_states_the_schema():
    """docs/dataset_format.md section 3 lists exactly the fields of `Annotation`, required as marked."""
    import re

    text = (Path(__file__).resolve().parents[2] / "docs" / "dataset_format.md").read_text()
    section = text.split("## 3. The annotation", 1)[1].split("\n## ", 1)[0]
    documented = {}
    for row in re.findall(r"^\| (`[^|]+`) \| (\w+) \|", section, re.M):
        for name in re.findall(r"`(\w+)`", row[0]):
            documented[name] = row[1]
    schema = {f.name: f for f in Annotation.fields()}
    assert set(documented) == set(schema)
    for name, required in documented.items():
        expected = "yes" if schema[name].metadata["required"] else "no"
        if name in ("augmentation", "variant"):
            expected = "composited"
        assert required == expected, name
