"""Does the standard preset's denoiser pay for itself, and what are the cheapest settings that keep
its quality? One run, the same frames for every variant:

    python benchmarks/bench_denoise.py [--resolution 320 240] [--frames 3] [--cameras a,b]
                                       [--reference 1024] [--against REV] [--save DIR]

The demo scene (`generator.render.demo.demo_spec`: hand gripping a textured can) over `--frames`
frames from `--cameras`, rendered at the standard preset (16 samples, the combined image and the
light layers denoised by OpenImageDenoise, cropped to the geometry's window), once
at `--reference` samples without denoising as the reference, and in these variants:

- without denoising at 16, 32, 64 and 128 samples: the denoiser pays for itself when the standard
  preset's PSNR is higher than the undenoised PSNR at the same CPU time (interpolated in log time);
- denoised at 4, 8 and 12 samples, and with the guides' other prefilters (Accurate, Fast, None
  but the preset's; `render.denoise_prefilter`): the cheaper settings searched;
- the full frame (`render.crop: false`);
- the light layers denoised at another quality than the preset's, or not at all
  (`render.denoise_light_quality`): only the re-skinned hand (below) sees those layers;
- `--against REV`: the render job of git revision REV on the same spec (what the standard preset
  cost and gave there), run first and once more last so that machine load hits it like the rest.

And what one light layer's denoise pass costs at each quality on a full frame of that size
(`benchmarks/denoise_pass.py`: Blender's Denoise node timed on its own, interleaved repeats).

Per variant: CPU-s per render (the median over every render but each job's first, which also loads
kernels and builds the BVH) and the PSNR of the combined image against the reference, on the hand's
pixels and on all rendered pixels (linear values clipped to [0, 1], the MSE pooled over renders).
And the PSNR of the re-skinned hand, what a build's networks see of it: every skin of the asset
catalogue swapped onto the render by the compositor (`generator.compositing.skin_sheet.swapped`:
the skin swap reads the combined image and the light layers; the camera's white balance and
exposure, no other augmentation), 8-bit sRGB against the same swap onto the reference, MSE pooled
over the hand's pixels of every render and skin. Prints `FIGURE name value unit` lines for make
bench.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_render import render_timings  # noqa: E402
from revisions import export  # noqa: E402

from generator.compositing.skin_sheet import catalogue_skins, swapped  # noqa: E402
from generator.dataset.colorspace import encode_srgb8  # noqa: E402
from generator.dataset.layers import validate_layers  # noqa: E402
from generator.render.demo import demo_spec  # noqa: E402
from generator.render.exr import read_layers  # noqa: E402
from generator.render.launcher import blender_command, job_environment, run_render_job  # noqa: E402
from generator.scene.spec import LIGHT_QUALITIES, PRESETS, save_spec, spec_to_dict  # noqa: E402

UNDENOISED = (16, 32, 64, 128)
CHEAPER = (4, 8, 12)
"""Denoised sample counts below the standard preset's 16: the cheaper settings searched."""
PREFILTERS = tuple(p for p in ("Accurate", "Fast", "None") if p != PRESETS["standard"]["denoise_prefilter"])
"""OIDN guide prefilters other than the standard preset's."""
LIGHT_VARIANTS = tuple(
    q for q in LIGHT_QUALITIES if q not in ("High", PRESETS["standard"]["denoise_light_quality"])
)
"""The light layers' denoising other than the standard preset's, but for the dearer "High"
("None": not denoised)."""


def figure(name: str, value: float, unit: str) -> None:
    print(f"FIGURE {name} {value:.4g} {unit}", flush=True)


