"""The kinematic stage: JORNet's global joints (and 2D maxima) -> the tracked skeleton.

Per frame: bone lengths (the user's, from `fit.bone_lengths`, or calibrated from JORNet's joints
over the first `fit.calibrate_frames` frames, `fit.calibration`; the default skeleton until then),
then the paper's energy E = w3 E_pos3D + w2 E_pos2D + wl E_lim + wt E_temp, warm-started from
the previous frame (`handmodel.fitting.OnlineFit`). `fit.mode` is the paper's kinematic ablation:
`raw` (no fit), `3d` (w2 = 0), `2d` (w3 = 0; the 3D joints only start the first frame), `full`.
"""

from __future__ import annotations

import numpy as np

import handmodel as hm
from handmodel.fitting import OnlineFit
from tracker.config import FitConfig

PALM_BONES = [1, 5, 9, 13, 17]
"""Joints whose parent is the wrist: the five wrist-to-knuckle (CMC for the thumb) bones."""


def calibrate_scale(joints: np.ndarray) -> float:
    """(T, 21, 3) observed joints -> the hand's scale against the default skeleton: the median over
    frames of the summed wrist-to-knuckle lengths over the default's sum."""
    observed = np.linalg.norm(joints[:, PALM_BONES] - joints[:, [hm.WRIST]], axis=-1).sum(1)
    default = hm.calibrate_bone_lengths(hm.forward_kinematics(np.zeros(26))[None])
    return float(np.median(observed) / default[np.array(PALM_BONES) - 1].sum())


class Kinematics:
    def __init__(self, config: FitConfig, side: str, camera):
        """camera: (fx, fy, cx, cy) of the pixels the 2D targets are in (the network frame)."""
        self.config = config
        c = config
        weights = hm.FitWeights(
            pos3d=0.0 if c.mode == "2d" else c.pos3d,
            pos2d=0.0 if c.mode == "3d" else c.pos2d,
            limits=c.limits,
            temporal=c.temporal,
            units=c.units,
        )
        self.fitter = OnlineFit(
            side=side,
            weights=weights,
            camera=camera,
            iterations=c.iterations,
            method=c.method,
            bone_lengths=c.bone_lengths,
        )
        self.bone_lengths = None if c.bone_lengths is None else np.asarray(c.bone_lengths, float)
        self.calibrating: list[np.ndarray] = []

    def reset(self) -> None:
        """The hand was lost: the next frame starts afresh (no warm start, no temporal term)."""
        self.fitter.reset()

    def _calibrate(self, joints: np.ndarray, conf: np.ndarray) -> None:
        if self.bone_lengths is not None or self.config.calibration == "off" or (conf <= 0).any():
            return
        self.calibrating.append(joints)
        if len(self.calibrating) >= self.config.calibrate_frames:
            observed = np.stack(self.calibrating)
            if self.config.calibration == "bones":
                self.bone_lengths = hm.calibrate_bone_lengths(observed)
            else:
                self.bone_lengths = calibrate_scale(observed) * np.asarray(hm.DEFAULT_BONE_LENGTHS, float)
            self.fitter.set_bone_lengths(self.bone_lengths)
            self.calibrating = []

    def step(self, joints_3d, conf3d, joints_2d, conf2d) -> tuple[np.ndarray, np.ndarray | None]:
        """joints_3d (21, 3) m (any value where conf3d is 0), conf3d (21,), joints_2d (21, 2) px,
        conf2d (21,) -> (tracked joints (21, 3) m, theta (26,) or None for `raw`)."""
        joints_3d = np.asarray(joints_3d, float)
        conf3d = np.asarray(conf3d, float)
        self._calibrate(joints_3d, conf3d)
        if self.config.mode == "raw":
            return np.where(conf3d[:, None] > 0, joints_3d, np.nan), None
        theta, joints = self.fitter.step(
            joints_3d,
            confidence=conf3d,
            joints_2d=None if self.config.mode == "3d" else joints_2d,
            confidence_2d=None if self.config.mode == "3d" else conf2d,
        )
        return joints, theta
