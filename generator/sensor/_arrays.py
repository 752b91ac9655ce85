"""Small array helpers for the per-sample hot paths (sensor model, colour camera, compositor)."""

from __future__ import annotations

import numpy as np

from generator.dataset import _switch


def nonzero2d(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`np.nonzero` of a 2-D mask, (rows, cols) intp: the flat indices split by divmod, 6x faster
    than numpy's 2-D nonzero (which builds the multi-index element by element)."""
    flat = np.flatnonzero(mask)
    return np.divmod(flat, mask.shape[1])


def mask_box(mask: np.ndarray, margin: int = 0) -> tuple[slice, slice] | None:
    """Bounding box of a 2-D bool mask (any strides) grown by `margin` px and clipped to it, or
    None when the mask is empty. A composite takes a dozen boxes, most of them of small masks,
    so what counts is the cost per call: with the kernels one compiled pass
    (`generator.compositing._kernel.mask_extent`, 8 pixels a step where the rows are whole
    words; a strided view is copied first, which costs less than a strided loop), else two
    numpy reductions."""
    h, w = mask.shape
    if mask.size == 0:
        return None
    if _switch.enabled():
        from generator.compositing import _kernel  # late: the numpy path never loads numba

        m = np.ascontiguousarray(mask).view(np.uint8)  # a strided loop would not vectorise
        if w % 8 == 0:  # whole words: eight pixels an OR, where the rows start on a word
            words = m.view(np.uint64)
            m = words if words.flags.aligned else m  # (`.flags`, not `.ctypes`: 4 us a call)
        r0, r1, c0, c1 = _kernel.mask_extent(m)
        if r0 < 0:
            return None
    else:
        rows = np.flatnonzero(mask.any(axis=1))
        if rows.size == 0:
            return None
        cols = np.flatnonzero(mask.any(axis=0))
        r0, r1, c0, c1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
    return slice(max(r0 - margin, 0), min(r1 + margin, h)), slice(max(c0 - margin, 0), min(c1 + margin, w))
