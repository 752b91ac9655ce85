"""The benchmarks' real Blender render: one frame of the demo scene as a production build renders
it, rendered once and cached, shared by every benchmark that needs real layers (`demo_spec` builds
the assets it renders on first use); and the benchmarks' asset setup for what else they take from
the asset store (`built_store`, `bank_folders`: the catalogue a bank composites with)."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

CACHE = Path.home() / ".cache" / "synthhands" / "bench_composite"
"""Where the renders are kept (one folder per size and render job)."""
BANK_ASSETS = {"textures": "texture", "skins": "skin", "backgrounds": "background"}
"""data.textures / skins / backgrounds (a training config's keys) and their asset kinds: the
catalogue a build composites with."""


def built_store(kinds):
    """The asset store (`AssetStore`: the user's cache, `$SYNTHHANDS_CACHE` included) with every
    asset of `kinds` built (`AssetStore.ensure`): a fresh machine's cache is empty, and a
    benchmark sets itself up rather than skip its figure."""
    from generator.assets import AssetStore

    store = AssetStore()
    store.ensure([i for kind in kinds for i in store.ids(kind)], log=lambda m: print(m, flush=True))
    return store


def bank_folders() -> dict:
    """{data.textures / skins / backgrounds: folder} of the whole asset catalogue in the asset
    store (`built_store`), as a build's bank and a training run's `data` section take it."""
    store = built_store(BANK_ASSETS.values())
    out = {}
    for key, kind in BANK_ASSETS.items():
        ids = store.ids(kind)
        if not ids:
            raise SystemExit(f"the asset catalogue has no {kind} assets")
        folders = {store.location(i).parent for i in ids}
        if len(folders) != 1:
            raise SystemExit(f"{kind} assets are in {len(folders)} folders, expected one")
        out[key] = str(folders.pop())
    return out


def render_job_fingerprint() -> str:
    """8 hex digits of this tree's render job (every module beside its `render_job.py`): a cached
    render is made again when the job that made it has changed. This file's tree, not the one
    `generator` comes from: the workers of `--against` share the fixture."""
    (job,) = Path(__file__).resolve().parents[1].glob("*/render_job.py")
    digest = hashlib.sha256()
    for path in sorted(job.parent.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:8]


def real_render(w: int, h: int, cache: Path = CACHE) -> tuple[Path, Path]:
    """(depth-camera EXR, colour-camera EXR) of one real Blender render of the demo scene (hand
    gripping a can, head_centre camera, standard preset, `render.color_camera`, the depth camera's
    view as a geometry view) at w x h, as a production build renders it: head_centre's view of
    `real_views`. Imports `generator` from whatever tree is first on the path (a benchmark's
    `--against` worker renders with its own)."""
    views = real_views(w, h, cache)
    return next(v for v in views if v[0].parent.name == "head_centre")


def real_views(w: int, h: int, cache: Path = CACHE) -> list[tuple[Path, Path]]:
    """[(depth-camera EXR, colour-camera EXR)] of the same frame from each of the five cameras, in
    `CAMERA_NAMES` order: the mix of views a build renders (the chest camera sees the most of the
    hand and the arm); rendered once into `cache` (about two minutes on 2 cores)."""
    from generator.scene.cameras import CAMERA_NAMES
    from generator.scene.spec import view_stem

    stem = f"{w}x{h}-five-cameras"
    folder = cache / f"{stem}-{render_job_fingerprint()}"
    views = [folder / "render" / c / f"{view_stem(0)}.exr" for c in CAMERA_NAMES]
    views = [(d, d.with_name(f"{view_stem(0, color=True)}.exr")) for d in views]
    if all(d.is_file() and c.is_file() for d, c in views):
        return views
    from generator.render.demo import demo_spec
    from generator.render.launcher import run_render_job
    from generator.scene.spec import save_spec

    for old in cache.glob(f"{stem}*"):  # renders of another render job: what it no longer makes
        shutil.rmtree(old, ignore_errors=True)
    folder.mkdir(parents=True, exist_ok=True)
    print(f"rendering the real-render fixture into {folder} (once) ...", flush=True)
    spec = demo_spec(folder, frames=1, resolution=(w, h), preset="standard",
                     color_camera=True, depth_view="geometry")  # fmt: skip
    run_render_job(save_spec(spec, folder / "spec.json"))
    missing = [str(p) for view in views for p in view if not p.is_file()]
    if missing:
        found = [str(f) for f in sorted(Path(spec.output).rglob("*.exr"))]
        raise RuntimeError(f"the render job wrote {found}, not {missing}")
    return views
