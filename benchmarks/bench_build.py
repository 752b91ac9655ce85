"""Data set build throughput and its scaling from 1 to 2 local workers (one core per worker).

Builds the same small config repeatedly into fresh folders, in the same run, interleaved:
`--workers 1`, `--workers 2`, 1, 2, ... (`--repeats` of each, 3 in the full run), so that load from
other processes on the machine hits both alike. Before the first timed build the caches are warmed:
the assets are built and one untimed build runs (Blender, the Python modules and the asset files
are then in the page cache for every timed build). Every worker is held to one core: Blender renders
with one Cycles thread (`render.threads: 1`) and the build's environment sets OMP_NUM_THREADS,
OPENBLAS_NUM_THREADS, MKL_NUM_THREADS, NUMBA_NUM_THREADS and OPENCV_FOR_THREADS_NUM (OpenCV's
thread count, so cv2 in the compositing runs on one thread) to 1, so that N workers use N cores.

Scaling efficiency = (samples/s with 2 workers) / (2 x samples/s with 1), computed per interleaved
pair (each 1-worker build with the 2-worker build right after it); reported: the median of the
pairs with their min and max, beside the target (>= 90 %). Also prints the time split of a shard
task (render job vs compositing and encoding) from the 1-worker builds' logs, and how much longer
the same scene tasks took beside another worker than alone (from both builds' shard logs): 1 / that
slowdown is the most a work-conserving pool can reach on this machine, so the figure says how much
of the loss is the machine's (shared memory and caches, other load) and how much the build's
(the last shard's tail, its serial start and end). Prints `FIGURE name
value unit` lines for `make bench`.

`--machine`: instead, an arithmetic-only and a memory-streaming probe, alone and two side by side
(`--repeats` interleaved rounds, 3 by default): whether the two cores share arithmetic units or
only memory and cache.

`--executors`: instead, the `--quick` build with 2 workers through `--executor local`, `ray` (a
local Ray instance) and `slurm` (submitit's local executor), interleaved, `--repeats` of each:
what each executor's task handling costs beside the local pool (the cost model's Ray and Slurm
rows in docs/dataset.md).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from generator.pipeline.executors import THREAD_ENV  # noqa: E402


def config(scenes: int, frames: int, resolution: list[int]) -> dict:
    return {
        "name": "bench",
        "seed": 5,
        "groups": [
            {"sex": "female", "with_object": False, "scenes": scenes // 2},
            {"sex": "male", "with_object": True, "scenes": scenes - scenes // 2},
        ],
        "frames_per_scene": frames,
        "frame_step": 5,
        "cameras": ["head_centre", "head_side", "shoulder_same", "shoulder_other", "chest"],
        "render": {"resolution": resolution, "preset": "draft", "threads": 1},
        "composites_per_render": 2,
        "scenes_per_shard": 1,
    }


PINNED = dict.fromkeys(THREAD_ENV, "1")
"""One thread per worker process for every library that would start its own pool (the 1-worker
build too, which a build would give every CPU: each worker is held to one core)."""

TARGET_EFFICIENCY = 90.0


def run_build(cfg_path: Path, out: Path, workers: int, executor: str = "local") -> float:
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "synthhands", "build", str(cfg_path), "--out", str(out), "--workers",
         str(workers), "--executor", executor],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, **PINNED},
    )  # fmt: skip
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"build failed:\n{proc.stdout}\n{proc.stderr}")
    return elapsed


def executors(cfg_path: Path, tmp: Path, samples: int, repeats: int) -> None:
    """Wall and CPU-s per sample of the same 2-worker build with each executor, interleaved:
    what Ray's and Slurm's task handling add to a local build (Slurm through submitit's local
    executor, which runs the same submission path as a cluster's job array)."""
    times: dict[str, list[tuple[float, float]]] = {"local": [], "ray": [], "slurm": []}
    for k in range(repeats):
        for name in times:
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            wall = run_build(cfg_path, tmp / f"{name}_{k}", 2, name)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            times[name].append((wall, cpu))
            shutil.rmtree(tmp / f"{name}_{k}", ignore_errors=True)
    local_wall = statistics.median(w for w, _ in times["local"])
    local_cpu = statistics.median(c for _, c in times["local"])
    for name, runs in times.items():
        wall, cpu = statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs)
        print(f"executor {name}: {wall:.1f} s wall ({wall / local_wall:.2f}x local), median of {len(runs)}")
        print(f"FIGURE build_{name}_wall_vs_local {wall / local_wall:.3f} x")
        if name == "ray":  # Ray's workers are children of its raylet, not of the build: not counted
            continue
        print(f"  {cpu / samples:.3f} CPU-s per sample ({cpu / local_cpu:.2f}x local)")
        print(f"FIGURE build_{name}_cpu_s_per_sample {cpu / samples:.3f} CPU-s")


