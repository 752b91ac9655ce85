"""User assets: folders of texture images or RGB-D captures, and RealSense `.bag` import.

In the manifest::

    user_folders:
      - {kind: texture, path: /data/my_textures, prefix: mine}        # *.png / *.jpg
      - {kind: background, path: /data/captures, prefix: lab}          # *_color.png + *_depth.png

A capture folder holds pairs `NAME_color.png` (RGB, registered to depth) and `NAME_depth.png`
(uint16 millimetres, 0 = invalid) and one `intrinsics.json` of the depth camera
({"fx", "fy", "cx", "cy", "width", "height"}). Building a pair re-images it into the SR300 depth
camera at 640x480, the camera every background of the bank is in (`backgrounds.reproject_rgbd`:
a capture made at other intrinsics lands at the pixels and depths the SR300 would see).
`synthhands assets import-bag` writes such a folder from a RealSense recording, with the depth
scale and calibration the file holds (extra `sensors`: pyrealsense2, else rosbags;
`generator.sensor.realsense_bag`), plus `recording.json` (that calibration).
Hashes of user assets are recorded in the cache when they are built (`pin: build`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from contextlib import closing
from pathlib import Path

import numpy as np

from generator.assets.fetch import AssetError
from generator.assets.manifest import Entry, Manifest, Source, UserFolder

IMAGE_EXT = (".png", ".jpg", ".jpeg")
INTRINSIC_KEYS = ("fx", "fy", "cx", "cy", "width", "height")


def _slug(text: str) -> str:
    s = re.sub(r"[^a-z0-9_.-]+", "-", text.lower()).strip("-.")
    return s or "x"


def _entry(folder, name: str, source: Source) -> Entry:
    """One asset of a user folder; its hash is recorded at build time (the files are the user's)."""
    return Entry(
        id=f"{folder.kind}/{folder.prefix}-{name}",
        kind=folder.kind,
        source=source,
        licence=folder.licence,
        attribution=folder.attribution,
        pin="build",
    )


def folder_entries(manifest: Manifest, folder: UserFolder) -> list[Entry]:
    root = manifest.resolve(folder.path)
    if not root.is_dir():
        raise AssetError(f"user folder {root} ({folder.kind}): not a directory")
    out = []
    if folder.kind == "texture":
        files = sorted(p for p in root.iterdir() if p.suffix.lower() in IMAGE_EXT)
        for p in files:
            out.append(_entry(folder, _slug(p.stem), Source(type="user", path=str(p))))
    else:
        for name, _colour, _depth in capture_pairs(root):
            source = Source(type="user", path=str(root), params={"pair": name})
            out.append(_entry(folder, _slug(name), source))
    if not out:
        raise AssetError(f"user folder {root} ({folder.kind}): no usable files")
    return out


def capture_pairs(root: Path) -> list[tuple[str, Path, Path]]:
    """(name, colour path, depth path) for every complete pair in a capture folder."""
    pairs = []
    for colour in sorted(root.glob("*_color.png")):
        name = colour.name[: -len("_color.png")]
        depth = root / f"{name}_depth.png"
        if depth.is_file():
            pairs.append((name, colour, depth))
    return pairs


def read_intrinsics(path: Path) -> dict:
    if not path.is_file():
        raise AssetError(f"{path}: missing (a capture folder needs the depth camera intrinsics)")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise AssetError(f"{path}: not valid JSON: {err}") from err
    missing = [k for k in INTRINSIC_KEYS if k not in data]
    if missing:
        raise AssetError(f"{path}: missing keys {missing}")
    for k in INTRINSIC_KEYS:
        v = data[k]
        if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) or v <= 0:
            raise AssetError(f"{path}: {k} must be a positive number, got {v!r}")
    return {k: data[k] for k in INTRINSIC_KEYS}


