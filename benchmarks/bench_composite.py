"""Composites per second on one core: render layers -> SR300 RGB-D sample with full augmentation.

Two figures, both printed by a plain run, with the targets (>= 200/s at 320x240, >= 50/s at
640x480, one core: OpenCV, BLAS and numba held to one thread):

- production (`composite_production_*`), what a build's worker does per (frame, camera) with
  `configs/synthhands.yaml` (`composites_per_render: 1`): real Blender renders of one frame of
  the demo scene (hand gripping a can, standard preset, the colour camera rendered too and the
  depth camera's view as a geometry view, as builds do) from each of the five cameras, sample s
  taking camera s % 5 (the mix a build composites; `ProductionViews`), rendered once into
  ~/.cache/synthhands/bench_composite; the bank of the whole asset
  catalogue (`synthhands assets build`: 155 textures, 12 skins, 20 backgrounds), as
  `runner.make_bank` makes it; each sample validates both views afresh as the build's reader
  does (a windowed render inside its window, `framed_layers`; the per-render caches on `Layers`
  start empty and are charged to its one composite), composites with the rendered
  colour view and reads the labels off the final pixels (`with_pixel_labels`). Every sample
  draws its own seed, so it meets a new texture and background almost every time. Not counted,
  printed apart: EXR decoding and PNG encoding (the render reader's and the shard writer's), the
  decoding of the catalogue into the worker's asset cache (once per process), numba's compile
  (once per machine: `cache=True`). Both compositor paths are timed, interleaved round by round:
  the compiled kernels (`generator.compositing._kernel`) and the numpy reference. Then the
  fixed part of a composite (`composite_production_fixed_ms`): the same samples made at 64x48,
  where the pixels cost almost nothing.
- today's figure (`composite_<size>_*`, kept for comparison with earlier runs): one set of
  synthetic render layers (the numpy capsule hand holding a sphere in front of a wall,
  `generator.compositing.synthetic`) composited many times with a procedural bank of 8 textures,
  6 skins and 4 rendered backgrounds (all in the cache), layers validated once, the colour view
  warped: object re-texturing, skin swap, background with offset and z-test, the SR300 depth
  model, the colour camera and the colormap; also with `color.color_view: false` and with
  captured backgrounds.

Reported: the best of several rounds (composites/s, wall clock, so that other load on the machine
inflates it least), the CPU-time rate, stage shares (today's figure). A ratio of two paths or
trees is the median of their per-round ratios, with the quartiles (`per_round_ratios`): this host has
fast and slow phases seconds long, so each one's best round may fall in different phases.
Prints `FIGURE name value unit` lines for make bench.

`--against REV` measures this tree (kernels and numpy path) and git revision REV (exported to a
temporary folder; its numpy path and its kernels) in ONE run: four worker processes on the same
samples, each pair (this tree's kernels and REV's, this tree's numpy path and REV's) timed side by
side, one worker per CPU, swapped every round, so that machine load hits both alike; it prints the
rates and the medians of the per-round ratios. With `--production` it does so on the production
figure, else on today's; `--production` alone prints only the production figure.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"  # one core, before numpy loads

import argparse  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

if __name__ == "__main__" and len(sys.argv) > 2 and sys.argv[1] == "--worker":
    sys.path.insert(0, sys.argv[2])  # the code tree this worker measures, before generator loads

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from real_render import bank_folders, real_render, real_views  # noqa: E402
from revisions import export, one_round, pin_side_by_side, require_tree  # noqa: E402

try:  # this tree's layout
    from generator.compositing.bank import AugmentationBank
    from generator.compositing.compositor import CompositeConfig, chroma_export, composite
    from generator.dataset.layers import validate_layers
except ImportError:  # a revision of `--against` from before generator/dataset (issue 11)
    from generator.compositor import (
        AugmentationBank,
        CompositeConfig,
        chroma_export,
        composite,
        validate_layers,
    )
from generator.compositing.synthetic import hand_object_layers, write_bank  # noqa: E402

TARGETS = {(320, 240): 200.0, (640, 480): 50.0}


def catalogue_bank() -> AugmentationBank:
    """The bank a production build makes (`generator.pipeline.runner.make_bank`): every texture,
    skin and background of the asset store, built first where missing (`real_render.bank_folders`)."""
    return AugmentationBank.from_folders(**bank_folders())


class ProductionRender:
    """One real render as a build's worker meets it: the decoded EXRs of both cameras, the rig and
    the render's annotation (the labels are then read off each composite)."""

    def __init__(self, w: int, h: int, exrs: tuple[Path, Path] | None = None):
        """exrs: (depth-camera EXR, colour-camera EXR) of one view of the demo frame (default:
        head_centre's, `real_render`)."""
        from generator.pipeline.annotate import camera_rig, sample_annotation
        from generator.render.exr import read_layers
        from generator.scene.spec import load_spec

        depth_exr, color_exr = exrs or real_render(w, h)
        t0 = time.perf_counter()
        self.raw = read_layers(depth_exr)
        self.raw_color = read_layers(color_exr)
        self.read_s = (time.perf_counter() - t0) / 2
        self.views = [self._per_render(p, L) for p, L in ((depth_exr, self.raw), (color_exr, self.raw_color))]
        spec = load_spec(depth_exr.parents[2] / "spec.json")
        cam = next(c for c in spec.cameras if c.name == depth_exr.parent.name)
        self.rig = camera_rig(spec, cam)
        self.base = sample_annotation(
            spec, 0, cam.name, validate_layers(self.raw), key="bench", seed=0, sex="male"
        )

    @staticmethod
    def _per_render(path: Path, full: dict):
        """What a build's worker does per render once the EXR is decoded and its window put into
        the frame (that is the reader's, timed apart as `read`): validating the layers, as the
        reader of the tree does it. This tree's `read_layers` checks a windowed render in its
        window (`framed_layers`); a tree before that checked the whole frame. Returns a function
        giving a new `Layers` (empty per-render caches) each call."""
        from generator.dataset import layers as lay

        if not hasattr(lay, "framed_layers"):
            return lambda: validate_layers(dict(full))
        import OpenEXR

        note = OpenEXR.File(str(path)).parts[0].header.get("Note", "")
        if not note.startswith(lay.WINDOW_NOTE):
            return lambda: validate_layers(dict(full))
        (x0, y0, x1, y1), _, _ = lay.parse_window_note(note, str(path))
        cut = {k: np.ascontiguousarray(v[y0:y1, x0:x1]) for k, v in full.items()}  # read_layers' window

        def check_window():
            validate_layers(cut)
            return lay.Layers(full)

        return check_window

    def sample(self, seed: int, bank: AugmentationBank, config=None, timings: dict | None = None) -> dict:
        """What `runner.scene_samples` does per render with composites_per_render = 1: validate
        both views (fresh per-render caches), composite, read the labels off the final pixels.
        timings: a dict that collects seconds per stage (the compositor's, plus `validate` and
        `labels`)."""
        from generator.pipeline.annotate import with_pixel_labels

        t0 = time.perf_counter()
        layers, color_layers = (view() for view in self.views)  # new `Layers`: per-render caches empty
        render_hand = layers["mask_hand"] & (layers["depth"] > 0)
        t1 = time.perf_counter()
        out = composite(
            layers,
            seed=seed,
            bank=bank,
            config=config,
            rig=self.rig,
            color_layers=color_layers,
            timings=timings,
        )
        t2 = time.perf_counter()
        out["annotation"] = with_pixel_labels(self.base, out, render_hand, seed=seed)
        if timings is not None:
            timings["validate"] = timings.get("validate", 0.0) + t1 - t0
            timings["labels"] = timings.get("labels", 0.0) + time.perf_counter() - t2
        return out


