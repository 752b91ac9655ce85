"""Labels read off pixels: which joints a sample's image shows.

A joint counts as VISIBLE when it projects inside the image, lies in front of the camera, and some
pixel of the `window` x `window` neighbourhood of its (rounded) pixel that is NOT the object has
depth >= z_joint - tolerance, or no geometry (default tolerance 20 mm, window 3: thin fingers at
low resolution). Joints lie inside the hand (bone centres), so the visible skin in front of a joint
is up to a finger's or the wrist's half thickness nearer to the camera. Object pixels never show a
joint: a finger touching the object lies only millimetres behind the object's surface.

Otherwise the occluder is recorded: the object if the object mask covers the joint's pixel, else
the hand itself (another finger, the palm, the forearm). Codes: `generator.dataset.annotation`.
"""

from __future__ import annotations

import numpy as np

from generator.dataset.annotation import OBJECT_OCCLUDED, OUTSIDE, SELF_OCCLUDED, VISIBLE

DEFAULT_TOLERANCE = 0.020
"""Metres a joint may lie behind the surface in front of it and still count as visible."""


def occlusion(
    joints_cam: np.ndarray,
    pixels: np.ndarray,
    depth: np.ndarray,
    mask_object: np.ndarray | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    window: int = 3,
) -> np.ndarray:
    """Occlusion code (21,) int8 per joint (module docstring) for one frame and camera.

    joints_cam (21, 3) m; pixels (21, 2); depth (H, W) m with 0 = no geometry; mask_object (H, W).
    """
    H, W = depth.shape
    codes = np.full(len(joints_cam), OUTSIDE, dtype=np.int8)
    u = np.rint(pixels[:, 0]).astype(int)
    v = np.rint(pixels[:, 1]).astype(int)
    inside = (joints_cam[:, 2] > 0) & (u >= 0) & (u < W) & (v >= 0) & (v < H)
    r = window // 2
    # "no geometry" is infinitely far: nothing is in front of the joint there; object pixels
    # never show a joint (a finger touching the object lies behind its surface)
    far = np.where(depth > 0, depth, np.inf)
    if mask_object is not None:
        far = np.where(mask_object, -np.inf, far)
    for j in np.flatnonzero(inside):
        patch = far[max(v[j] - r, 0) : v[j] + r + 1, max(u[j] - r, 0) : u[j] + r + 1]
        if patch.max() >= joints_cam[j, 2] - tolerance:
            codes[j] = VISIBLE
        elif mask_object is not None and mask_object[v[j], u[j]]:
            codes[j] = OBJECT_OCCLUDED
        else:
            codes[j] = SELF_OCCLUDED
    return codes
