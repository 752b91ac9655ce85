"""`synthhands preview DIR OUT.png [--n 16]`: a contact sheet of a data set.

Per sample one row of three panels, all in the depth camera's image: the registered colour with
the skeleton drawn on it (visible joints filled, hidden joints hollow), the depth colour-mapped
over the SR300 range (invalid depth black), and the mask over the colour (hand red, forearm
blue, object green). `--panels color` shows the colour camera's own image instead, as it is
(`--width 640` keeps a 640x480 set at full size). Samples are spread evenly over the data set,
so the sheet shows every part. OUT may be .png or .jpg.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

import handmodel
from generator.dataset import codec
from generator.dataset import shards as sh

FINGER_COLORS = [(255, 80, 80), (255, 200, 0), (80, 220, 80), (0, 200, 255), (200, 100, 255)]
"""RGB per finger, thumb..little (the wrist's bones take the finger's colour)."""
MASK_COLORS = {1: (255, 40, 40), 2: (40, 90, 255), 3: (40, 230, 60)}
PANEL_WIDTH = 240


def finger_of(joint: int) -> int:
    return max(0, (joint - 1) // 4)


def draw_skeleton(img: np.ndarray, joints_2d: np.ndarray, visible, scale: float) -> np.ndarray:
    """Bones and joints on an RGB image (in place); joints_2d (21, 2) px in the unscaled image."""
    pts = [tuple(int(round(c)) for c in (p + 0.5) * scale - 0.5) for p in np.asarray(joints_2d)]
    for j, p in enumerate(handmodel.PARENTS):
        if p >= 0:
            cv2.line(img, pts[p], pts[j], FINGER_COLORS[finger_of(j)], 2, cv2.LINE_AA)
    for j, pt in enumerate(pts):
        color = FINGER_COLORS[finger_of(j)] if j else (255, 255, 255)
        cv2.circle(img, pt, 3, color, -1 if visible[j] else 1, cv2.LINE_AA)
    return img


def depth_panel(depth_mm: np.ndarray, lo: int = 200, hi: int = 1500) -> np.ndarray:
    """uint16 mm -> RGB turbo colour map over [lo, hi] mm, 0 (invalid) black."""
    d = np.clip((depth_mm.astype(np.float32) - lo) / (hi - lo), 0, 1)
    rgb = cv2.cvtColor(cv2.applyColorMap((d * 255).astype(np.uint8), cv2.COLORMAP_TURBO), cv2.COLOR_BGR2RGB)
    rgb[depth_mm == 0] = 0
    return rgb


def mask_panel(color: np.ndarray, mask: np.ndarray, alpha: float = 0.55) -> np.ndarray:
    out = color.astype(np.float32)
    for label, rgb in MASK_COLORS.items():
        sel = mask == label
        out[sel] = (1 - alpha) * out[sel] + alpha * np.array(rgb, np.float32)
    return out.astype(np.uint8)


def sample_row(images: dict, ann: dict, width: int = PANEL_WIDTH) -> np.ndarray:
    """(h, 3 * width, 3) uint8 RGB: skeleton on colour | depth | mask overlay, with the key."""
    cod = images["color_on_depth"]
    h0, w0 = cod.shape[:2]
    s = width / w0
    size = (width, int(round(h0 * s)))
    color = cv2.resize(cod, size, interpolation=cv2.INTER_AREA)
    draw_skeleton(color, np.asarray(ann["joints_2d"]), ann.get("visible", [True] * 21), s)
    depth = cv2.resize(depth_panel(images["depth"]), size, interpolation=cv2.INTER_NEAREST)
    mask = cv2.resize(images["mask"], size, interpolation=cv2.INTER_NEAREST)
    over = mask_panel(cv2.resize(cod, size, interpolation=cv2.INTER_AREA), mask)
    row = np.concatenate([color, depth, over], axis=1)
    cv2.putText(row, ann["key"], (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return row


def color_panel(images: dict, ann: dict, width: int) -> np.ndarray:
    """The colour camera's own image at `width`, with the key."""
    color = images["color"]
    size = (width, int(round(color.shape[0] * width / color.shape[1])))
    panel = (
        color.copy() if size == color.shape[1::-1] else cv2.resize(color, size, interpolation=cv2.INTER_AREA)
    )
    cv2.putText(panel, ann["key"], (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return panel


PANELS = {"all": sample_row, "color": color_panel}


def pick(total: int, n: int) -> list[int]:
    """n indices spread evenly over range(total) (all of them when total <= n)."""
    if total <= n:
        return list(range(total))
    return sorted({int(round(i * (total - 1) / (n - 1))) for i in range(n)}) if n > 1 else [0]


def contact_sheet(
    root: str | Path, n: int = 16, columns: int = 2, width: int = PANEL_WIDTH, panels: str = "all"
) -> np.ndarray:
    """The sheet as an RGB array (rows of `columns` samples)."""
    total = sh.read_manifest(root)["samples"]
    chosen = set(pick(total, n))
    rows = []
    for i, raw in enumerate(sh.iter_samples(root, decode=False)):
        if i in chosen:
            images, ann = codec.decode_sample(raw)
            rows.append(PANELS[panels](images, ann, width))
    if not rows:
        raise sh.ShardError(f"{root}: no samples to preview")
    h = max(r.shape[0] for r in rows)
    rows = [np.pad(r, ((0, h - r.shape[0]), (0, 0), (0, 0))) for r in rows]
    while len(rows) % columns:
        rows.append(np.zeros_like(rows[0]))
    pad = 4
    lines = []
    for i in range(0, len(rows), columns):
        cells = [
            np.pad(r, ((pad, pad), (pad, pad), (0, 0)), constant_values=32) for r in rows[i : i + columns]
        ]
        lines.append(np.concatenate(cells, axis=1))
    return np.concatenate(lines, axis=0)


def write_png_atomic(path: str | Path, rgb: np.ndarray) -> None:
    """Write an RGB image as PNG or JPEG (by the suffix) under a temporary name, then rename."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    try:
        if not cv2.imwrite(str(tmp), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 88]):
            raise OSError(f"{path}: cannot write the image")
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="synthhands preview", description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="data set folder")
    ap.add_argument("out", help="output PNG")
    ap.add_argument("--n", type=int, default=16, help="number of samples on the sheet (default 16)")
    ap.add_argument("--columns", type=int, default=2, help="samples per row of the sheet (default 2)")
    ap.add_argument("--width", type=int, default=PANEL_WIDTH, help="panel width in pixels")
    ap.add_argument("--panels", choices=tuple(PANELS), default="all",
                    help="all: colour+skeleton, depth, mask; color: the colour camera's image")  # fmt: skip
    args = ap.parse_args(argv)
    if args.n < 1 or args.columns < 1 or args.width < 32:
        print("synthhands preview: --n and --columns must be >= 1, --width >= 32", file=sys.stderr)
        return 2
    if not args.out.lower().endswith((".png", ".jpg", ".jpeg")):
        print(f"synthhands preview: {args.out}: the output must be a .png or .jpg file", file=sys.stderr)
        return 2
    if not Path(args.out).resolve().parent.is_dir():
        print(f"synthhands preview: {args.out}: its folder does not exist", file=sys.stderr)
        return 2
    try:
        sheet = contact_sheet(args.dir, args.n, args.columns, args.width, args.panels)
    except (sh.ShardError, codec.SampleError, KeyError) as err:
        print(f"synthhands preview: {err}", file=sys.stderr)
        return 1
    write_png_atomic(args.out, sheet)
    print(f"wrote {args.out} ({sheet.shape[1]}x{sheet.shape[0]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
