"""End-to-end data set builds with the real Blender job at a tiny size: validate, kill -9 and
resume, one shard alone, bad configs, a failing render job."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from generator.dataset import shards
from generator.dataset.codec import decode_annotation

TINY = {
    "name": "tiny",
    "seed": 11,
    "groups": [
        {"sex": "female", "with_object": False, "scenes": 1},
        {"sex": "male", "with_object": True, "scenes": 1},
    ],
    "frames_per_scene": 2,
    "frame_step": 3,
    "cameras": ["head_centre", "shoulder_same"],
    "render": {"resolution": [64, 48], "preset": "draft", "samples": 2},
    "composites_per_render": 2,
    "scenes_per_shard": 1,
    "raw_layers": True,
    "backgrounds": "2",
}


def write_config(path: Path, **changes) -> Path:
    data = json.loads(json.dumps(TINY))
    data.update(changes)
    path.write_text(yaml.safe_dump(data))
    return path


def build(config: Path, out: Path, *extra, fault: str | None = None, check=True):
    env = dict(os.environ)
    env.pop("SYNTHHANDS_FAULT", None)
    if fault:
        env["SYNTHHANDS_FAULT"] = fault
    proc = subprocess.run(
        [sys.executable, "-m", "synthhands", "build", str(config), "--out", str(out), *extra],
        capture_output=True,
        text=True,
        env=env,
        start_new_session=True,  # the fault injection kills the build's whole process group
        timeout=900,
    )
    if check:
        assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def annotations(root: Path) -> dict[str, bytes]:
    out = {}
    for tar in sorted((root / "shards").glob("*.tar")):
        for sample in shards.iter_tar(tar):
            out[sample["__key__"]] = sample["json"]
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted build of the tiny config."""
    root = tmp_path_factory.mktemp("reference")
    config = write_config(root / "tiny.yaml")
    build(config, root / "data")
    return config, root / "data"


