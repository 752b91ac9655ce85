"""`synthhands build CONFIG --out DIR`: build a data set from a config into shards.

    synthhands build configs/demo.yaml --out data/demo
    synthhands build configs/synthhands.yaml --out /scratch/sh --executor slurm --workers 200
    synthhands build configs/small.yaml --out data/small --shard 3/8      # this machine's part

Per scene: seeded sampling -> motion -> scene spec -> Blender render job (a subprocess) ->
compositor and SR300 model (`composites_per_render` samples per render) -> shard writer. Shards
are independent tasks; a build that is stopped (even with kill -9) and started again with the same
command finishes the missing shards and gives the same shards as an uninterrupted build.
`--shard I/N` builds only the shards whose index is I modulo N (so N machines can share a build);
the manifest lists what is finished and says whether the build is complete.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from importlib import metadata
from pathlib import Path

from generator.config import ConfigError, load_config, merge, parse_override, to_dict
from generator.motion.iwer import IwerParseError
from generator.motion.retarget import RetargetInputError
from generator.pipeline import runner
from generator.pipeline.config import BuildConfig

BUILD_JSON = "build.json"
NEEDED_KINDS = ("hand", "skin", "texture", "hdri", "background")


def _parse_shard(text: str | None) -> tuple[int, int]:
    if text is None:
        return 0, 1
    try:
        i, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise ConfigError(f"--shard: expected I/N (for example 0/4), got {text!r}") from None
    if n < 1 or not 0 <= i < n:
        raise ConfigError(f"--shard: need 0 <= I < N, got {text!r}")
    return i, n


def _versions() -> dict:
    out = {}
    for name in ("synthhands", "bpy", "numpy", "opencv-python-headless", "OpenEXR", "trimesh", "webdataset"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    out["python"] = sys.version.split()[0]
    return out


def prepare_assets(
    cache_dir: str | None,
    build_missing: bool,
    need_backgrounds: bool = True,
    backgrounds="default",
    log=print,
):
    """Asset catalogue and paths for a build; builds missing assets first (unless told not to)."""
    from generator.assets import AssetStore
    from generator.assets.objects import OBJECT_FAMILIES

    store = AssetStore(
        cache_dir=cache_dir, backgrounds=int(backgrounds) if backgrounds.isdigit() else backgrounds
    )
    ids = [i for kind in NEEDED_KINDS for i in store.ids(kind)]
    missing = store.missing(ids)
    if missing:
        if not build_missing:
            raise ConfigError(
                f"{len(missing)} assets are not built (e.g. {missing[0]}); run `synthhands assets build`"
            )
        log(f"building {len(missing)} missing assets into {store.cache_dir} ...")
        store.build(missing)
    catalogue = {kind: sorted(store.ids(kind)) for kind in NEEDED_KINDS}
    catalogue["object_family"] = sorted(OBJECT_FAMILIES)
    paths = {i: str(store.path(i)) for i in ids}
    for kind in ("skin", "texture", "hdri") + (("background",) if need_backgrounds else ()):
        if not catalogue[kind]:
            raise ConfigError(f"the asset set has no {kind} assets (see `synthhands assets list`)")
    return catalogue, paths


def _comparable(resolved: dict) -> dict:
    """The resolved config without groups' default (procedural) motion, so that folders built
    before groups had a motion source still resume."""
    from generator.pipeline.config import MotionSource

    default = to_dict(MotionSource())
    groups = [{k: v for k, v in g.items() if not (k == "motion" and v == default)}
              for g in resolved.get("groups", [])]  # fmt: skip
    return {**resolved, "groups": groups} if "groups" in resolved else resolved


def check_build_dir(out: Path, resolved: dict, captured: dict | None = None) -> None:
    """Refuse to mix two different builds in one folder; record the config of a new one.

    captured: {config entry: sha256} of the captured motion inputs (`read_captures`); a build
    resumed after a capture changed is refused, naming the input."""
    from generator.dataset.shards import write_json_atomic

    captured = captured or {}
    record = out / BUILD_JSON
    if record.exists():
        import json

        try:
            data = json.loads(record.read_text())
            previous = data["config"]
        except (ValueError, KeyError) as err:
            raise ConfigError(
                f"{record}: unreadable build record ({err}); remove it or use a new --out"
            ) from err
        previous, now = _comparable(previous), _comparable(resolved)
        if previous != now:
            changed = sorted(k for k in set(previous) | set(now) if previous.get(k) != now.get(k))
            raise ConfigError(
                f"{out} holds a build of a different config (differs in: {', '.join(changed)}); "
                "use a new --out folder or the same config to resume"
            )
        before = data.get("captured_motion", {})
        changed = sorted(k for k in set(before) | set(captured) if before.get(k) != captured.get(k))
        if changed:
            raise ConfigError(
                f"{out}: captured motion changed since this build began ({', '.join(changed)}: content "
                "hash differs); use a new --out folder or restore the capture to resume"
            )
        return
    out.mkdir(parents=True, exist_ok=True)
    record_data = {"config": resolved, "versions": _versions()}
    if captured:
        record_data["captured_motion"] = captured
    write_json_atomic(record, record_data, indent=1)


MOTION_DIR = "motion"
"""The build folder's cache of retargeted captured clips, `{sha256[:24]}.npz` each."""