class ProductionViews:
    """The demo frame from each of the five cameras (`real_views`), sample `seed` composited from
    view `seed % 5`: the mix of views a build composites (the chest camera's render covers about
    twice the pixels of head_centre's, the cheapest view)."""

    def __init__(self, w: int, h: int):
        self.views = [ProductionRender(w, h, exrs) for exrs in real_views(w, h)]
        self.read_s = sum(v.read_s for v in self.views) / len(self.views)

    def sample(self, seed: int, bank: AugmentationBank, config=None, timings: dict | None = None) -> dict:
        return self.views[seed % len(self.views)].sample(seed, bank, config, timings)


def bench_production(w: int, h: int, bank: AugmentationBank, n: int, rounds: int, warm: int) -> dict:
    """Seconds per production sample (one composite per render, the catalogue bank), wall and CPU,
    best of `rounds` rounds of `n`, per compositor path (compiled kernels, numpy reference),
    interleaved round by round in this process so that machine load hits both alike, and the
    rounds' numpy / kernel ratios (`speedups`). `warm`
    samples first (numba load, the bank's cache filled as a long-running worker's is); PNG
    encoding is not counted (timed apart, it is the shard writer's)."""
    from generator.compositing._kernel import ENV
    from generator.dataset.codec import encode_png

    render = ProductionViews(w, h)
    for s in range(warm):
        render.sample(10_000_000 + s, bank)
    best = {k: [float("inf"), float("inf")] for k in ("numba", "numpy")}
    cpus: dict[str, list[float]] = {k: [] for k in best}
    for r in range(rounds):
        for kernel in best:
            os.environ[ENV] = kernel
            t0, c0 = time.perf_counter(), time.process_time()
            for s in range(n):
                out = render.sample(1000 * r + s, bank)
            wall, cpu = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
            best[kernel] = [min(best[kernel][0], wall), min(best[kernel][1], cpu)]
            cpus[kernel].append(cpu)
    shares = {}
    for kernel in best:  # stage shares, one more round per path (timing each stage costs a little)
        os.environ[ENV] = kernel
        timings: dict = {}
        for s in range(n):
            render.sample(5000 + s, bank, timings=timings)
        total = sum(timings.values())
        shares[kernel] = {k: v / total for k, v in timings.items()}
    os.environ.pop(ENV)
    t0 = time.perf_counter()
    for name in ("color", "color_on_depth", "depth", "mask"):
        encode_png(out[name])
    png = time.perf_counter() - t0
    speedups = per_round_ratios(cpus, "numpy", "numba")
    return dict(best=best, speedups=speedups, shares=shares, read=render.read_s, png=png)


