"""Network inputs and the hand crop, as the paper's published demo computes them.

Frame input (HALNet): depth in metres with values beyond 1 m or invalid (0) set to 1.0, colour in
[0, 1], channels depth first; source frames (640x480) are resized to the network frame (320x240)
in the toolkit's one pixel convention (`generator.dataset.calibration`: pixel centres at integers,
c' = (c + 0.5) s - 0.5): colour by area averaging, depth by the mean of the valid samples of each
block (an integer factor; invalid samples never count; a block with none stays invalid), so both
stay registered to the scaled intrinsics and to the labels projected with them.

The crop (JORNet input), at the network frame resolution:
  1. root pixel (u, v) = argmax of the root heatmap upsampled bicubically to the frame size
     (`root_from_heatmap`), or the projected ground-truth root during JORNet training;
  2. root depth z = mean of the valid depth in the 5x5 window around (u, v) (`root_depth`);
  3. half size r = round(1.15 * 23500 / z_mm) px at 320x240 (scaled with the frame width for other
     sizes), the crop is the (2r+1)^2 square centred on (u, v) (`crop_half_size`);
  4. pixels outside the frame are padded with depth 1.0 and colour 0;
  5. resized to 128x128, nearest for depth, bilinear for colour;
  6. depth minus z on valid pixels (< 1.0); invalid and padded pixels stay 1.0.

Pixel convention: integer coordinates are pixel centres. Projection and intrinsics are
`generator.dataset.calibration`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch
import torch.nn.functional as F

FAR = 1.0
"""Depth value (m) for beyond 1 m, invalid and padding, as the demo."""
CROP_CONSTANT = 23500.0
CROP_MARGIN = 1.15
REFERENCE_WIDTH = 320


def preprocess_depth(depth_mm: np.ndarray) -> np.ndarray:
    """(H, W) uint16/float millimetres (0 = invalid) -> (H, W) float32 metres, far/invalid = 1.0."""
    d = np.asarray(depth_mm, dtype=np.float32) / 1000.0
    d[(d <= 0) | (d > FAR) | ~np.isfinite(d)] = FAR
    return d


def preprocess_color(color: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W, 3) float32 in [0, 1]."""
    return np.asarray(color, dtype=np.float32) / 255.0


def resize_frame(depth_mm: np.ndarray, color: np.ndarray | None, width: int, height: int):
    """Source frame -> network frame (module docstring): (depth (h, w) uint16 mm, colour or None)."""
    if depth_mm.shape[:2] != (height, width):
        depth_mm = resize_depth(depth_mm, width, height)
    if color is not None and color.shape[:2] != (height, width):
        color = cv2.resize(color, (width, height), interpolation=cv2.INTER_AREA)
    return depth_mm, color


def resize_depth(depth_mm: np.ndarray, width: int, height: int) -> np.ndarray:
    """(H, W) depth (0 invalid) -> (height, width), same dtype.

    Integer factors (640x480 -> 320x240): each output pixel is the mean of the valid samples of
    its block, the block's centre being the output pixel's centre (exact in the pixel-centre
    convention; a nearest-neighbour pick would sit a quarter output pixel off). Other sizes: the
    sample whose centre is nearest (`cv2.INTER_NEAREST_EXACT`), which never mixes depths.
    """
    h, w = depth_mm.shape
    ky, kx = h // height, w // width
    if ky < 1 or kx < 1 or ky * height != h or kx * width != w:
        return cv2.resize(depth_mm, (width, height), interpolation=cv2.INTER_NEAREST_EXACT)
    if (ky * kx) & (ky * kx - 1) == 0 and ky * kx <= 16:
        # block means by area averaging: with weights 1 / (kx ky) a power of two, sums of at most 16
        # uint16 values are exact in float32, and a mean k / n (n <= 16) lies at least 1/30 from a
        # rounding tie, so these are the numbers of the block mean below, 5x faster (a tracker pays
        # this every frame)
        d = depth_mm.astype(np.float32)
        total = cv2.resize(d, (width, height), interpolation=cv2.INTER_AREA)
        count = cv2.resize((d > 0).astype(np.float32), (width, height), interpolation=cv2.INTER_AREA)
        mean = np.divide(total, count, out=np.zeros_like(total), where=count > 0)
        return np.rint(mean).astype(depth_mm.dtype)
    blocks = depth_mm.reshape(height, ky, width, kx).astype(np.float64)
    count = (blocks > 0).sum(axis=(1, 3))
    mean = blocks.sum(axis=(1, 3)) / np.maximum(count, 1)
    return np.where(count > 0, np.rint(mean), 0).astype(depth_mm.dtype)


