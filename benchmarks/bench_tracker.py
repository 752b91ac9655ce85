"""Tracker latency per stage (preprocess, HALNet, root, crop, JORNet, fit, total), eager PyTorch and
ONNX Runtime, 1 and 2 CPU threads, in ONE run, for two network sizes:

    paper   HALNet 320x240 and JORNet 128x128 at full width (the paper's networks)
    demo    160x120 frames, quarter width, 64x64 crops (what `make tracker-demo` trains)

    OMP_NUM_THREADS=2 .venv/bin/python benchmarks/bench_tracker.py [--quick] [--frames 30]

Inputs: 640x480 RGB-D frames of stick-figure hands (`training.data.stick_shards`, the
background at 0.9 m), the SR300 depth camera; the networks have random weights (latency does not
depend on them, except the fit's: on garbage joints it runs all 20 iterations). The
configurations run interleaved, one frame each per round, so that load from other processes hits
all alike; the median over frames is reported. The fit alone is also timed on oracle joints
(ground truth + 10 mm noise), GD and LM.
Prints `FIGURE name value unit` lines (collected by `make bench`) and a table.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from generator.config import from_dict, to_dict  # noqa: E402
from generator.dataset.calibration import SR300_DEPTH  # noqa: E402
from generator.dataset.codec import decode_sample  # noqa: E402
from tracker.backends import load_network  # noqa: E402
from tracker.config import FitConfig, TrackerConfig  # noqa: E402
from tracker.kinematics import Kinematics  # noqa: E402
from tracker.pipeline import STAGES, RGBDFrame, Tracker  # noqa: E402
from training.config import HALNetConfig, JORNetConfig  # noqa: E402
from training.data.stick_shards import make_sample  # noqa: E402
from training.engine import save_checkpoint  # noqa: E402
from training.models import build_model  # noqa: E402

SIZES = {
    "paper": dict(width=1.0, frame=(320, 240), crop=128),
    "demo": dict(width=0.25, frame=(160, 120), crop=64),
}


def figure(name: str, value: float, unit: str) -> None:
    print(f"FIGURE {name} {value:.4g} {unit}", flush=True)


def checkpoints(folder: Path, size: dict) -> tuple[Path, Path]:
    out = []
    for task, cls in (("halnet", HALNetConfig), ("jornet", JORNetConfig)):
        torch.manual_seed(0)
        cfg = from_dict(
            cls,
            {
                "model": {"width": size["width"]},
                "data": {
                    "frame_width": size["frame"][0],
                    "frame_height": size["frame"][1],
                    "crop_size": size["crop"],
                },
            },
        )
        path = folder / f"{task}_{size['frame'][0]}_{size['width']}.pt"
        save_checkpoint(
            path, model=build_model(task, cfg).eval().state_dict(), task=task, config=to_dict(cfg)
        )
        out.append(path)
    return out[0], out[1]


def frames(n: int) -> list[tuple[RGBDFrame, np.ndarray]]:
    """Stick-hand frames whose background (and holes) are moved to 0.9 m: with random weights the
    root lands anywhere, and every pixel must have depth for the full pipeline to run."""
    out = []
    for i in range(n):
        images, ann = decode_sample(make_sample(i, seed=3))
        d = images["depth"]
        d[(d == 0) | (d > 900)] = 900
        out.append(
            (
                RGBDFrame(images["depth"], images["color_on_depth"], SR300_DEPTH, f"f{i}"),
                np.asarray(ann["joints_3d"]),
            )
        )
    return out


def bench_pipeline(folder: Path, inputs, sizes, backends, threads) -> dict:
    trackers = {}
    for size in sizes:
        h, j = checkpoints(folder, SIZES[size])
        for backend in backends:
            for t in threads:
                cfg = TrackerConfig(backend=backend, threads=t)
                cfg.root.lost_peak = -np.inf  # random weights (maxima may be negative): never lost
                trackers[(size, backend, t)] = Tracker(
                    load_network(h, "halnet", backend, t, folder / "onnx"),
                    load_network(j, "jornet", backend, t, folder / "onnx"),
                    cfg,
                )
    times: dict = {k: [] for k in trackers}
    for tr in trackers.values():  # warm-up
        for f, _ in inputs[:3]:
            tr.step(f)
    for f, _ in inputs:
        for k, tr in trackers.items():
            r = tr.step(f)
            times[k].append([r.timings.get(s, 0.0) * 1000 for s in (*STAGES, "total")])
    return {k: np.median(np.array(v), axis=0) for k, v in times.items()}


def bench_fit(n: int) -> dict:
    """ms per frame of the kinematic fit alone (sequential, warm-started), oracle joints."""
    from tests.fixtures.oracle import NET, motion, noisy_observations

    gt = motion(n)
    obs, uv = noisy_observations(gt)
    intr = NET
    out = {}
    for method in ("gd", "lm"):
        k = Kinematics(FitConfig(method=method), "left", intr.params)
        k.step(obs[0], np.ones(21), uv[0], np.ones(21))
        t = time.perf_counter()
        for i in range(1, n):
            k.step(obs[i], np.ones(21), uv[i], np.ones(21))
        out[method] = (time.perf_counter() - t) / (n - 1) * 1000
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true")
    p.add_argument("--full", action="store_true")
    p.add_argument("--frames", type=int, default=0)
    args = p.parse_args(argv)
    n = args.frames or (12 if args.quick else 40)
    inputs = frames(n + 3)
    with tempfile.TemporaryDirectory() as d:
        res = bench_pipeline(Path(d), inputs, list(SIZES), ["torch", "onnx"], [1, 2])
    head = f"{'size':6} {'backend':7} {'thr':3} " + " ".join(f"{s:>10}" for s in (*STAGES, "total"))
    print(head)
    for (size, backend, t), row in res.items():
        print(f"{size:6} {backend:7} {t:<3} " + " ".join(f"{v:10.2f}" for v in row))
        for s, v in zip((*STAGES, "total"), row):
            figure(f"tracker_{size}_{backend}_{t}t_{s}_ms", v, "ms")
    fit = bench_fit(max(n, 30))
    for method, ms in fit.items():
        figure(f"tracker_fit_{method}_ms_per_frame", ms, "ms")
    print(
        f"fit alone (oracle joints, 20 iterations at most): GD {fit['gd']:.2f} ms, "
        f"LM {fit['lm']:.2f} ms per frame"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
