"""Speed and memory of the render job (issue 4, item 6), all figures from one run.

    python benchmarks/bench_render.py            # full figures (about 20 min on 2 busy cores)
    python benchmarks/bench_render.py --quick    # reduced (320x240, fewer frames; a few minutes)

Scene: the demo scene (`generator.render.demo.demo_spec`): WebXR hand with the subsurface skin,
the arm, a textured can, the studio HDRI and one area light, 13 layers written per
(frame, camera) as a multilayer EXR plus the raw preview PNG.

Figures:
- per preset and resolution: seconds per (frame, camera) in a running job (the first render of a
  job, which also loads kernels and builds the scene's BVH, is reported as `first_render`);
- overhead share: each render is modelled as t(S) = overhead + S * c (S samples): rendering the
  same frames at 1 sample and at the preset's S gives c and the overhead (scene update, BVH,
  denoising, compositing, file writing); share = overhead / t(S); a third job at 1 sample without
  denoising splits the denoisers' share off (`denoise_share`, `overhead_share_excl_denoise`, the
  issue's target: <= 10 % at the standard preset). The three jobs run interleaved, several
  rounds, each job several renders (medians of the steady renders, i.e. all but each job's
  first); the estimates are printed raw, without clamping, with their per-round min and max (a
  negative estimate is what was measured: the difference is within the noise);
- peak RSS after 20 and after 200 renders (draft, 320x240) and its growth;
- the naive ways, as ratios against the job (draft, 320x240, same frames): a new process per
  frame (`naive_process_ratio`), and one process rendering without persistent data
  (`naive_nopersist_ratio`). Ratios compare wall time per (frame, camera), including process
  start and scene build, amortised over the frames rendered;
- the colour view both ways (standard preset, the same job): CPU-s of rendering the colour camera
  (`render.color_camera`) per (frame, camera) beside the depth camera's render, and the
  compositor's colour-view stage when it composites the rendered view and when it warps the
  depth view instead (`color_view_render_ms`, `color_view_warp_ms`), with the CPU-s per sample of
  each way (render + composite); and the same frames with the depth camera's view rendered as a
  geometry view (`render.depth_view: geometry`, one sample, undenoised; the build's default with
  the colour camera), its CPU-s against the shaded view's.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from generator.render.demo import demo_spec  # noqa: E402
from generator.render.launcher import run_render_job  # noqa: E402
from generator.scene.spec import save_spec, spec_from_dict, spec_to_dict  # noqa: E402


def figure(name: str, value: float, unit: str) -> None:
    print(f"FIGURE {name} {value:.4g} {unit}", flush=True)


def render_timings(output: str) -> list[tuple[float, float]]:
    """(wall, cpu) seconds of every render a job's output reports (`TIMING frame` lines)."""
    return [
        (float(a), float(b)) for a, b in re.findall(r"^TIMING frame \S+ \S+ ([\d.]+) ([\d.]+)$", output, re.M)
    ]


def job(spec, folder: Path, extra=()) -> dict:
    """Run one job: wall and CPU seconds of the process, build and per-render (wall, cpu), RSS trace."""
    path = save_spec(spec, folder / f"spec_{time.monotonic_ns()}.json")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    output = run_render_job(path, list(extra))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    renders = render_timings(output)
    rss = [int(m) for m in re.findall(r"^RSS \d+ (\d+)$", output, re.M)]
    build = tuple(map(float, re.search(r"^TIMING build ([\d.]+) ([\d.]+)$", output, re.M).groups()))
    return {"wall": wall, "cpu": cpu, "build": build, "renders": renders, "rss": rss}


def scene(folder: Path, frames: int, resolution, preset: str, cameras, **render):
    return demo_spec(
        folder, frames=frames, resolution=resolution, preset=preset, camera_names=cameras, **render
    )