def scene_timings(folder: Path) -> list[dict]:
    """The `timing` lines of a build's shard logs: per scene its render_s and total_s (seconds)."""
    out = []
    for log in (folder / "logs").glob("*.log"):
        for line in log.read_text().splitlines():
            if line.startswith("  timing "):
                out.append(json.loads(line.split("timing ", 1)[1]))
    return out


def render_share(timings: list[dict]) -> float | None:
    total_s = sum(t["total_s"] for t in timings)
    return sum(t["render_s"] for t in timings) / total_s if total_s > 0 else None


def side_by_side(one: list[dict], two: list[dict]) -> float:
    """How much longer the same scene tasks took in the 2-worker build than in the 1-worker one
    (their summed total_s, ratio): what sharing the machine's memory, caches and whatever else
    runs there costs each worker. 1 / this bounds the scaling a work-conserving pool can reach."""
    return sum(t["total_s"] for t in two) / sum(t["total_s"] for t in one)


_PROBE = """
import sys, time
import numpy as np
def alu():  # integer arithmetic on a few registers: no memory traffic
    x = 0
    for _ in range(25_000_000):
        x = (x * 1103515245 + 12345) & 0xFFFFFFFF
a = np.ones(2**23)  # 64 MB, twice the L3 cache
def mem():  # streams it from memory
    for _ in range(200):
        a.sum()
start = time.process_time()
{"alu": alu, "mem": mem}[sys.argv[1]]()
print(time.process_time() - start)
"""


