"""The slow tier (`make test-slow`): runs of minutes that `make test` leaves out: the tiny
ablation end to end, and HALNet learning on a real build (docs/training.md's figure)."""

import csv
import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow


def test_tiny_ablation_reports_every_row_and_resumes(tmp_path):
    from training.ablations import HALNET_VARIANTS, JORNET_VARIANTS, load, run_all

    cfg = load("tiny")
    report = run_all(cfg, tmp_path / "abl")
    text = report.read_text()
    for n in range(1, 9):
        assert f"| {n} |" in text, n
    assert "meaningless" in text and (report.parent / "results.csv").is_file()
    assert (report.parent / "tracking_s0_pck.png").is_file()
    stages = json.loads((tmp_path / "abl" / "stages.json").read_text())
    expected = {f"build_{b}" for b in ("train", "val", "test", "sequences")} | {"timing", "track_tracking_s0"}
    expected |= {f"{s}_{v}_s0" for v in (*HALNET_VARIANTS, *JORNET_VARIANTS) for s in ("train", "eval")}
    assert expected <= set(stages)
    run_all(cfg, tmp_path / "abl")  # a finished run is reused: no stage runs again
    assert json.loads((tmp_path / "abl" / "stages.json").read_text()) == stages


def synthhands(*args):
    proc = subprocess.run([sys.executable, "-m", "synthhands", *args], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]


def test_halnet_validation_error_falls_on_a_real_build(tmp_path):
    """docs/training.md: two builds of configs/demo.yaml at 160x120 (other seeds for validation),
    HALNet at quarter width, 400 iterations: the validation root error falls to well under half
    its value at iteration 50 (one run here: 45.9 px at 50 -> 12.5 px at 400 iterations)."""
    train, val, runs = tmp_path / "train", tmp_path / "val", tmp_path / "runs"
    small = ["--set", "render.resolution=[160,120]", "--set", "render.color_camera=false"]
    synthhands("build", "configs/demo.yaml", "--out", str(train), *small, "--set", "composites_per_render=4")
    synthhands("build", "configs/demo.yaml", "--out", str(val), *small, "--set", "seed=99")
    sets = [f"data.train=[{train}]", f"data.val=[{val}]", f"log.out_dir={runs}", "log.val_every=50",
            "log.tensorboard=false"]  # fmt: skip
    synthhands(
        "train", "halnet", "configs/train/halnet_cpu_small.yaml", *[a for s in sets for a in ("--set", s)]
    )
    with open(runs / "log.csv") as f:
        val_px = [float(r["root_px"]) for r in csv.DictReader(f) if r["split"] == "val" and r["root_px"]]
    assert len(val_px) >= 3 and val_px[-1] < 0.5 * val_px[0], val_px
