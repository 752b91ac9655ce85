"""Frame dict -> network input and targets, one function per task (HALNet, JORNet, single CNN).

All outputs are numpy arrays (the DataLoader collates them):
    input       (C, H, W) float32, depth first (C = 4 RGB-D, 1 depth-only)
    heatmaps    (J, H/8, W/8) float32 Gaussian targets (training/losses.py)
    joints_2d   (21, 2) frame pixels at the network frame size
    joints_3d   (21, 3) metres, depth camera (ground truth, for evaluation)
    intrinsics  (4,) fx, fy, cx, cy at the network frame size
JORNet adds: joints (J, 3) regression target in metres (relative to `root_3d`, or global for the
single CNN), root_3d (3,), crop (4,) x0, y0, side, z of the crop (training/crop.py).
"""

from __future__ import annotations

import numpy as np

from generator.dataset.calibration import backproject, project
from handmodel import ROOT
from training import crop as C
from training.losses import gaussian_heatmaps, to_heatmap_coords
from training.models import JOINT_SETS


def stride8(n: int) -> int:
    for _ in range(3):
        n = (n + 1) // 2
    return n


def frame_inputs(frame: dict, width: int, height: int, rgbd: bool):
    """Resize and normalise a frame: (depth_m (H, W), color (H, W, 3) or None, intrinsics, joints_2d)."""
    depth_mm, color = C.resize_frame(frame["depth_mm"], frame["color"] if rgbd else None, width, height)
    intr = frame["intrinsics"].scaled(width, height)
    depth = C.preprocess_depth(depth_mm)
    color = C.preprocess_color(color) if rgbd else None
    return depth, color, intr, project(frame["joints_3d"], intr)


def _common(frame: dict, intr, uv: np.ndarray) -> dict:
    return {
        "joints_2d": uv.astype(np.float32),
        "joints_3d": frame["joints_3d"].astype(np.float32),
        "intrinsics": np.array(intr.params, np.float32),
    }


def halnet_sample(frame: dict, cfg, rng: np.random.Generator | None = None) -> dict:
    """HALNet: the full frame at data.frame_width x frame_height and heatmaps of the chosen joints."""
    d = cfg.data
    rgbd = cfg.model.input == "rgbd"
    depth, color, intr, uv = frame_inputs(frame, d.frame_width, d.frame_height, rgbd)
    joints = list(JOINT_SETS[cfg.model.joints])
    hm = gaussian_heatmaps(
        to_heatmap_coords(uv[joints]), stride8(d.frame_height), stride8(d.frame_width), d.heatmap_sigma
    )
    return {"input": C.stack_channels(depth, color), "heatmaps": hm, **_common(frame, intr, uv)}


def noisy_root(frame: dict, intr, noise_mm: float, rng: np.random.Generator | None, depth_m=None):
    """Ground-truth root + uniform noise in [-n, n] mm per axis -> (integer (u, v), z m).

    With `depth_m` (the frame's depth, far = 1.0) z is the sensor's: the mean valid depth of the
    5x5 window at (u, v) (`crop.root_depth`, what the tracker measures) plus the z noise, or the
    noisy joint depth where that window holds no valid depth."""
    root = frame["joints_3d"][ROOT].copy()
    noise = np.zeros(3)
    if rng is not None and noise_mm > 0:
        noise = rng.uniform(-noise_mm, noise_mm, 3) / 1000.0
    root += noise
    u, v = np.rint(project(root, intr)).astype(int)
    z = float(root[2])
    if depth_m is not None:
        h, w = depth_m.shape
        sensed = C.root_depth(depth_m, int(np.clip(u, 0, w - 1)), int(np.clip(v, 0, h - 1)))
        if np.isfinite(sensed):
            z = sensed + float(noise[2])
    return int(u), int(v), z


def jornet_sample(frame: dict, cfg, rng: np.random.Generator | None = None) -> dict:
    """JORNet: the crop around the (noisy, when rng is given) ground-truth root, or the full frame
    (data.full_frame, the single-CNN ablation)."""
    d = cfg.data
    rgbd = cfg.model.input == "rgbd"
    depth, color, intr, uv = frame_inputs(frame, d.frame_width, d.frame_height, rgbd)
    joints = list(JOINT_SETS[cfg.model.joints])
    out = _common(frame, intr, uv)
    if d.full_frame:
        hm_uv = to_heatmap_coords(uv[joints])
        hm = gaussian_heatmaps(hm_uv, stride8(d.frame_height), stride8(d.frame_width), d.heatmap_sigma)
        out.update(input=C.stack_channels(depth, color), heatmaps=hm)
        out.update(joints=frame["joints_3d"][joints].astype(np.float32), root_3d=np.zeros(3, np.float32))
        out["crop"] = np.array([0, 0, 0, 0], np.float32)
        return out
    u, v, z = noisy_root(frame, intr, d.root_noise_mm, rng, depth if d.root_depth == "sensor" else None)
    crop = C.make_crop(u, v, z, d.frame_width, d.crop_size)
    cd, cc = C.crop_inputs(depth, color, crop)
    root_3d = backproject(np.array([u, v]), z, intr)  # the exact point the crop is centred on
    n = stride8(d.crop_size)
    hm = gaussian_heatmaps(to_heatmap_coords(crop.to_crop(uv[joints])), n, n, d.heatmap_sigma)
    out.update(input=C.stack_channels(cd, cc), heatmaps=hm)
    out["joints"] = (frame["joints_3d"][joints] - root_3d).astype(np.float32)
    out["root_3d"] = root_3d.astype(np.float32)
    out["crop"] = np.array([crop.x0, crop.y0, crop.side, crop.z], np.float32)
    return out


SAMPLERS = {"halnet": halnet_sample, "jornet": jornet_sample}