class Run:
    """The spec's shape shared by every variant: resolution, frames, cameras."""

    def __init__(self, tmp: Path, resolution, frames: int, cameras: tuple[str, ...], old_tree: Path | None):
        self.tmp, self.resolution, self.frames, self.cameras = tmp, resolution, frames, cameras
        self.old_tree = old_tree

    def spec(self, folder: Path, **render):
        return demo_spec(folder, frames=self.frames, resolution=self.resolution, preset="standard",
                         camera_names=self.cameras, **render)  # fmt: skip

    def render(self, name: str, **render) -> tuple[list[float], list[dict]]:
        """(CPU-s of every render but the job's first, layers of every render) of variant `name`."""
        folder = self.tmp / name
        spec = self.spec(folder, **render)
        out = run_render_job(save_spec(spec, folder / "spec.json"), [])
        return self._result(out, spec.output)

    def render_old(self, name: str) -> tuple[list[float], list[dict]]:
        """The standard preset rendered by the render job of the `--against` tree."""
        folder = self.tmp / name
        spec = self.spec(folder)
        d = spec_to_dict(spec)
        for key in ("crop", "denoise_light_quality"):  # fields the old tree may not know: its default
            d["render"].pop(key, None)
        (folder / "spec.json").write_text(json.dumps(d))
        env = job_environment()
        env["PYTHONPATH"] = str(self.old_tree)
        proc = subprocess.run(
            blender_command("render_job", [str(folder / "spec.json")]),
            cwd=self.old_tree, env=env, capture_output=True, text=True,
        )  # fmt: skip
        if proc.returncode != 0:
            raise RuntimeError(f"the render job of the --against tree failed: {proc.stderr[-2000:]}")
        return self._result(proc.stdout + proc.stderr, spec.output)

    def _result(self, output: str, folder: str) -> tuple[list[float], list[dict]]:
        cpu = [c for _, c in render_timings(output)]
        exrs = sorted(p for p in Path(folder).rglob("*.exr"))
        want = self.frames * len(self.cameras)
        if len(cpu) != want or len(exrs) != want:
            raise RuntimeError(f"{folder}: expected {want} renders, got {len(cpu)} timings, {len(exrs)} EXRs")
        return cpu[1:], [read_layers(p) for p in exrs]


def psnr(images: list[dict], references: list[dict], mask_of) -> float:
    """dB of the combined images against the references over `mask_of(reference)` pixels, MSE pooled."""
    err, n = 0.0, 0
    for img, ref in zip(images, references):
        m = mask_of(ref)
        d = np.clip(img["combined"][m], 0, 1).astype(np.float64) - np.clip(ref["combined"][m], 0, 1)
        err, n = err + float(np.sum(d**2)), n + d.size
    return 10 * math.log10(n / err) if err > 0 else float("inf")


class Reskinned:
    """PSNR of the re-skinned hand: `skins` swapped onto each render and onto its reference."""

    def __init__(self, references: list[dict], skins: list[str]):
        self.skins = skins
        self.masks = [hand(r) for r in references]
        self.truth = [self._swaps(r, m) for r, m in zip(references, self.masks)]

    def _swaps(self, layers: dict, mask: np.ndarray) -> list[np.ndarray]:
        checked = validate_layers(dict(layers))
        return [swapped(checked, skin)[mask].astype(np.float64) for skin in self.skins]

    def psnr(self, images: list[dict]) -> float:
        err, n = 0.0, 0
        for img, mask, truth in zip(images, self.masks, self.truth):
            for got, want in zip(self._swaps(img, mask), truth):
                err, n = err + float(np.sum((got - want) ** 2)), n + got.size
        return 10 * math.log10(255.0**2 * n / err) if err > 0 else float("inf")


def hand(layers: dict) -> np.ndarray:
    return layers["mask_hand"]


def rendered(layers: dict) -> np.ndarray:
    return layers["alpha"] > 0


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

    def save(name: str, layers: list[dict]) -> None:
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
            rgb = encode_srgb8(np.clip(layers[-1]["combined"], 0, 1))
            cv2.imwrite(str(folder / f"denoise_{name}_{res[0]}x{res[1]}.png"), rgb[..., ::-1])

    return save


