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
from generator.scene.spec import view_stem  # noqa: E402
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


def train_rate(task: str, cfg, batch: dict, steps: int, device: torch.device | None = None) -> float:
    """Samples/s of full training steps (forward, all losses, backward, AdaDelta) on a fixed batch,
    on `device` (default: the CPU), after one untimed step."""
    mod = train_halnet if task == "halnet" else train_jornet
    from training.models import build_model

    device = device or torch.device("cpu")
    batch = {k: v.to(device) if torch.is_tensor(v) else v for k, v in batch.items()}
    model = build_model(task, cfg).train().to(device)
    opt = make_optimizer(model, cfg.optim)
    weights = mod.phases(cfg)[0].weights
    sync = torch.cuda.synchronize if device.type == "cuda" else (lambda: None)

    def step():
        loss, _ = mod.compute_loss(model, batch, weights)
        opt.zero_grad()
        loss.backward()
        opt.step()

    step()
    sync()
    t = time.perf_counter()
    for _ in range(steps):
        step()
    sync()
    return steps * len(batch["input"]) / (time.perf_counter() - t)


def loader_rate(ds: FrameDataset, n: int) -> float:
    ds[0]
    t = time.perf_counter()
    for i in range(n):
        ds[i % len(ds)]
    return n / (time.perf_counter() - t)


def sample_times(ds: FrameDataset, n: int, warmup: int) -> list[float]:
    """Seconds of each of `n` samples after `warmup` untimed ones (a worker's bank cache fills as it
    goes, as in an epoch)."""
    for i in range(warmup):
        ds[i % len(ds)]
    out = []
    for i in range(warmup, warmup + n):
        t = time.perf_counter()
        ds[i % len(ds)]
        out.append(time.perf_counter() - t)
    return out


def asset_bank_folders() -> dict:
    """data.textures / skins / backgrounds: the folders of the asset cache (`AssetStore`, the
    catalogue a build composites from), building whatever is missing as a build does."""
    from generator.assets import AssetStore

    store = AssetStore()
    kinds = {"textures": "texture", "skins": "skin", "backgrounds": "background"}
    ids = {key: store.ids(kind) for key, kind in kinds.items()}
    missing = store.missing([i for v in ids.values() for i in v])
    if missing:
        print(f"building {len(missing)} missing assets into {store.cache_dir} ...", flush=True)
        store.build(missing)
    out = {}
    for key, v in ids.items():
        if not v:
            raise SystemExit(f"the asset catalogue has no {kinds[key]} assets")
        folders = {store.location(i).parent for i in v}
        if len(folders) != 1:
            raise SystemExit(f"{kinds[key]} assets are in {len(folders)} folders, expected one")
        out[key] = str(folders.pop())
    return out


CACHE = Path.home() / ".cache" / "synthhands" / "bench_train"
"""Where the real render of `real_render_layers` is kept (rendered once)."""


def real_render_layers(w: int = 640, h: int = 480, cache: Path = CACHE) -> Path:
    """The depth camera's EXR of one real Blender render of the demo scene (hand gripping a can,
    head_centre camera, standard preset, rendered as builds do: the colour camera too, into the
    `_color.exr` beside it, and the depth camera's view as a geometry view), rendered once into
    `cache` (a minute or two on 2 cores)."""
    folder = cache / f"{w}x{h}-geometry"
    exr = folder / "render" / "head_centre" / f"{view_stem(0)}.exr"
    if exr.is_file() and exr.with_name(f"{view_stem(0, color=True)}.exr").is_file():
        return exr
    from generator.render.demo import demo_spec
    from generator.render.launcher import run_render_job
    from generator.scene.spec import save_spec

    folder.mkdir(parents=True, exist_ok=True)
    print(f"rendering the layers fixture into {folder} (once) ...", flush=True)
    spec = demo_spec(folder, frames=1, resolution=(w, h), preset="standard", camera_names=("head_centre",),
                     color_camera=True, depth_view="geometry")  # fmt: skip
    run_render_job(save_spec(spec, folder / "spec.json"))
    if not exr.is_file():
        found = [str(f) for f in sorted(Path(spec.output).rglob("*.exr"))]
        raise RuntimeError(f"the render job wrote {found}, not {exr}")
    return exr


