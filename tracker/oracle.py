"""Oracle networks: HALNet and JORNet replaced by the ground truth of a sequence, with controlled
noise, to see what the rest of the tracker (stabilisation, crop, fit) does with network outputs of
a known quality: `synthhands eval-tracker INPUT --oracle 10` (3D noise in mm).

They answer in the networks' own output layouts, so the whole pipeline runs unchanged: HALNet a
Gaussian heatmap (stride 8, sigma 1 heatmap pixel) at the true root; JORNet the true joints
relative to the back-projected centre of the crop the tracker made, plus Gaussian 3D noise (mean
error `noise_mm`), a share `outliers` of joints moved by 50 mm (gross errors), and Gaussian
heatmaps at the true joints' crop pixels moved by 2D noise (`noise_px` per axis, network pixels).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from generator.dataset.calibration import Intrinsics, project
from tracker.backends import Network
from tracker.config import TrackerConfig
from tracker.pipeline import Tracker
from training import crop as C
from training.data.transforms import stride8
from training.losses import gaussian_heatmaps, to_heatmap_coords


class Oracle:
    """The ground truth the oracle networks answer with; `truth` is set before every frame."""

    def __init__(self, frame=(320, 240), crop: int = 128, noise_mm: float = 10.0, noise_px: float = 1.0,
                 outliers: float = 0.02, seed: int = 0):  # fmt: skip
        self.frame, self.crop = tuple(frame), int(crop)
        self.noise_mm, self.noise_px, self.outliers = float(noise_mm), float(noise_px), float(outliers)
        self.rng = np.random.default_rng(seed)
        self.truth: np.ndarray | None = None
        self.intrinsics: Intrinsics | None = None
        self.tracker: Tracker | None = None

    def halnet(self, x: np.ndarray) -> dict:
        fw, fh = self.frame
        maps = np.zeros((1, 21, stride8(fh), stride8(fw)), np.float32)
        if self.truth is not None:
            uv = project(self.truth, self.intrinsics.scaled(fw, fh))
            maps[0] = gaussian_heatmaps(to_heatmap_coords(uv), stride8(fh), stride8(fw))
        return {"heatmaps": maps}

    def jornet(self, x: np.ndarray) -> dict:
        t, fw = self.tracker, self.frame[0]
        intr = self.intrinsics.scaled(*self.frame)
        u, v = (int(np.clip(np.rint(c), 0, n - 1)) for c, n in zip(t.stabilizer.previous, self.frame))
        crop = C.make_crop(u, v, t.last_z, fw, self.crop)
        root3d = np.array([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, 1.0]) * t.last_z
        rel = self.truth - root3d + self.rng.normal(0, self.noise_mm / 1000.0 / np.sqrt(3), (21, 3))
        gross = self.rng.random(21) < self.outliers
        rel[gross] += self.rng.choice([-1.0, 1.0], (int(gross.sum()), 3)) * 0.05 / np.sqrt(3)
        uv = (
            crop.to_crop(project(self.truth, intr))
            + self.rng.normal(0, self.noise_px, (21, 2)) * crop.size / crop.side
        )
        n = stride8(self.crop)
        return {
            "heatmaps": gaussian_heatmaps(to_heatmap_coords(uv), n, n)[None],
            "joints": rel[None].astype(np.float32),
        }


def oracle_tracker(config: TrackerConfig | None = None, **oracle) -> Tracker:
    """A Tracker whose networks are an `Oracle` (tracker.oracle); set `tracker.oracle.truth` and
    `.intrinsics` (the input frame's) before each `step`."""
    o = Oracle(**oracle)
    data = SimpleNamespace(
        frame_width=o.frame[0], frame_height=o.frame[1], crop_size=o.crop, full_frame=False
    )
    cfg = SimpleNamespace(model=SimpleNamespace(input="rgbd", joints="all"), data=data)
    nets = [Network(task, cfg, tuple(range(21)), run, "oracle", f"oracle-{task}")
            for task, run in (("halnet", o.halnet), ("jornet", o.jornet))]  # fmt: skip
    tracker = Tracker(*nets, config)
    tracker.oracle, o.tracker = o, tracker
    return tracker