def machine(rounds: int) -> None:
    """CPU-s of an arithmetic-only and a memory-streaming probe, alone and two side by side,
    interleaved: whether the two cores share arithmetic units (hardware threads) or only memory
    and the last-level cache, which is what bounds the builds' scaling here."""

    def probe(kind: str, copies: int) -> list[float]:
        procs = [subprocess.Popen([sys.executable, "-c", _PROBE, kind], stdout=subprocess.PIPE, text=True)
                 for _ in range(copies)]  # fmt: skip
        return [float(p.communicate()[0]) for p in procs]

    for kind in ("alu", "mem"):
        alone, paired = [], []
        for _ in range(rounds):
            alone += probe(kind, 1)
            paired += probe(kind, 2)
        ratio = statistics.median(paired) / statistics.median(alone)
        print(f"{kind} probe: alone {', '.join(f'{t:.2f}' for t in alone)} CPU-s, side by side "
              f"{', '.join(f'{t:.2f}' for t in paired)} CPU-s: {ratio:.2f}x")  # fmt: skip
        print(f"FIGURE machine_{kind}_side_by_side {ratio:.3f} x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="4 scenes x 2 frames at 160x120, 2 pairs")
    parser.add_argument("--full", action="store_true", help="16 scenes x 1 frame at 320x240, 3 pairs")
    parser.add_argument("--repeats", type=int, default=0, help="timed builds per worker count")
    parser.add_argument("--executors", action="store_true",
                        help="instead: the --quick build with --executor local, ray and slurm")  # fmt: skip
    parser.add_argument("--machine", action="store_true",
                        help="instead: arithmetic and memory probes, alone and side by side")  # fmt: skip
    args = parser.parse_args()
    if args.machine:
        return machine(args.repeats or 3)
    # --full: more shards than workers by 8x, as a real build has (thousands), so that the last
    # shard's tail weighs less (one 1-frame scene per shard: as many renders as 8 scenes x 2
    # frames, twice the shards); --quick: 4 shards, the same shape, smaller
    scenes, frames, res = (4, 2, [160, 120]) if not args.full else (16, 1, [320, 240])
    repeats = args.repeats or (3 if args.full else 2)
    cfg = config(scenes, frames, res)
    samples = scenes * frames * 5 * cfg["composites_per_render"]
    print(f"load average at the start {os.getloadavg()} (cores here: {os.cpu_count()})", flush=True)
    times: dict[int, list[float]] = {1: [], 2: []}
    timings: dict[int, list[list[dict]]] = {1: [], 2: []}
    shares = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfg_path = tmp / "bench.yaml"
        cfg_path.write_text(yaml.safe_dump(cfg))
        # warm the caches: assets built, then one untimed build (all timed runs share the cache)
        subprocess.run([sys.executable, "-m", "synthhands", "assets", "build"], cwd=ROOT, check=True,
                       capture_output=True)  # fmt: skip
        t = run_build(cfg_path, tmp / "warmup", 2)
        print(f"warm-up build (2 workers, untimed): {t:.1f} s", flush=True)
        if args.executors:
            return executors(cfg_path, tmp, samples, repeats)
        for k in range(repeats):
            for workers in (1, 2):
                out = tmp / f"w{workers}_{k}"
                t = run_build(cfg_path, out, workers)
                times[workers].append(t)
                print(
                    f"pair {k + 1}, {workers} worker(s): {t:.1f} s ({samples / t:.3f} samples/s)", flush=True
                )
                timings[workers].append(scene_timings(out))
                if workers == 1:
                    share = render_share(timings[1][-1])
                    if share is not None:
                        shares.append(share)
                shutil.rmtree(out, ignore_errors=True)
    pairs = [t1 / (2 * t2) * 100 for t1, t2 in zip(times[1], times[2], strict=True)]
    eff = statistics.median(pairs)
    rate1 = samples / statistics.median(times[1])
    rate2 = samples / statistics.median(times[2])
    print(
        f"{scenes} scenes x {frames} frames x 5 cameras x 2 composites = {samples} samples, {res[0]}x{res[1]}"
    )
    print(
        f"1 worker: median {statistics.median(times[1]):.1f} s ({rate1:.3f} samples/s), "
        f"runs {', '.join(f'{t:.1f}' for t in times[1])} s"
    )
    print(
        f"2 workers: median {statistics.median(times[2]):.1f} s ({rate2:.3f} samples/s), "
        f"runs {', '.join(f'{t:.1f}' for t in times[2])} s"
    )
    verdict = "meets" if eff >= TARGET_EFFICIENCY else "MISSES"
    print(
        f"scaling efficiency 1 -> 2 workers per pair: {', '.join(f'{e:.0f}' for e in pairs)} %; median "
        f"{eff:.0f} % (min {min(pairs):.0f}, max {max(pairs):.0f}), {verdict} the target "
        f">= {TARGET_EFFICIENCY:.0f} %"
    )
    slow = [side_by_side(a, b) for a, b in zip(timings[1], timings[2], strict=True)]
    bound = 100 / statistics.median(slow)
    print(
        f"the scene tasks took {', '.join(f'{x:.3f}' for x in slow)}x as long beside another worker "
        f"as alone (per pair): a work-conserving pool can reach at most {bound:.0f} % here; the build "
        f"reached {eff / bound * 100:.0f} % of that (the rest: the last shard's tail, the serial start, "
        "the end)"
    )
    print(
        f"load average at the end {os.getloadavg()} (other processes on the machine lower the 2-worker rate)"
    )
    print(f"FIGURE build_side_by_side_slowdown {statistics.median(slow):.3f} x")
    print(f"FIGURE build_scaling_bound {bound:.1f} % (1 / the slowdown)")
    print(f"FIGURE build_samples_per_s_1worker {rate1:.3f} samples/s")
    print(f"FIGURE build_samples_per_s_2workers {rate2:.3f} samples/s")
    print(f"FIGURE build_scaling_efficiency {eff:.1f} % (target >= {TARGET_EFFICIENCY:.0f} %)")
    print(f"FIGURE build_scaling_efficiency_min {min(pairs):.1f} %")
    print(f"FIGURE build_scaling_efficiency_max {max(pairs):.1f} %")
    if shares:
        share = statistics.median(shares) * 100
        print(
            f"render job share of shard task time (1 worker, median of {len(shares)} builds): {share:.0f} %"
        )
        print(f"FIGURE build_render_share {share:.1f} %")


if __name__ == "__main__":
    main()