def mean(xs):
    return sum(xs) / len(xs)


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def split(cpu_S: float, cpu_1: float, cpu_1_raw: float, S: int) -> dict:
    """The overhead model from steady CPU-s per render at S samples, at 1 sample, and at 1 sample
    without denoising. No clamps: a negative estimate is returned as measured."""
    per_sample = (cpu_S - cpu_1) / (S - 1) if S > 1 else 0.0
    overhead = cpu_1 - per_sample
    denoise = cpu_1 - cpu_1_raw
    return {
        "per_sample": per_sample,
        "overhead": 100.0 * overhead / cpu_S,
        "denoise": 100.0 * denoise / cpu_S,
        "excl_denoise": 100.0 * (overhead - denoise) / cpu_S,
    }


TARGET_OVERHEAD = 10.0  # % of a render outside path tracing and denoising, standard preset


def bench_presets(folder: Path, resolutions, presets, frames: int, cameras, rounds: int = 3) -> None:
    """Per preset and resolution, `rounds` rounds of three jobs run interleaved (preset's S samples,
    1 sample, 1 sample without denoising), each job several renders; the first render of every job
    (kernel load, BVH) is left out of the steady figures."""
    for w, h in resolutions:
        for preset in presets:
            n_frames = min(frames, 2) if preset == "high" else frames
            cams = cameras[:1] if preset == "high" else cameras
            variants = {
                "full": {},
                "one": {"samples": 1},
                "raw": {"samples": 1, "denoise": False},
            }
            S = scene(folder, n_frames, (w, h), preset, cams).render.resolved_samples()
            runs = {k: [] for k in variants}  # per round: the job's dict
            for _ in range(rounds):
                for name, extra in variants.items():
                    runs[name].append(job(scene(folder, n_frames, (w, h), preset, cams, **extra), folder))

            def steady(name, col, r=None, runs=runs):
                jobs = runs[name] if r is None else [runs[name][r]]
                return [x[col] for j in jobs for x in (j["renders"][1:] or j["renders"])]

            cpu = {name: steady(name, 1) for name in variants}
            wall = steady("full", 0)
            pooled = split(median(cpu["full"]), median(cpu["one"]), median(cpu["raw"]), S)
            per_round = [split(*(median(steady(name, 1, r)) for name in variants), S) for r in range(rounds)]
            tag = f"{preset}_{w}x{h}"
            firsts = [j["renders"][0][0] for j in runs["full"]]
            print(
                f"{tag}: {S} samples, {rounds} rounds x 3 jobs interleaved, "
                f"{len(runs['full'][0]['renders'])} renders per job "
                f"({len(cpu['full'])} steady renders per variant), build "
                f"{runs['full'][0]['build'][0]:.2f} s, first render {median(firsts):.2f} s",
                flush=True,
            )
            for name, label in (
                ("full", f"{S} samples"),
                ("one", "1 sample"),
                ("raw", "1 sample, no denoise"),
            ):
                xs = cpu[name]
                print(
                    f"  steady CPU-s per render, {label}: median {median(xs):.3f} "
                    f"(min {min(xs):.3f}, max {max(xs):.3f}; {' '.join(f'{x:.3f}' for x in xs)})"
                )
            print(
                f"  steady wall s per render at {S} samples: median {median(wall):.3f} "
                f"(min {min(wall):.3f}, max {max(wall):.3f})"
            )
            for key, label in (
                ("overhead", "overhead share (incl. denoising)"),
                ("denoise", "denoise share"),
                ("excl_denoise", "overhead outside path tracing + denoising"),
            ):
                rs = [pr[key] for pr in per_round]
                print(
                    f"  {label}: {pooled[key]:+.1f} % from the medians; per round "
                    f"{', '.join(f'{x:+.1f}' for x in rs)} % (min {min(rs):+.1f}, max {max(rs):+.1f})"
                )
            figure(f"render_{tag}_s_per_frame_camera", median(wall), "s")
            figure(f"render_{tag}_cpu_s_per_frame_camera", median(cpu["full"]), "cpu-s")
            figure(f"render_{tag}_first_render", median(firsts), "s")
            figure(f"render_{tag}_overhead_share", pooled["overhead"], "%")
            figure(f"render_{tag}_denoise_share", pooled["denoise"], "%")
            unit = f"% (target <= {TARGET_OVERHEAD:.0f} %)" if preset == "standard" else "%"
            figure(f"render_{tag}_overhead_share_excl_denoise", pooled["excl_denoise"], unit)
            rs = [pr["excl_denoise"] for pr in per_round]
            figure(f"render_{tag}_overhead_share_excl_denoise_min", min(rs), "%")
            figure(f"render_{tag}_overhead_share_excl_denoise_max", max(rs), "%")


