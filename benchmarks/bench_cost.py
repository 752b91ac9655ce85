"""CPU-seconds per sample of a real build at the production preset (standard, 640x480), end to end.

    python benchmarks/bench_cost.py [--frames 4] [--against REV] [--quick] [--composites N [N ...]]

Builds a small config shaped like `configs/synthhands.yaml` (standard preset, 640x480, five
cameras, every 5th frame, one composite per render, raw layers kept): one free-hand scene and one
scene with an object, `--frames` frames each, with the SR300 colour camera rendered
(`render.color_camera: true`, the default) and without it (colour view warped). `synthhands build
--workers 1` runs as a child process; its CPU-s are those of the whole process tree (the build, its
pool worker and every Blender job, reaped), over the samples it wrote. The assets are built first
and one small untimed build per tree warms the page cache and the tree's compiled-kernel cache.

A scene's fixed cost (Blender's start, the scene build, motion synthesis and grasp planning) is
shared by its frames x cameras; production scenes have 40 frames (200 renders), these few. So the
figure is also given per sample as it would be with 40-frame scenes: the job's CPU-s outside its
renders (from the render logs: the process's CPU less the sum of the `TIMING frame` CPU-s) spread
over 200 samples instead of `--frames` x 5.

`--against REV`: the same builds with git revision REV (exported to a temporary folder), in the
same run, so that the before/after ratio comes from one machine state. Prints `FIGURE name value
unit` lines for `make bench`.

`--against REV --concurrent [--rounds N]`: the ratio only, measured so that the host's drift
cancels. On a shared host the CPU-s of one and the same build moved by up to 50 % between builds
run minutes apart, which hides a 5-10 % change in builds run one after the other. Here the two
trees' builds (colour camera rendered, `render.threads: 1`) run at the same time, each pinned to
one CPU, so whatever slows the host slows both; the CPUs are swapped every round so that a slower
CPU hits both alike. Each build's CPU-s are its process tree's (`wait4`). Per round the ratio of
CPU-s per sample, then the geometric mean over rounds and their range. `--against HEAD` gives the
method's own spread (the same code on both sides).

`--render-set KEY=VALUE [...]`: render settings of the build config (`render.KEY`) for this tree's
builds; with `--concurrent` (and no `--against`, one `--composites` value) this tree's builds with
and without them side by side, as above: what a render setting such as `arm_subsurface=burley`
saves end to end, without the host's drift.

`--composites N [N ...]`: `composites_per_render` of the builds (1, as production's config, by
default); several values build once each, in turn. The samples of one render share its pose,
camera and light and differ in the compositor's draws (texture, skin, background, sensor noise),
so the render's cost is shared by N samples. `--concurrent --composites A B` (no `--against`):
this tree's builds at A and at B composites per render side by side, as above: the cost of the
extra composites without the host's drift.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import geometric_mean
from typing import NamedTuple

import yaml
from revisions import export, side_by_side_cpus

ROOT = Path(__file__).resolve().parent.parent
TARGET_CPU_S = 4.5
"""CPU-s per sample at the standard preset, 640x480 (issue 16: half of the 8.5 measured before)."""
PRODUCTION_FRAMES = 40
CAMERAS = ["head_centre", "head_side", "shoulder_same", "shoulder_other", "chest"]


def config(frames: int, color_camera: bool, composites: int = 1, render: dict | None = None) -> dict:
    """The build config; `render`: settings over the render section's."""
    return {
        "name": "cost",
        "seed": 11,
        "groups": [
            {"sex": "female", "with_object": False, "scenes": 1},
            {"sex": "male", "with_object": True, "scenes": 1},
        ],
        "frames_per_scene": frames,
        "frame_step": 5,
        "cameras": CAMERAS,
        "render": {"resolution": [640, 480], "preset": "standard", "color_camera": color_camera}
        | (render or {}),
        "composites_per_render": composites,
        "scenes_per_shard": 1,
        "raw_layers": True,
    }


def sample_count(frames: int, composites: int = 1) -> int:
    """Samples of a `config(frames, ..., composites)` build: 2 scenes x frames x cameras x composites."""
    return 2 * frames * len(CAMERAS) * composites


