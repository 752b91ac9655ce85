"""What a person looks at to judge a track: per frame the skeleton on the colour image beside a
3D view, written as an MP4 video and a contact sheet.

Frame panel (the input frame's size): tracked skeleton on `color_on_depth` (or the depth colour
map without colour), ground truth (where known) as thin white bones, the root as a cross (cyan:
confident, orange: stabilised), "LOST" and the reason on lost frames. 3D panel: the tracked
joints (finger colours) and the ground truth (grey), orthographic, seen from the camera's side
(rotated 60 degrees about the vertical through the root), 25 cm across.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

import handmodel as hm
from generator.pipeline.preview import FINGER_COLORS, depth_panel, draw_skeleton, finger_of, write_png_atomic
from tracker.pipeline import TrackResult

VIEW_SPAN_M = 0.25
VIEW_YAW_DEG = 60.0
DISPLAY_HEIGHT = 360
"""Small frames (the demo's 160x120) are enlarged by an integer factor to about this height."""


def _bones(img, pts, colors, width: int) -> None:
    for j, p in enumerate(hm.PARENTS):
        if p >= 0 and np.all(np.isfinite(pts[[p, j]])):
            a, b = (tuple(int(round(c)) for c in pts[k]) for k in (p, j))
            cv2.line(img, a, b, colors(j), width, cv2.LINE_AA)


def display_scale(height: int) -> int:
    return max(1, int(round(DISPLAY_HEIGHT / max(height, 1))))


def frame_panel(frame, result: TrackResult, gt_2d: np.ndarray | None = None) -> np.ndarray:
    """(k H, k W, 3) uint8: the input frame, enlarged k = `display_scale` times, with the track."""
    img = frame.color if frame.color is not None else depth_panel(np.asarray(frame.depth_mm, np.uint16))
    k = display_scale(img.shape[0])
    img = cv2.resize(img, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST) if k > 1 else img.copy()

    def up(uv):
        return (np.asarray(uv, float) + 0.5) * k - 0.5

    if gt_2d is not None and np.isfinite(gt_2d).any():
        _bones(img, up(gt_2d), lambda j: (255, 255, 255), 1)
    if not result.lost and np.isfinite(result.joints_2d).all():
        draw_skeleton(img, result.joints_2d, np.ones(21, bool), float(k))
    if np.isfinite(result.root_uv).all():
        u, v = (int(round(c)) for c in up(result.root_uv))
        color = (0, 230, 255) if result.root_confident else (255, 150, 0)
        cv2.drawMarker(img, (u, v), color, cv2.MARKER_CROSS, 14, 2)
    if result.lost:
        cv2.putText(img, "LOST", (6, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 60, 60), 2, cv2.LINE_AA)
    return img


def view_panel(result: TrackResult, gt_3d: np.ndarray | None, size: int) -> np.ndarray:
    """(size, size, 3) uint8: tracked (colours) and ground-truth (grey) joints, orthographic."""
    img = np.full((size, size, 3), 24, np.uint8)
    ref = gt_3d if gt_3d is not None and np.isfinite(gt_3d).all() else result.joints_3d
    if ref is None or not np.isfinite(ref).all():
        return img
    centre = ref[hm.ROOT]
    a = np.deg2rad(VIEW_YAW_DEG)
    R = np.array([[np.cos(a), 0, -np.sin(a)], [0, 1, 0], [np.sin(a), 0, np.cos(a)]])
    px = size / VIEW_SPAN_M

    def to_px(j):
        q = (np.asarray(j, float) - centre) @ R.T
        return np.stack([q[:, 0] * px + size / 2, q[:, 1] * px + size / 2], 1)

    cv2.line(img, (size // 2, size - 12), (size // 2 + int(0.05 * px), size - 12), (200, 200, 200), 2)
    cv2.putText(img, "5 cm", (size // 2, size - 18), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (200, 200, 200), 1)
    if gt_3d is not None and np.isfinite(gt_3d).all():
        _bones(img, to_px(gt_3d), lambda j: (150, 150, 150), 1)
    if not result.lost and np.isfinite(result.joints_3d).all():
        _bones(img, to_px(result.joints_3d), lambda j: FINGER_COLORS[finger_of(j)], 2)
    return img


def compose(frame, result: TrackResult, gt_2d=None, gt_3d=None) -> np.ndarray:
    """Frame panel and 3D panel side by side, (H, W + H, 3) uint8 RGB."""
    left = frame_panel(frame, result, gt_2d)
    return np.concatenate([left, view_panel(result, gt_3d, left.shape[0])], axis=1)


class VideoOut:
    """MP4 (mp4v) at `fps`, written to a temporary name and renamed on close."""

    def __init__(self, path: str | Path, fps: float = 30.0):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.stem}.partial{self.path.suffix}")
        self.fps, self.writer, self.frames = fps, None, 0

    def write(self, rgb: np.ndarray) -> None:
        if self.writer is None:
            h, w = rgb.shape[:2]
            self.size = (w, h)
            self.writer = cv2.VideoWriter(str(self.tmp), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
            if not self.writer.isOpened():
                raise OSError(f"{self.path}: OpenCV cannot write MP4 video here")
        if rgb.shape[1::-1] != self.size:  # an unreadable first frame was drawn at another size
            rgb = cv2.resize(rgb, self.size, interpolation=cv2.INTER_AREA)
        self.writer.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()
            self.tmp.replace(self.path)


def write_sheet(path: str | Path, tiles: list[np.ndarray], columns: int = 4) -> None:
    """Tiles (same size) in rows of `columns`, as PNG/JPEG."""
    if not tiles:
        return
    h, w = tiles[-1].shape[:2]
    tiles = [
        t if t.shape[:2] == (h, w) else cv2.resize(t, (w, h), interpolation=cv2.INTER_AREA) for t in tiles
    ]
    blank = np.zeros((h, w, 3), np.uint8)
    rows = []
    for i in range(0, len(tiles), columns):
        row = tiles[i : i + columns] + [blank] * (columns - len(tiles[i : i + columns]))
        rows.append(np.concatenate([np.pad(t, ((2, 2), (2, 2), (0, 0))) for t in row], axis=1))
    write_png_atomic(path, np.concatenate(rows, axis=0))