def fill_time(bank: AugmentationBank, w: int, h: int) -> tuple[float, int]:
    """(seconds, bytes) to decode and prepare the whole catalogue once for w x h (a new worker's
    first draws) and what the cache then holds."""
    from generator.compositing.bank import clear_cache
    from generator.dataset.calibration import NATIVE_WIDTH, Rig

    clear_cache()  # the process's asset cache, shared by its banks: cold, as in a new worker
    cold = AugmentationBank(bank.textures, bank.skins, bank.backgrounds)
    intr = Rig.sr300(w, h).depth
    t0 = time.perf_counter()
    for i in range(len(cold.textures)):
        cold.texture(i)
    for i in range(len(cold.skins)):
        cold.skin_mean(i)
    for i in range(len(cold.backgrounds)):
        _ = cold.background(i, intr, int(np.ceil(100 * w / NATIVE_WIDTH))).edge_clean_color  # derived
    return time.perf_counter() - t0, cold.cache_bytes()


def bench_size(w: int, h: int, bank: AugmentationBank, n: int, rounds: int, config=None) -> dict:
    raw = hand_object_layers(w, h)
    t0 = time.perf_counter()
    for _ in range(20):
        layers = validate_layers(raw)  # once per render in a data loader; timed on its own
    validate = (time.perf_counter() - t0) / 20
    for s in range(8):  # warm the bank's caches (decoded textures, resampled backgrounds)
        composite(layers, seed=s, bank=bank, config=config)
    best_wall, best_cpu, stages = float("inf"), float("inf"), {}
    for r in range(rounds):
        timings: dict = {}
        t0, c0 = time.perf_counter(), time.process_time()
        for s in range(n):
            composite(layers, seed=1000 * r + s, bank=bank, config=config, timings=timings)
        wall, cpu = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
        if wall < best_wall:
            best_wall, stages = wall, timings
        best_cpu = min(best_cpu, cpu)
    t0 = time.perf_counter()
    for s in range(n):
        chroma_export(layers, seed=s)
    chroma = (time.perf_counter() - t0) / n
    total = sum(stages.values())
    shares = {k: v / total for k, v in stages.items()}
    return dict(wall=best_wall, cpu=best_cpu, chroma=chroma, validate=validate, shares=shares)


