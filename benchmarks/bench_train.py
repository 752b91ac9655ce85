"""Training-side speed: forward latency of HALNet (320x240) and JORNet (128x128) at batch 1 with 2
threads, the paper's trimmed trunk versus the full ResNet-50 in the same run; training samples/s;
data-loader samples/s of one worker (one process preparing samples from 640x480 shards).

    OMP_NUM_THREADS=2 .venv/bin/python benchmarks/bench_train.py [--repeats 10]

Prints `FIGURE name value unit` lines (collected by `make bench`) and a readable summary. The
paper (Titan X Pascal GPU): HALNet 10 ms vs 18 ms untrimmed, JORNet 6 ms vs 11 ms.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from generator.config import from_dict  # noqa: E402
from training import train_halnet, train_jornet  # noqa: E402
from training.config import HALNetConfig, JORNetConfig  # noqa: E402
from training.data.datasets import FrameDataset  # noqa: E402
from training.data.stick_shards import write_stick_dataset  # noqa: E402
from training.engine import make_optimizer  # noqa: E402
from training.models import HALNet, JORNet  # noqa: E402


def figure(name: str, value: float, unit: str) -> None:
    print(f"FIGURE {name} {value:.4g} {unit}", flush=True)


@torch.no_grad()
def latencies_ms(models: dict, repeats: int) -> dict:
    """Median forward time per model (eval mode, batch 1). The models run interleaved, one pass each
    per round, so that load from other processes on a shared machine hits all of them alike."""
    inputs = {name: torch.rand(*shape) for name, (_, shape) in models.items()}
    for name, (m, _) in models.items():
        m.eval()
        for _ in range(3):
            m(inputs[name])
    times: dict = {name: [] for name in models}
    for _ in range(repeats):
        for name, (m, _) in models.items():
            t = time.perf_counter()
            m(inputs[name])
            times[name].append(time.perf_counter() - t)
    return {name: 1000 * statistics.median(v) for name, v in times.items()}


def train_rate(task: str, cfg, batch: dict, steps: int) -> float:
    """Samples/s of full training steps (forward, all losses, backward, AdaDelta) on a fixed batch."""
    mod = train_halnet if task == "halnet" else train_jornet
    from training.models import build_model

    model = build_model(task, cfg).train()
    opt = make_optimizer(model, cfg.optim)
    weights = mod.phases(cfg)[0].weights

    def step():
        loss, _ = mod.compute_loss(model, batch, weights)
        opt.zero_grad()
        loss.backward()
        opt.step()

    step()
    t = time.perf_counter()
    for _ in range(steps):
        step()
    return steps * len(batch["input"]) / (time.perf_counter() - t)


def loader_rate(ds: FrameDataset, n: int) -> float:
    ds[0]
    t = time.perf_counter()
    for i in range(n):
        ds[i % len(ds)]
    return n / (time.perf_counter() - t)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=10, help="timed forward passes per network")
    p.add_argument("--train-steps", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="fewer timed passes (for make bench)")
    p.add_argument("--full", action="store_true", help="the default numbers of passes")
    a = p.parse_args(argv)
    if a.quick:
        a.repeats = min(a.repeats, 5)
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    print(
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, CPU, load average {os.getloadavg()}"
    )
    models = {}
    for trunk in ("trimmed", "resnet50"):
        models["halnet", trunk] = (HALNet(trunk=trunk), (1, 4, 240, 320))
        models["jornet", trunk] = (JORNet(trunk=trunk), (1, 4, 128, 128))
    # the figures use 2 threads; on a machine shared with other jobs two OpenMP threads
    # that wait for each other can be many times slower than one, so 1 thread is measured too
    lat_by_threads = {}
    for threads in dict.fromkeys((a.threads, 1)):
        torch.set_num_threads(threads)
        lat_by_threads[threads] = latencies_ms(models, a.repeats)
        for (net, trunk), ms in lat_by_threads[threads].items():
            figure(f"{net}_{trunk}_forward_b1_{threads}thread", ms, "ms")
        for net in ("halnet", "jornet"):
            ratio = lat_by_threads[threads][net, "resnet50"] / lat_by_threads[threads][net, "trimmed"]
            figure(f"{net}_untrimmed_over_trimmed_{threads}thread", ratio, "x")
    torch.set_num_threads(a.threads)
    lat = lat_by_threads[a.threads]

    with tempfile.TemporaryDirectory() as tmp:
        root = write_stick_dataset(Path(tmp) / "stick", samples=16, shard_size=8)
        rates = {}
        for task, cls, bs in (("halnet", HALNetConfig, 4), ("jornet", JORNetConfig, 8)):
            cfg = from_dict(cls, {"data": {"train": [str(root)]}})
            ds = FrameDataset(cfg.data.train, task, cfg, train=True)
            rates[task, "loader"] = loader_rate(ds, 32)
            batch = torch.utils.data.default_collate([ds[i] for i in range(bs)])
            rates[task, "train"] = train_rate(task, cfg, batch, a.train_steps)
            figure(f"{task}_train_samples_per_s_b{bs}", rates[task, "train"], "samples/s")
            figure(f"{task}_loader_samples_per_s_per_worker", rates[task, "loader"], "samples/s")
            figure(f"{task}_loader_over_train", rates[task, "loader"] / rates[task, "train"], "x")
        # render once, composite many: raw layers through generator.compositing.compositor in the loader
        raw = write_stick_dataset(Path(tmp) / "raw", samples=8, shard_size=8, raw=True)
        cfg = from_dict(HALNetConfig, {"data": {"train": [str(raw)], "composite": True}})
        rates["composite"] = loader_rate(FrameDataset(cfg.data.train, "halnet", cfg, train=True), 8)
        figure("halnet_composite_loader_samples_per_s_per_worker", rates["composite"], "samples/s")
        figure("halnet_composite_loader_over_train", rates["composite"] / rates["halnet", "train"], "x")
    print(f"load average at the end {os.getloadavg()} (other processes on the machine slow every figure)")
    for threads, lat in lat_by_threads.items():
        for net, size in (("halnet", "320x240"), ("jornet", "128x128")):
            t, f = lat[net, "trimmed"], lat[net, "resnet50"]
            print(
                f"{net} {size} batch 1, {threads} thread(s): trimmed {t:.1f} ms, full ResNet-50 {f:.1f} ms "
                f"({f / t:.2f}x)"
            )
    print(f"halnet, compositing on the fly: one loader worker {rates['composite']:.1f} samples/s")
    for task in ("halnet", "jornet"):
        lr, tr = rates[task, "loader"], rates[task, "train"]
        verdict = "one worker feeds it" if lr >= tr else "one worker does NOT feed it"
        print(f"{task}: one loader worker {lr:.1f} samples/s, training {tr:.2f} samples/s: {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
