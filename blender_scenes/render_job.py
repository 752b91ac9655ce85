"""The render job: one process renders every frame x camera of a scene spec into layered EXRs.

    python -m blender_scenes.render_job SPEC.json [--frames N] [--cameras a,b]
    blender -b -P blender_scenes/render_job.py -- SPEC.json [...]

Arguments are read after `--` when present (Blender's own arguments come before it). The scene is
built once; per (frame, camera) only matrices change and Cycles renders with persistent data.
Per (frame, camera) it writes, in the spec's output folder,

    {out}/{camera}/{frame:06d}.exr        multilayer EXR (generator.render.exr.read_layers)
    {out}/{camera}/{frame:06d}_raw.png    the render over SynthHands green (14, 255, 14)
    {out}/{camera}/{frame:06d}_color.exr  with `render.color_camera`: the SR300 colour camera

(with `render.depth_view: geometry` the depth camera's view is rendered at one sample, without
bounces or denoising, and the colour camera's at the preset's settings: `BuiltScene.set_view`)

first into `{out}/{camera}/.partial/`, renamed into place only when both files are complete. A
failure prints `render_job: SPEC: reason` on stderr, removes the partial files and exits 1.
Timing lines (`TIMING build wall_s cpu_s`, `TIMING frame t camera wall_s cpu_s`, at the end
`TIMING job wall_s cpu_s` of the whole process; CPU time of all threads, which a loaded machine
disturbs less than wall time) and the peak RSS after each render
(`RSS renders KiB`) go to stdout for the benchmark; so do `TBB_THREADS n CPUS m` (`load_bpy`),
`DEVICE` and `LIGHT_TREE on|off`.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import sys
import time
from pathlib import Path

START = time.perf_counter()

if __package__ in (None, ""):  # run as a script (blender -P): make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def parse_args(argv: list[str]) -> argparse.Namespace:
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    p = argparse.ArgumentParser(prog="render_job", description="Render a scene spec with Cycles.")
    p.add_argument("spec", help="scene spec JSON (generator.scene.spec)")
    p.add_argument("--frames", type=int, default=0, help="render only the first N frames (0 = all)")
    p.add_argument("--cameras", default="", help="comma-separated camera names (default: all)")
    p.add_argument(
        "--no-persistent",
        action="store_true",
        help="turn Cycles' persistent data off (the naive loop; for the benchmark only)",
    )
    return p.parse_args(argv)


def check_inputs(spec) -> None:
    for key, path in spec.input_files().items():
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{key}: file not found: {path}")
        if os.path.getsize(path) == 0:
            raise ValueError(f"{key}: file is empty: {path}")


def load_bpy(threads: int) -> int | None:
    """Import bpy with its task scheduler sized to `threads` (0: every CPU); returns the size it
    got (None where it cannot be read).

    Cycles, Blender's compositor and OpenImageDenoise share one TBB scheduler, which sizes its
    pool of workers once, from the CPUs the loading thread may run on, when bpy loads;
    `render.threads` caps only Cycles' own arena. With fewer render threads than CPUs, the pool's
    other workers spin in sched_yield through every render: a 1-thread render on this project's
    2-CPU machine took 19.6 CPU-s for 9.9 s of wall time, and two such jobs side by side ran
    3-7 % slower than two held to one CPU each (docs/render.md, "Threads"). So bpy loads while
    this thread is held to `threads` CPUs, then every thread of the process gets all of them back:
    the scheduler keeps the size it saw, and the OS still runs any thread on any CPU. Under a
    Blender binary (bpy loaded before the job starts) or without Linux's affinity calls nothing
    changes."""
    cpus = os.sched_getaffinity(0) if hasattr(os, "sched_setaffinity") else set()
    hold = "bpy" not in sys.modules and 0 < threads < len(cpus)
    if hold:
        os.sched_setaffinity(0, sorted(cpus)[:threads])
    try:
        import bpy  # noqa: F401
    finally:
        for tid in os.listdir("/proc/self/task") if hold else ():  # threads started meanwhile: held too
            try:
                os.sched_setaffinity(int(tid), cpus)
            except ProcessLookupError:  # it has ended since
                pass
    return tbb_concurrency()


def tbb_concurrency() -> int | None:
    """How many threads the loaded TBB scheduler runs tasks on (its default arena's concurrency,
    `tbb::this_task_arena::max_concurrency`), or None when no libtbb.so.12 is loaded."""
    import ctypes

    try:
        lib = ctypes.CDLL("libtbb.so.12", mode=os.RTLD_NOLOAD | os.RTLD_LAZY)
        probe = lib._ZN3tbb6detail2r115max_concurrencyEPKNS0_2d115task_arena_baseE
    except (OSError, AttributeError):
        return None
    probe.restype, probe.argtypes = ctypes.c_int, [ctypes.c_void_p]
    return int(probe(None))


def peak_rss_kb() -> int:
    """Peak resident set size of this process so far (KiB; Linux ru_maxrss)."""
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def set_window(scene, window: tuple[int, int, int, int] | None) -> None:
    """Render only `window` (x0, y0, x1, y1; None: the whole frame) and name it in the EXR's Note
    (`generator.dataset.layers.window_note`)."""
    from generator.dataset.layers import window_note

    r = scene.render
    r.use_border = r.use_crop_to_border = window is not None
    r.use_stamp_note = window is not None  # stamp metadata go into the EXR header, not the pixels
    if window is None:
        return
    w, h = r.resolution_x, r.resolution_y
    x0, y0, x1, y1 = window
    # Blender's border is in fractions of the frame from the bottom-left, and it truncates
    # fraction x size to whole pixels: a quarter pixel inside keeps float rounding off the edge
    r.border_min_x, r.border_max_x = (x0 + 0.25) / w, min(1.0, (x1 + 0.25) / w)
    r.border_min_y, r.border_max_y = (h - y1 + 0.25) / h, min(1.0, (h - y0 + 0.25) / h)
    r.stamp_note_text = window_note(window, w, h)


def pad_preview(path: Path, window: tuple[int, int, int, int], width: int, height: int) -> None:
    """Put a cropped raw preview PNG back into its full frame of SynthHands green, in place."""
    import bpy
    import numpy as np

    from generator.dataset.layers import CHROMA_RGB

    crop = bpy.data.images.load(str(path))
    cw, ch = crop.size
    x0, y0, x1, y1 = window
    if (cw, ch) != (x1 - x0, y1 - y0):
        raise RuntimeError(
            f"{path.name}: Blender rendered {cw}x{ch}, its window {window} is {x1 - x0}x{y1 - y0}"
        )
    pixels = np.empty(cw * ch * 4, np.float32)
    crop.pixels.foreach_get(pixels)
    bpy.data.images.remove(crop)
    full = np.empty((height, width, 4), np.float32)
    full[..., :3] = np.asarray(CHROMA_RGB, np.float32) / 255.0
    full[..., 3] = 1.0
    full[height - y1 : height - y0, x0:x1] = pixels.reshape(ch, cw, 4)  # Blender's rows run bottom-up
    image = bpy.data.images.new("raw_preview", width, height, alpha=False)
    image.pixels.foreach_set(full.ravel())
    image.filepath_raw = str(path)
    image.file_format = "PNG"
    image.save()
    bpy.data.images.remove(image)


def render_all(spec, frames: int = 0, cameras: list[str] | None = None, persistent: bool = True) -> int:
    """Build once, render frames x cameras; returns the number of (frame, camera) renders."""
    import bpy

    from blender_scenes.scene import BuiltScene
    from generator.dataset.seeds import render_seed
    from generator.scene.spec import view_stem

    t0, c0 = time.perf_counter(), time.process_time()
    built = BuiltScene(spec)
    built.scene.render.use_persistent_data = persistent
    print(f"TIMING build {time.perf_counter() - t0:.4f} {time.process_time() - c0:.4f}", flush=True)
    print(f"DEVICE {built.device}", flush=True)
    print(f"LIGHT_TREE {'on' if built.scene.cycles.use_light_tree else 'off'}", flush=True)
    names = cameras or [c.name for c in spec.cameras]
    unknown = [n for n in names if n not in built.cameras]
    if unknown:
        raise ValueError(f"--cameras: unknown camera(s) {unknown}")
    out = Path(spec.output)
    count = 0
    numbers = spec.frame_numbers()[: frames or None]
    geometry = spec.render.depth_view == "geometry"
    for t, frame in enumerate(numbers):
        built.pose_frame(t)
        for ci, name in enumerate(names):
            views = [(name, built.cameras[name], view_stem(frame), geometry)]
            if name in built.color_cameras:
                color = built.color_cameras[name][0]
                views.append((f"{name} color", color, view_stem(frame, color=True), False))
            for label, camera, stem, geometry_view in views:
                t1, c1 = time.perf_counter(), time.process_time()
                partial = out / name / ".partial"
                partial.mkdir(parents=True, exist_ok=True)
                built.scene.camera = camera
                built.scene.frame_current = frame
                built.scene.cycles.seed = render_seed(spec.seed, frame, ci)
                built.set_view(geometry_view)
                built.outputs.point_to(str(partial), stem)
                window = built.content_window(camera) if spec.render.crop else None
                set_window(built.scene, window)
                bpy.ops.render.render(write_still=False)
                produced = [(partial / f"{stem}.exr", out / name / f"{stem}.exr")]
                preview = spec.render.raw_preview and not geometry_view  # a geometry view has no colour
                if preview:
                    produced.append((partial / f"{stem}_raw.png", out / name / f"{stem}_raw.png"))
                for src, _ in produced:
                    if not src.is_file() or src.stat().st_size == 0:
                        raise RuntimeError(f"Blender wrote no {src.name} for frame {frame}, camera {label}")
                if window is not None and preview:
                    pad_preview(produced[1][0], window, *spec.resolution())
                for src, dst in produced:
                    os.replace(src, dst)
                count += 1
                wall, cpu = time.perf_counter() - t1, time.process_time() - c1
                print(f"TIMING frame {frame} {label.replace(' ', '_')} {wall:.4f} {cpu:.4f}", flush=True)
                print(f"RSS {count} {peak_rss_kb()}", flush=True)
    return count


def cleanup_partial(spec) -> None:
    for cam in spec.cameras:
        shutil.rmtree(Path(spec.output) / cam.name / ".partial", ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(list(sys.argv[1:] if argv is None else argv))
    spec = None
    try:
        from generator.scene.spec import load_spec

        spec = load_spec(args.spec)
        check_inputs(spec)
        cams = [c for c in args.cameras.split(",") if c] or None
        tbb = load_bpy(spec.render.threads) or "?"
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"
        print(f"TBB_THREADS {tbb} CPUS {cpus}", flush=True)  # the scheduler's size; where this thread may run
        n = render_all(spec, args.frames, cams, persistent=not args.no_persistent)
        usage = resource.getrusage(resource.RUSAGE_SELF)  # the whole job: Blender's start included
        cpu = usage.ru_utime + usage.ru_stime
        print(f"TIMING job {time.perf_counter() - START:.4f} {cpu:.4f}", flush=True)
        print(f"render_job: {args.spec}: rendered {n} (frame, camera) pairs into {spec.output}", flush=True)
        return 0
    except Exception as err:  # one clear line naming the spec and the reason; no traceback noise
        print(f"render_job: {args.spec}: {type(err).__name__}: {err}", file=sys.stderr, flush=True)
        if os.environ.get("SYNTHHANDS_TRACEBACK"):
            import traceback

            traceback.print_exc()
        return 1
    finally:
        if spec is not None:
            cleanup_partial(spec)


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # exit hard: under `blender -P` Blender would otherwise carry on, and bpy's teardown is slow
    os._exit(code)
