"""Training's view of the data contract: a data set folder -> frames, by index (map-style, seekable).

A thin adapter: the files are read and decoded by `generator.dataset` (the shard index, the sample
codec, the SynthHands reader); this module only turns a decoded sample into the "frame" dict the
task transforms take, and raises `DataError` naming the file for anything broken.

Sources:
  * shard data sets (`manifest.json` + `shards/`): composited samples, or the raw render layers
    (`raw/`, composited on the fly by a hook);
  * SynthHands-layout folders (the root or any folder inside one), with the SR300 depth camera
    scaled to the image size (what public SynthHands loaders assume).

A frame is a dict:
    key: str; depth_mm: (H, W) uint16 (0 invalid); color: (H, W, 3) uint8 RGB registered to depth;
    joints_3d: (21, 3) float64 m, depth camera; joints_2d: (21, 2) px; intrinsics: Intrinsics of
    the depth image; side: str
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from generator.dataset.annotation import Annotation
from generator.dataset.calibration import SR300_DEPTH, Intrinsics, project
from generator.dataset.codec import RAW_LAYERS, SampleError, decode_any, decode_raw_color_layers
from generator.dataset.readers.synthhands import SynthHandsError, SynthHandsReader
from generator.dataset.shards import IndexedShards, ShardError

Composite = Callable[..., dict]
"""Hook for raw-layer shards: (layers dict, seed[, color_layers dict]) -> dict with
'color_on_depth' (H, W, 3) uint8 and 'depth' (H, W) uint16 mm (the generator compositor's output
keys). The third argument is passed only for samples that hold the colour camera's render."""


class DataError(ValueError):
    """A data set file is missing or broken; the message names the file."""


class ShardSet:
    """A shard data set folder. kind="shards": the composited samples; kind="raw": the raw render
    layers, composited by the `composite` hook of `frame`."""

    def __init__(self, root: str | Path, kind: str = "shards"):
        try:
            self.index = IndexedShards(root, kind)
        except ShardError as err:
            raise DataError(str(err)) from None
        self.root, self.kind = Path(root), kind

    def __len__(self) -> int:
        return len(self.index)

    def frame(self, i: int, composite: Composite | None = None, seed: int = 0) -> dict:
        where = self.index.where(i)
        try:
            raw = self.index.raw(i)
            data, meta = decode_any(raw, images=("depth", "color_on_depth"))
            ann = Annotation.from_dict(meta)
        except (ShardError, SampleError) as err:
            raise DataError(f"{where}: {err}") from None
        if RAW_LAYERS in raw:
            if composite is None:
                raise DataError(f"{where}: raw-layer sample (layers.npz) but no compositor is available")
            try:
                color_layers = decode_raw_color_layers(raw)
            except SampleError as err:
                raise DataError(f"{where}: {err}") from None
            out = composite(data, seed) if color_layers is None else composite(data, seed, color_layers)
            depth, color = out["depth"], out["color_on_depth"]
        else:
            depth, color = data["depth"], data["color_on_depth"]
        if depth.dtype != np.uint16 or depth.ndim != 2:
            raise DataError(f"{where}: depth must be 16-bit single-channel millimetres, got {depth.dtype}")
        if (ann.intrinsics.width, ann.intrinsics.height) != (depth.shape[1], depth.shape[0]):
            raise DataError(f"{where}: depth is {depth.shape[1]}x{depth.shape[0]}, its intrinsics say "
                            f"{ann.intrinsics.width}x{ann.intrinsics.height}")  # fmt: skip
        return {
            "key": ann.key,
            "depth_mm": depth,
            "color": color,
            "joints_3d": ann.joints_3d,
            "joints_2d": ann.joints_2d,
            "intrinsics": ann.intrinsics,
            "side": ann.side,
        }


class SynthHandsFolder:
    """A SynthHands-layout folder (or any folder inside one): one frame per *_joint_pos.txt."""

    def __init__(self, root: str | Path, intrinsics: Intrinsics = SR300_DEPTH, side: str = "left"):
        try:
            self.reader = SynthHandsReader(root)
        except SynthHandsError as err:
            raise DataError(str(err)) from None
        self.intrinsics = intrinsics
        self.side = side

    def __len__(self) -> int:
        return len(self.reader)

    def frame(self, i: int, composite: Composite | None = None, seed: int = 0) -> dict:
        try:
            item = self.reader[i]
        except SynthHandsError as err:
            raise DataError(str(err)) from None
        depth = item["depth"]
        intr = self.intrinsics
        if (intr.width, intr.height) != (depth.shape[1], depth.shape[0]):
            intr = intr.scaled(depth.shape[1], depth.shape[0])
        ref = item["ref"]
        return {
            "key": ref.stem.relative_to(self.reader.root).as_posix(),
            "depth_mm": depth,
            "color": item["color_on_depth"],
            "joints_3d": item["joints_3d"],
            "joints_2d": project(item["joints_3d"], intr),
            "intrinsics": intr,
            "side": self.side,
        }


def open_source(root: str | Path, raw: bool = False):
    """A data set folder -> ShardSet (has manifest.json; its raw layers when `raw`) or SynthHandsFolder."""
    root = Path(root)
    if (root / "manifest.json").is_file():
        return ShardSet(root, "raw" if raw else "shards")
    if not root.exists():
        raise DataError(f"{root}: data set folder not found")
    return SynthHandsFolder(root)
