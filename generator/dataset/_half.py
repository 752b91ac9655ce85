"""Half floats <-> float32 through OpenCV's conversion (the CPU's F16C instructions where it has
them). Numpy 1.x converts half floats one element at a time: a 400x290 four-channel half-float
layer, what a 640x480 render's window holds, takes 2.0 ms with numpy and 0.14 ms with OpenCV.
Render layers are stored as half floats (the render job's EXRs, `RenderSpec.exr_half`, and the
raw-layer shards) and the layer contract is float32, so every read of a render converts a few
million of them. The values and bits are numpy's, but for signalling NaNs, which come back quiet
(layers hold no NaN: `validate_layers` refuses them).
"""

from __future__ import annotations

import cv2
import numpy as np


def _rows(a: np.ndarray) -> np.ndarray:
    """A C-contiguous array as the 2-D single-channel image cv2 takes (rows, everything else)."""
    return a.reshape(a.shape[0] if a.ndim > 1 else 1, -1)


def to_float32(a: np.ndarray) -> np.ndarray:
    """float16 array (any shape, any strides) -> a new C-contiguous float32 array of its values."""
    shape, a = np.shape(a), np.ascontiguousarray(a, dtype=np.float16)
    if a.size == 0:
        return a.astype(np.float32).reshape(shape)
    return cv2.convertFp16(_rows(a)).reshape(shape)


def to_float16(a: np.ndarray) -> np.ndarray:
    """float32 array -> a new C-contiguous float16 array, rounded as numpy rounds (to nearest,
    ties to even; beyond the half range to inf)."""
    shape, a = np.shape(a), np.ascontiguousarray(a, dtype=np.float32)
    if a.size == 0:
        return a.astype(np.float16).reshape(shape)
    return cv2.convertFp16(_rows(a)).view(np.float16).reshape(shape)
