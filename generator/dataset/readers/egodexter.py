"""Reader of the EgoDexter evaluation set (Mueller et al. 2017), as published.

Layout (DESIGN.md 4), below `data/`:

    {Desk,Fruits,Kitchen,Rotunda}/color/image_%05d_color.png
                                 /depth/image_%05d_depth.png                uint16 mm
                                 /color_on_depth/image_%05d_color_on_depth.png
                                 /annotation.txt         per frame line i: "u,v;" x 5 fingertips
                                                         (thumb..little, depth image px); blank or
                                                         -1 when a tip is not annotated
                                 /annotation.txt_3D.txt  per frame line i: "x, y, z;" x 5 in mm;
                                                         0, 0, 0 when not annotated

The 3D tips are returned in metres as published; missing tips are NaN. Public loaders differ on
the camera frame of the 3D file (one projects it with the colour intrinsics), so the reader makes
no claim about it and leaves the choice to the evaluation code.
"""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

SEQUENCES = ("Desk", "Fruits", "Kitchen", "Rotunda")
IMAGE_RE = re.compile(r"^image_(\d+)_(color|depth|color_on_depth)\.png$")


class EgoDexterError(ValueError):
    """An EgoDexter file is missing or malformed; the message names the file and line."""


def _parse_line(line: str, dims: int, path: Path, lineno: int) -> np.ndarray:
    """One annotation line -> (5, dims) with NaN for a missing tip."""
    out = np.full((5, dims), np.nan)
    parts = line.strip().split(";")
    if parts and parts[-1].strip() == "":
        parts = parts[:-1]
    if len(parts) > 5:
        raise EgoDexterError(f"{path}:{lineno}: {len(parts)} entries, expected at most 5 fingertips")
    for i, part in enumerate(parts):
        fields = [f.strip() for f in part.split(",")]
        if all(f == "" for f in fields):
            continue
        try:
            v = np.array([float(f) for f in fields])
        except ValueError as err:
            raise EgoDexterError(f"{path}:{lineno}: tip {i + 1}: not numbers: {part!r}") from err
        if v.shape != (dims,):
            raise EgoDexterError(f"{path}:{lineno}: tip {i + 1} has {v.size} values, expected {dims}")
        missing = np.all(v == 0) if dims == 3 else np.any(v < 0)
        if not missing:
            out[i] = v
    return out


def read_annotations(path: str | Path, dims: int) -> np.ndarray:
    """annotation.txt (dims=2, px) or annotation.txt_3D.txt (dims=3, mm) -> (T, 5, dims)."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as err:
        raise EgoDexterError(f"{path}: cannot read: {err}") from err
    if not lines:
        return np.zeros((0, 5, dims))
    return np.stack([_parse_line(line, dims, path, i + 1) for i, line in enumerate(lines)])


class EgoDexterSequence:
    """One sequence folder. seq[i] -> dict with depth, color_on_depth, color (None if absent),
    tips_2d (5, 2) px, tips_3d (5, 3) m (NaN where not annotated), annotated (5,) bool."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.name = self.folder.name
        depth_dir = self.folder / "depth"
        if not depth_dir.is_dir():
            raise EgoDexterError(f"{depth_dir}: missing (an EgoDexter sequence has color/, depth/, ...)")
        self.frames = sorted(int(m[1]) for p in depth_dir.iterdir() if (m := IMAGE_RE.match(p.name)))
        if not self.frames:
            raise EgoDexterError(f"{depth_dir}: no image_NNNNN_depth.png files")
        self.tips_2d = read_annotations(self.folder / "annotation.txt", 2)
        path_3d = self.folder / "annotation.txt_3D.txt"
        self.tips_3d = read_annotations(path_3d, 3) / 1000.0 if path_3d.exists() else None
        if len(self.tips_2d) < len(self.frames):
            raise EgoDexterError(
                f"{self.folder / 'annotation.txt'}: {len(self.tips_2d)} lines for {len(self.frames)} frames"
            )

    def __len__(self) -> int:
        return len(self.frames)

    def _image(self, kind: str, index: int, required: bool = True):
        path = self.folder / kind / f"image_{index:05d}_{kind}.png"
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if img is None:
            if required:
                raise EgoDexterError(f"{path}: missing or not a readable PNG")
            return None
        return cv2.cvtColor(img[..., :3], cv2.COLOR_BGR2RGB) if img.ndim == 3 else img

    def __getitem__(self, i: int) -> dict:
        index = self.frames[i]
        depth = self._image("depth", index)
        if depth.dtype != np.uint16:
            raise EgoDexterError(f"{self.folder}/depth/image_{index:05d}_depth.png: expected uint16 mm")
        tips_3d = self.tips_3d[index] if self.tips_3d is not None else np.full((5, 3), np.nan)
        return {
            "sequence": self.name,
            "index": index,
            "depth": depth,
            "color_on_depth": self._image("color_on_depth", index),
            "color": self._image("color", index, required=False),
            "tips_2d": self.tips_2d[index],
            "tips_3d": tips_3d,
            "annotated": ~np.isnan(self.tips_2d[index][:, 0]),
        }


def open_egodexter(root: str | Path) -> dict[str, EgoDexterSequence]:
    """The sequences present below `root` (the release folder, or its `data/`)."""
    root = Path(root)
    data = root / "data" if (root / "data").is_dir() else root
    found = {s: EgoDexterSequence(data / s) for s in SEQUENCES if (data / s).is_dir()}
    if not found:
        raise EgoDexterError(f"{data}: none of the sequences {', '.join(SEQUENCES)} found")
    return found
