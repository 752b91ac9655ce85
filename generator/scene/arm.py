"""The arm behind the hand, as pure data: forearm, elbow and upper arm up to the body's shoulder.

An egocentric camera sees the forearm leave the frame towards the body, never an arm that ends in
mid-air. The arm is one closed tube (both ends capped) swept along wrist -> elbow -> shoulder:

    wrist end   starts `WRIST_INSET` inside the palm, its cross-section (an ellipse, wider than
                deep) turned with the hand, so no gap opens at the wrist whatever the wrist angle;
                the hand mesh is cut `HAND_MESH_CUT` beyond the wrist joint, inside the tube;
    forearm     `forearm_length` from the wrist to the elbow, along the motion's forearm axis;
    elbow       a rounded bend (no kink, no self-intersection);
    upper arm   from the elbow to the shoulder of the hand's side (`shoulder`), where it ends in
                a cap that sits beside the head, outside every egocentric camera's view.

`arm_vertices` gives the vertex positions of one frame for a fixed topology (`arm_faces`), so the
render job only moves vertices per frame. Frames and units: world = body frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

SHOULDER_LEFT = (-0.18, 0.0, 0.0)
"""Shoulder joint of a left arm in the body frame (m); mirrored in x for a right arm."""
FOREARM_LENGTH = 0.25
"""Wrist to elbow (m), the default of `HandSpec.forearm_length`."""
UPPER_ARM_LENGTH = 0.30
"""Shoulder to elbow (m), for an elbow solved from the shoulder and the wrist."""
WRIST_INSET = 0.015
"""The tube starts this far inside the palm (m, along the hand's y)."""
HAND_MESH_CUT = 0.004
"""The hand mesh ends this far beyond the wrist joint (m, along the hand's -y); the WebXR mesh goes
on for 2.5 cm as a stub rigid with the hand, which a bent wrist would turn out of the forearm
(a visible cuff). The tube's wrist ellipse encloses the cut."""
WRIST_DEPTH_RATIO = 0.7
"""Depth over width of the tube's wrist ellipse: the WebXR hand's cross-section at the cut is
52 x 37 mm (x by z), inside a 61 x 43 mm ellipse."""
ELBOW_ROUNDING = 0.06
"""Length (m) of the rounded bend on either side of the elbow."""


@dataclass(frozen=True)
class ArmShape:
    """Cross-section radii (m) of the tube; the wrist's ellipse is (width, depth) in the hand frame."""

    wrist: tuple[float, float] = (0.031, 0.0186)
    elbow: float = 0.038
    shoulder: float = 0.05
    ring_points: int = 20
    """Vertices around every cross-section."""

    @classmethod
    def for_hand(cls, thickness: float) -> ArmShape:
        """The tube of a hand `thickness` times as thick as the WebXR mesh's (its wrist 61 mm wide
        at thickness 1), wider towards the elbow and the shoulder."""
        w = 0.031 * thickness
        return cls(wrist=(w, WRIST_DEPTH_RATIO * w), elbow=1.2 * w, shoulder=1.6 * w)


def shoulder(side: str) -> np.ndarray:
    """(3,) the shoulder joint of the hand's side."""
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return np.asarray(SHOULDER_LEFT) * (np.array([-1.0, 1.0, 1.0]) if side == "right" else 1.0)


def elbow_positions(
    hand_frames: np.ndarray, forearm_length: float, motion_elbow=None, shoulder_pt=None
) -> np.ndarray:
    """(T, 3) elbows for (T, 4, 4) hand frames (hand -> world, wrist at the origin).

    With `motion_elbow` (the pivot of the procedural motion, `generator.motion.synthesis.Arm`,
    about which the motion turned the hand) the forearm points from the wrist towards it, with the
    anatomical `forearm_length`. Without one (captured or hand-made motion) the elbow is solved
    from the shoulder: two bones of `UPPER_ARM_LENGTH` and `forearm_length`, the elbow hanging
    down and out (`solve_elbow`).
    """
    wrist = hand_frames[:, :3, 3]
    if motion_elbow is None:
        return np.stack([solve_elbow(shoulder_pt, w, UPPER_ARM_LENGTH, forearm_length) for w in wrist])
    direction = np.asarray(motion_elbow, float)[None] - wrist
    direction = direction / np.linalg.norm(direction, axis=1, keepdims=True)
    return wrist + forearm_length * direction


def solve_elbow(shoulder_pt, wrist, upper: float, fore: float) -> np.ndarray:
    """(3,) the elbow of a two-bone arm from `shoulder_pt` to `wrist` (both (3,), m): of the circle of
    possible elbows, the point lowest and furthest out from the body's midline (a relaxed arm).
    A wrist out of reach stretches the arm along the line (the elbow splits it in the bones'
    ratio); one too close folds it."""
    s, w = np.asarray(shoulder_pt, float), np.asarray(wrist, float)
    axis = w - s
    d = float(np.linalg.norm(axis))
    axis = axis / max(d, 1e-9)
    d = min(max(d, abs(upper - fore) + 1e-4), upper + fore - 1e-4)
    a = (upper**2 - fore**2 + d**2) / (2 * d)
    h = np.sqrt(max(upper**2 - a**2, 0.0))
    outward = np.array([np.sign(s[0]) or 1.0, 0.0, -2.0])  # down, and away from the midline
    perp = outward - axis * (outward @ axis)
    if np.linalg.norm(perp) < 1e-9:
        perp = np.cross(axis, [0.0, 1.0, 0.0])
    return s + a * axis + h * perp / np.linalg.norm(perp)


def _path(start, wrist, elbow, shoulder_pt, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) along start -> wrist -> (rounded) elbow -> shoulder and their arc length."""
    a = min(ELBOW_ROUNDING, 0.45 * np.linalg.norm(elbow - wrist), 0.45 * np.linalg.norm(shoulder_pt - elbow))
    d1 = (elbow - wrist) / np.linalg.norm(elbow - wrist)
    d2 = (shoulder_pt - elbow) / np.linalg.norm(shoulder_pt - elbow)
    p_in, p_out = elbow - a * d1, elbow + a * d2
    s = np.linspace(0, 1, 7)[:, None]
    bend = (1 - s) ** 2 * p_in + 2 * (1 - s) * s * elbow + s**2 * p_out  # quadratic Bezier
    pieces = [np.stack([start, wrist]), _line(wrist, p_in, step), bend, _line(p_out, shoulder_pt, step)]
    pts = np.concatenate(pieces)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-6])
    pts = pts[keep]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return pts, arc


def _line(a, b, step):
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
    return a + np.linspace(0, 1, n)[:, None] * (b - a)


RINGS = 28
"""Cross-sections along the tube (resampled from the path), plus one pole at each end."""


def _resample(pts: np.ndarray, arc: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n points evenly spaced in arc length along the polyline, and their tangents."""
    t = np.linspace(0, arc[-1], n)
    out = np.stack([np.interp(t, arc, pts[:, k]) for k in range(3)], 1)
    tang = np.gradient(out, axis=0)
    return out, tang / np.linalg.norm(tang, axis=1, keepdims=True)


def arm_vertices(
    hand_frame: np.ndarray, elbow: np.ndarray, shoulder_pt: np.ndarray, shape: ArmShape
) -> np.ndarray:
    """(V, 3) vertices of one frame: RINGS cross-sections of `shape.ring_points`, then the two poles.

    hand_frame: (4, 4) hand -> world (wrist at the origin, y towards the fingers, x the hand's
    width); elbow, shoulder_pt: (3,) world.
    """
    R, wrist = hand_frame[:3, :3], hand_frame[:3, 3]
    start = wrist + WRIST_INSET * R[:, 1]
    pts, arc = _path(start, wrist, np.asarray(elbow, float), np.asarray(shoulder_pt, float), 0.02)
    centres, tangents = _resample(pts, arc, RINGS)
    s = np.linspace(0, 1, RINGS)
    # radii along the tube: the wrist ellipse widens to the elbow, then to the shoulder
    fore = np.linalg.norm(np.asarray(elbow) - wrist) / max(arc[-1], 1e-9)
    k = np.clip(s / max(fore, 1e-9), 0, 1)
    up = np.clip((s - fore) / max(1 - fore, 1e-9), 0, 1)
    rx = np.where(
        s <= fore,
        shape.wrist[0] + k * (shape.elbow - shape.wrist[0]),
        shape.elbow + up * (shape.shoulder - shape.elbow),
    )
    rz = np.where(
        s <= fore,
        shape.wrist[1] + k * (shape.elbow - shape.wrist[1]),
        shape.elbow + up * (shape.shoulder - shape.elbow),
    )
    # rotation-minimising frames from the hand's own: the ellipse's width follows the hand's x
    x = R[:, 0] - tangents[0] * (R[:, 0] @ tangents[0])
    x /= np.linalg.norm(x)
    xs = [x]
    for i in range(1, RINGS):
        x = xs[-1] - tangents[i] * (xs[-1] @ tangents[i])
        xs.append(x / np.linalg.norm(x))
    xs = np.stack(xs)
    zs = np.cross(xs, tangents)
    a = 2 * np.pi * np.arange(shape.ring_points) / shape.ring_points
    ring = (centres[:, None] + rx[:, None, None] * np.cos(a)[None, :, None] * xs[:, None]
            + rz[:, None, None] * np.sin(a)[None, :, None] * zs[:, None])  # fmt: skip
    poles = np.stack([centres[0] - tangents[0] * rz[0], centres[-1] + tangents[-1] * rx[-1]])
    return np.concatenate([ring.reshape(-1, 3), poles])


def palmar_weights(ring_points: int) -> np.ndarray:
    """(V,) per vertex of `arm_vertices`: 0 on the back of the arm, 1 on the palm's side, smooth
    around every ring (the poles 0.5). A ring point at angle a lies at cos(a) x + sin(a) z with
    z = x cross tangent; at the wrist the tangent points from the fingers to the elbow (-y of the
    hand), so z is the hand's -z, the back of the hand (hand frame: +z palmar, both sides)."""
    a = 2 * np.pi * np.arange(ring_points) / ring_points
    ring = (1.0 - np.sin(a)) / 2.0
    return np.concatenate([np.tile(ring, RINGS), [0.5, 0.5]])


@lru_cache(maxsize=8)
def arm_faces(ring_points: int) -> tuple[tuple[int, ...], ...]:
    """The fixed topology: quads between neighbouring rings, triangle fans to the two poles.
    Faces are oriented outwards (counter-clockwise seen from outside)."""
    n = ring_points
    first_pole, last_pole = RINGS * n, RINGS * n + 1
    faces = []
    for r in range(RINGS - 1):
        for i in range(n):
            j = (i + 1) % n
            faces.append((r * n + i, (r + 1) * n + i, (r + 1) * n + j, r * n + j))
    for i in range(n):
        j = (i + 1) % n
        faces.append((first_pole, i, j))
        faces.append((last_pole, (RINGS - 1) * n + j, (RINGS - 1) * n + i))
    return tuple(faces)