def bench_memory(folder: Path, checkpoints) -> None:
    last = checkpoints[-1]
    spec = scene(folder, last, (320, 240), "draft", ("head_centre",))
    run = job(spec, folder)
    rss = run["rss"]
    a, b = checkpoints
    print(
        f"memory: peak RSS after {a} renders {rss[a - 1] / 1024:.0f} MiB, "
        f"after {b}: {rss[b - 1] / 1024:.0f} MiB"
    )
    figure(f"render_rss_after_{a}", rss[a - 1] / 1024.0, "MiB")
    figure(f"render_rss_after_{b}", rss[b - 1] / 1024.0, "MiB")
    figure("render_rss_growth", 100.0 * (rss[b - 1] - rss[a - 1]) / rss[a - 1], "%")
    figure("render_draft_320x240_job_cpu_per_frame_camera_long", run["cpu"] / last, "cpu-s")


def bench_naive(folder: Path, frames: int) -> None:
    cams = ("head_centre",)
    spec = scene(folder, frames, (320, 240), "draft", cams)
    ours = job(spec, folder)
    nopersist = job(spec, folder, ["--no-persistent"])
    # a new process per frame: one single-frame spec per frame
    data = spec_to_dict(spec)
    procs = []
    for t in range(frames):
        one = json.loads(json.dumps(data))
        one["frame_start"] = t
        one["hand"]["theta"] = [data["hand"]["theta"][t]]
        for c in one["cameras"]:
            c["extrinsics"] = [c["extrinsics"][t]]
        if one["object"] is not None:
            one["object"]["poses"] = [one["object"]["poses"][t]]
        procs.append(job(spec_from_dict(one), folder))
    cpu_proc = sum(r["cpu"] for r in procs)
    wall_proc = sum(r["wall"] for r in procs)
    print(
        f"naive ({frames} frames, draft 320x240, 1 camera), per frame: job {ours['cpu'] / frames:.2f} CPU-s "
        f"({ours['wall'] / frames:.2f} s wall); new process per frame {cpu_proc / frames:.2f} CPU-s "
        f"({wall_proc / frames:.2f} s); no persistent data {nopersist['cpu'] / frames:.2f} CPU-s "
        f"({nopersist['wall'] / frames:.2f} s)"
    )
    figure("render_draft_320x240_job_cpu_per_frame", ours["cpu"] / frames, "cpu-s")
    figure("render_naive_process_ratio", cpu_proc / ours["cpu"], "x")
    figure("render_naive_process_ratio_wall", wall_proc / ours["wall"], "x")
    figure("render_naive_nopersist_ratio", nopersist["cpu"] / ours["cpu"], "x")
    figure("render_naive_nopersist_ratio_wall", nopersist["wall"] / ours["wall"], "x")


