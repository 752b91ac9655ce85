"""The GPU path, measured beside the CPU in one run (benchmarks/device_check.sh runs it):

    .venv/bin/python benchmarks/device_check.py [--frames 4] [--steps 20] [--cpu-steps 3]

1. Render: the demo scene (`generator.render.demo.demo_spec`) at the standard preset, 640x480,
   one camera, `render.device` gpu and cpu: seconds per steady render (each job's first render,
   which loads kernels and builds the BVH, is reported apart).
2. Training: full HALNet (320x240) and JORNet (128x128) training steps at the paper's batch 16
   (forward, every loss, backward, AdaDelta) on CUDA and on the CPU: samples/s, and the hours
   that 45,000 iterations would take.

Where Cycles or torch sees no GPU, the GPU figures are reported as absent (exit 0): the script is
for a GPU machine and no test depends on it. Prints `FIGURE name value unit` lines.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import bench_render  # noqa: E402
import bench_train  # noqa: E402

from generator.config import from_dict  # noqa: E402
from generator.render.demo import demo_spec  # noqa: E402
from generator.render.launcher import BlenderJobError, run_render_job  # noqa: E402
from generator.scene.spec import save_spec  # noqa: E402
from training.config import HALNetConfig, JORNetConfig  # noqa: E402
from training.data.datasets import FrameDataset  # noqa: E402
from training.data.stick_shards import write_stick_dataset  # noqa: E402

PAPER_ITERATIONS, PAPER_BATCH = 45_000, 16


def figure(name: str, value: float, unit: str) -> None:
    print(f"FIGURE {name} {value:.4g} {unit}", flush=True)


def render_seconds(device: str, frames: int, folder: Path) -> tuple[float, float] | None:
    """(first, median steady) wall seconds per render of the standard 640x480 demo frame on
    `device`; None when Cycles has no such device."""
    spec = demo_spec(folder / device, frames=frames, resolution=(640, 480), preset="standard",
                     camera_names=("head_centre",), device=device)  # fmt: skip
    try:
        out = run_render_job(save_spec(spec, folder / f"spec_{device}.json"), [])
    except BlenderJobError as err:
        lines = str(err).replace(" | ", "\n").splitlines()
        why = next((ln for ln in lines if "sees no" in ln), lines[-1] if lines else "")
        print(f"render on {device}: not available ({why.strip()[:200]})")
        return None
    times = [w for w, _ in bench_render.render_timings(out)]
    used = re.search(r"^DEVICE (.+)$", out, re.M)
    print(f"render on {device}: Cycles used {used.group(1) if used else '?'}, renders {times}")
    steady = sorted(times[1:]) or times
    return times[0], steady[len(steady) // 2]


def train_rate(task: str, device: torch.device, steps: int, data: Path) -> float:
    """Samples/s of full training steps at batch 16 on `device` (bench_train's step)."""
    cls = HALNetConfig if task == "halnet" else JORNetConfig
    cfg = from_dict(cls, {"data": {"train": [str(data)]}})
    ds = FrameDataset(cfg.data.train, task, cfg, train=True)
    batch = torch.utils.data.default_collate([ds[i % len(ds)] for i in range(PAPER_BATCH)])
    return bench_train.train_rate(task, cfg, batch, steps, device)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--frames", type=int, default=4, help="renders per job (the first is reported apart)")
    p.add_argument("--steps", type=int, default=20, help="timed GPU training steps")
    p.add_argument("--cpu-steps", type=int, default=3, help="timed CPU training steps")
    p.add_argument("--skip-render", action="store_true")
    a = p.parse_args(argv)
    cuda = torch.cuda.is_available()
    gpu = torch.cuda.get_device_name(0) if cuda else "absent"
    print(f"torch {torch.__version__}, CUDA device: {gpu}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if not a.skip_render:
            for device in ("gpu", "cpu"):
                got = render_seconds(device, a.frames, tmp)
                if got:
                    figure(f"render_standard_640_{device}_first_s", got[0], "s")
                    figure(f"render_standard_640_{device}_s", got[1], "s")
        data = write_stick_dataset(tmp / "stick", samples=PAPER_BATCH, shard_size=PAPER_BATCH)
        for task in ("halnet", "jornet"):
            for name, device, steps in (("gpu", "cuda", a.steps), ("cpu", "cpu", a.cpu_steps)):
                if device == "cuda" and not cuda:
                    print(f"{task} training on the GPU: no CUDA device")
                    continue
                rate = train_rate(task, torch.device(device), steps, data)
                figure(f"{task}_train_b16_{name}_samples_per_s", rate, "samples/s")
                hours = PAPER_ITERATIONS * PAPER_BATCH / rate / 3600
                figure(f"{task}_45k_iterations_{name}_hours", hours, "h")
    return 0


if __name__ == "__main__":
    sys.exit(main())
