"""Does the standard preset's denoiser pay for itself? One run, the same frame:

    python benchmarks/bench_denoise.py [--resolution 320 240] [--reference 1024]

The demo frame (`generator.render.demo.demo_spec`, hand gripping a can, head_centre camera)
rendered at the standard preset (16 samples + OpenImageDenoise on the combined image and the light
layers), without denoising at 16, 32, 64 and 128 samples, and once at `--reference` samples
without denoising as the reference. Per variant: CPU-s of the steady render (the job's second
frame; the first also loads kernels and builds the BVH) and the PSNR of the combined image on the
hand's pixels against the reference (linear values clipped to [0, 1]). The undenoised PSNR at the
standard preset's CPU time is interpolated (in log time) between the undenoised variants: the
denoiser pays for itself when the standard preset's PSNR is higher. Cheaper settings: the same
preset denoised at 4, 8 and 12 samples, and at 16 with the guides' prefilter Fast or None
(`render.denoise_prefilter`), against the standard's PSNR.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_render import render_timings  # noqa: E402

from generator.dataset.colorspace import encode_srgb8  # noqa: E402
from generator.render.demo import demo_spec  # noqa: E402
from generator.render.exr import read_layers  # noqa: E402
from generator.render.launcher import run_render_job  # noqa: E402
from generator.scene.spec import save_spec  # noqa: E402

UNDENOISED = (16, 32, 64, 128)
CHEAPER = (4, 8, 12)
"""Denoised sample counts below the standard preset's 16: the cheaper settings searched."""
PREFILTERS = ("Fast", "None")
"""OIDN guide prefilters other than the standard preset's Accurate."""


def figure(name: str, value: float, unit: str) -> None:
    print(f"FIGURE {name} {value:.4g} {unit}", flush=True)


def render(folder: Path, resolution, **render) -> tuple[float, dict]:
    """(CPU-s of the second render, layers of the second frame) of a two-frame job."""
    spec = demo_spec(folder, frames=2, resolution=resolution, preset="standard",
                     camera_names=("head_centre",), **render)  # fmt: skip
    out = run_render_job(save_spec(spec, folder / "spec.json"), [])
    cpu = [c for _, c in render_timings(out)]
    exrs = sorted(Path(spec.output).rglob("*.exr"))
    if len(cpu) < 2 or len(exrs) < 2:
        raise RuntimeError(f"{folder}: expected two renders, got {len(cpu)} timings and {len(exrs)} EXRs")
    return cpu[1], read_layers(exrs[1])


def psnr(image: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> float:
    """dB over the (H, W) `mask` pixels of two (H, W, 3) linear images clipped to [0, 1]."""
    d = np.clip(image[mask], 0, 1) - np.clip(reference[mask], 0, 1)
    mse = float(np.mean(d.astype(np.float64) ** 2))
    return 10 * math.log10(1.0 / mse) if mse > 0 else float("inf")


def at_time(points: list[tuple[float, float]], t: float) -> float:
    """PSNR interpolated in log time through (cpu_s, psnr) points sorted by time; clamped ends."""
    if t <= points[0][0]:
        return points[0][1]
    for (t0, p0), (t1, p1) in zip(points, points[1:]):
        if t <= t1:
            return p0 + (p1 - p0) * (math.log(t) - math.log(t0)) / (math.log(t1) - math.log(t0))
    return points[-1][1]


def _saver(folder: Path | None, res):
    """save(name, layers): the combined image as an sRGB PNG in `folder` (nothing when None)."""
    import cv2

    def save(name: str, layers: dict) -> None:
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
            rgb = encode_srgb8(np.clip(layers["combined"], 0, 1))
            cv2.imwrite(str(folder / f"denoise_{name}_{res[0]}x{res[1]}.png"), rgb[..., ::-1])

    return save


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--resolution", type=int, nargs=2, default=(320, 240))
    p.add_argument("--reference", type=int, default=1024, help="samples of the undenoised reference")
    p.add_argument("--quick", action="store_true", help="reference at 256 samples (for make bench)")
    p.add_argument("--save", type=Path, help="write the renders as sRGB PNGs here")
    a = p.parse_args(argv)
    ref_samples = min(a.reference, 256) if a.quick else a.reference
    res = tuple(a.resolution)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _, ref = render(tmp / "ref", res, samples=ref_samples, denoise=False)
        save = _saver(a.save, res)
        save("reference", ref)
        mask = ref["mask_hand"]
        t_std, std = render(tmp / "std", res)
        p_std = psnr(std["combined"], ref["combined"], mask)
        save("standard", std)
        print(f"{res[0]}x{res[1]}, reference {ref_samples} samples undenoised, {int(mask.sum())} hand pixels")
        print(f"standard (16 samples + denoising): {t_std:.2f} CPU-s, PSNR {p_std:.2f} dB")
        points = []
        for s in UNDENOISED:
            t, lay = render(tmp / f"raw{s}", res, samples=s, denoise=False)
            points.append((t, psnr(lay["combined"], ref["combined"], mask)))
            print(f"undenoised {s} samples: {t:.2f} CPU-s, PSNR {points[-1][1]:.2f} dB")
        points.sort()
        p_same = at_time(points, t_std)
        for prefilter in PREFILTERS:
            t, lay = render(tmp / f"pre{prefilter}", res, denoise_prefilter=prefilter)
            q = psnr(lay["combined"], ref["combined"], mask)
            save(f"prefilter_{prefilter.lower()}", lay)
            print(f"standard with prefilter {prefilter}: {t:.2f} CPU-s ({t / t_std:.2f}x standard), "
                  f"PSNR {q:.2f} dB ({q - p_std:+.2f} dB against standard)")  # fmt: skip
            figure(f"denoise_prefilter_{prefilter.lower()}_{res[0]}x{res[1]}_psnr", q, "dB")
            figure(f"denoise_prefilter_{prefilter.lower()}_{res[0]}x{res[1]}_cpu_s", t, "s")
        for s in CHEAPER:
            t, lay = render(tmp / f"den{s}", res, samples=s)
            q = psnr(lay["combined"], ref["combined"], mask)
            print(f"denoised {s} samples: {t:.2f} CPU-s ({t / t_std:.2f}x standard), PSNR {q:.2f} dB "
                  f"({q - p_std:+.2f} dB against standard)")  # fmt: skip
            figure(f"denoise_{s}_samples_{res[0]}x{res[1]}_psnr", q, "dB")
            figure(f"denoise_{s}_samples_{res[0]}x{res[1]}_cpu_s", t, "s")
        tag = f"{res[0]}x{res[1]}"
        figure(f"denoise_standard_{tag}_cpu_s", t_std, "s")
        figure(f"denoise_standard_{tag}_psnr", p_std, "dB")
        figure(f"denoise_undenoised_same_cpu_{tag}_psnr", p_same, "dB")
        verdict = "pays for itself" if p_std > p_same else "does NOT pay for itself"
        print(f"at the standard preset's {t_std:.2f} CPU-s an undenoised render reaches {p_same:.2f} dB: "
              f"the denoiser {verdict} ({p_std - p_same:+.2f} dB)")  # fmt: skip
        figure(f"denoise_gain_{tag}", p_std - p_same, "dB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
