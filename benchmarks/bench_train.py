"""Training-side speed: forward latency of HALNet (320x240) and JORNet (128x128) at batch 1 with 2
threads, the paper's trimmed trunk versus the full ResNet-50 in the same run; training samples/s;
data-loader samples/s of one worker (one process preparing samples from 640x480 shards).

    OMP_NUM_THREADS=2 .venv/bin/python benchmarks/bench_train.py [--repeats 10]
    .venv/bin/python benchmarks/bench_train.py --against REV [--quick]

The on-the-fly-compositing loader figure (`halnet_composite_loader_*`): one worker prepares HALNet
samples (`data.composite: true`, `FrameDataset(..., train=True)`) from a raw-layer shard whose every
sample is stored as a build stores it (`generator.dataset.codec.encode_raw_sample`, so its layer
dtypes and bytes, and the decode they cost the loader, are a build's): the layers of real
Blender renders of one frame of the demo scene (hand gripping a can, both SR300 cameras, 640x480)
from each of the five cameras in turn (`benchmarks/real_render.py: real_views`, rendered once
into ~/.cache/synthhands/bench_composite: the mix of views a build stores), the annotations
stick-hand ones, the bank the asset catalogue's.
Timed per sample after `--composite-warmup` untimed ones.

`--against REV` times only that loader, in this tree and in git revision REV (exported into a
temporary folder) in ONE run: one worker process per tree, each writing its shard with its own
tree's codec (each tree reads what its own build writes) from the same cached render; the workers
run side by side, one per CPU, swapped round by round, so that load from other processes hits both
alike. Prints samples/s, per-sample median / p10 / p90 and the raw bytes per sample of each tree,
and the ratios this tree / REV (the speed-up: the median of the samples' paired ratios); skips the
rest of the benchmark.

Prints `FIGURE name value unit` lines (collected by `make bench`) and a readable summary. The
paper (Titan X Pascal GPU): HALNet 10 ms vs 18 ms untrimmed, JORNet 6 ms vs 11 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
if __name__ == "__main__" and len(sys.argv) > 2 and sys.argv[1] == "--loader-worker":
    sys.path.insert(0, sys.argv[2])  # the code tree this worker measures, before generator loads
else:
    sys.path.insert(0, str(REPO))

from real_render import bank_folders, real_views  # noqa: E402
from revisions import export, one_round, pin_side_by_side, require_tree  # noqa: E402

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


def write_raw_dataset(root: Path, samples: int) -> tuple[Path, str, int]:
    """A raw-layer shard data set of `samples` samples at 640x480, each stored as a build stores
    it (`encode_raw_sample`: the on-disk dtypes and layout of this process's `generator`). The
    layers are real Blender renders of one frame of the demo scene (hand gripping a can: object,
    skin, forearm and background stages all run) from each of the five cameras, sample i taking
    camera i % 5 (`real_render.real_views`: the mix of views a build stores), the annotations
    stick-hand ones (the loader's cost does not depend on them). Falls back to the stick hands'
    own layers (no object) if the render fails. Returns (root, where the layers came from, the
    mean bytes of a sample's layer entries: layers.npz + color_layers.npz)."""
    from generator.dataset.annotation import Annotation
    from generator.dataset.codec import decode_annotation, encode_raw_sample
    from generator.dataset.layers import validate_layers
    from generator.dataset.shards import RAW_DIR, ShardWriter, write_manifest
    from generator.render.exr import read_layers
    from training.data.stick_shards import make_sample

    views, source = [], "stick-hand layers (no object)"
    try:
        for depth_exr, color_exr in real_views(640, 480):
            views.append((validate_layers(read_layers(depth_exr)), validate_layers(read_layers(color_exr))))
        source = "layers of real renders (both SR300 cameras, the five views)"
    except Exception as err:  # noqa: BLE001 - report and fall back
        print(f"no real render layers ({err}); using stick-hand layers", flush=True)
        views = []
    raw_bytes = 0
    with ShardWriter(root / RAW_DIR, "shard-000000") as writer:
        for i in range(samples):
            sample = make_sample(i, 0, 640, 480, raw=True)  # already a build's sample: stick layers
            if views:  # the stick sample's annotation, a real render's layers
                key = sample["__key__"]
                annotation = Annotation.from_dict(decode_annotation(sample["json"], key))
                layers, color_layers = views[i % len(views)]
                sample = encode_raw_sample(key, layers, annotation, color_layers)
            # every entry but the annotation: what the layers cost on disk
            raw_bytes += sum(len(v) for k, v in sample.items() if k not in ("__key__", "json"))
            writer.write(sample)
    raw_bytes //= max(samples, 1)
    write_manifest(root, {"generator": "bench_train", "samples": samples, "width": 640, "height": 480}, 0,
                   {"complete": True})  # fmt: skip
    return root, source, raw_bytes


def composite_dataset(raw: Path, bank_dirs: dict):
    """The HALNet training set that composites `raw`'s layers on the fly with the bank in
    `bank_dirs` (data.textures / skins / backgrounds), as a training run configures it; imported
    from this process's tree (a `--loader-worker`'s)."""
    from generator.config import from_dict
    from training.config import HALNetConfig
    from training.data.datasets import FrameDataset

    cfg = from_dict(HALNetConfig, {"data": {"train": [str(raw)], "composite": True, **bank_dirs}})
    return FrameDataset(cfg.data.train, "halnet", cfg, train=True)


def loader_worker(tree: str, bank_dirs: dict, warmup: int, raw_samples: int, threads: int) -> None:
    """`--against`'s worker for the code tree `tree`: writes its raw shard with the tree's own codec,
    builds the compositing loader with the bank in `bank_dirs` (`real_render.bank_folders`, given by the
    main process: the same asset files for both trees, whose manifest is not in an exported tree),
    warms it up (`warmup` samples), prints `ready BYTES SOURCE` (BYTES: a sample's layer entries
    on disk, the mean), then serves lines `N` on stdin: times the next N samples and prints their
    seconds as one line of N floats."""
    import generator
    import training

    require_tree(tree, generator, training)  # sys.path[0] is `tree` (set before any import)
    torch.set_num_threads(threads)
    with tempfile.TemporaryDirectory() as tmp:
        raw, source, raw_bytes = write_raw_dataset(Path(tmp) / "raw", raw_samples)
        ds = composite_dataset(raw, bank_dirs)
        i = 0  # both trees prepare the same samples (seeded per index), in the same order
        for _ in range(warmup):
            ds[i % len(ds)]
            i += 1
        print(f"ready {raw_bytes} {source}", flush=True)
        for line in sys.stdin:
            times = []
            for _ in range(int(line)):
                t = time.perf_counter()
                ds[i % len(ds)]
                times.append(time.perf_counter() - t)
                i += 1
            print(" ".join(f"{x:.6f}" for x in times), flush=True)


def _reply(name: str, proc: subprocess.Popen, ready: bool = False) -> list:
    """The next protocol line of worker `name`: `ready BYTES SOURCE` split in three, or the floats
    of a timing line; other lines (what the tree's code prints, e.g. while it builds assets) are
    passed on."""
    for line in proc.stdout:
        parts = line.split()
        if ready and parts[:1] == ["ready"]:
            return line.strip().split(maxsplit=2)
        if not ready and parts:
            try:
                return [float(x) for x in parts]
            except ValueError:
                pass
        print(f"[{name}] {line}", end="", flush=True)
    raise SystemExit(f"the loader worker for {name} failed (exit {proc.wait()})")


def loader_stats(per: list[float]) -> dict:
    """per: seconds of each sample -> samples/s and the median / p10 / p90 in ms."""
    q = statistics.quantiles(per, n=10)
    ms = {"median": 1000 * statistics.median(per), "p10": 1000 * q[0], "p90": 1000 * q[-1]}
    return {"rate": len(per) / sum(per), **ms}


def against(rev: str, a: argparse.Namespace) -> None:
    """The compositing loader of this tree against git revision `rev`'s: one worker per tree,
    6 rounds of 16 samples each (`--quick`: 4 of 8), the two workers side by side, one per CPU,
    swapped every round, so that whatever slows the host slows both (taking turns, this host's
    slow phases, seconds long, and a waiting worker's cold start fall on one tree more than the
    other: the compositor's benchmark read 0.78-1.07x for a tree against itself); with one CPU
    they take turns, which goes first alternating from round to round."""
    rounds, n = (4, 8) if a.quick else (6, 16)  # even: each tree as often on each CPU
    try:  # once, here: the workers find it cached rather than both rendering it
        real_views(640, 480)
    except Exception as err:  # noqa: BLE001 - the workers fall back to stick-hand layers
        print(f"no real render ({err}); the workers use stick-hand layers", flush=True)
    bank = json.dumps(bank_folders())  # builds what is missing once, before the workers start
    with tempfile.TemporaryDirectory() as tmp:
        rev_tree = export(rev, Path(tmp) / "rev", ("generator", "handmodel", "training"))
        trees = {"this": str(REPO), "rev": str(rev_tree)}
        cwd = Path(tmp) / "cwd"  # neither tree's folder, so that nothing is imported from the cwd
        cwd.mkdir()
        # one thread each: the two workers run side by side, one per CPU
        args = ["--composite-warmup", str(a.composite_warmup), "--raw-samples", str(a.raw_samples),
                "--threads", "1", "--bank", bank]  # fmt: skip
        procs = {
            name: subprocess.Popen(
                [sys.executable, __file__, "--loader-worker", tree, *args],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
                cwd=cwd,
            )
            for name, tree in trees.items()
        }
        try:
            info = {name: _reply(name, p, ready=True) for name, p in procs.items()}
            per: dict = {name: [] for name in procs}

            def ask(name: str) -> None:
                procs[name].stdin.write(f"{n}\n")
                procs[name].stdin.flush()

            def answer(name: str) -> None:
                per[name].extend(_reply(name, procs[name]))

            for r in range(rounds):
                side_by_side = pin_side_by_side([p.pid for p in procs.values()], r)  # one CPU each
                one_round(list(procs)[:: 1 if r % 2 == 0 else -1], ask, answer, side_by_side)
        finally:
            for p in procs.values():
                p.stdin.close()
                p.wait()
    stats = {name: loader_stats(v) for name, v in per.items()}
    this, base = stats["this"], stats["rev"]
    print(f"halnet compositing on the fly, 640x480, catalogue bank, one worker per tree, {rounds} "
          f"rounds of {n} samples side by side after {a.composite_warmup} warm-up, load average "
          f"{os.getloadavg()}:")  # fmt: skip
    for name, label in (("this", "this tree"), ("rev", rev)):
        s, (_, nbytes, source) = stats[name], info[name]
        print(f"  {label}: {s['rate']:.2f} samples/s; per sample median {s['median']:.0f} ms, p10 "
              f"{s['p10']:.0f}, p90 {s['p90']:.0f}; raw layers {int(nbytes) / 2**20:.2f} MiB per "
              f"sample ({source})")  # fmt: skip
    # both trees prepare the same samples in the same order, side by side: sample i's two times
    # met the same load, and their ratio cancels what the sample itself costs (a first decode)
    paired = [b / t for t, b in zip(per["this"], per["rev"])]
    q = statistics.quantiles(paired, n=4)
    print(f"  this tree / {rev}: median per sample {this['median'] / base['median']:.2f}x, samples/s "
          f"{this['rate'] / base['rate']:.2f}x; speed-up, the median of the samples' paired ratios "
          f"({rev} / this tree): {statistics.median(paired):.2f}x "
          f"(quartiles {q[0]:.2f}-{q[2]:.2f})")  # fmt: skip
    for name, s in stats.items():
        figure(f"halnet_composite_loader_ms_per_sample_median_{name}", s["median"], "ms")
    figure("halnet_composite_loader_speedup_against_rev", statistics.median(paired), "x")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=10, help="timed forward passes per network")
    p.add_argument("--train-steps", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="fewer timed passes (for make bench)")
    p.add_argument("--full", action="store_true", help="the default numbers of passes")
    p.add_argument("--composite-samples", type=int, default=256, help="timed on-the-fly composites")
    p.add_argument("--composite-warmup", type=int, default=16, help="untimed composites first")
    p.add_argument("--raw-samples", type=int, default=20, help="raw samples in the shard (4 per view)")
    p.add_argument("--against", metavar="REV", help="only the compositing loader, this tree vs git REV")
    p.add_argument("--loader-worker", metavar="TREE", help=argparse.SUPPRESS)  # --against's workers
    p.add_argument("--bank", type=json.loads, help=argparse.SUPPRESS)  # their bank folders (JSON)
    a = p.parse_args(argv)
    if a.quick:
        a.repeats = min(a.repeats, 5)
        a.composite_samples = min(a.composite_samples, 64)
        a.composite_warmup = min(a.composite_warmup, 8)
    if a.loader_worker:
        loader_worker(a.loader_worker, a.bank, a.composite_warmup, a.raw_samples, a.threads)
        return 0
    if a.against:
        against(a.against, a)
        return 0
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
        raw, layers_from, raw_bytes = write_raw_dataset(Path(tmp) / "raw", a.raw_samples)
        bank_dirs = bank_folders()
        cds = composite_dataset(raw, bank_dirs)
        from generator.compositing.bank import AugmentationBank

        bank = AugmentationBank.from_folders(**bank_dirs)  # what the loader's hook draws from
        sizes = f"{len(bank.textures)} textures, {len(bank.skins)} skins, {len(bank.backgrounds)} backgrounds"
        per = sample_times(cds, a.composite_samples, a.composite_warmup)
        rates["composite"] = len(per) / sum(per)
        q = statistics.quantiles(per, n=10)
        print(
            f"halnet compositing on the fly ({layers_from}, {raw_bytes / 2**20:.2f} MiB per raw sample, "
            f"640x480, real asset bank: {sizes}), one worker, "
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
