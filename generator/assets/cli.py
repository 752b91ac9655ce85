"""`synthhands assets build|verify|list|preview OUT.png`."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from generator.assets.fetch import AssetError
from generator.assets.manifest import DEFAULT_MANIFEST, KINDS, ManifestError, dump_manifest, load_manifest


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="synthhands assets", description="Build, verify, list and preview the asset set."
    )
    ap.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="cache folder (default: $SYNTHHANDS_CACHE or ~/.cache/synthhands/assets)",
    )
    ap.add_argument(
        "--manifest",
        type=Path,
        default=None,
        help=f"manifest file (default: {DEFAULT_MANIFEST.name} at the repo root)",
    )
    ap.add_argument(
        "--backgrounds", default="default", help="background bank size: default, full (10,000) or a count"
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="fetch and generate every missing asset")
    b.add_argument("--kind", action="append", choices=KINDS, help="only these kinds (repeatable)")
    b.add_argument("--id", action="append", dest="ids", help="only these ids (repeatable)")
    b.add_argument("--force", action="store_true", help="rebuild even if present")
    b.add_argument(
        "--update-hashes", action="store_true", help="regenerate and write the sha256 pins into the manifest"
    )
    b.add_argument("-q", "--quiet", action="store_true")
    v = sub.add_parser("verify", help="re-hash every built asset; list what is not built yet")
    v.add_argument("--kind", action="append", choices=KINDS)
    v.add_argument("--complete", action="store_true", help="an asset that is not built is an error too")
    ls = sub.add_parser("list", help="list the assets and whether they are built")
    ls.add_argument("--kind", action="append", choices=KINDS)
    bag = sub.add_parser(
        "import-bag", help="RealSense .bag -> a capture folder (extra sensors: pyrealsense2 or rosbags)"
    )
    bag.add_argument("bag", type=Path)
    bag.add_argument(
        "out",
        type=Path,
        help="new folder for NAME_color.png, NAME_depth.png, intrinsics.json, recording.json",
    )
    bag.add_argument("--every", type=int, default=30, help="keep every Nth frame")
    bag.add_argument("--limit", type=int, default=1000, help="at most this many pairs")
    bag.add_argument(
        "--reader",
        choices=("auto", "pyrealsense2", "rosbags"),
        default="auto",
        help="how to read the file (auto: pyrealsense2 where it loads, else rosbags)",
    )
    p = sub.add_parser("preview", help="contact sheet of hands, skins, objects, textures and backgrounds")
    p.add_argument("out", type=Path)
    p.add_argument("--no-render", action="store_true", help="skip the Blender hand render (faster)")
    return ap


def _select(store, kinds, ids=None) -> list[str]:
    if ids:
        return [store.entry(i).id for i in ids]
    return [i for i in store.ids() if not kinds or store.entry(i).kind in kinds]


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.cmd == "import-bag":
            from generator.assets.user import import_bag

            if args.every < 1 or args.limit < 1:
                raise ValueError("--every and --limit must be >= 1")
            n = import_bag(args.bag, args.out, every=args.every, limit=args.limit, reader=args.reader)
            print(f"wrote {n} colour/depth pairs to {args.out}; add it to user_folders (kind: background)")
            return 0
        from generator.assets.store import AssetStore

        update = args.cmd == "build" and args.update_hashes
        manifest = load_manifest(args.manifest, require_pins=not update)
        store = AssetStore(args.cache, manifest, backgrounds=args.backgrounds)
        if args.cmd == "build":
            return _build(store, args)
        if args.cmd == "verify":
            return _verify(store, _select(store, args.kind), args.complete)
        if args.cmd == "list":
            for asset_id in _select(store, args.kind):
                e = store.entry(asset_id)
                state = "built" if store.location(asset_id).exists() else "missing"
                print(f"{asset_id:36s} {e.kind:10s} {e.source.type:10s} {e.licence:14s} {state}")
            return 0
        if args.cmd == "preview":
            from generator.assets.preview import write_preview

            write_preview(store, args.out, render_hand=not args.no_render)
            print(f"wrote {args.out}")
            return 0
    except (ManifestError, AssetError, KeyError, ValueError) as err:
        print(f"synthhands assets: error: {err}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # `synthhands assets list | head`
        sys.stderr.close()
        return 0
    return 2


def _verify(store, ids: list[str], complete: bool) -> int:
    """Exit 1 on a built asset whose hash is wrong (or, with `complete`, on one not built)."""
    problems = store.verify(ids, complete=complete)
    for line in problems:
        print(line, file=sys.stderr)
    unbuilt = store.missing(ids)
    built = len(ids) - len(unbuilt)
    wrong = len(problems) - (len(unbuilt) if complete else 0)
    print(f"verified {built - wrong}/{built} built assets in {store.cache_dir}")
    if unbuilt:
        kinds = sorted({store.entry(i).kind for i in unbuilt})
        print(
            f"not built: {len(unbuilt)} ({', '.join(kinds)}); a build fetches what it draws, "
            "`synthhands assets build` builds them all"
        )
    return 1 if problems else 0


def _build(store, args) -> int:
    ids = _select(store, args.kind, args.ids)
    t0 = time.perf_counter()

    def progress(asset_id, done, total):
        if not args.quiet:
            print(f"[{done}/{total}] {asset_id}", flush=True)

    built = store.build(ids, progress=progress, update_hashes=args.update_hashes, force=args.force)
    seconds = time.perf_counter() - t0
    if args.update_hashes:
        _write_pins(store.manifest.path, built)
    size = store.size_bytes() / 1e6
    print(f"built {len(built)} assets in {seconds:.1f} s; cache {store.cache_dir} holds {size:.1f} MB")
    return 0


def _write_pins(path: Path, built: dict[str, str]) -> None:
    data = yaml.safe_load(path.read_text())
    changed = 0
    for a in data["assets"]:
        sha = built.get(a["id"])
        if sha and a.get("pin", "manifest") == "manifest" and a.get("sha256") != sha:
            a["sha256"] = sha
            changed += 1
    dump_manifest(data, path)
    print(f"updated {changed} pins in {path}")