def worker(tree: str, mode: str) -> None:
    """Serve `W H N [BASE]` requests on stdin: N samples (seeds BASE.., default 1000), print wall
    and CPU seconds each. mode
    `synthetic`: today's figure (one synthetic render composited many times, a small bank);
    `production`: one composite per real render from the catalogue bank (`ProductionRender`)."""
    import generator

    require_tree(tree, generator)
    cv2.setNumThreads(1)
    with tempfile.TemporaryDirectory() as tmp:
        if mode == "production":
            bank = catalogue_bank()
            renders = {size: ProductionViews(*size) for size in TARGETS}
            step = {size: (lambda s, r=r: r.sample(s, bank)) for size, r in renders.items()}
            warm = 160  # a worker past its first shard has decoded most of the catalogue
        else:
            folders = write_bank(
                tmp + "/rendered", seed=0, textures=8, skins=6, backgrounds=4, captured=False
            )
            bank = AugmentationBank.from_folders(**folders)
            layers = {size: validate_layers(hand_object_layers(*size)) for size in TARGETS}
            step = {size: (lambda s, L=L: composite(L, seed=s, bank=bank)) for size, L in layers.items()}
            warm = 8
        for f in step.values():
            for s in range(warm):
                f(10_000_000 + s)
        print("ready", flush=True)
        for line in sys.stdin:
            w, h, n, *base = (int(x) for x in line.split())
            base = base[0] if base else 1000
            t0, c0 = time.perf_counter(), time.process_time()
            for s in range(n):
                step[(w, h)](base + s)
            print((time.perf_counter() - t0) / n, (time.process_time() - c0) / n, flush=True)


WARM_PER_TURN = 2
"""Untimed composites a worker makes at the start of each of its turns in `against`: between its
turns it waits, and a build's worker, compositing one render after another, does not."""

PAIRS = (("numba", "{rev}_numba"), ("numpy", "{rev}"))
"""`against`'s pairs: each is timed side by side, one worker per CPU (this tree's kernels with
REV's kernels, this tree's numpy path with REV's numpy path)."""


def per_round_ratios(times: dict[str, list[float]], num: str, den: str) -> list[float]:
    """times[num][r] / times[den][r] for every round r."""
    return [a / b for a, b in zip(times[num], times[den])]


def ratio_text(ratios: list[float]) -> str:
    """`1.02x (quartiles 0.97-1.05)`: the median of per-round ratios and their quartiles."""
    q = statistics.quantiles(ratios, n=4)
    return f"{statistics.median(ratios):.2f}x (quartiles {q[0]:.2f}-{q[2]:.2f})"


def report_against(rev: str, mode: str, size, n: int, rounds: int, cpus: dict) -> None:
    """Print `against`'s rates (best rounds) and ratios for one size; cpus: CPU seconds per
    composite per round, per worker. The ratio of a pair is the median of its per-round ratios
    (timed side by side); the kernels over REV's numpy path crosses pairs: the ratio of medians."""
    w, h = size
    text = ", ".join(f"{name}: {1 / min(t):.1f}/s" for name, t in cpus.items())
    own, numpy_path = per_round_ratios(cpus, f"{rev}_numba", "numba"), per_round_ratios(cpus, rev, "numpy")
    cross = statistics.median(cpus[rev]) / statistics.median(cpus["numba"])
    print(f"{w}x{h} {mode}, {rounds} rounds of {n}, each pair side by side on the two CPUs (best "
          f"round, CPU time: {text}); over {rev}'s kernels {ratio_text(own)}, over {rev}'s numpy "
          f"path {ratio_text(numpy_path)} on the numpy path and {cross:.2f}x with the kernels "
          f"(medians of the rounds); target {TARGETS[(w, h)]:.0f}/s")  # fmt: skip
    tag = "" if mode == "synthetic" else "production_"
    for name, values in ((f"kernel_speedup_vs_{rev}_kernels", own), (f"numpy_speedup_vs_{rev}", numpy_path)):
        print(f"FIGURE composite_{tag}{w}x{h}_{name} {statistics.median(values):.2f} x")
        print(f"FIGURE composite_{tag}{w}x{h}_{name}_min {min(values):.2f} x")
        print(f"FIGURE composite_{tag}{w}x{h}_{name}_max {max(values):.2f} x")
    print(f"FIGURE composite_{tag}{w}x{h}_speedup_vs_{rev} {cross:.2f} x")  # ratio of medians
    for name in cpus:
        print(f"FIGURE composite_{tag}{w}x{h}_cpu_per_s_{name} {1 / min(cpus[name]):.1f} composites/s")