def build(tree: Path, cfg: Path, out: Path) -> tuple[float, float]:
    """(wall s, CPU-s of the whole process tree) of `synthhands build` from code tree `tree`."""
    start = time.perf_counter()
    proc = start_build(tree, cfg, out)
    cpu = finish_build(proc, out)
    return time.perf_counter() - start, cpu


def start_build(tree: Path, cfg: Path, out: Path, cpu: int | None = None) -> subprocess.Popen:
    """`synthhands build` from code tree `tree` started (on CPU `cpu` alone when given: its whole
    process tree inherits the affinity); its output goes to `out`.log."""
    out.parent.mkdir(parents=True, exist_ok=True)
    log = open(f"{out}.log", "w")  # a file, not a pipe: `wait4` reaps it without reading pipes
    env = dict(os.environ, PYTHONPATH=str(tree))
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    with log:
        return subprocess.Popen(
            [sys.executable, "-m", "synthhands", "build", str(cfg), "--out", str(out), "--workers", "1"],
            cwd=tree, env=env, stdout=log, stderr=subprocess.STDOUT, preexec_fn=pin,
        )  # fmt: skip


def finish_build(proc: subprocess.Popen, out: Path, check: bool = True) -> float:
    """CPU-s of a build's whole process tree (it and every descendant it reaped), once it ends;
    exits with the build's log when it failed (`check`)."""
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if check:
        check_build(proc, out)
    return usage.ru_utime + usage.ru_stime


def check_build(proc: subprocess.Popen, out: Path) -> None:
    if proc.returncode != 0:
        tail = Path(f"{out}.log").read_text()[-3000:]
        sys.exit(f"build into {out} failed (exit {proc.returncode}):\n{tail}")


class Side(NamedTuple):
    """One of the two builds of `--concurrent`."""

    label: str
    tree: Path
    composites: int
    render: dict
    """Render settings over the config's (`--render-set`)."""


def concurrent(sides: list[Side], tmp: Path, frames: int, rounds: int) -> list[list[float]]:
    """Per round, the CPU-s per sample of two builds run at the same time on one CPU each (swapped
    every round), colour camera rendered, one render thread: this tree and REV, this tree at two
    `--composites` values, or this tree with and without `--render-set`."""
    if side_by_side_cpus(0) is None:
        sys.exit("--concurrent needs two CPUs")
    cfgs, samples = [], []
    for i, side in enumerate(sides):
        c = config(frames, True, side.composites, side.render)
        c["render"]["threads"] = 1
        cfgs.append(tmp / f"cost_concurrent{i}.yaml")
        cfgs[-1].write_text(yaml.safe_dump(c))
        samples.append(sample_count(frames, side.composites))
    trees = [side.tree for side in sides]
    first, second = (side.label for side in sides)
    per_round = []
    for r in range(rounds):
        order = side_by_side_cpus(r)
        outs = [tmp / f"concurrent{r}" / f"side{i}" for i in range(2)]
        procs = [start_build(tree, cfg, out, cpu) for tree, cfg, out, cpu in zip(trees, cfgs, outs, order)]
        cpu_s = [finish_build(p, out, check=False) / n for p, out, n in zip(procs, outs, samples)]
        for proc, out in zip(procs, outs):  # both waited for before either is judged
            check_build(proc, out)
        per_round.append(cpu_s)
        raw = [raw_mb(out) / n for out, n in zip(outs, samples)]
        print(f"round {r}: {first} on CPU {order[0]} {cpu_s[0]:.2f} CPU-s per sample, {second} on "
              f"CPU {order[1]} {cpu_s[1]:.2f}: {cpu_s[0] / cpu_s[1]:.3f}x; raw layers {raw[0]:.3f} against "
              f"{raw[1]:.3f} MB per sample", flush=True)  # fmt: skip
    return per_round


