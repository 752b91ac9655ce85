"""Speed and size of the shard format on one core: encode, write, read back, validate.

Samples are the synthetic ones of `tests.fixtures.synthetic_dataset` (real annotations, drawn images)
with Gaussian noise added to colour (sigma 4 levels) and depth (sigma 2 mm on valid pixels), so
the PNGs compress roughly like sensor-simulated composites rather than like flat drawings; real
textured composites may compress differently, so the zlib settings of the PNGs are also compared
on production composites (`png_production`: the real 640x480 render composited with the whole
asset catalogue, as `bench_composite --production` makes them). Prints `FIGURE name value unit`
lines for make bench.

Raw-layer samples (`raw_layers: true`, what training's on-the-fly compositing decodes every
epoch) are timed on the layers of real renders: the benchmarks' 640x480 demo frame from each of
the five cameras (`benchmarks/real_render.py: real_views`: both SR300 cameras, the depth camera's
view a geometry view, as builds render; rendered once into its cache), so that the figure is the
mix of views a build encodes (the chest camera's raw sample is about three times head_centre's),
encoded with `codec.encode_raw_sample` and decoded with `decode_raw_sample` and
`decode_raw_color_layers`; per camera the best of several rounds, the figure their mean.
`--raw-against REV` times git revision REV's codec on the same layers in the same run: two worker
processes side by side, one per CPU, swapped every round; the ratios are the medians of the
rounds' ratios.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"  # one core, before numpy/cv2 load

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the test fixture's samples
sys.path.insert(1, str(Path(__file__).resolve().parent))  # revisions, bench_composite
if __name__ == "__main__" and len(sys.argv) == 3 and sys.argv[1] == "--raw-worker":
    sys.path.insert(0, sys.argv[2])  # the code tree this worker measures, before generator loads

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from revisions import export, one_round, pin_side_by_side, require_tree  # noqa: E402

from generator.dataset import codec  # noqa: E402
from generator.dataset import shards as sh  # noqa: E402
from generator.pipeline.validate import validate  # noqa: E402
from tests.fixtures.synthetic_dataset import labelled_drawing, sample_annotation  # noqa: E402

cv2.setNumThreads(1)


def make_samples(n: int, width: int, height: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        key = codec.make_key(f"scene{i // 10:04d}", "head_centre", i % 10)
        ann = sample_annotation(rng, key, "head_centre", width=width, height=height, sex="female",
                                with_object=i % 2 == 1, seed=i)  # fmt: skip
        ann, images = labelled_drawing(ann, rng)  # validate (timed below) checks labels against pixels
        for name in ("color", "color_on_depth"):
            noisy = images[name].astype(np.float32) + rng.normal(0, 4, images[name].shape)
            images[name] = np.clip(noisy, 0, 255).astype(np.uint8)
        d = images["depth"]
        noisy = np.where(d > 0, d + rng.normal(0, 2, d.shape), 0)
        images["depth"] = np.clip(noisy, 0, 1500).astype(np.uint16)
        out.append((key, images, ann))
    return out


def run(n: int, width: int, height: int) -> None:
    tag = f"{width}x{height}"
    samples = make_samples(n, width, height)
    t0 = time.perf_counter()
    encoded = [codec.encode_sample(k, im, a) for k, im, a in samples]
    t_enc = (time.perf_counter() - t0) / n
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        with sh.ShardWriter(root / "shards", "shard-000000") as w:
            for s in encoded:
                w.write(s)
        t_write = (time.perf_counter() - t0) / n
        sh.write_manifest(root, {"bench": True}, 0)
        size = (root / "shards" / "shard-000000.tar").stat().st_size
        t0 = time.perf_counter()
        for _ in sh.iter_samples(root):
            pass
        t_read = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        problems = validate(root, quiet=True)
        t_val = (time.perf_counter() - t0) / n
        assert not problems, problems
    print(f"{tag}: {n} samples, {size / n / 1024:.1f} KiB per sample in the shard")
    print(f"  encode {t_enc * 1e3:.2f} ms, write {t_write * 1e3:.2f} ms, read+decode {t_read * 1e3:.2f} ms, "
          f"validate {t_val * 1e3:.2f} ms per sample")  # fmt: skip
    print(f"FIGURE shard_bytes_per_sample_{tag} {size / n / 1024:.1f} KiB")
    print(f"FIGURE shard_encode_{tag} {t_enc * 1e3:.2f} ms/sample")
    print(f"FIGURE shard_write_{tag} {t_write * 1e3:.3f} ms/sample")
    print(f"FIGURE shard_read_decode_{tag} {t_read * 1e3:.2f} ms/sample")
    print(f"FIGURE shard_validate_{tag} {t_val * 1e3:.2f} ms/sample")


PNG_VARIANTS = {
    "level 1": (cv2.IMWRITE_PNG_COMPRESSION, 1),
    "level 3": (cv2.IMWRITE_PNG_COMPRESSION, 3),
    "level 6": (cv2.IMWRITE_PNG_COMPRESSION, 6),
    "Huffman only": (
        cv2.IMWRITE_PNG_COMPRESSION,
        3,
        cv2.IMWRITE_PNG_STRATEGY,
        cv2.IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY,
    ),
    "in use": codec.PNG_PARAMS,
}
"""zlib settings compared by `png_settings` (the first three with zlib's default strategy)."""


def png_settings(tag: str, images: list[np.ndarray], rounds: int = 3) -> None:
    """Size and time of PNG-encoding `images` (the four PNGs of each sample, as `encode_png` gets
    them, BGR) per zlib setting of `PNG_VARIANTS`, against the one in use (`codec.PNG_PARAMS`);
    best of `rounds`, the settings interleaved round by round."""
    best = dict.fromkeys(PNG_VARIANTS, float("inf"))
    size = dict.fromkeys(PNG_VARIANTS, 0)
    for _ in range(rounds):
        for name, params in PNG_VARIANTS.items():
            t0 = time.perf_counter()
            size[name] = sum(len(cv2.imencode(".png", img, params)[1]) for img in images)
            best[name] = min(best[name], time.perf_counter() - t0)
    n = len(images) / 4
    for name in PNG_VARIANTS:
        ratios = f"size x{size[name] / size['in use']:.3f}, time x{best[name] / best['in use']:.2f}"
        print(f"  PNG {name} ({tag}): {size[name] / n / 1024:.0f} KiB, {best[name] / n * 1e3:.1f} ms per "
              f"sample; {ratios} of the one in use")  # fmt: skip
        slug = name.replace(" ", "_")
        print(f"FIGURE png_{slug}_size_ratio_{tag} {size[name] / size['in use']:.3f} x")
        print(f"FIGURE png_{slug}_time_ratio_{tag} {best[name] / best['in use']:.2f} x")


def _bgr(images: dict) -> list[np.ndarray]:
    """A sample's four images as `encode_png` passes them to cv2 (colour as BGR, contiguous)."""
    out = []
    for name in codec.REQUIRED_IMAGES:
        img = images[name]
        out.append(np.ascontiguousarray(img[..., ::-1] if img.ndim == 3 else img))
    return out


def png_synthetic(n: int, width: int, height: int) -> None:
    """`png_settings` on the noisy synthetic samples of `run`."""
    images = [img for _, sample, _ in make_samples(n, width, height, seed=1) for img in _bgr(sample)]
    png_settings(f"synthetic_{width}x{height}", images)


def png_production(n: int) -> None:
    """`png_settings` on production composites at 640x480: the real renders of
    `benchmarks/real_render.py` (the five cameras) composited with the whole asset catalogue, as
    `bench_composite --production` makes them (a new seed, so texture and background, per
    sample)."""
    from bench_composite import ProductionViews, catalogue_bank

    bank, render = catalogue_bank(), ProductionViews(640, 480)
    images = [img for s in range(n) for img in _bgr(render.sample(s, bank))]
    png_settings("production_640x480", images)


def raw_worker(tree: str) -> None:
    """Serve `N` lines on stdin: N encode + decode rounds of each camera's raw sample of the real
    render with the codec of the code tree `tree`; print, per camera, "encode_s decode_s bytes"
    (best round), all on one line."""
    import generator
    from generator.dataset import codec as c
    from generator.dataset.annotation import Annotation

    require_tree(tree, generator)  # sys.path[0] is `tree` (set before any import)
    from generator.compositing import _heap
    from generator.dataset.layers import validate_layers
    from generator.render.exr import read_layers

    _heap.keep_freed_memory()  # as in a training loader, whose compositor sets it on first use
    views = []
    for depth_exr, color_exr in _raw_fixture():
        key = f"bench/{depth_exr.parent.name}/00000000"
        ann = Annotation.from_dict(json.loads(_stick_annotation_json(key)))
        views.append(
            (key, validate_layers(read_layers(depth_exr)), validate_layers(read_layers(color_exr)), ann)
        )
    print("ready", flush=True)
    for line in sys.stdin:
        figures = []
        for key, layers, color, ann in views:
            best = [float("inf")] * 2
            for _ in range(int(line)):
                t0 = time.perf_counter()
                sample = c.encode_raw_sample(key, layers, ann, color)
                t1 = time.perf_counter()
                c.decode_raw_sample(sample), c.decode_raw_color_layers(sample)
                t2 = time.perf_counter()
                best = [min(best[0], t1 - t0), min(best[1], t2 - t1)]
            figures += [*best, len(sample[c.RAW_LAYERS]) + len(sample[c.RAW_COLOR_LAYERS])]
        print(*figures, flush=True)


def _raw_fixture() -> list[tuple[Path, Path]]:
    from real_render import real_views

    return real_views(640, 480)


def _stick_annotation_json(key: str) -> bytes:
    """A valid annotation for the raw sample (its cost does not depend on it)."""
    from training.data.stick_shards import make_sample

    sample = make_sample(0, 0, 640, 480, raw=True)
    ann = json.loads(sample["json"])
    ann["key"] = key
    return json.dumps(ann).encode()


def raw_layers(rounds: int, per_round: int, against: str | None) -> None:
    """Encode and decode ms and bytes of the real render's raw samples (the mean over the five
    cameras), this tree (and `against`)."""
    cameras = [d.parent.name for d, _ in _raw_fixture()]  # rendered once, before the workers time anything
    root = str(Path(__file__).resolve().parent.parent)
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this tree": root}
        if against:
            trees[against] = str(export(against, Path(tmp) / "rev", ("generator", "handmodel")))
        cmd = {name: [sys.executable, __file__, "--raw-worker", tree] for name, tree in trees.items()}
        pipes = dict(stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=tmp)
        procs = {name: subprocess.Popen(c, **pipes) for name, c in cmd.items()}
        for name, proc in procs.items():
            if proc.stdout.readline().strip() != "ready":
                raise SystemExit(f"the raw-layer worker for {name} failed to start")
        best = {
            name: np.full((len(cameras), 3), np.inf) for name in trees
        }  # per camera: encode, decode, bytes
        per_round_means = {name: [] for name in trees}  # per round: the cameras' mean

        def ask(name: str) -> None:
            procs[name].stdin.write(f"{per_round}\n")
            procs[name].stdin.flush()

        def answer(name: str) -> None:
            got = np.array(procs[name].stdout.readline().split(), float).reshape(len(cameras), 3)
            best[name] = np.minimum(best[name], got)
            per_round_means[name].append(got.mean(axis=0))

        for r in range(rounds):
            # one CPU each, swapped every round: load hits both alike (one worker: nothing to pin)
            side_by_side = pin_side_by_side([proc.pid for proc in procs.values()], r)
            one_round(list(procs)[:: 1 if r % 2 == 0 else -1], ask, answer, side_by_side)
        for proc in procs.values():
            proc.stdin.close()
            proc.wait()
    for name, per_camera in best.items():
        for camera, (enc, dec, size) in zip(cameras, per_camera):
            print(f"raw sample, 640x480 real render, {camera}, both SR300 cameras ({name}): "
                  f"{size / 1e6:.2f} MB, encode {enc * 1e3:.1f} ms, decode {dec * 1e3:.1f} ms")  # fmt: skip
        enc, dec, size = per_camera.mean(axis=0)
        print(f"raw sample, mean of the {len(cameras)} cameras ({name}): {size / 1e6:.2f} MB, "
              f"encode {enc * 1e3:.1f} ms, decode {dec * 1e3:.1f} ms")  # fmt: skip
    best = {name: per_camera.mean(axis=0) for name, per_camera in best.items()}
    enc, dec, size = best["this tree"]
    print(f"FIGURE raw_sample_bytes_640x480 {size / 1e6:.3f} MB")
    print(f"FIGURE raw_sample_encode_640x480 {enc * 1e3:.1f} ms")
    print(f"FIGURE raw_sample_decode_640x480 {dec * 1e3:.1f} ms")
    if against:
        # per round, this tree over REV (timed side by side), the cameras' means; the median
        ratio = np.median(np.array(per_round_means["this tree"]) / np.array(per_round_means[against]), axis=0)
        ratios = f"bytes {ratio[2]:.3f}x, encode {ratio[0]:.3f}x, decode {ratio[1]:.3f}x"
        print(f"against {against} (medians of {rounds} rounds side by side): {ratios}")
        print(f"FIGURE raw_sample_decode_against_rev {ratio[1]:.3f} x")
        print(f"FIGURE raw_sample_encode_against_rev {ratio[0]:.3f} x")


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--raw-worker":
        raw_worker(sys.argv[2])
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples (the make bench default)")
    ap.add_argument("--full", action="store_true", help="more samples")
    ap.add_argument("--raw-against", metavar="REV", help="also time git revision REV's raw-layer codec")
    ap.add_argument("--only-raw", action="store_true", help="only the raw-layer figures")
    args = ap.parse_args()
    n = 200 if args.full else 40
    if not args.only_raw:
        for width, height in ((320, 240), (640, 480)):
            run(n, width, height)
        png_synthetic(n // 2, 320, 240)
        png_production(8 if args.quick else 24)
    # an even number of rounds: with --raw-against, each tree as often on each CPU
    raw_layers(rounds=4 if args.quick else 6, per_round=3, against=args.raw_against)


if __name__ == "__main__":
    main()
