"""The reference tracker (paper Sec. 4-5): per RGB-D frame

    resize to the network frame -> HALNet root heatmap -> root stabilisation -> root depth (5x5)
    -> crop -> JORNet (root-relative 3D + 2D heatmaps) -> global joints -> kinematic fit

`Tracker.step(frame) -> TrackResult`. Frames are `RGBDFrame`: depth in mm (0 invalid) with the
colour registered to it (`color_on_depth`) and the depth camera's intrinsics at the frame's size.
A frame that cannot be tracked (no valid depth, a missing colour image for an RGB-D network, no
hand in view) is returned `lost` with a message naming it; the next frame starts afresh.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from generator.dataset.calibration import Intrinsics, backproject, project
from handmodel import ROOT
from tracker.backends import Network, NetworkError, load_network
from tracker.config import TrackerConfig
from tracker.kinematics import Kinematics
from tracker.stabilize import RootStabilizer
from training import crop as C

STAGES = ("preprocess", "halnet", "root", "crop", "jornet", "fit")


@dataclass
class RGBDFrame:
    depth_mm: np.ndarray
    """(H, W) depth in millimetres, 0 = invalid (uint16, or float: NaN counts as invalid)."""
    color: np.ndarray | None
    """(H, W, 3) uint8 RGB registered to the depth image, or None."""
    intrinsics: Intrinsics
    """The depth camera at (W, H)."""
    name: str = ""


@dataclass
class TrackResult:
    name: str
    lost: bool
    message: str = ""
    joints_3d: np.ndarray = field(default_factory=lambda: np.full((21, 3), np.nan))
    """(21, 3) m, depth camera frame: the tracked skeleton (NaN when lost)."""
    joints_2d: np.ndarray = field(default_factory=lambda: np.full((21, 2), np.nan))
    """(21, 2) px of the input frame: the projection of joints_3d."""
    theta: np.ndarray | None = None
    """(26,) the fitted pose (None without a fit)."""
    confidence: np.ndarray = field(default_factory=lambda: np.zeros(21))
    """(21,) JORNet's heatmap maximum per joint (0 for joints it does not predict)."""
    raw_joints_3d: np.ndarray = field(default_factory=lambda: np.full((21, 3), np.nan))
    """(21, 3) m: JORNet's global joints before the fit."""
    root_uv: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    """(2,) px of the input frame: the stabilised root."""
    root_z: float = float("nan")
    root_peak: float = 0.0
    root_confident: bool = False
    timings: dict = field(default_factory=dict)
    """Seconds per stage (`STAGES`) and "total"."""