def pass_costs(res, repeats: int) -> None:
    """Print (and FIGURE) the CPU-s of one light-layer denoise pass per quality at `res`."""
    script = REPO / "benchmarks" / "denoise_pass.py"
    args = [sys.executable, str(script), *map(str, res), f"--repeats={repeats}"]
    proc = subprocess.run(args, capture_output=True, text=True, check=True)
    tag = f"{res[0]}x{res[1]}"
    cost = {}
    for quality, median, lo, hi in re.findall(r"^PASS (\S+) (\S+) (\S+) (\S+)$", proc.stdout, re.M):
        cost[quality] = float(median)
        print(f"one light-layer denoise pass, {tag} full frame, {quality}: {median} CPU-s ({lo}-{hi})")
        figure(f"denoise_light_pass_{quality.lower()}_{tag}_cpu_s", float(median), "s")
    print(f"two light layers at Fast instead of Balanced: {2 * (cost['Balanced'] - cost['Fast']):.3f} CPU-s "
          f"less per full {tag} frame")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--resolution", type=int, nargs=2, default=(320, 240))
    p.add_argument("--frames", type=int, default=3, help="frames per variant (the first render is not timed)")
    p.add_argument("--cameras", default="head_centre,shoulder_same")
    p.add_argument("--reference", type=int, default=1024, help="samples of the undenoised reference")
    p.add_argument("--against", metavar="REV", help="also render with git revision REV's render job")
    p.add_argument("--quick", action="store_true", help="2 frames, one camera, reference at 256 samples")
    p.add_argument("--save", type=Path, help="write each variant's last render as an sRGB PNG here")
    a = p.parse_args(argv)
    frames, cameras = (2, ("head_centre",)) if a.quick else (max(2, a.frames), tuple(a.cameras.split(",")))
    ref_samples = min(a.reference, 256) if a.quick else a.reference
    res = tuple(a.resolution)
    tag = f"{res[0]}x{res[1]}"
    save = _saver(a.save, res)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run = Run(tmp, res, frames, cameras, export(a.against, tmp / "against") if a.against else None)
        _, ref = run.render("ref", samples=ref_samples, denoise=False)
        save("reference", ref)
        hand_px = sum(int(hand(r).sum()) for r in ref)
        print(f"{tag}, {frames} frames x {len(cameras)} cameras ({', '.join(cameras)}), reference "
              f"{ref_samples} samples undenoised, {hand_px} hand pixels")  # fmt: skip
        reskinned = Reskinned(ref, list(catalogue_skins().values()))
        results: dict[str, tuple[float, float, float, float]] = {}

        def measure(name: str, cpu: list[float], layers: list[dict]) -> tuple[float, ...]:
            t = statistics.median(cpu)
            results[name] = (t, psnr(layers, ref, hand), psnr(layers, ref, rendered), reskinned.psnr(layers))
            save(name, layers)
            return results[name]

        old_cpu, old = run.render_old("against_first") if a.against else ([], None)
        t_std, p_std, q_std, r_std = measure("standard", *run.render("standard"))
        for s in UNDENOISED:
            measure(f"undenoised_{s}", *run.render(f"raw{s}", samples=s, denoise=False))
        for prefilter in PREFILTERS:
            layers = run.render(f"pre{prefilter}", denoise_prefilter=prefilter)
            measure(f"prefilter_{prefilter.lower()}", *layers)
        for quality in LIGHT_VARIANTS:
            layers = run.render(f"light{quality}", denoise_light_quality=quality)
            measure(f"light_{quality.lower()}", *layers)
        for s in CHEAPER:
            measure(f"denoised_{s}", *run.render(f"den{s}", samples=s))
        measure("full_frame", *run.render("full", crop=False))
        if a.against:
            more, _ = run.render_old("against_last")
            measure(f"against_{a.against}", old_cpu + more, old)
        print(f"{len(reskinned.skins)} skins swapped onto every render for the re-skinned hand")
        for name, (t, ph, pr, rs) in results.items():
            print(f"{name:>22}: {t:6.2f} CPU-s per render ({t / t_std:.2f}x standard), PSNR {ph:.2f} dB "
                  f"on the hand ({ph - p_std:+.2f}), {pr:.2f} dB on all rendered pixels "
                  f"({pr - q_std:+.2f}), {rs:.2f} dB on the re-skinned hand ({rs - r_std:+.2f})")  # fmt: skip
            figure(f"denoise_{name}_{tag}_cpu_s", t, "s")
            figure(f"denoise_{name}_{tag}_psnr_hand", ph, "dB")
            figure(f"denoise_{name}_{tag}_psnr_rendered", pr, "dB")
            figure(f"denoise_{name}_{tag}_psnr_reskinned", rs, "dB")
        for column, what, key in ((1, "hand", ""), (3, "re-skinned hand", "_reskinned")):
            points = sorted(
                (results[f"undenoised_{s}"][0], results[f"undenoised_{s}"][column]) for s in UNDENOISED
            )
            p_same, p_ours = at_time(points, t_std), results["standard"][column]
            verdict = "pays for itself" if p_ours > p_same else "does NOT pay for itself"
            print(f"at the standard preset's {t_std:.2f} CPU-s an undenoised render reaches {p_same:.2f} dB "
                  f"on the {what}: the denoiser {verdict} ({p_ours - p_same:+.2f} dB)")  # fmt: skip
            figure(f"denoise_undenoised_same_cpu_{tag}_psnr{key}", p_same, "dB")
            figure(
                f"denoise_gain_{tag}{key}", p_ours - p_same, "dB (target >= 0: the denoiser pays for itself)"
            )
    pass_costs(res, 4 if a.quick else 10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
