"""The SynthHands folder layout (Mueller et al. 2017), read and written.

Published layout (DESIGN.md 4), one frame of one camera per file group:

    {female,male}_{object,noobject}/seqNN/camNN/NN/%08d_color.png
                                               .../%08d_color_on_depth.png
                                               .../%08d_depth.png        uint16, mm, 0 invalid
                                               .../%08d_joint_pos.txt    63 comma-separated floats,
                                                                         mm, depth camera frame,
                                                                         21 joints x (x, y, z)

The joints are in the SynthHands order (W, T0-T3, I0-I3, M0-M3, R0-R3, L0-L3), which is ours.
The reader knows only this layout, not how our exporter chose the numbers, so reading an export
back tests the export against the published format.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

FRAME_RE = re.compile(
    r"^(?P<sex>female|male)_(?P<obj>object|noobject)/seq(?P<seq>\d+)/cam(?P<cam>\d+)/(?P<chunk>\d+)/"
    r"(?P<frame>\d{8})_joint_pos\.txt$"
)
ENTRIES = ("color", "color_on_depth", "depth")


class SynthHandsError(ValueError):
    """A SynthHands-layout file is missing or malformed; the message names the file."""


@dataclass(frozen=True)
class FrameRef:
    """Where one frame lives in the layout."""

    sex: str
    with_object: bool
    seq: int
    cam: int
    chunk: int
    frame: int
    stem: Path
    """Path prefix: add `_color.png`, `_depth.png`, ... ."""

    @property
    def group(self) -> str:
        return f"{self.sex}_{'object' if self.with_object else 'noobject'}"


def frame_stem(
    root: str | Path, sex: str, with_object: bool, seq: int, cam: int, chunk: int, frame: int
) -> Path:
    """`root/{sex}_{object|noobject}/seq{seq:02d}/cam{cam:02d}/{chunk:02d}/{frame:08d}` (no suffix)."""
    if sex not in ("female", "male"):
        raise SynthHandsError(f"sex must be 'female' or 'male', got {sex!r}")
    if min(seq, cam, chunk, frame) < 0 or frame > 99_999_999:
        raise SynthHandsError(f"seq/cam/chunk/frame out of range: {seq}, {cam}, {chunk}, {frame}")
    group = f"{sex}_{'object' if with_object else 'noobject'}"
    return Path(root) / group / f"seq{seq:02d}" / f"cam{cam:02d}" / f"{chunk:02d}" / f"{frame:08d}"


def format_joint_pos(joints_m: np.ndarray) -> str:
    """(21, 3) metres -> the joint_pos.txt line: 63 comma-separated millimetre values."""
    j = np.asarray(joints_m, dtype=np.float64)
    if j.shape != (21, 3) or not np.all(np.isfinite(j)):
        raise SynthHandsError(f"joint_pos needs finite (21, 3) joints, got {j.shape}")
    return ",".join(f"{v:.4f}" for v in (j * 1000.0).ravel()) + "\n"


def read_joint_pos(path: str | Path) -> np.ndarray:
    """A joint_pos.txt -> (21, 3) float64 metres (the file holds millimetres)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise SynthHandsError(f"{path}: cannot read: {err}") from err
    try:
        values = [float(x) for x in re.split(r"[,\s]+", text.strip()) if x]
    except ValueError as err:
        raise SynthHandsError(f"{path}: not comma-separated numbers: {err}") from err
    if len(values) != 63 or not np.all(np.isfinite(values)):
        raise SynthHandsError(f"{path}: expected 63 finite values (21 joints x 3, mm), found {len(values)}")
    return np.asarray(values).reshape(21, 3) / 1000.0


def write_frame(stem: Path, *, joints_m: np.ndarray, png: dict[str, bytes]) -> None:
    """Write one frame: `png` maps 'color'/'color_on_depth'/'depth' to PNG bytes (already encoded)."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    for name, data in png.items():
        if name not in ENTRIES:
            raise SynthHandsError(f"{stem}: unknown entry {name!r} (layout entries: {', '.join(ENTRIES)})")
        Path(f"{stem}_{name}.png").write_bytes(data)
    Path(f"{stem}_joint_pos.txt").write_text(format_joint_pos(joints_m))


def _imread(path: Path, rgb: bool) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise SynthHandsError(f"{path}: missing or not a readable PNG")
    if rgb:
        if img.ndim != 3:
            raise SynthHandsError(f"{path}: expected a colour image, got shape {img.shape}")
        img = cv2.cvtColor(img[..., :3], cv2.COLOR_BGR2RGB)
    return img


class SynthHandsReader:
    """Every frame below a SynthHands-layout root (or any folder inside one, for example a single
    `female_object/seq01`), sorted by (group, seq, cam, chunk, frame).

    reader[i] -> {"ref": FrameRef, "joints_3d": (21, 3) m, "depth": (H, W) uint16 mm,
                  "color_on_depth": (H, W, 3) uint8 RGB, "color": (h, w, 3) uint8 RGB or None}
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)
        if not self.root.is_dir():
            raise SynthHandsError(f"{self.root}: not a folder")
        refs = [self._ref(txt) for txt in self.root.rglob("*_joint_pos.txt")]
        if not refs:
            raise SynthHandsError(
                f"{self.root}: no {{female,male}}_{{object,noobject}}/seqNN/camNN/NN/*_joint_pos.txt "
                "below it (not SynthHands)"
            )
        self.refs = sorted(refs, key=lambda r: (r.group, r.seq, r.cam, r.chunk, r.frame))

    @staticmethod
    def _ref(txt: Path) -> FrameRef:
        """The layout position of a joint_pos.txt, from the last five parts of its absolute path."""
        parts = txt.resolve().parts[-5:]
        m = FRAME_RE.match("/".join(parts))
        if len(parts) < 5 or not m:
            raise SynthHandsError(f"{txt}: path does not follow the SynthHands layout")
        return FrameRef(
            m["sex"], m["obj"] == "object", int(m["seq"]), int(m["cam"]), int(m["chunk"]), int(m["frame"]),
            Path(str(txt)[: -len("_joint_pos.txt")]),
        )  # fmt: skip

    def __len__(self) -> int:
        return len(self.refs)

    def __getitem__(self, i: int) -> dict:
        ref = self.refs[i]
        color_path = Path(f"{ref.stem}_color.png")
        depth = _imread(Path(f"{ref.stem}_depth.png"), rgb=False)
        if depth.dtype != np.uint16 or depth.ndim != 2:
            raise SynthHandsError(
                f"{ref.stem}_depth.png: expected 16-bit single-channel mm, got {depth.dtype}"
            )
        return {
            "ref": ref,
            "joints_3d": read_joint_pos(f"{ref.stem}_joint_pos.txt"),
            "depth": depth,
            "color_on_depth": _imread(Path(f"{ref.stem}_color_on_depth.png"), rgb=True),
            "color": _imread(color_path, rgb=True) if color_path.exists() else None,
        }
