"""Recorded RGB-D sequences for the tracker, from the layouts the toolkit reads.

`open_sequences(path)` -> list of `Sequence`; iterating one yields `SequenceFrame`s in time order:

    our data sets        a folder with manifest.json; one sequence per (scene + variant, camera),
                         frames in frame order (build them with frame_step 1 for 30 Hz)
    SynthHands layout    one sequence per {group}/seqNN/camNN, frames in order
    EgoDexter layout     one sequence per Desk, Fruits, Kitchen, Rotunda; ground truth: the
                         annotated fingertips (5, 2) px and (5, 3) m
    RealSense .bag       pyrealsense2 playback, else rosbags (`tracker.realsense`; colour
                         registered to depth, the file's depth scale and calibration)

A frame that cannot be read is yielded with `error` set (the tracker marks it lost), so one broken
file never ends a sequence.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from generator.dataset.calibration import SR300_DEPTH, Intrinsics
from tracker.pipeline import RGBDFrame


class SourceError(ValueError):
    """An input that is not a sequence the tracker reads; the message names the path."""


@dataclass
class SequenceFrame:
    frame: RGBDFrame
    joints_3d: np.ndarray | None = None
    """(21, 3) m ground truth, depth camera frame (our data sets, SynthHands)."""
    tips_2d: np.ndarray | None = None
    """(5, 2) px annotated fingertips, NaN where not annotated (EgoDexter)."""
    tips_3d: np.ndarray | None = None
    """(5, 3) m annotated fingertips as published, NaN where not annotated (EgoDexter)."""
    error: str | None = None


class Sequence:
    """A named list of frame readers (callables -> SequenceFrame), or a stream (a callable that
    returns an iterator of SequenceFrame; its length is unknown: 0)."""

    def __init__(self, name: str, readers: list | None, kind: str, stream=None):
        self.name, self.readers, self.kind, self.stream = name, readers, kind, stream

    def __len__(self) -> int:
        return len(self.readers) if self.readers is not None else 0

    def __iter__(self) -> Iterator[SequenceFrame]:
        if self.stream is not None:
            yield from self.stream()
            return
        for read in self.readers:
            yield read()


def _failed(name: str, intr: Intrinsics, err: Exception) -> SequenceFrame:
    empty = RGBDFrame(np.zeros((intr.height, intr.width), np.uint16), None, intr, name)
    return SequenceFrame(empty, error=f"{name}: {err}")


# ---------------------------------------------------------------------------------------------
def _dataset_sequences(root: Path) -> list[Sequence]:
    from generator.dataset.annotation import Annotation
    from generator.dataset.codec import SampleError, decode_any
    from generator.dataset.shards import IndexedShards, ShardError

    try:
        index = IndexedShards(root)
    except ShardError as err:
        raise SourceError(str(err)) from None
    groups: dict[str, list[tuple[int, int]]] = {}
    for i, (_, key, _) in enumerate(index.samples):
        seq, _, frame = key.rpartition("/")
        groups.setdefault(seq, []).append((int(frame), i))
    intr0 = SR300_DEPTH

    def reader(i: int, key: str):
        def read() -> SequenceFrame:
            try:
                data, meta = decode_any(index.raw(i), images=("depth", "color_on_depth"))
                ann = Annotation.from_dict(meta)
            except (ShardError, SampleError, ValueError) as err:
                return _failed(key, intr0, err)
            frame = RGBDFrame(data["depth"], data["color_on_depth"], ann.intrinsics, key)
            return SequenceFrame(frame, joints_3d=np.asarray(ann.joints_3d, float))

        return read

    return [
        Sequence(seq, [reader(i, f"{seq}/{f:08d}") for f, i in sorted(frames)], "dataset")
        for seq, frames in sorted(groups.items())
    ]


def _synthhands_sequences(root: Path) -> list[Sequence]:
    from generator.dataset.readers.synthhands import SynthHandsError, SynthHandsReader

    try:
        reader = SynthHandsReader(root)
    except SynthHandsError as err:
        raise SourceError(str(err)) from None
    groups: dict[str, list[int]] = {}
    for i, ref in enumerate(reader.refs):
        groups.setdefault(f"{ref.group}/seq{ref.seq:02d}/cam{ref.cam:02d}", []).append(i)

    def read_one(i: int):
        def read() -> SequenceFrame:
            ref = reader.refs[i]
            name = f"{ref.group}/seq{ref.seq:02d}/cam{ref.cam:02d}/{ref.frame:08d}"
            try:
                item = reader[i]
            except SynthHandsError as err:
                return _failed(name, SR300_DEPTH, err)
            d = item["depth"]
            intr = SR300_DEPTH.scaled(d.shape[1], d.shape[0])
            return SequenceFrame(
                RGBDFrame(d, item["color_on_depth"], intr, name), joints_3d=item["joints_3d"]
            )

        return read

    return [Sequence(name, [read_one(i) for i in idx], "synthhands") for name, idx in sorted(groups.items())]


def _egodexter_sequences(root: Path) -> list[Sequence]:
    """The release folder (or its data/), or one sequence folder."""
    from generator.dataset.readers.egodexter import EgoDexterError, EgoDexterSequence, open_egodexter

    try:
        seqs = {root.name: EgoDexterSequence(root)} if (root / "depth").is_dir() else open_egodexter(root)
    except EgoDexterError as err:
        raise SourceError(str(err)) from None

    def read_one(seq, i: int):
        def read() -> SequenceFrame:
            name = f"{seq.name}/{seq.frames[i]:05d}"
            try:
                item = seq[i]
            except EgoDexterError as err:
                return _failed(name, SR300_DEPTH, err)
            d = item["depth"]
            intr = SR300_DEPTH.scaled(d.shape[1], d.shape[0])
            frame = RGBDFrame(d, item["color_on_depth"], intr, name)
            return SequenceFrame(frame, tips_2d=item["tips_2d"], tips_3d=item["tips_3d"])

        return read

    return [Sequence(name, [read_one(s, i) for i in range(len(s))], "egodexter") for name, s in seqs.items()]


def _bag_sequences(path: Path) -> list[Sequence]:
    from generator.sensor.realsense_bag import BagError, open_bag
    from tracker.realsense import RealSenseError, bag_frames

    try:  # a file that cannot be opened fails here, before any output is written
        open_bag(path)
    except BagError as err:
        raise SourceError(str(err)) from None

    def stream():
        try:
            for f in bag_frames(path):
                yield SequenceFrame(f)
        except RealSenseError as err:
            raise SourceError(str(err)) from None

    return [Sequence(path.stem, None, "bag", stream=stream)]


def detect_kind(path: str | Path) -> str:
    path = Path(path)
    if path.suffix == ".bag":
        return "bag"
    if not path.exists():
        raise SourceError(f"{path}: not found")
    if (path / "manifest.json").is_file():
        return "dataset"
    data = path / "data" if (path / "data").is_dir() else path
    if any((data / s / "depth").is_dir() for s in ("Desk", "Fruits", "Kitchen", "Rotunda")) or (
        (path / "depth").is_dir() and (path / "annotation.txt").is_file()
    ):
        return "egodexter"
    if any(path.rglob("*_joint_pos.txt")):
        return "synthhands"
    raise SourceError(
        f"{path}: neither a data set (manifest.json), a SynthHands or EgoDexter folder, nor a .bag"
    )


def open_sequences(path: str | Path, kind: str = "auto", select: str | None = None) -> list[Sequence]:
    """The sequences of `path`; `select`: a regular expression the sequence names must match."""
    path = Path(path)
    kind = detect_kind(path) if kind == "auto" else kind
    open_kind = {
        "dataset": _dataset_sequences,
        "synthhands": _synthhands_sequences,
        "egodexter": _egodexter_sequences,
        "bag": _bag_sequences,
    }
    if kind not in open_kind:
        raise SourceError(f"input kind must be one of auto, {', '.join(open_kind)}; got {kind!r}")
    seqs = open_kind[kind](path)
    if select:
        pattern = re.compile(select)
        seqs = [s for s in seqs if pattern.search(s.name)]
        if not seqs:
            raise SourceError(f"{path}: no sequence matches {select!r}")
    return seqs