def side_by_side_composites(procs: dict, names: list[str], w: int, h: int, n: int, base: int) -> dict:
    """{name: CPU seconds per composite} of the workers `names`, each asked at the same time for
    n composites at w x h from seed `base` on."""
    cpu: dict[str, float] = {}

    def ask(name: str) -> None:
        procs[name].stdin.write(f"{w} {h} {n} {base}\n")
        procs[name].stdin.flush()

    def answer(name: str) -> None:
        cpu[name] = float(procs[name].stdout.readline().split()[1])  # (wall, CPU) seconds

    one_round(names, ask, answer, side_by_side=True)
    return cpu


def timed_pair(procs: dict, pair: tuple[str, str], r: int, w: int, h: int, n: int) -> list[float]:
    """CPU seconds per composite of the two workers of `pair` in round `r`, run at the same time,
    one per CPU (`pin_side_by_side`), after `WARM_PER_TURN` untimed composites (on seeds the
    timed ones do not draw), also side by side."""
    pin_side_by_side([procs[name].pid for name in pair], r)
    side_by_side_composites(procs, list(pair), w, h, WARM_PER_TURN, 900_000)
    cpu = side_by_side_composites(procs, list(pair), w, h, n, 1000)
    return [cpu[name] for name in pair]


def against(rev: str, rounds: int, mode: str = "synthetic") -> None:
    """This tree (compiled kernels, and the numpy reference path) against git revision `rev`, in
    `mode` (see `worker`). Each pair of `PAIRS` is timed side by side, one worker per CPU,
    swapped every round, so that whatever slows the host slows both (taking turns, a tree
    against itself read 0.78-1.07x: this host has slow phases seconds long, and a worker that
    waited starts slow); the ratios are the medians of the per-round ratios, with their quartiles."""
    root = Path(__file__).resolve().parent.parent
    if len(os.sched_getaffinity(0)) < 2:
        raise SystemExit("--against needs two CPUs: it times each pair side by side")
    with tempfile.TemporaryDirectory() as tmp:
        export(rev, Path(tmp), ("generator", "handmodel"))
        trees = {"numba": (str(root), "numba"), "numpy": (str(root), "numpy"), rev: (tmp, "numpy")}
        trees[f"{rev}_numba"] = (tmp, "numba")  # REV's own kernels (a REV before them: its one path)
        procs = {
            name: subprocess.Popen(
                [sys.executable, __file__, "--worker", tree, mode],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
                cwd=tmp,
                env=dict(os.environ, SYNTHHANDS_COMPOSITOR_KERNEL=kernel),
            )  # fmt: skip
            for name, (tree, kernel) in trees.items()
        }
        pairs = [tuple(x.format(rev=rev) for x in pair) for pair in PAIRS]
        try:
            for name, p in procs.items():
                if p.stdout.readline().strip() != "ready":
                    raise SystemExit(f"the worker for {name} failed")
            for (w, h), n in (((320, 240), 30), ((640, 480), 12)):
                cpus: dict[str, list[float]] = {name: [] for name in procs}
                for r in range(rounds):
                    for pair in pairs:
                        for name, t in zip(pair, timed_pair(procs, pair, r, w, h, n)):
                            cpus[name].append(t)
                report_against(rev, mode, (w, h), n, rounds, cpus)
        finally:
            for p in procs.values():
                p.stdin.close()
                p.wait()


def compile_seconds() -> float:
    """Seconds numba takes to compile the compositor's kernels from nothing: the first sample
    less the second, in a fresh process with an empty numba cache (what `cache=True` saves every
    later process)."""
    code = (
        "import sys, time; sys.path.insert(0, 'benchmarks'); import bench_composite as b; "
        "bank = b.catalogue_bank(); r = b.ProductionRender(320, 240); t = []\n"
        "for s in range(2):\n"
        "    t0 = time.perf_counter(); r.sample(s, bank); t.append(time.perf_counter() - t0)\n"
        "print(t[0] - t[1])"
    )
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp, SYNTHHANDS_COMPOSITOR_KERNEL="numba")
        out = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(out.stderr)
    return float(out.stdout.split()[-1])


