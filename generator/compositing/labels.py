"""Labels read off the final pixels: which joints a sample's image shows, and how much of the hand.

The labels are facts about the image a network sees, so they are computed from the composite
(after the background's z-test), not from the render alone. Per joint j with camera-frame
position (x, y, z) and pixel p, the joint's own skin is one of its parts
(`generator.dataset.layers.JOINT_PARTS`: the skin of the bones that meet at j) no more than
`DEPTH_SLACK_M[j]` in front of it (the hand's local half-thickness: 4 cm at the wrist, 3.5 cm at
the thumb's base, 3 cm at the knuckles, 2 cm along the fingers). Then, by what p shows:

    own skin                       VISIBLE
    another part, the arm, or own  SELF_OCCLUDED
      skin too far in front
    the object                     OBJECT_OCCLUDED
    a background surface nearer    BACKGROUND_OCCLUDED
      than the joint
    nothing in front of the joint  VISIBLE if some pixel within `WINDOW_M` (4 mm at the joint's
      (background behind it, or    depth, at least one pixel) of p shows its own skin: a tip
      no render)                   lies on the end of its finger, on the silhouette; else
                                   BACKGROUND_OCCLUDED (no skin of the joint in the image there)
    p outside the image, or the    OUTSIDE
      joint behind the camera

Codes: `generator.dataset.annotation`.
"""

from __future__ import annotations

import math

import numpy as np

from generator.dataset.annotation import (
    BACKGROUND_OCCLUDED,
    OBJECT_OCCLUDED,
    OUTSIDE,
    SELF_OCCLUDED,
    VISIBLE,
)
from generator.dataset.calibration import Intrinsics
from generator.dataset.layers import JOINT_PARTS, MASK_OBJECT, PART_ARM, PART_NONE

WINDOW_M = 0.004
"""Half side (m, at the joint's depth) of the window searched for the joint's own skin."""
DEPTH_SLACK_M = np.array([0.04, 0.035, 0.02, 0.02, 0.02] + [0.03, 0.02, 0.02, 0.02] * 4)
"""How far in front of a joint its own visible skin may lie (m): the local half-thickness."""
_SLACK = DEPTH_SLACK_M.tolist()  # as Python floats, for the per-joint loop
MAX_WINDOW_PX = 8


def joint_occlusion(
    joints_cam: np.ndarray, pixels: np.ndarray, part: np.ndarray, mask: np.ndarray, depth: np.ndarray,
    intr: Intrinsics,
) -> np.ndarray:  # fmt: skip
    """(21,) int8 occlusion codes (module docstring) of one sample.

    joints_cam (21, 3) m; pixels (21, 2); part (H, W) uint8 part ids of what each pixel shows;
    mask (H, W) uint8 labels (`generator.dataset.layers.MASK_LABELS`); depth (H, W) m, the
    composite's z-depth (0 = nothing).
    """
    H, W = part.shape
    codes = np.full(len(joints_cam), OUTSIDE, dtype=np.int8)
    u = np.rint(pixels[:, 0]).astype(int)
    v = np.rint(pixels[:, 1]).astype(int)
    z = joints_cam[:, 2]
    inside = (z > 0) & (u >= 0) & (u < W) & (v >= 0) & (v < H)
    js = np.flatnonzero(inside)
    vs, us = v[js], u[js]
    # the pixels' values as Python scalars in one gather each (21 numpy scalar reads a joint cost
    # more than the labels' arithmetic)
    looked = zip(js.tolist(), vs.tolist(), us.tolist(), z[js].tolist(), part[vs, us].tolist(),
                 depth[vs, us].tolist(), mask[vs, us].tolist())  # fmt: skip
    for j, vj, uj, zj, pc, dc, mc in looked:
        lo = zj - _SLACK[j]
        if pc in JOINT_PARTS[j] and dc >= lo:
            codes[j] = VISIBLE
        elif mc == MASK_OBJECT:
            codes[j] = OBJECT_OCCLUDED
        elif pc != PART_NONE:
            codes[j] = SELF_OCCLUDED
        elif 0 < dc < zj:
            codes[j] = BACKGROUND_OCCLUDED
        else:  # nothing in front of the joint: its own skin beside it, on the silhouette?
            r = min(max(math.ceil(WINDOW_M * intr.fx / zj - 1e-9), 1), MAX_WINDOW_PX)
            win = slice(max(vj - r, 0), vj + r + 1), slice(max(uj - r, 0), uj + r + 1)
            own = _own_parts(part[win], j) & (depth[win] >= lo)
            codes[j] = VISIBLE if own.any() else BACKGROUND_OCCLUDED
    return codes


_JOINT_LUT = np.array([[p in parts for p in range(256)] for parts in JOINT_PARTS])
"""(21, 256) bool: part id -> whether it is joint j's own skin (`np.isin` as one lookup)."""


def _own_parts(part: np.ndarray, j: int) -> np.ndarray:
    """(h, w) bool: where `part` (uint8 ids) shows joint j's own skin."""
    if part.dtype == np.uint8:
        return _JOINT_LUT[j][part]
    return np.isin(part, list(JOINT_PARTS[j]))


def hand_visible_share(part: np.ndarray, render_hand: np.ndarray) -> float:
    """Share of the render's hand pixels (`render_hand`, (H, W) bool) that the composite still
    shows (its part map holds a hand part there)."""
    n = int(np.count_nonzero(render_hand))
    if n == 0:
        return 0.0
    shown = (part > PART_NONE) & (part < PART_ARM) & render_hand
    return float(np.count_nonzero(shown)) / n