def test_tiny_build_validates(reference):
    _, data = reference
    manifest = shards.read_manifest(data)
    assert manifest["complete"] is True
    assert manifest["samples"] == 2 * 2 * 2 * 2  # scenes x frames x cameras x composites
    proc = subprocess.run(
        [sys.executable, "-m", "synthhands", "validate", str(data)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    anns = [decode_annotation(b) for b in annotations(data).values()]
    assert {a["camera"] for a in anns} == {"head_centre", "shoulder_same"}
    assert sum(a["object_id"] is not None for a in anns) == 8
    assert all(len(a["joints_3d"]) == 21 and len(a["visible"]) == 21 for a in anns)
    assert len(list((data / "logs").glob("shard-*.log"))) == 2
    assert len(list((data / "logs").glob("render-*.log"))) == 2  # one per render job, kept
    assert len(list((data / "raw").glob("*.tar"))) == 2


def shard_bytes(root: Path) -> dict[str, str]:
    """sha256 of every tar of a data set (composited and raw), by path relative to the root."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted([*(root / "shards").glob("*.tar"), *(root / "raw").glob("*.tar")])
    }


def test_kill_and_resume_gives_the_same_bytes(reference, tmp_path):
    config, data = reference
    out = tmp_path / "data"
    per_shard = 2 * 2 * 2  # frames x cameras x composites
    # killed (SIGKILL, the whole process group) 4 samples into the second shard task
    killed = build(config, out, fault=f"after-samples:{per_shard + 4}", check=False)
    assert killed.returncode != 0
    finished = shards.completed_shards(out / "shards")
    assert len(finished) == 1  # the first shard task finished ...
    partial = list((out / "shards").glob(".*.tar.partial"))
    assert len(partial) == 1 and partial[0].stat().st_size > 0  # ... the second died half written
    (done,) = finished
    done_tar = out / "shards" / f"{done}.tar"
    before = (done_tar.stat().st_ino, done_tar.stat().st_mtime_ns, shard_bytes(out))
    build(config, out)  # the same command again finishes the build
    after = shard_bytes(out)
    assert (done_tar.stat().st_ino, done_tar.stat().st_mtime_ns) == before[:2]  # not rewritten
    assert after[f"shards/{done}.tar"] == before[2][f"shards/{done}.tar"]
    assert after == shard_bytes(data)  # every shard byte, images included, as an uninterrupted build
    manifest = shards.read_manifest(out)
    assert manifest["complete"] is True and manifest["samples"] == shards.read_manifest(data)["samples"]
    assert not list((out / "shards").glob(".*")) and not list((out / "raw").glob(".*"))


def test_one_shard_alone_equals_the_full_builds(reference, tmp_path):
    config, data = reference
    out = tmp_path / "part"
    build(config, out, "--shard", "1/2")
    manifest = shards.read_manifest(out)
    assert manifest["complete"] is False and [s["name"] for s in manifest["shards"]] == ["shard-000001.tar"]
    full = shard_bytes(data)
    assert shard_bytes(out) == {k: full[k] for k in ("shards/shard-000001.tar", "raw/shard-000001.tar")}


def test_bad_config_is_named(tmp_path):
    bad = write_config(tmp_path / "bad.yaml", frames_per_scen=3)
    proc = build(bad, tmp_path / "x", check=False)
    assert proc.returncode == 2 and "frames_per_scen" in proc.stderr and "bad.yaml" in proc.stderr
    bad = write_config(tmp_path / "bad2.yaml", composites_per_render=0)
    proc = build(bad, tmp_path / "y", check=False)
    assert proc.returncode == 2 and "composites_per_render" in proc.stderr
    assert not (tmp_path / "y" / "shards").exists()


def test_full_disk_leaves_nothing_half_written(reference, tmp_path):
    config, _ = reference
    out = tmp_path / "data"
    proc = build(config, out, fault="disk-full:3", check=False)
    assert proc.returncode == 1 and "No space left on device" in proc.stderr
    assert not list((out / "shards").glob("*.tar")) and not list((out / "shards").glob(".*"))
    build(config, out)  # once there is space again, the same command finishes
    assert shards.read_manifest(out)["complete"] is True


def test_failing_render_job_leaves_nothing_half_written(tmp_path):
    # a resolution the render job accepts but Cycles cannot allocate is hard to make portable;
    # instead an HDRI path that does not exist fails inside the job
    config = write_config(tmp_path / "tiny.yaml", retries=0)
    env_cache = tmp_path / "cache"
    proc = subprocess.run(
        [sys.executable, "-c", _BROKEN_HDRI_BUILD, str(config), str(tmp_path / "data")],
        capture_output=True,
        text=True,
        timeout=900,
        env=dict(os.environ, SYNTHHANDS_TEST_CACHE=str(env_cache)),
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "render job" in proc.stderr and "shard-000000.log" in proc.stderr
    assert not list((tmp_path / "data" / "shards").glob("*.tar"))
    assert not list((tmp_path / "data" / "shards").glob(".*"))


# builds with every HDRI path pointing at a missing file, so each render job fails
_BROKEN_HDRI_BUILD = """
import sys
from generator.pipeline import build as cli
real = cli.prepare_assets
def broken(*a, **k):
    catalogue, paths = real(*a, **k)
    for hdri in catalogue["hdri"]:
        paths[hdri] = "/nonexistent/" + hdri + ".exr"
    return catalogue, paths
cli.prepare_assets = broken
sys.exit(cli.main([sys.argv[1], "--out", sys.argv[2]]))
"""


def test_test_split_build_draws_only_held_out_assets(tmp_path):
    """`split: test` (generator/dataset/splits.py): every sample's background and object texture
    is a held-out one, named in its annotation; a split with no background in the bank is refused."""
    from generator.dataset.splits import asset_split

    small = dict(groups=[{"sex": "male", "with_object": True, "scenes": 1}], frames_per_scene=1,
                 cameras=["head_centre"], raw_layers=False, split="test")  # fmt: skip
    data = tmp_path / "test"
    build(write_config(tmp_path / "test.yaml", **small), data)
    anns = [decode_annotation(b) for b in annotations(data).values()]
    assert anns and shards.read_manifest(data)["config"]["split"] == "test"
    for a in anns:
        aug = a["augmentation"]
        assert asset_split(aug["background"]["id"]) == "test", aug["background"]
        assert asset_split(aug["object_texture"]["id"]) == "test", aug["object_texture"]
    # a one-background bank holds desk-000, a held-out background: nothing for a train build
    no_train = write_config(tmp_path / "refused.yaml", **{**small, "backgrounds": "1", "split": "train"})
    proc = build(no_train, tmp_path / "refused", check=False)
    assert proc.returncode == 2 and "no background of that split" in proc.stderr
