"""RealSense .bag recordings as tracker frames: depth in mm with the colour registered to it and
the depth camera's intrinsics, everything as the file records it (depth scale, both cameras'
intrinsics, the colour-from-depth extrinsic; `generator.sensor.realsense_bag`).

The reader is pyrealsense2's playback where that package loads, else the pure-Python rosbags
reader of the same topics (tests/quick/test_realsense_bag.py runs both on a written recording).
A file that cannot be read, or one that ends early, ends the stream with a `RealSenseError`
naming the file after the frames read so far (`tracker.sources` turns it into a `SourceError`).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from generator.sensor.realsense_bag import BagError, open_bag
from tracker.pipeline import RGBDFrame


class RealSenseError(RuntimeError):
    """A recording that cannot be read, or one that ends early; names the file."""


def bag_frames(path: str | Path, reader: str = "auto") -> Iterator[RGBDFrame]:
    """The frames of a recording, named `<file stem>/<frame:06d>`; `reader`: auto, pyrealsense2
    or rosbags (`realsense_bag.READERS`)."""
    path = Path(path)
    try:
        rec = open_bag(path, reader)
        intr = rec.calibration.depth
        for f in rec.frames():
            yield RGBDFrame(f.depth_mm, f.color, intr, f"{path.stem}/{f.index:06d}")
    except BagError as err:
        raise RealSenseError(str(err)) from None