def heatmap_maxima(heatmaps: np.ndarray, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(J, h, w) heatmaps -> (J, 2) integer (u, v) maxima after bicubic upsampling to height x width
    and the (J,) values there: training's read-out (`training.crop.heatmap_peaks`, torch's bicubic,
    align_corners=False), computed with OpenCV's bicubic resize, which gives the same map to 3e-7
    (tests/quick/test_tracker.py) at a quarter of the cost."""
    J = heatmaps.shape[0]
    up = cv2.resize(np.ascontiguousarray(np.moveaxis(heatmaps, 0, -1), np.float32), (width, height),
                    interpolation=cv2.INTER_CUBIC).reshape(height * width, J)  # fmt: skip
    idx = up.argmax(0)
    values = up[idx, np.arange(J)]
    return np.stack([idx % width, idx // width], -1).astype(np.float64), values.astype(np.float64)


def _frame_problem(frame: RGBDFrame, need_color: bool) -> str | None:
    d = frame.depth_mm
    if d is None or np.ndim(d) != 2:
        return "no depth image (expected (H, W) millimetres)"
    if (frame.intrinsics.width, frame.intrinsics.height) != (d.shape[1], d.shape[0]):
        i = frame.intrinsics
        return f"depth is {d.shape[1]}x{d.shape[0]}, its intrinsics say {i.width}x{i.height}"
    if need_color and frame.color is None:
        return "no colour image, and the networks take RGB-D"
    if need_color and frame.color.shape[:2] != d.shape:
        return f"colour is {frame.color.shape[1]}x{frame.color.shape[0]}, depth {d.shape[1]}x{d.shape[0]}"
    return None


def _clean_depth(depth_mm: np.ndarray) -> np.ndarray:
    """uint16 mm with NaN, infinities and negative values as 0 (invalid)."""
    d = np.asarray(depth_mm)
    if d.dtype == np.uint16:
        return d
    d = np.where(np.isfinite(d) & (d > 0), d, 0)
    return np.clip(np.rint(d), 0, 65535).astype(np.uint16)


class Tracker:
    def __init__(self, halnet: Network, jornet: Network, config: TrackerConfig | None = None):
        self.config = config or TrackerConfig()
        if halnet.task != "halnet" or jornet.task != "jornet":
            raise NetworkError(f"{halnet.path} / {jornet.path}: need a HALNet and a JORNet checkpoint")
        if ROOT not in halnet.joints:
            raise NetworkError(f"{halnet.path}: HALNet predicts no root heatmap")
        hd, jd = halnet.config.data, jornet.config.data
        if (hd.frame_width, hd.frame_height) != (jd.frame_width, jd.frame_height):
            raise NetworkError(
                f"{halnet.path} ({hd.frame_width}x{hd.frame_height}) and {jornet.path} "
                f"({jd.frame_width}x{jd.frame_height}) were trained at different frame sizes"
            )
        if len(jornet.joints) != 21 and self.config.fit.mode != "raw":
            n = len(jornet.joints)
            raise NetworkError(
                f"{jornet.path}: JORNet predicts {n} joints; the kinematic fit needs all 21 "
                "(set fit.mode=raw for the light variant)"
            )
        self.halnet, self.jornet = halnet, jornet
        self.size = (hd.frame_width, hd.frame_height)
        self.crop_size = jd.crop_size
        self.stabilizer = RootStabilizer(self.config.root, scale=hd.frame_width / C.REFERENCE_WIDTH)
        self.kinematics: Kinematics | None = None
        self._intrinsics: Intrinsics | None = None
        self.last_z: float | None = None

    @classmethod
    def from_checkpoints(cls, halnet: str, jornet: str, config: TrackerConfig | None = None, cache_dir=None):
        config = config or TrackerConfig()
        load = lambda p, t: load_network(p, t, config.backend, config.threads, cache_dir)  # noqa: E731
        return cls(load(halnet, "halnet"), load(jornet, "jornet"), config)

    def reset(self) -> None:
        """Forget the past (a new sequence): stabiliser, warm start, root depth, calibration."""
        self.stabilizer.reset()
        self.kinematics = None
        self.last_z = None

    def _lost(self, frame: RGBDFrame, message: str, result: TrackResult | None = None) -> TrackResult:
        self.stabilizer.reset()
        self.last_z = None
        if self.kinematics is not None:
            self.kinematics.reset()
        out = result or TrackResult(frame.name, lost=True)
        out.lost, out.message = True, f"{frame.name}: {message}" if frame.name else message
        return out

    def _kinematics(self, intr: Intrinsics) -> Kinematics:
        if self.kinematics is None or self._intrinsics != intr:
            self.kinematics = Kinematics(self.config.fit, self.config.side, intr.params)
            self._intrinsics = intr
        return self.kinematics

    def step(self, frame: RGBDFrame) -> TrackResult:
        t0 = time.perf_counter()
        clock = {"t": t0}
        timings: dict[str, float] = {}

        def lap(name):
            now = time.perf_counter()
            timings[name] = now - clock["t"]
            clock["t"] = now

        problem = _frame_problem(frame, self.halnet.channels == 4 or self.jornet.channels == 4)
        if problem:
            return self._lost(frame, problem)
        fw, fh = self.size
        depth_mm = _clean_depth(frame.depth_mm)
        if not depth_mm.any():
            return self._lost(frame, "no valid depth in the frame")
        depth_mm, color = C.resize_frame(depth_mm, frame.color, fw, fh)
        intr = frame.intrinsics.scaled(fw, fh)
        depth = C.preprocess_depth(depth_mm)
        color = C.preprocess_color(color) if color is not None else None
        x = C.stack_channels(depth, color if self.halnet.channels == 4 else None)[None]
        lap("preprocess")

        heat = self.halnet(x)["heatmaps"][0]
        uv, peak = heatmap_maxima(heat[[self.halnet.joints.index(ROOT)]], fh, fw)
        lap("halnet")  # the network and reading its root maximum
        result = TrackResult(frame.name, lost=False, timings=timings, root_peak=float(peak[0]))
        if peak[0] < self.config.root.lost_peak:
            return self._lost(frame, f"no hand in view (root heatmap maximum {peak[0]:.3f})", result)
        root, result.root_confident = self.stabilizer.step(uv[0], float(peak[0]))
        u, v = (int(np.clip(np.rint(c), 0, n - 1)) for c, n in zip(root, (fw, fh)))
        z = C.root_depth(depth, u, v, self.config.root.window)
        if not np.isfinite(z):
            if self.last_z is None:
                return self._lost(frame, f"no valid depth around the root pixel ({u}, {v})", result)
            z = self.last_z
        self.last_z = float(z)
        lap("root")

        crop = C.make_crop(u, v, z, fw, self.crop_size)
        cd, cc = C.crop_inputs(depth, color, crop)
        xj = C.stack_channels(cd, cc if self.jornet.channels == 4 else None)[None]
        lap("crop")
        out = self.jornet(xj)
        peaks, conf = heatmap_maxima(out["heatmaps"][0], crop.size, crop.size)
        lap("jornet")  # the network and reading its 2D maxima

        root3d = backproject(np.array([u, v], float), z, intr)
        j3, c3 = np.zeros((21, 3)), np.zeros(21)
        j2, c2 = np.zeros((21, 2)), np.zeros(21)
        idx = list(self.jornet.joints)
        j3[idx] = out["joints"][0].astype(np.float64) + root3d
        c3[idx] = 1.0
        j2[idx] = crop.to_frame(peaks)
        c2[idx] = np.clip(conf, 0.0, 1.0)
        joints, theta = self._kinematics(intr).step(j3, c3, j2, c2)
        lap("fit")

        scale = frame.intrinsics.width / fw
        result.joints_3d, result.theta = joints, theta
        result.joints_2d = project(joints, frame.intrinsics)
        result.raw_joints_3d = np.where(c3[:, None] > 0, j3, np.nan)
        result.confidence = c2
        result.root_uv = (np.array([u, v], float) + 0.5) * scale - 0.5
        result.root_z = float(z)
        timings["total"] = time.perf_counter() - t0
        return result
