"""The demo scene (posed hand gripping a can, five egocentric cameras) and failing jobs."""

import dataclasses
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from generator.dataset.layers import JOINT_PARTS
from generator.pipeline import annotate
from generator.render.demo import demo_spec
from generator.render.exr import read_layers
from generator.render.launcher import BlenderJobError, run_render_job
from generator.scene.spec import save_spec, spec_to_dict
from handmodel import FINGERTIPS

ENV = {"OMP_NUM_THREADS": "1"}


def failing_job(path) -> str:
    """The message of the render job's failure (it must fail)."""
    with pytest.raises(BlenderJobError) as info:
        run_render_job(path, env=ENV, timeout=120)
    return str(info.value)


def make_demo(tmp_path, **kw):
    return demo_spec(tmp_path, **kw)  # assets: the session fixture in tests/conftest.py


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("demo")
    spec = make_demo(tmp, frames=1, resolution=(160, 120))
    path = save_spec(spec, tmp / "spec.json")
    run_render_job(path, env=ENV, timeout=600)
    return spec


def test_every_camera_sees_hand_and_object(rendered):
    spec = rendered
    for cam in spec.cameras:
        out = Path(spec.output) / cam.name
        assert (out / "000000.exr").is_file() and (out / "000000_raw.png").is_file()
        layers = read_layers(out / "000000.exr")
        assert layers["mask_hand"].sum() > 50, cam.name
        assert layers["mask_object"].sum() > 50, cam.name
        assert not (layers["mask_hand"] & layers["mask_object"]).any()
        d = layers["depth"][layers["mask_hand"]]
        assert 0.1 < d.min() and d.max() < 1.2, cam.name  # the hand is in the SR300 range


def test_visible_joints_sit_on_their_own_rendered_skin(rendered):
    """Every joint labelled visible projects onto the rendered skin of its own bones: at its exact
    pixel, or (tips, which end their finger on the silhouette) within one pixel."""
    spec = rendered
    total, on_own, counts = 0, 0, []
    for cam in spec.cameras:
        layers = read_layers(Path(spec.output) / cam.name / "000000.exr")
        rec = annotate.sample_annotation(spec, 0, cam.name, layers, key="demo/x/00000000", seed=0, sex="male")
        px = np.rint(rec.joints_2d).astype(int)
        part = np.pad(layers["part"], 1)
        for j in np.flatnonzero(rec.visible):
            total += 1
            u, v = px[j] + 1
            r = 1 if j in FINGERTIPS else 0
            on_own += bool(np.isin(part[v - r : v + r + 1, u - r : u + r + 1], list(JOINT_PARTS[j])).any())
        counts.append(int(rec.visible.sum()))
    assert total >= 20 and min(counts) >= 3  # the grip hides many joints behind the can, but not most
    assert on_own == total


def test_light_tree_only_where_the_scene_has_lights_of_its_own(tmp_path):
    """A build's scenes are lit by the HDRI alone, where Cycles' light tree costs CPU and changes
    nothing measurable (docs/render.md): the render job turns it off there and keeps it on for a
    scene with lights (the demo scene's area light)."""
    lit = make_demo(tmp_path / "lit", frames=1, resolution=(32, 24))
    world_only = dataclasses.replace(
        lit, output=str(tmp_path / "world" / "render"), lighting=dataclasses.replace(lit.lighting, lights=[])
    )
    assert lit.lighting.lights
    for spec, want in ((lit, "on"), (world_only, "off")):
        out = run_render_job(
            save_spec(spec, Path(spec.output).parent / "spec.json"), ["--cameras", "head_centre"], env=ENV,
            timeout=300,
        )  # fmt: skip
        assert re.findall(r"^LIGHT_TREE (\w+)$", out, re.M) == [want]


def test_render_threads_size_blenders_task_scheduler(tmp_path):
    """TBB, which Cycles and the denoiser share, sizes itself to the CPUs it sees when bpy loads;
    with fewer render threads than that its other workers spin through every render
    (docs/render.md, "Threads"). The job sizes it to `render.threads` and leaves the process free
    to run on every CPU."""
    cpus = len(os.sched_getaffinity(0))
    if cpus < 2:
        pytest.skip("one CPU: no render can have fewer threads than CPUs")
    for threads, want in ((1, 1), (0, cpus)):
        spec = make_demo(tmp_path / str(threads), frames=1, resolution=(32, 24), threads=threads)
        out = run_render_job(
            save_spec(spec, tmp_path / str(threads) / "spec.json"), ["--cameras", "head_centre"], env=ENV,
            timeout=300,
        )  # fmt: skip
        assert re.findall(r"^TBB_THREADS (\S+) CPUS (\S+)$", out, re.M) == [(str(want), str(cpus))]


def test_relative_paths_mean_what_they_mean_to_the_caller(tmp_path, monkeypatch):
    """A spec and its output given relative to the caller's working folder (as `synthhands build
    CONFIG --out data` from any folder writes them) are found and written there."""
    spec = dataclasses.replace(make_demo(tmp_path, frames=1, resolution=(32, 24)), output="relative/render")
    monkeypatch.chdir(tmp_path)
    save_spec(spec, Path("relative/spec.json"))
    run_render_job("relative/spec.json", ["--cameras", "head_centre"], env=ENV, timeout=300)
    assert (tmp_path / "relative" / "render" / "head_centre" / "000000.exr").is_file()


def test_missing_texture_fails_naming_spec_and_field(tmp_path):
    spec = make_demo(tmp_path, frames=1, resolution=(32, 24))
    spec.object.texture_path = str(tmp_path / "no_such_texture.png")
    path = save_spec(spec, tmp_path / "bad.json")
    err = failing_job(path)
    assert str(path) in err and "object.texture_path" in err and "not found" in err
    assert not Path(spec.output).exists() or not any(Path(spec.output).rglob("*.*"))


def test_broken_hand_file_fails_and_leaves_no_frame(tmp_path):
    spec = make_demo(tmp_path, frames=1, resolution=(32, 24))
    broken = tmp_path / "broken.glb"
    broken.write_bytes(b"glTF" + b"\x00" * 64)
    spec.hand.mesh_path = str(broken)
    path = save_spec(spec, tmp_path / "bad.json")
    err = failing_job(path)
    assert str(path) in err and "broken.glb" in err
    assert not any(Path(spec.output).rglob("*.exr")) and not any(Path(spec.output).rglob("*.png"))


def test_invalid_spec_fails_before_blender(tmp_path):
    spec = make_demo(tmp_path, frames=1, resolution=(32, 24))
    data = spec_to_dict(spec)
    data["render"]["samples"] = -1
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    err = failing_job(path)
    assert "render.samples" in err and str(path) in err


def test_script_entry_reads_arguments_after_double_dash(tmp_path):
    """`blender -b -P blender_scenes/render_job.py -- SPEC.json` style: script path, args after --."""
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[2] / "blender_scenes" / "render_job.py"
    missing = tmp_path / "missing.json"
    proc = subprocess.run(
        [sys.executable, str(script), "--ignored-blender-arg", "--", str(missing)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1 and f"render_job: {missing}: " in proc.stderr and "not found" in proc.stderr


def test_cli_rejects_a_bad_spec_without_starting_blender(tmp_path, capsys):
    from generator.render.cli import main

    path = tmp_path / "bad.json"
    path.write_text('{"hand": {}, "cameras": [], "output": "x"}')
    assert main([str(path)]) == 2
    assert "bad.json" in capsys.readouterr().err