def production(n: int, rounds: int) -> None:
    """The production figures: one composite per real render from the catalogue bank, per-render
    costs (validation, per-render caches, labels) charged to it; both compositor paths."""
    from generator.compositing._kernel import ENV

    try:  # rendered once per machine (the assets it needs are built first)
        for size in (*TARGETS, FIXED_SIZE):
            real_views(*size)
    except Exception as err:  # noqa: BLE001 - any failure of the render job
        # the production figure is the one the targets are for: without it the run has failed
        sys.exit(f"bench_composite: no real render could be made for the production figures: {err}")
    bank = catalogue_bank()
    jit = compile_seconds()
    print(f"numba compile of the kernels (once per machine; cached on disk): {jit:.1f} s")
    print(f"FIGURE composite_numba_compile_s {jit:.1f} s")
    print(f"production bank: {len(bank.textures)} textures, {len(bank.skins)} skins, "
          f"{len(bank.backgrounds)} backgrounds, cache budget {bank.cache_mb:.0f} MB")  # fmt: skip
    per_size = {}
    for (w, h), target in TARGETS.items():
        os.environ[ENV] = "numba"
        t0 = time.perf_counter()
        ProductionViews(w, h).sample(0, bank)  # the first sample: numba's compile (or cache load)
        first = time.perf_counter() - t0
        os.environ.pop(ENV)
        fill, nbytes = fill_time(bank, w, h)
        # warm: enough draws that the worker's cache has seen most of the catalogue
        r = bench_production(w, h, bank, n, rounds, warm=160)
        for kernel, (wall, cpu) in r["best"].items():
            rate = 1.0 / wall
            verdict = "meets" if rate >= target else "MISSES"
            print(
                f"{w}x{h} production, {kernel} path (real render, colour camera rendered, catalogue bank, "
                f"validation + per-render caches + labels per composite): {rate:.1f} composites/s "
                f"({wall * 1e3:.2f} ms; best of {rounds} rounds of {n}); CPU-time rate {1.0 / cpu:.1f}/s; "
                f"{verdict} the target of {target:.0f}/s"
            )
            unit = f"composites/s (target >= {target:.0f})" if kernel == "numba" else "composites/s"
            print(f"FIGURE composite_production_{kernel}_{w}x{h}_per_s {rate:.1f} {unit}")
            print(f"FIGURE composite_production_{kernel}_{w}x{h}_cpu_per_s {1.0 / cpu:.1f} composites/s")
            print(f"FIGURE composite_production_{kernel}_{w}x{h}_ms {wall * 1e3:.2f} ms")
            shares = r["shares"][kernel]
            print("  stage shares: " + ", ".join(f"{k} {v * 100:.0f}%" for k, v in shares.items()))
            for k, v in shares.items():
                print(f"FIGURE composite_production_{kernel}_{w}x{h}_share_{k} {v * 100:.1f} %")
        ratio = statistics.median(r["speedups"])
        print(
            f"{w}x{h} production: kernels over numpy {ratio_text(r['speedups'])} (CPU time, median of "
            f"the rounds' ratios, same run). Not counted: EXR "
            f"decode {r['read'] * 1e3:.1f} ms per view, PNG encoding {r['png'] * 1e3:.1f} ms per sample; "
            f"decoding the whole catalogue once per worker process (its shards' banks share it) "
            f"{fill:.2f} s ({nbytes / 2**20:.0f} MB cached; {fill / 400 * 1e3:.2f} ms per sample if "
            f"spread over one 400-sample shard); first sample {first:.2f} s"
        )
        print(f"FIGURE composite_production_{w}x{h}_target {target:.0f} composites/s")
        print(f"FIGURE composite_production_{w}x{h}_kernel_speedup {ratio:.2f} x")
        print(f"FIGURE composite_production_{w}x{h}_png_ms {r['png'] * 1e3:.2f} ms")
        print(f"FIGURE composite_production_{w}x{h}_catalogue_fill_s {fill:.2f} s")
        print(f"FIGURE composite_production_{w}x{h}_cache_mb {nbytes / 2**20:.0f} MB")
        print(f"FIGURE composite_production_{w}x{h}_first_s {first:.2f} s")
        per_size[w, h] = r["best"]["numba"][0]
    fixed_part(bank, n, rounds, per_size)


FIXED_SIZE = (64, 48)
"""The size at which a composite's pixels cost almost nothing: its time there is the fixed part."""