def heatmap_peaks(heatmaps: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """(B, J, h, w) heatmaps -> (B, J, 2) integer (u, v) of each maximum after bicubic upsampling to
    height x width (the demo's way of reading a heatmap at the input resolution)."""
    up = F.interpolate(heatmaps.float(), size=(height, width), mode="bicubic", align_corners=False)
    idx = up.flatten(2).argmax(2)
    return torch.stack([idx % width, idx // width], -1)


def root_from_heatmap(heatmaps: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """(B, h, w) root heatmaps -> (B, 2) integer (u, v) at the frame size: bicubic upsampling, argmax."""
    return heatmap_peaks(heatmaps[:, None], height, width)[:, 0]


def root_depth(depth_m: np.ndarray, u: int, v: int, window: int = 5) -> float:
    """Mean valid depth (m) in the window x window square around (u, v); NaN when none is valid."""
    h, w = depth_m.shape
    k = window // 2
    patch = depth_m[max(0, v - k) : min(h, v + k + 1), max(0, u - k) : min(w, u + k + 1)]
    valid = patch[(patch > 0) & (patch < FAR)]
    return float(valid.mean()) if valid.size else float("nan")


def crop_half_size(z_m: float, frame_width: int = REFERENCE_WIDTH) -> int:
    """Half side r (px) of the crop at root depth z: round(1.15 * 23500 / z_mm) at 320 px wide."""
    if not np.isfinite(z_m) or z_m <= 0:
        raise ValueError(f"crop: root depth must be a positive number of metres, got {z_m}")
    return int(round(CROP_MARGIN * CROP_CONSTANT / (z_m * 1000.0) * frame_width / REFERENCE_WIDTH))


@dataclass
class Crop:
    """A square crop of the frame: source pixels x0..x0+side-1, y0..y0+side-1, resized to `size`."""

    x0: int
    y0: int
    side: int
    size: int
    z: float
    """Root depth (m) subtracted from the crop's depth."""

    def to_crop(self, uv: np.ndarray) -> np.ndarray:
        """Frame pixels (..., 2) -> crop pixels (..., 2)."""
        uv = np.asarray(uv, dtype=np.float64)
        s = self.size / self.side
        return (uv - np.array([self.x0, self.y0]) + 0.5) * s - 0.5

    def to_frame(self, uv: np.ndarray) -> np.ndarray:
        """Crop pixels (..., 2) -> frame pixels (..., 2)."""
        uv = np.asarray(uv, dtype=np.float64)
        s = self.side / self.size
        return (uv + 0.5) * s - 0.5 + np.array([self.x0, self.y0])


def make_crop(u: int, v: int, z_m: float, frame_width: int = REFERENCE_WIDTH, size: int = 128) -> Crop:
    r = crop_half_size(z_m, frame_width)
    return Crop(x0=int(u) - r, y0=int(v) - r, side=2 * r + 1, size=size, z=float(z_m))


def _window(img: np.ndarray, crop: Crop, fill: float) -> np.ndarray:
    """The crop's side x side window of img, padded with `fill` outside the frame."""
    h, w = img.shape[:2]
    out = np.full((crop.side, crop.side) + img.shape[2:], fill, dtype=img.dtype)
    xa, ya = max(crop.x0, 0), max(crop.y0, 0)
    xb, yb = min(crop.x0 + crop.side, w), min(crop.y0 + crop.side, h)
    if xa < xb and ya < yb:
        out[ya - crop.y0 : yb - crop.y0, xa - crop.x0 : xb - crop.x0] = img[ya:yb, xa:xb]
    return out


def crop_inputs(depth_m: np.ndarray, color: np.ndarray | None, crop: Crop):
    """Frame depth (H, W) m (far = 1.0) and colour (H, W, 3) [0, 1] -> the crop's (size, size) depth
    minus the root z (far/padding stay 1.0) and (size, size, 3) colour (or None)."""
    d = _window(depth_m.astype(np.float32), crop, FAR)
    d = cv2.resize(d, (crop.size, crop.size), interpolation=cv2.INTER_NEAREST_EXACT)
    valid = d < FAR
    d[valid] -= np.float32(crop.z)
    c = None
    if color is not None:
        c = _window(color.astype(np.float32), crop, 0.0)
        c = cv2.resize(c, (crop.size, crop.size), interpolation=cv2.INTER_LINEAR)
    return d, c


def stack_channels(depth: np.ndarray, color: np.ndarray | None) -> np.ndarray:
    """(H, W) depth and (H, W, 3) colour -> (C, H, W) float32, depth first (C = 4, or 1 without colour)."""
    chans = [depth[None]]
    if color is not None:
        chans.append(np.transpose(color, (2, 0, 1)))
    return np.ascontiguousarray(np.concatenate(chans, 0), dtype=np.float32)
