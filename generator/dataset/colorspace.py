"""sRGB <-> linear light: the one colour-space module of the toolkit.

Render layers, HDRIs and the compositor's shading work in linear light; PNGs (textures, skins,
backgrounds, the samples' colour images) hold 8-bit sRGB. Blender's "Standard" view transform is
the sRGB curve below (IEC 61966-2-1), clipped to [0, 1].

Two encoders: `encode_srgb8` is exact (float64 power per value: previews, asset building, where
speed does not matter); `linear_to_srgb` goes through a 4096-entry table of the linear range (a
per-pixel power would cost more than the rest of the compositor's colour pipeline). They differ
by at most one 8-bit level near black.
"""

from __future__ import annotations

import cv2
import numpy as np


def decode_srgb(c):
    """sRGB values in [0, 1] (float or array) -> linear, float64."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def encode_srgb(x):
    """Linear values in [0, 1] (float or array) -> sRGB values in [0, 1], float64 (no clipping)."""
    x = np.asarray(x, dtype=np.float64)
    return np.where(x <= 0.0031308, x * 12.92, 1.055 * x ** (1 / 2.4) - 0.055)


def encode_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear RGB -> 8-bit sRGB, exact: NaN -> 0, clipped to [0, 1], rounded to nearest (even)."""
    x = np.clip(np.nan_to_num(np.asarray(linear, dtype=np.float64), nan=0.0), 0.0, 1.0)
    return np.clip(np.rint(encode_srgb(x) * 255.0), 0, 255).astype(np.uint8)


_SRGB_DECODE = decode_srgb(np.arange(256) / 255.0).astype(np.float32)
_SRGB_DECODE.flags.writeable = False
_ENC_N = 4096
_SRGB_ENCODE = np.rint(255 * encode_srgb(np.arange(_ENC_N) / (_ENC_N - 1))).astype(np.uint8)
_SRGB_ENCODE.flags.writeable = False
# the encode table indexed by any uint16: cv2.multiply's saturating, rounding conversion to uint16
# is then the whole clip-scale-round, in one pass
_SRGB_ENCODE16 = np.full(65536, 255, np.uint8)
_SRGB_ENCODE16[:_ENC_N] = _SRGB_ENCODE


def srgb_to_linear(img: np.ndarray) -> np.ndarray:
    """uint8 sRGB -> float32 linear in [0, 1], same shape (a table lookup)."""
    a = np.asarray(img)
    if a.dtype == np.uint8 and a.size and (a.ndim == 2 or (a.ndim == 3 and a.shape[2] <= 4)):
        return cv2.LUT(a, _SRGB_DECODE)  # the same lookup as np.take, several times faster
    return np.take(_SRGB_DECODE, img)


def linear_to_srgb(img: np.ndarray) -> np.ndarray:
    """float32 linear (values clipped to [0, 1]) -> uint8 sRGB, same shape (the 4096-entry table)."""
    a = np.ascontiguousarray(img)
    if a.size == 0:
        return np.zeros(a.shape, np.uint8)
    flat = a.reshape(a.shape[0], -1) if a.ndim > 1 else a.reshape(1, -1)
    idx = cv2.multiply(flat, float(_ENC_N - 1), dtype=cv2.CV_16U)  # rounds, saturates at 0
    return np.take(_SRGB_ENCODE16, idx).reshape(img.shape)


def gain_table(gains) -> np.ndarray:
    """(256, 1, 3) uint8 table: sRGB in -> sRGB out after per-channel gains on linear light.

    Gains act on linear light; on an 8-bit sRGB image that is one table per channel (one cv2.LUT)."""
    lin = _SRGB_DECODE.astype(np.float64)[:, None] * np.asarray(gains, np.float64)[None, :]
    idx = np.clip(np.rint(lin * (_ENC_N - 1)), 0, _ENC_N - 1).astype(np.int64)
    return _SRGB_ENCODE[idx][:, None, :]


_REC709 = np.array([[0.2126, 0.7152, 0.0722]], np.float32)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """(h, w, 3) linear RGB -> (h, w) float32 luminance (Rec. 709 weights)."""
    y = cv2.transform(rgb, _REC709)
    return y[..., 0] if y.ndim == 3 else y