def read_captures(config: BuildConfig) -> dict:
    """Every captured input of the build's groups, read and checked: {entry: Capture}.

    Runs before anything is written: a bad input (NaN, missing joint, a clip shorter than one
    scene's window, units that fit no hand) raises `RetargetInputError` naming file and frame."""
    from generator.motion.captured import read_capture

    out = {}
    for group in config.groups:
        m = group.motion
        if group.scenes == 0 or m.share == 0.0:
            continue
        for entry in m.captured:
            if entry not in out:
                out[entry] = read_capture(
                    entry, units=m.units, fps=m.fps, side=m.side, min_frames=config.captured_window
                )
    return out


def retarget_captures(config: BuildConfig, captures: dict, out: Path, log=print) -> tuple[dict, list]:
    """Retargeted clips {entry: MotionSequence} (from the build's cache where present, else fitted
    now, in memory) and the per-group cache paths; object groups are checked for a grasp window.
    Nothing is written (`write_clip_cache` does, once the build folder is accepted)."""
    from generator.motion import captured as cap
    from generator.motion.sequence import MotionFileError, load_npz

    clips = {}
    for entry, capture in captures.items():
        path = cap.cache_path(out / MOTION_DIR, capture.sha256)
        try:
            clips[entry] = load_npz(path) if path.is_file() else None
        except MotionFileError:
            clips[entry] = None  # a damaged cache file is fitted again (and rewritten)
        if clips[entry] is None:
            log(f"retargeting captured motion {entry} ...")
            clips[entry] = cap.retarget_capture(capture)
    paths = []
    for g, group in enumerate(config.groups):
        m = group.motion
        used = [e for e in m.captured if e in clips]
        paths.append([str(cap.cache_path(out / MOTION_DIR, captures[e].sha256)) for e in used])
        if used and group.with_object:
            kinds = {e: cap.grasp_kind(clips[e].theta[:, 6:], clips[e].side) for e in used}
            frames, step = config.frames_per_scene, config.frame_step
            if not any(len(cap.window_starts(clips[e].n_frames, frames, step, kinds[e])) for e in used):
                raise cap.RetargetInputError(
                    f"groups[{g}].motion.captured: no clip ({', '.join(used)}) has a window of "
                    f"{config.frames_per_scene} frames {config.frame_step} apart where every frame is a "
                    "grasp (docs/motion.md: captured motion with objects)"
                )
    return clips, paths


def write_clip_cache(captures: dict, clips: dict, out: Path) -> None:
    """Write the clips not yet cached (atomically: temporary name, then rename)."""
    from generator.motion.captured import cache_path

    for entry, capture in captures.items():
        path = cache_path(out / MOTION_DIR, capture.sha256)
        if not path.is_file():
            clips[entry].save_npz(path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="synthhands build", description=__doc__.split("\n\n")[0])
    parser.add_argument("config", help="build config YAML (configs/demo.yaml, small.yaml, synthhands.yaml)")
    parser.add_argument("--out", required=True, help="data set folder (created; resumed if it exists)")
    parser.add_argument("--shard", help="I/N: build only the shards with index = I mod N")
    parser.add_argument("--executor", choices=("local", "ray", "slurm"), default="local")
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        help="shard tasks at a time (default 1); local: each renders with its share of the CPUs; "
        "ray, slurm: each reserves render.threads CPUs (1 unless set)",
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config value"
    )
    parser.add_argument("--assets-cache", help="asset cache folder (default $SYNTHHANDS_CACHE or ~/.cache)")
    parser.add_argument(
        "--no-assets-build", action="store_true", help="fail instead of building missing assets"
    )
    parser.add_argument("--slurm-partition", help="Slurm partition (executor slurm)")
    args = parser.parse_args(argv)
    try:
        overrides: dict = {}
        for item in args.set:
            overrides = merge(overrides, parse_override(item))
        config = load_config(args.config, BuildConfig, overrides)
        part, parts = _parse_shard(args.shard)
        if args.workers < 1:
            raise ConfigError(f"--workers: must be >= 1, got {args.workers}")
        # absolute: a build's tasks may run in another working folder (a Ray node, a Slurm job)
        out = Path(args.out).absolute()
        resolved = to_dict(config)
        captures = read_captures(config)
        clips, clip_paths = retarget_captures(config, captures, out)
        captured = {e: c.sha256 for e, c in captures.items()}
        check_build_dir(out, resolved, captured)
        write_clip_cache(captures, clips, out)
        catalogue, paths = prepare_assets(
            args.assets_cache,
            not args.no_assets_build,
            need_backgrounds=config.composite.background.enabled,
            backgrounds=config.backgrounds,
        )
    except (ConfigError, RetargetInputError, IwerParseError) as err:
        print(f"synthhands build: {err}", file=sys.stderr)
        return 2
    from generator.dataset.splits import restrict

    catalogue = restrict(catalogue, config.split)
    for kind in ("texture", "background") if config.split != "all" else ():
        if kind == "background" and not config.composite.background.enabled:
            continue
        if not catalogue[kind]:
            print(f"synthhands build: split {config.split!r}: the asset set holds no {kind} of that split "
                  f"(`backgrounds: full` or more textures)", file=sys.stderr)  # fmt: skip
            return 2
    return run_build(config, resolved, out, catalogue, paths, part, parts, args, clip_paths, captured)


