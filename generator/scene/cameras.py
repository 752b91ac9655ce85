"""The five egocentric camera rigs on a virtual body and their per-frame extrinsics.

Pure numpy; the Blender job only turns the resulting world -> camera matrices into Blender cameras
(`blender_scenes.convention`).

World = body frame (common brief): Z up, +Y the direction the body faces, +X to the body's right,
origin between the shoulders, metres. The paper mounts the sensor on the head, the shoulder or the
chest; we use five mounts, given for a LEFT hand and mirrored (x -> -x) for a right hand, so
"side" means the side of the hand's shoulder:

    head_centre      between the eyes            ( 0.00,  0.09,  0.26)
    head_side        temple on the hand's side   (-0.07,  0.07,  0.24)
    shoulder_same    the hand's shoulder         (-0.18,  0.04,  0.06)
    shoulder_other   the other shoulder          ( 0.18,  0.04,  0.06)
    chest            sternum                     ( 0.00,  0.12, -0.22)

Every camera looks at a target in the hand's workspace (the sequence's mean middle-MCP position,
or the workspace centre when no motion is given), with sampled jitter of the mount position, of
the target and of the roll about the optical axis. `head_*` cameras can sway per frame (a smooth
random walk of the head), the others are fixed to the torso.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CAMERA_NAMES: tuple[str, ...] = ("head_centre", "head_side", "shoulder_same", "shoulder_other", "chest")

MOUNTS_LEFT: dict[str, tuple[float, float, float]] = {
    "head_centre": (0.00, 0.09, 0.26),
    "head_side": (-0.07, 0.07, 0.24),
    "shoulder_same": (-0.18, 0.04, 0.06),
    "shoulder_other": (0.18, 0.04, 0.06),
    "chest": (0.00, 0.12, -0.22),
}
"""Mount positions (m, body frame) for a left hand; mirrored in x for a right hand."""

WORKSPACE_CENTRE_LEFT = (-0.12, 0.40, -0.20)
"""Centre of the hand workspace in front of the chest (common brief), for a left hand."""

UP = np.array([0.0, 0.0, 1.0])


@dataclass
class RigJitter:
    """Standard deviations of the per-scene camera jitter."""

    position: float = field(default=0.015, metadata=dict(min=0.0, max=0.2))
    """Mount position jitter (m, per axis)."""
    target: float = field(default=0.03, metadata=dict(min=0.0, max=0.3))
    """Look-at target jitter (m, per axis)."""
    roll_deg: float = field(default=4.0, metadata=dict(min=0.0, max=45.0))
    """Roll about the optical axis (deg)."""
    head_sway: float = field(default=0.004, metadata=dict(min=0.0, max=0.05))
    """Per-frame step of the head cameras' random walk (m); 0 = static head."""


def look_at(position, target, roll: float = 0.0, up=UP) -> np.ndarray:
    """World -> camera (OpenCV) 4x4 of a camera at `position` (3,) looking at `target` (3,).

    x right, y down, z forward; `roll` (rad) turns the camera about its optical axis.
    """
    position, target = np.asarray(position, float), np.asarray(target, float)
    z = target - position
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-6:  # looking straight up/down: any right vector will do
        x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(roll), np.sin(roll)
    x, y = c * x + s * y, -s * x + c * y
    R = np.stack([x, y, z])  # rows: camera axes in world coordinates
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = -R @ position
    return E


def mounts(side: str) -> dict[str, np.ndarray]:
    """Mount positions (m) for the hand's side ('left' or 'right')."""
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    mirror = np.array([-1.0 if side == "right" else 1.0, 1.0, 1.0])
    return {name: np.asarray(p) * mirror for name, p in MOUNTS_LEFT.items()}


def workspace_target(side: str, hand_points: np.ndarray | None = None) -> np.ndarray:
    """Where the cameras look: mean of `hand_points (T, 3)` or the workspace centre of `side`."""
    if hand_points is not None and len(hand_points):
        return np.asarray(hand_points, float).reshape(-1, 3).mean(0)
    mirror = np.array([-1.0 if side == "right" else 1.0, 1.0, 1.0])
    return np.asarray(WORKSPACE_CENTRE_LEFT) * mirror


def sample_rig(
    rng: np.random.Generator,
    frames: int,
    side: str = "left",
    hand_points: np.ndarray | None = None,
    jitter: RigJitter | None = None,
    names: tuple[str, ...] = CAMERA_NAMES,
) -> dict[str, np.ndarray]:
    """Per-frame world -> camera extrinsics `(frames, 4, 4)` for each named camera.

    hand_points: optional (T, 3) or (T, 21, 3) world points the cameras should centre on.
    """
    jitter = jitter or RigJitter()
    base = mounts(side)
    target0 = workspace_target(side, hand_points)
    out = {}
    for name in names:
        if name not in base:
            raise ValueError(f"unknown camera {name!r} (known: {', '.join(CAMERA_NAMES)})")
        pos = base[name] + rng.normal(0.0, jitter.position, 3)
        target = target0 + rng.normal(0.0, jitter.target, 3)
        roll = np.deg2rad(rng.normal(0.0, jitter.roll_deg))
        steps = np.zeros((frames, 3))
        if name.startswith("head") and jitter.head_sway > 0 and frames > 1:
            steps[1:] = rng.normal(0.0, jitter.head_sway, (frames - 1, 3))
        path = pos + np.cumsum(steps, 0)
        out[name] = np.stack([look_at(p, target, roll) for p in path])
    return out


def to_camera(points_world: np.ndarray, extrinsic: np.ndarray) -> np.ndarray:
    """World points `(..., 3)` -> camera frame with a 4x4 world -> camera matrix."""
    points_world = np.asarray(points_world, float)
    return points_world @ extrinsic[:3, :3].T + extrinsic[:3, 3]