def fixed_part(bank: AugmentationBank, n: int, rounds: int, per_size: dict) -> None:
    """The part of a production composite that does not grow with the pixels (Python and numpy
    call overheads, the per-render metering, dispatching the kernels): the same production
    samples made at `FIXED_SIZE`, compiled kernels, printed beside the targets' sizes' times."""
    r = bench_production(*FIXED_SIZE, bank, n, rounds, warm=160)
    fixed = r["best"]["numba"][0]
    shares = ", ".join(f"{fixed / t * 100:.0f} % of a {w}x{h} sample" for (w, h), t in per_size.items())
    print(f"fixed part of a production composite (the same samples at {FIXED_SIZE[0]}x{FIXED_SIZE[1]}, "
          f"kernels, best of {rounds} rounds of {n}): {fixed * 1e3:.2f} ms; {shares}")  # fmt: skip
    print(f"FIGURE composite_production_fixed_ms {fixed * 1e3:.2f} ms")


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--worker":
        worker(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else "synthetic")
        return
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer composites per round")
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--against", metavar="REV", help="also time git revision REV, interleaved")
    parser.add_argument("--production", action="store_true", help="only the production figures")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    if args.against:
        against(args.against, 20 if args.quick else 40, "production" if args.production else "synthetic")
        return
    n, rounds = (40, 3) if args.quick else (200, 5)
    production(n, rounds)
    if args.production:
        return
    with tempfile.TemporaryDirectory() as tmp:
        # rendered backgrounds (exact depth, like the asset bank's procedural scenes): the sensor
        # model then runs over the whole composite, the costlier case
        folders = write_bank(tmp + "/rendered", seed=0, textures=8, skins=6, backgrounds=4, captured=False)
        bank = AugmentationBank.from_folders(**folders)
        # captured backgrounds (real sensor data, with holes): only the render is simulated
        cap = write_bank(tmp + "/captured", seed=0, textures=8, skins=6, backgrounds=4, captured=True)
        bank_captured = AugmentationBank.from_folders(**cap)
        for (w, h), target in TARGETS.items():
            r = bench_size(w, h, bank, n, rounds)
            rate = 1.0 / r["wall"]
            verdict = "meets" if rate >= target else "MISSES"
            print(
                f"{w}x{h}: {rate:.1f} composites/s (best of {rounds} rounds of {n}: "
                f"{r['wall'] * 1e3:.2f} ms each); "
                f"CPU-time rate {1.0 / r['cpu']:.1f}/s; {verdict} the target of {target:.0f}/s; "
                f"chroma export {1.0 / r['chroma']:.1f}/s; validating the layers (once per render) "
                f"{r['validate'] * 1e3:.2f} ms"
            )
            print("  stage shares: " + ", ".join(f"{k} {v * 100:.0f}%" for k, v in r["shares"].items()))
            print(f"FIGURE composite_{w}x{h}_per_s {rate:.1f} composites/s")
            print(f"FIGURE composite_{w}x{h}_cpu_per_s {1.0 / r['cpu']:.1f} composites/s")
            print(f"FIGURE composite_{w}x{h}_ms {r['wall'] * 1e3:.2f} ms")
            print(f"FIGURE chroma_export_{w}x{h}_per_s {1.0 / r['chroma']:.1f} exports/s")
            print(f"FIGURE validate_layers_{w}x{h}_ms {r['validate'] * 1e3:.2f} ms")
            for k, v in r["shares"].items():
                print(f"FIGURE composite_{w}x{h}_share_{k} {v * 100:.1f} %")
            fast = CompositeConfig()
            fast.color.color_view = False  # training loaders: colormap only, no colour-camera view
            f = bench_size(w, h, bank, n, rounds, config=fast)
            print(
                f"{w}x{h} without the colour camera's own view (color.color_view=false): "
                f"{1.0 / f['wall']:.1f} composites/s, CPU-time rate {1.0 / f['cpu']:.1f}/s; ratio to full "
                f"{r['wall'] / f['wall']:.2f}x (same run)"
            )
            print(f"FIGURE composite_nocolorview_{w}x{h}_per_s {1.0 / f['wall']:.1f} composites/s")
            print(f"FIGURE composite_nocolorview_{w}x{h}_cpu_per_s {1.0 / f['cpu']:.1f} composites/s")
            c = bench_size(w, h, bank_captured, n, rounds)
            print(
                f"{w}x{h} with captured backgrounds (only the render simulated): {1.0 / c['wall']:.1f} "
                f"composites/s, CPU-time rate {1.0 / c['cpu']:.1f}/s"
            )
            print(f"FIGURE composite_captured_bg_{w}x{h}_per_s {1.0 / c['wall']:.1f} composites/s")
            print(f"FIGURE composite_captured_bg_{w}x{h}_cpu_per_s {1.0 / c['cpu']:.1f} composites/s")


if __name__ == "__main__":
    main()