def build_user_background(entry: Entry, folder: Path) -> None:
    """One capture pair -> a background (colour RGB uint8, depth uint16 mm) in the SR300 depth
    camera at 640x480, whatever camera the capture was made with."""
    from generator.assets.backgrounds import reproject_rgbd, write_background
    from generator.assets.images import read_png
    from generator.dataset.calibration import SR300_DEPTH, Intrinsics

    root = Path(entry.source.path)
    name = entry.source.params["pair"]
    intr = read_intrinsics(root / "intrinsics.json")
    colour = read_png(root / f"{name}_color.png")
    depth = read_png(root / f"{name}_depth.png")
    if colour.ndim != 3:
        raise AssetError(f"{root / (name + '_color.png')}: expected an RGB image, got shape {colour.shape}")
    if depth.ndim != 2 or depth.dtype != np.uint16:
        raise AssetError(
            f"{root / (name + '_depth.png')}: expected uint16 depth in mm, got {depth.dtype} {depth.shape}"
        )
    if colour.shape[:2] != depth.shape or depth.shape != (intr["height"], intr["width"]):
        raise AssetError(
            f"{entry.id}: colour {colour.shape[:2]}, depth {depth.shape} and intrinsics "
            f"{intr['width']}x{intr['height']} disagree"
        )
    src = Intrinsics.from_dict(intr, str(root / "intrinsics.json"))
    colour = np.ascontiguousarray(colour[..., :3]).astype(np.uint8)
    if src != SR300_DEPTH:
        colour, depth = reproject_rgbd(colour, depth, src, SR300_DEPTH)
    write_background(folder, colour, depth, SR300_DEPTH.to_dict())


def build_user_texture(entry: Entry, dest: Path) -> None:
    from generator.assets.images import write_png
    from generator.assets.textures import load_user_texture

    write_png(dest, load_user_texture(entry.source.path))


def import_bag(
    bag: str | Path, out: str | Path, every: int = 30, limit: int = 1000, reader: str = "auto"
) -> int:
    """RealSense .bag -> capture folder `out`; returns the pairs written.

    Every `every`-th depth frame that has colour, at most `limit`: `NNNNNN_color.png` (registered
    to depth), `NNNNNN_depth.png` (mm, through the file's depth scale), `intrinsics.json` (the
    file's depth camera) and `recording.json` (the file's calibration and reader). The folder is
    written under a temporary name and renamed when complete: a recording that cannot be read,
    or one that breaks off, leaves nothing in `out` (which must not exist or be empty)."""
    from generator.sensor.realsense_bag import BagError, open_bag

    bag, out = Path(bag), Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise AssetError(f"{out}: exists and is not an empty folder (import-bag writes a new capture folder)")
    try:
        rec = open_bag(bag, reader)
    except BagError as err:
        raise AssetError(str(err)) from None
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".part"))
    try:
        n = _write_pairs(rec, tmp, every, limit)
        _write_recording_info(rec, tmp, n)
        if out.exists():
            out.rmdir()
        os.replace(tmp, out)
    except BagError as err:
        raise AssetError(str(err)) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return n


def _write_pairs(rec, folder: Path, every: int, limit: int) -> int:
    from generator.assets.images import write_png

    n = 0
    with closing(rec.frames()) as frames:  # closed at once: pyrealsense2 stops its pipeline
        for f in frames:
            if f.index % every or f.color is None:
                continue
            write_png(folder / f"{n:06d}_color.png", f.color)
            write_png(folder / f"{n:06d}_depth.png", f.depth_mm)
            n += 1
            if n >= limit:
                break
    if n == 0:
        raise AssetError(f"{rec.path}: no depth frame with colour in the recording")
    return n


def _write_recording_info(rec, folder: Path, n: int) -> None:
    cal = rec.calibration
    (folder / "intrinsics.json").write_text(json.dumps(cal.depth.to_dict(), sort_keys=True) + "\n")
    info = {
        "source": str(rec.path.resolve()),
        "reader": rec.reader,
        "pairs": n,
        "depth_scale_m": cal.depth_scale,
        "depth": cal.depth.to_dict(),
        "color": cal.color.to_dict() if cal.color is not None else None,
        "color_from_depth": np.asarray(cal.color_from_depth).tolist(),
    }
    (folder / "recording.json").write_text(json.dumps(info, indent=1, sort_keys=True) + "\n")
