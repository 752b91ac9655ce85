"""Composites per second on one core: render layers -> SR300 RGB-D sample with full augmentation.

One set of synthetic render layers (the numpy capsule hand holding a sphere in front of a wall,
`generator.compositing.synthetic`) is composited with a procedural bank (textures, skins, rendered
RGB-D backgrounds with exact depth, like the asset bank's) at 320x240 and 640x480: object
re-texturing, skin swap, background with offset and z-test, the SR300 depth model (shadow,
noise, edges, dropout), the colour camera (exposure, white balance, blur, warped colour view,
noise) and the colormap. Each sample has its own seed, as in a data loader; the layers are
validated once, as a loader that composites one render many times does (that time is reported
on its own). OpenCV and BLAS are held to one thread. Reported: the best of several rounds
(composites/s, wall clock, so that other load on the machine inflates it least), the CPU-time
rate, each stage's share of the time, and the rate without the colour camera's own view
(`color.color_view: false`, what a training loader that only reads `color_on_depth` uses) and
with captured backgrounds (real sensor data: only the render goes through the depth model).
Prints `FIGURE name value unit` lines for make bench.

`--against REV` measures this tree and git revision REV (exported to a temporary folder) in ONE
run: two worker processes, one per code tree, take turns on the same composites (full pipeline,
rendered backgrounds), so that machine load hits both alike; it prints both rates and the ratio.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"  # one core, before numpy loads

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

if __name__ == "__main__" and len(sys.argv) > 2 and sys.argv[1] == "--worker":
    sys.path.insert(0, sys.argv[2])  # the code tree this worker measures, before generator loads

import cv2  # noqa: E402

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


def worker(tree: str) -> None:
    """Serve `W H N` requests on stdin: composite N samples, print wall and CPU seconds each."""
    import generator

    if not Path(generator.__file__).resolve().is_relative_to(Path(tree).resolve()):
        raise SystemExit(f"worker for {tree} imported generator from {generator.__file__}")
    cv2.setNumThreads(1)
    with tempfile.TemporaryDirectory() as tmp:
        folders = write_bank(tmp + "/rendered", seed=0, textures=8, skins=6, backgrounds=4, captured=False)
        bank = AugmentationBank.from_folders(**folders)
        layers = {size: validate_layers(hand_object_layers(*size)) for size in TARGETS}
        for lay in layers.values():
            for s in range(8):
                composite(lay, seed=s, bank=bank)
        print("ready", flush=True)
        for line in sys.stdin:
            w, h, n = (int(x) for x in line.split())
            t0, c0 = time.perf_counter(), time.process_time()
            for s in range(n):
                composite(layers[(w, h)], seed=1000 + s, bank=bank)
            print((time.perf_counter() - t0) / n, (time.process_time() - c0) / n, flush=True)


def against(rev: str, rounds: int) -> None:
    """This tree against git revision `rev`, interleaved round by round (best of `rounds`)."""
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "archive", rev, "generator", "handmodel"], cwd=root, capture_output=True, check=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        trees = {"this tree": str(root), rev: tmp}
        procs = {
            name: subprocess.Popen(
                [sys.executable, __file__, "--worker", tree],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
                cwd=tmp,
            )  # fmt: skip
            for name, tree in trees.items()
        }
        try:
            for name, p in procs.items():
                if p.stdout.readline().strip() != "ready":
                    raise SystemExit(f"the worker for {name} failed")
            for (w, h), n in (((320, 240), 30), ((640, 480), 10)):
                best = {name: [float("inf"), float("inf")] for name in procs}
                for _ in range(rounds):
                    for name, p in procs.items():
                        p.stdin.write(f"{w} {h} {n}\n")
                        p.stdin.flush()
                        wall, cpu = (float(x) for x in p.stdout.readline().split())
                        best[name] = [min(best[name][0], wall), min(best[name][1], cpu)]
                text = ", ".join(
                    f"{name}: {1 / b[0]:.1f}/s wall, {1 / b[1]:.1f}/s CPU-time" for name, b in best.items()
                )
                ratio = best[rev][1] / best["this tree"][1]
                print(f"{w}x{h} full pipeline, best of {rounds} interleaved rounds of {n}: {text}; "
                      f"speed-up {ratio:.2f}x (CPU time)")  # fmt: skip
                print(f"FIGURE composite_{w}x{h}_speedup_vs_{rev} {ratio:.2f} x")
        finally:
            for p in procs.values():
                p.stdin.close()
                p.wait()


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--worker":
        worker(sys.argv[2])
        return
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer composites per round")
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--against", metavar="REV", help="also time git revision REV, interleaved")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    if args.against:
        against(args.against, 3 if args.quick else 6)
        return
    n, rounds = (40, 3) if args.quick else (200, 5)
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
