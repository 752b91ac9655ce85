"""Contact sheets of composites: colour beside colour-mapped depth, for looking at the data."""

from __future__ import annotations

import cv2
import numpy as np


def depth_colormap(depth_mm: np.ndarray, near_mm: int = 200, far_mm: int = 1500) -> np.ndarray:
    """(H, W) uint16 mm -> (H, W, 3) uint8 RGB (turbo, near = blue); invalid (0) is black."""
    t = (depth_mm.astype(np.float32) - near_mm) * (255.0 / max(far_mm - near_mm, 1))
    img = cv2.applyColorMap(np.clip(t, 0, 255).astype(np.uint8), cv2.COLORMAP_TURBO)[..., ::-1].copy()
    img[depth_mm == 0] = 0
    return img


def mask_colormap(mask: np.ndarray) -> np.ndarray:
    """(H, W) labels 0..3 -> RGB: background black, hand orange, forearm yellow, object cyan."""
    lut = np.array([(0, 0, 0), (240, 130, 40), (230, 220, 60), (60, 200, 230)], np.uint8)
    return lut[np.clip(mask, 0, 3)]


def sample_tile(sample: dict, label: str | None = None, near_mm: int = 200, far_mm: int = 1500) -> np.ndarray:
    """One composite as [color_on_depth | depth] side by side, (H, 2W, 3) uint8 RGB."""
    tile = np.concatenate(
        [sample["color_on_depth"], depth_colormap(sample["depth"], near_mm, far_mm)], axis=1
    )
    if label:
        cv2.putText(tile, label, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return tile


def contact_sheet(tiles: list[np.ndarray], cols: int = 2, gap: int = 4) -> np.ndarray:
    """Tiles of one size in a grid with `gap` px of grey between them, (rows*h, cols*w, 3) uint8."""
    if not tiles:
        raise ValueError("contact_sheet: no tiles")
    h, w = tiles[0].shape[:2]
    rows = -(-len(tiles) // cols)
    sheet = np.full((rows * h + (rows - 1) * gap, cols * w + (cols - 1) * gap, 3), 60, np.uint8)
    for i, t in enumerate(tiles):
        r, c = divmod(i, cols)
        sheet[r * (h + gap) : r * (h + gap) + h, c * (w + gap) : c * (w + gap) + w] = t
    return sheet


def sensor_strip(layers: dict, seed: int = 0, near_mm: int = 200, far_mm: int = 1200) -> np.ndarray:
    """[ideal render depth | SR300 depth | colormap] of one set of layers (no background bank):
    the figure of docs/sensor.md. (H, 3W, 3) uint8 RGB."""
    from generator.compositing.bank import AugmentationBank
    from generator.compositing.compositor import composite

    ideal = np.rint(np.clip(layers["depth"], 0, 65.535) * 1000).astype(np.uint16)
    s = composite(layers, seed=seed, bank=AugmentationBank())
    return np.concatenate(
        [
            depth_colormap(ideal, near_mm, far_mm),
            depth_colormap(s["depth"], near_mm, far_mm),
            s["color_on_depth"],
        ],
        axis=1,
    )
