"""The benchmarks' real Blender render: one frame of the demo scene as a production build renders
it, rendered once and cached, shared by every benchmark that needs real layers."""

from __future__ import annotations

from pathlib import Path

CACHE = Path.home() / ".cache" / "synthhands" / "bench_composite"
"""Where the renders are kept (one folder per size)."""


def real_render(w: int, h: int, cache: Path = CACHE) -> tuple[Path, Path]:
    """(depth-camera EXR, colour-camera EXR) of one real Blender render of the demo scene (hand
    gripping a can, head_centre camera, standard preset, `render.color_camera`, the depth camera's
    view as a geometry view) at w x h, as a production build renders it; rendered once into
    `cache` (a minute or two on 2 cores). Imports `generator` from whatever tree is first on the
    path (a benchmark's `--against` worker renders with its own)."""
    from generator.scene.spec import view_stem

    folder = cache / f"{w}x{h}-geometry"
    depth = folder / "render" / "head_centre" / f"{view_stem(0)}.exr"
    color = depth.with_name(f"{view_stem(0, color=True)}.exr")
    if depth.is_file() and color.is_file():
        return depth, color
    from generator.render.demo import demo_spec
    from generator.render.launcher import run_render_job
    from generator.scene.spec import save_spec

    folder.mkdir(parents=True, exist_ok=True)
    print(f"rendering the real-render fixture into {folder} (once) ...", flush=True)
    spec = demo_spec(folder, frames=1, resolution=(w, h), preset="standard",
                     camera_names=("head_centre",), color_camera=True, depth_view="geometry")  # fmt: skip
    run_render_job(save_spec(spec, folder / "spec.json"))
    if not (depth.is_file() and color.is_file()):
        found = [str(f) for f in sorted(Path(spec.output).rglob("*.exr"))]
        raise RuntimeError(f"the render job wrote {found}, not {depth} and {color}")
    return depth, color
