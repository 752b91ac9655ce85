"""RealSense .bag recordings through the optional pyrealsense2 package: depth in mm with the
colour aligned to it (`rs.align` to the depth stream), the depth stream's own intrinsics.

Not exercised by the test suite (pyrealsense2 is an optional extra, and a .bag needs a device to
record); a file that pyrealsense2 cannot play, or one that ends early, ends the stream with a
`RealSenseError` naming the file after the frames read so far (`tracker.sources` turns it into
a `SourceError`).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from generator.dataset.calibration import Intrinsics
from tracker.pipeline import RGBDFrame


class RealSenseError(RuntimeError):
    """A recording pyrealsense2 cannot play, or one that ends early; names the file."""


def bag_frames(rs, path: Path, timeout_ms: int = 2000) -> Iterator[RGBDFrame]:
    pipe, cfg = rs.pipeline(), rs.config()
    try:
        cfg.enable_device_from_file(str(path), repeat_playback=False)
        profile = pipe.start(cfg)
    except RuntimeError as err:
        raise RealSenseError(f"{path}: not a readable RealSense recording: {err}") from None
    try:
        device = profile.get_device()
        device.as_playback().set_real_time(False)
        scale_mm = device.first_depth_sensor().get_depth_scale() * 1000.0
        align = rs.align(rs.stream.depth)
        n = 0
        while True:
            try:
                ok, frames = pipe.try_wait_for_frames(timeout_ms)
            except RuntimeError as err:
                raise RealSenseError(f"{path}: recording ends early after {n} frames: {err}") from None
            if not ok:
                return
            frames = align.process(frames)
            d, c = frames.get_depth_frame(), frames.get_color_frame()
            if not d:
                continue
            i = d.profile.as_video_stream_profile().get_intrinsics()
            depth = np.rint(np.asanyarray(d.get_data()).astype(np.float64) * scale_mm)
            color = None
            if c:
                color = np.asanyarray(c.get_data()).copy()
                if str(c.profile.format()).endswith("bgr8"):
                    color = cv2.cvtColor(color, cv2.COLOR_BGR2RGB)
            intr = Intrinsics(i.fx, i.fy, i.ppx, i.ppy, i.width, i.height)
            yield RGBDFrame(np.clip(depth, 0, 65535).astype(np.uint16), color, intr, f"{path.stem}/{n:06d}")
            n += 1
    finally:
        pipe.stop()