def run_build(
    config, resolved, out: Path, catalogue, paths, part, parts, args, clip_paths=(), captured=None
) -> int:
    from tqdm import tqdm

    from generator.dataset.shards import (
        RAW_DIR,
        SHARDS_DIR,
        completed_shards,
        remove_partials,
        write_manifest,
    )
    from generator.pipeline.executors import TaskFailed, run_tasks, threads_per_worker

    cluster_threads = config.render.threads or 1  # a Ray or Slurm task's CPUs (`cpus_per_task`)
    ctx = runner.BuildContext(
        config=resolved,
        out_dir=str(out),
        catalogue=catalogue,
        asset_paths=paths,
        motion_clips=[list(p) for p in clip_paths],
        # local workers share this machine's cores; a cluster task renders with what it reserves
        render_threads=threads_per_worker(args.workers) if args.executor == "local" else cluster_threads,
    )
    mine = [i for i in range(config.num_shards) if i % parts == part]
    for sub in (SHARDS_DIR, RAW_DIR):  # only this run's shards: other --shard jobs may be writing theirs
        remove_partials(out / sub, names=[runner.shard_name(i) for i in mine])
    done = completed_shards(out / SHARDS_DIR)
    todo = [i for i in mine if runner.shard_name(i) not in done]
    # longest first: object scenes (grasp planning, more geometry) take longer, and starting them
    # first keeps all workers busy to the end (the shards' contents do not depend on the order)
    todo.sort(key=lambda i: (-sum(config.group_of(s).with_object for s in config.shard_scenes(i)), i))
    per_shard = config.scenes_per_shard * config.samples_per_scene
    print(
        f"{config.name}: {config.total_scenes} scenes, {config.num_shards} shards; "
        f"this run: {len(mine)} shards, {len(mine) - len(todo)} already done, {len(todo)} to build"
    )
    start = time.time()
    bar = tqdm(total=len(todo) * per_shard, unit="sample", dynamic_ncols=True, disable=None)

    def on_done(task, sidecar):
        bar.update(sidecar["samples"])
        bar.set_postfix_str(runner.shard_name(task))

    failed = None
    try:
        run_tasks(
            functools.partial(runner.build_shard, ctx),
            todo,
            executor=args.executor,
            workers=args.workers,
            retries=config.retries,
            log_for=lambda t: str(out / "logs" / f"{runner.shard_name(t)}.log"),
            on_done=on_done,
            slurm_folder=out / "submitit",
            slurm_parameters={"slurm_partition": args.slurm_partition} if args.slurm_partition else None,
            cpus_per_task=cluster_threads,
        )
    except TaskFailed as err:
        failed = err
    finally:
        bar.close()
    names = [runner.shard_name(i) for i in range(config.num_shards)]
    versions = _versions()
    # "complete" is decided under the manifest's lock, from the shards it lists: concurrent
    # `--shard I/N` jobs that finish together never write a manifest that drops another's shards
    manifest = write_manifest(
        out,
        config=resolved,
        seed=config.seed,
        extra=lambda done: {
            "complete": all(n in done for n in names),
            "versions": versions,
            "shards_expected": config.num_shards,
            **({"captured_motion": captured} if captured else {}),
        },
    )
    finished = completed_shards(out / SHARDS_DIR)
    complete = manifest["complete"]
    elapsed = time.time() - start
    built = sum(finished[runner.shard_name(i)]["samples"] for i in todo if runner.shard_name(i) in finished)
    rate = built / elapsed if elapsed > 0 else 0.0
    print(
        f"{manifest['samples']} samples in {len(finished)}/{config.num_shards} shards "
        f"({'complete' if complete else 'incomplete'}); this run built {built} samples in {elapsed:.0f} s "
        f"({rate:.2f} samples/s) -> {out}"
    )
    if failed is not None:
        print(f"synthhands build: {failed}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