def bench_color_view(folder: Path, resolutions, frames: int, cameras, composites: int = 8) -> None:
    import numpy as np

    from generator.compositing.bank import AugmentationBank
    from generator.compositing.compositor import composite
    from generator.compositing.synthetic import write_bank
    from generator.dataset.layers import validate_layers
    from generator.render.exr import read_layers

    bank_dirs = write_bank(folder / "bank", seed=0, textures=4, skins=4, backgrounds=2, captured=False)
    bank = AugmentationBank.from_folders(**bank_dirs)
    for w, h in resolutions:
        spec = scene(folder, frames, (w, h), "standard", cameras, color_camera=True)
        output = run_render_job(save_spec(spec, folder / f"spec_color_{w}.json"))
        rows = re.findall(r"^TIMING frame \S+ (\S+) ([\d.]+) ([\d.]+)$", output, re.M)
        depth_cpu = [float(c) for name, _, c in rows if not name.endswith("_color")][1:]
        color_cpu = [float(c) for name, _, c in rows if name.endswith("_color")][1:]
        warp, rendered = [], []
        for cam in cameras:
            for f in spec.frame_numbers():
                L = validate_layers(read_layers(Path(spec.output) / cam / f"{f:06d}.exr"))
                C = validate_layers(read_layers(Path(spec.output) / cam / f"{f:06d}_color.exr"))
                for k in range(composites + 2):  # two to warm the caches
                    t_w, t_r = {}, {}
                    composite(L, seed=k, bank=bank, timings=t_w)
                    composite(L, seed=k, bank=bank, color_layers=C, timings=t_r)
                    if k >= 2:
                        warp.append(t_w["color_view"])
                        rendered.append(t_r["color_view"])
        geo = scene(folder, frames, (w, h), "standard", cameras, color_camera=True, depth_view="geometry")
        geo.output = str(folder / f"geometry_{w}")
        geo_output = run_render_job(save_spec(geo, folder / f"spec_geometry_{w}.json"))
        rows = re.findall(r"^TIMING frame \S+ (\S+) ([\d.]+) ([\d.]+)$", geo_output, re.M)
        geometry_cpu = [float(c) for name, _, c in rows if not name.endswith("_color")][1:]
        tag = f"{w}x{h}"
        d, c, g = mean(depth_cpu), mean(color_cpu), mean(geometry_cpu)
        tw, tr = 1000 * float(np.median(warp)), 1000 * float(np.median(rendered))
        print(
            f"colour view {tag} (standard): depth camera render {d:.2f} CPU-s, colour camera render "
            f"{c:.2f} CPU-s per (frame, camera); colour view stage warped {tw:.1f} ms, from the render "
            f"{tr:.1f} ms; per sample render + colour view: warp {d + tw / 1000:.2f} CPU-s, "
            f"rendered {d + c + tr / 1000:.2f} CPU-s ({(d + c + tr / 1000) / (d + tw / 1000):.2f}x)",
            flush=True,
        )
        figure(f"color_camera_render_{tag}_cpu_s", c, "cpu-s")
        figure(f"depth_camera_render_{tag}_cpu_s", d, "cpu-s")
        figure(f"color_view_warp_{tag}_ms", tw, "ms")
        figure(f"color_view_render_{tag}_ms", tr, "ms")
        figure(f"color_view_rendered_over_warp_{tag}", (d + c + tr / 1000) / (d + tw / 1000), "x")
        print(
            f"depth view {tag} as a geometry view (`render.depth_view: geometry`): {g:.2f} CPU-s per "
            f"(frame, camera), {g / d:.3f}x the shaded one; per sample with the colour camera rendered "
            f"{g + c + tr / 1000:.2f} CPU-s ({(g + c + tr / 1000) / (d + c + tr / 1000):.2f}x the shaded "
            f"depth view's, {(g + c + tr / 1000) / (d + tw / 1000):.2f}x the warped view's)",
            flush=True,
        )
        figure(f"depth_camera_geometry_render_{tag}_cpu_s", g, "cpu-s")
        figure(f"depth_view_geometry_over_shaded_{tag}", g / d, "x")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="reduced run for `make bench`")
    p.add_argument("--full", action="store_true", help="full run (the default)")
    p.add_argument("--only", default="", help="comma list of parts: presets,memory,naive,color")
    args = p.parse_args(argv)
    parts = set(filter(None, args.only.split(","))) or {"presets", "memory", "naive", "color"}
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # the render jobs inherit it
    with tempfile.TemporaryDirectory(prefix="bench_render_") as tmp:
        folder = Path(tmp)
        if "presets" in parts:
            if args.quick:
                bench_presets(folder, [(320, 240)], ["draft", "standard"], 4, ("head_centre",), rounds=2)
            else:
                bench_presets(
                    folder,
                    [(320, 240), (640, 480)],
                    ["draft", "standard", "high"],
                    3,
                    ("head_centre", "chest"),
                    rounds=3,
                )
        if "memory" in parts:
            bench_memory(folder, (5, 20) if args.quick else (20, 200))
        if "naive" in parts:
            bench_naive(folder, 3 if args.quick else 10)
        if "color" in parts:
            if args.quick:
                bench_color_view(folder, [(320, 240)], 2, ("head_centre",), composites=3)
            else:
                bench_color_view(folder, [(320, 240), (640, 480)], 2, ("head_centre", "chest"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