def write_raw_dataset(root: Path, samples: int) -> tuple[Path, str]:
    """A raw-layer shard data set of `samples` samples at 640x480. The layers are one real Blender
    render of the demo scene (hand gripping a can: object, skin, forearm and background stages all
    run; `real_render_layers`), the annotations stick-hand ones (the loader's cost does not depend on
    them). Falls back to the stick hands' own layers (no object) if the render fails."""
    from generator.dataset.codec import encode_npz
    from generator.dataset.layers import validate_layers
    from generator.dataset.shards import RAW_DIR, ShardWriter, write_manifest
    from generator.render.exr import read_layers
    from training.data.stick_shards import make_sample

    layers, source = None, "stick-hand layers (no object)"
    try:
        exr = real_render_layers(640, 480)
        layers = validate_layers(read_layers(exr))
        color_layers = validate_layers(read_layers(exr.with_name(f"{view_stem(0, color=True)}.exr")))
        source = "layers of a real render (both cameras)"
    except Exception as err:  # noqa: BLE001 - report and fall back
        print(f"no real render layers ({err}); using stick-hand layers", flush=True)
    with ShardWriter(root / RAW_DIR, "shard-000000") as writer:
        for i in range(samples):
            sample = make_sample(i, 0, 640, 480, raw=True)
            if layers is not None:  # the stick sample's annotation, the real render's layers
                for entry, value in (("layers.npz", layers), ("color_layers.npz", color_layers)):
                    sample[entry] = encode_npz(dict(value), f"{sample['__key__']}.{entry}")
            writer.write(sample)
    write_manifest(root, {"generator": "bench_train", "samples": samples, "width": 640, "height": 480}, 0,
                   {"complete": True})  # fmt: skip
    return root, source


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=10, help="timed forward passes per network")
    p.add_argument("--train-steps", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="fewer timed passes (for make bench)")
    p.add_argument("--full", action="store_true", help="the default numbers of passes")
    p.add_argument("--composite-samples", type=int, default=256, help="timed on-the-fly composites")
    p.add_argument("--composite-warmup", type=int, default=16, help="untimed composites first")
    p.add_argument("--raw-samples", type=int, default=16, help="raw-layer samples in the shard")
    a = p.parse_args(argv)
    if a.quick:
        a.repeats = min(a.repeats, 5)
        a.composite_samples = min(a.composite_samples, 64)
        a.composite_warmup = min(a.composite_warmup, 8)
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
        # render once, composite many: raw layers through generator.compositing.compositor in the
        # loader, with the production bank (the asset catalogue's textures, skins and backgrounds)
        raw, layers_from = write_raw_dataset(Path(tmp) / "raw", a.raw_samples)
        bank_dirs = asset_bank_folders()
        cfg = from_dict(HALNetConfig, {"data": {"train": [str(raw)], "composite": True, **bank_dirs}})
        cds = FrameDataset(cfg.data.train, "halnet", cfg, train=True)
        from generator.compositing.bank import AugmentationBank

        bank = AugmentationBank.from_folders(**bank_dirs)  # what the loader's hook draws from
        sizes = f"{len(bank.textures)} textures, {len(bank.skins)} skins, {len(bank.backgrounds)} backgrounds"
        per = sample_times(cds, a.composite_samples, a.composite_warmup)
        rates["composite"] = len(per) / sum(per)
        q = statistics.quantiles(per, n=10)
        print(
            f"halnet compositing on the fly ({layers_from}, 640x480, real asset bank: {sizes}), one worker, "
            f"{len(per)} samples after {a.composite_warmup} warm-up: {rates['composite']:.2f} samples/s; "
            f"per sample median {1000 * statistics.median(per):.0f} ms, p10 {1000 * q[0]:.0f}, "
            f"p90 {1000 * q[-1]:.0f}, min {1000 * min(per):.0f}, max {1000 * max(per):.0f} ms",
            flush=True,
        )
        figure("halnet_composite_loader_samples_per_s_per_worker", rates["composite"], "samples/s")
        figure("halnet_composite_loader_ms_per_sample_median", 1000 * statistics.median(per), "ms")
        figure("halnet_composite_loader_ms_per_sample_p10", 1000 * q[0], "ms")
        figure("halnet_composite_loader_ms_per_sample_p90", 1000 * q[-1], "ms")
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