def report_concurrent(sides: list[Side], per_round: list[list[float]]) -> None:
    """The ratio of the two sides' CPU-s per sample (geometric mean over rounds, range) and each
    side's CPU-s per sample (geometric mean), as text and `FIGURE` lines."""
    ratios = [a / b for a, b in per_round]
    mean = geometric_mean(ratios)
    mine, theirs = sides[0].label, sides[1].label
    print(f"{mine} at {mean:.3f}x the CPU-s per sample of {theirs} (geometric mean of {len(ratios)} "
          f"concurrent rounds; range {min(ratios):.3f}-{max(ratios):.3f}x)")  # fmt: skip
    print(f"FIGURE cost_concurrent_ratio {mean:.4f} x ({mine} / {theirs})")
    print(f"FIGURE cost_concurrent_ratio_min {min(ratios):.4f} x")
    print(f"FIGURE cost_concurrent_ratio_max {max(ratios):.4f} x")
    for i, side in enumerate(sides):
        tag = re.sub(r"\W+", "_", side.label).strip("_")
        cpu = geometric_mean([r[i] for r in per_round])
        print(f"FIGURE cost_concurrent_{tag}_cpu_s_per_sample {cpu:.3f} CPU-s (one render thread each)")


def raw_mb(out: Path) -> float:
    """MB of a build's raw-layer shards (`raw/`, `raw_layers: true`)."""
    return sum(p.stat().st_size for p in (out / "raw").glob("*.tar")) / 1e6


def job_overhead(out: Path) -> tuple[float, int]:
    """(CPU-s of the render jobs outside their renders, number of jobs) from the build's logs; the
    render logs name each render's CPU-s (`TIMING frame`) and the job's own (`TIMING job`)."""
    fixed, jobs = 0.0, 0
    for log in (out / "logs").glob("render-*.log"):
        text = log.read_text()
        job = re.search(r"^TIMING job [\d.]+ ([\d.]+)$", text, re.M)
        if job is None:
            continue
        renders = sum(float(c) for c in re.findall(r"^TIMING frame \S+ \S+ [\d.]+ ([\d.]+)$", text, re.M))
        fixed, jobs = fixed + float(job.group(1)) - renders, jobs + 1
    return fixed, jobs


