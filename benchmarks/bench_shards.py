"""Speed and size of the shard format on one core: encode, write, read back, validate.

Samples are the synthetic ones of `tests.fixtures.synthetic_dataset` (real annotations, drawn images)
with Gaussian noise added to colour (sigma 4 levels) and depth (sigma 2 mm on valid pixels), so
the PNGs compress roughly like sensor-simulated composites rather than like flat drawings; real
textured composites may compress differently. Prints `FIGURE name value unit` lines for make bench.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"  # one core, before numpy/cv2 load

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the test fixture's samples

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from generator.dataset import codec  # noqa: E402
from generator.dataset import shards as sh  # noqa: E402
from generator.pipeline.validate import validate  # noqa: E402
from tests.fixtures.synthetic_dataset import draw_images, sample_annotation  # noqa: E402

cv2.setNumThreads(1)


def make_samples(n: int, width: int, height: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        key = codec.make_key(f"scene{i // 10:04d}", "head_centre", i % 10)
        ann = sample_annotation(rng, key, "head_centre", width=width, height=height, sex="female",
                                with_object=i % 2 == 1, seed=i)  # fmt: skip
        images = draw_images(ann, rng)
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


def png_levels(n: int, width: int, height: int, levels=(1, 3, 6)) -> None:
    """Size and time of the four PNGs of a sample per zlib level, relative to the level we use."""
    samples = make_samples(n, width, height, seed=1)
    res = {}
    for level in levels:
        t0, total = time.perf_counter(), 0
        for _, images, _ in samples:
            for img in images.values():
                img = np.ascontiguousarray(img[..., ::-1] if img.ndim == 3 else img)
                total += len(cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, level])[1])
        res[level] = (time.perf_counter() - t0, total)
    t_ref, s_ref = res[codec.PNG_COMPRESSION]
    for level, (t, s) in res.items():
        print(
            f"  PNG level {level}: size x{s / s_ref:.3f}, time x{t / t_ref:.2f} "
            f"(vs level {codec.PNG_COMPRESSION})"
        )
        print(f"FIGURE png_level{level}_size_ratio_{width}x{height} {s / s_ref:.3f} x")
        print(f"FIGURE png_level{level}_time_ratio_{width}x{height} {t / t_ref:.2f} x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples (the make bench default)")
    ap.add_argument("--full", action="store_true", help="more samples")
    args = ap.parse_args()
    n = 200 if args.full else 40
    for width, height in ((320, 240), (640, 480)):
        run(n, width, height)
    png_levels(n // 2, 320, 240)


if __name__ == "__main__":
    main()
