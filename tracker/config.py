"""The tracker's settings: one typed config (`generator.config`: strict keys, ranges, `--set`).

Defaults are the paper's (Sec. 5 and the appendix) except where docs/tracker.md says why not:
the fit's units ("si": metres, pixels, radians) and the JORNet root depth.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from generator.config import ConfigError

FIT_MODES = ("raw", "3d", "2d", "full")
"""Kinematic ablation: JORNet's global joints unfitted, 3D-only fit, 2D-only fit, 2D + 3D fit."""


@dataclass
class FitConfig:
    mode: str = field(default="full", metadata=dict(choices=FIT_MODES))
    """`full`: E_pos3D + E_pos2D + E_lim + E_temp (the paper); `3d` / `2d`: one data term; `raw`:
    no fit (JORNet's joints plus the root)."""
    units: str = field(default="si", metadata=dict(choices=("si", "mm")))
    """Units the weights are per: `si` (m, px, rad) or `mm` (mm, px, deg; `handmodel.fit`'s default)."""
    method: str = field(default="gd", metadata=dict(choices=("gd", "lm")))
    """`gd`: the paper's conditioned gradient descent; `lm`: Levenberg-Marquardt."""
    iterations: int = field(default=20, metadata=dict(min=0, max=1000))
    pos3d: float = field(default=0.01, metadata=dict(min=0.0))
    pos2d: float = field(default=5e-7, metadata=dict(min=0.0))
    limits: float = field(default=0.03, metadata=dict(min=0.0))
    temporal: float = field(default=1e-3, metadata=dict(min=0.0))
    calibration: str = field(default="scale", metadata=dict(choices=("scale", "bones", "off")))
    """The user's bone lengths from the first `calibrate_frames` tracked frames (the paper's
    per-user calibration): `scale` the default skeleton scaled by the median ratio of the five
    wrist-to-knuckle bones (long bones: JORNet's noise biases them least), `bones` every bone's
    median length (biased long by about sigma^2 / length: 2-7 mm per finger bone at 10 mm noise),
    `off` the default skeleton. `bone_lengths` overrides all three."""
    calibrate_frames: int = field(default=10, metadata=dict(min=1, max=100_000))
    bone_lengths: list[float] | None = None
    """20 bone lengths (m, `handmodel.calibrate_bone_lengths` order) of the user, from a file."""

    def __post_init__(self):
        if self.bone_lengths is not None and (
            len(self.bone_lengths) != 20 or not all(0.0 < b < 0.2 for b in self.bone_lengths)
        ):
            raise ConfigError("fit.bone_lengths: expected 20 lengths in metres, each in (0, 0.2)")


@dataclass
class RootConfig:
    uncertain_peak: float = field(default=0.1, metadata=dict(min=0.0, max=10.0))
    """A root maximum below this value ..."""
    jump_px: float = field(default=30.0, metadata=dict(min=0.0))
    """... and further than this from the previous root (px at 320x240, scaled with the frame
    width) is uncertain: the root moves on along its last confident direction instead."""
    decay: float = field(default=0.98, metadata=dict(min=0.0, max=1.0))
    """That move is decay^k (k frames since the last confident one) of a unit step (px at 320x240)."""
    window: int = field(default=5, metadata=dict(min=1, max=51))
    """Root depth: mean valid depth of this window around the root pixel (the paper: 5x5)."""
    lost_peak: float = field(default=0.02, metadata=dict(min=0.0, max=10.0))
    """A root maximum below this value means no hand in view: the frame is lost."""


@dataclass
class TrackerConfig:
    fit: FitConfig = field(default_factory=FitConfig)
    root: RootConfig = field(default_factory=RootConfig)
    backend: str = field(default="torch", metadata=dict(choices=("torch", "onnx")))
    """`torch`: eager PyTorch; `onnx`: ONNX Runtime on the CPU (exported from the checkpoints)."""
    threads: int = field(default=0, metadata=dict(min=0, max=256))
    """Intra-op threads of the networks (0 = the library's default)."""
    side: str = field(default="left", metadata=dict(choices=("left", "right")))
    """The tracked hand (SynthHands and EgoDexter: left)."""