def measure(
    label: str, tree: Path, tmp: Path, frames: int, color_camera: bool, composites: int = 1, render=None
) -> dict:
    """One build's CPU-s per sample (`per_sample`) and the same with 40-frame scenes (`at_40`;
    None for a tree whose render job does not report its own CPU-s)."""
    cfg = tmp / f"cost_{color_camera}_{composites}.yaml"
    cfg.write_text(yaml.safe_dump(config(frames, color_camera, composites, render)))
    out = tmp / f"out_{label}_{color_camera}_{time.monotonic_ns()}"
    wall, cpu = build(tree, cfg, out)
    samples = sample_count(frames, composites)
    fixed, jobs = job_overhead(out)
    per_sample = cpu / samples
    colour = "rendered" if color_camera else "warped"
    per_render = "" if composites == 1 else f", {composites} composites per render"
    text = (
        f"{label}, colour camera {colour}{per_render}: {samples} samples, {wall:.0f} s wall, "
        f"{cpu:.0f} CPU-s: {per_sample:.2f} CPU-s per sample"
    )
    at_40 = None
    if jobs:  # a tree whose render job reports its own CPU-s (`TIMING job`)
        at_40 = (cpu - fixed) / samples + fixed / jobs / (PRODUCTION_FRAMES * len(CAMERAS) * composites)
        text += (
            f"; the render jobs' fixed part {fixed / jobs:.1f} CPU-s per scene, so {at_40:.2f} CPU-s "
            f"per sample with {PRODUCTION_FRAMES}-frame scenes"
        )
    print(text, flush=True)
    return {"per_sample": per_sample, "at_40": at_40}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--frames", type=int, default=4, help="frames per scene (2 scenes, 5 cameras)")
    p.add_argument("--against", metavar="REV", help="also build with git revision REV, in the same run")
    p.add_argument("--quick", action="store_true", help="2 frames per scene, colour camera rendered only")
    p.add_argument("--concurrent", action="store_true",
                   help="two builds at once, one CPU each (this tree and --against REV, or this tree at two "
                        "--composites values); their ratio")  # fmt: skip
    p.add_argument("--rounds", type=int, default=2, help="rounds of --concurrent (CPUs swapped each round)")
    p.add_argument("--composites", type=int, nargs="+", default=[1], metavar="N",
                   help="composites_per_render of the builds (several: one build each, in turn)")  # fmt: skip
    p.add_argument("--render-set", nargs="+", default=[], metavar="KEY=VALUE",
                   help="render settings of this tree's builds (render.KEY); with --concurrent: this tree's "
                        "builds with and without them")  # fmt: skip
    a = p.parse_args()
    render = render_settings(p, a.render_set)
    if min(a.composites) < 1:
        p.error("--composites must be at least 1")
    if a.concurrent and len(a.composites) != (1 if a.against or render else 2):
        p.error("--concurrent compares two builds: --against REV or --render-set with one --composites "
                "value, or two --composites values")  # fmt: skip
    if a.concurrent and a.against and render:
        p.error("--concurrent compares two builds: --against REV or --render-set, not both")
    if a.rounds < 1:
        p.error("--rounds must be at least 1")
    frames = 2 if a.quick else a.frames
    colours = (True,) if a.quick else (True, False)
    subprocess.run([sys.executable, "-m", "synthhands", "assets", "build"], cwd=ROOT, check=True,
                   capture_output=True)  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        trees = {"this tree": ROOT}
        if a.against:
            trees[a.against] = export(a.against, tmp / "against")
        warm = tmp / "warm.yaml"
        cheap = config(1, True)
        cheap["render"].update(resolution=[160, 120], preset="draft")  # caches warm, little CPU
        warm.write_text(yaml.safe_dump(cheap))
        for i, tree in enumerate(trees.values()):  # each tree's own caches (numba's sit beside its code)
            build(tree, warm, tmp / f"warm{i}")
        if a.concurrent:
            if a.against:
                sides = [Side(label, tree, a.composites[0], {}) for label, tree in trees.items()]
            elif render:
                tag = " ".join(a.render_set)
                sides = [Side(tag, ROOT, a.composites[0], render), Side("default", ROOT, a.composites[0], {})]
            else:
                sides = [Side(f"{n} composite{'s' * (n != 1)} per render", ROOT, n, {}) for n in a.composites]
            report_concurrent(sides, concurrent(sides, tmp, frames, a.rounds))
            return 0
        results = {}
        for n in a.composites:
            for color_camera in colours:
                for label, tree in trees.items():  # interleaved: this tree, REV, per colour setting
                    mine = render if label == "this tree" else None
                    results[label, color_camera, n] = measure(label, tree, tmp, frames, color_camera, n, mine)
    for (label, color_camera, n), r in results.items():
        tag = ("" if label == "this tree" else "against_") + ("color_camera" if color_camera else "warped")
        tag += "" if n == 1 else f"_{n}_composites"
        target = f" (target <= {TARGET_CPU_S})" if n == 1 else " (the target is for 1 composite per render)"
        print(f"FIGURE cost_{tag}_cpu_s_per_sample {r['per_sample']:.3f} CPU-s{target}")
        if r["at_40"] is not None:
            print(f"FIGURE cost_{tag}_cpu_s_per_sample_40_frames {r['at_40']:.3f} CPU-s")
        if a.against and label == "this tree":
            ratio = r["per_sample"] / results[a.against, color_camera, n]["per_sample"]
            print(f"colour camera {'rendered' if color_camera else 'warped'}, {n} composites per render: "
                  f"this tree at {ratio:.2f}x the CPU-s per sample of {a.against}")  # fmt: skip
    return 0


def render_settings(p: argparse.ArgumentParser, pairs: list[str]) -> dict:
    """`--render-set`'s KEY=VALUE pairs as the render section's settings (values read as YAML)."""
    out = {}
    for pair in pairs:
        key, eq, value = pair.partition("=")
        if not eq or not key:
            p.error(f"--render-set: expected KEY=VALUE, got {pair!r}")
        out[key] = yaml.safe_load(value)
    sys.path.insert(0, str(ROOT))
    from generator.config import ConfigError, from_dict
    from generator.pipeline.config import BuildConfig

    try:  # a bad key or value is refused here, not by the first build's log minutes later
        from_dict(BuildConfig, config(1, True, 1, out))
    except ConfigError as e:
        p.error(f"--render-set: {e}")
    return out


if __name__ == "__main__":
    sys.exit(main())
