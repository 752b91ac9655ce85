"""Half floats <-> float32 (`generator.dataset._half`) give numpy's values and bits."""

import numpy as np
import pytest

from generator.dataset._half import to_float16, to_float32

EVERY_HALF = np.arange(65536, dtype=np.uint16).view(np.float16)


def test_every_half_float_converts_as_numpy_does():
    got, ref = to_float32(EVERY_HALF), EVERY_HALF.astype(np.float32)
    nan = np.isnan(ref)
    assert got.dtype == np.float32 and np.isnan(got[nan]).all()
    assert np.array_equal(got[~nan].view(np.uint32), ref[~nan].view(np.uint32))  # -0.0, subnormals, inf


def test_float32_rounds_to_half_as_numpy_does():
    finite = EVERY_HALF[np.isfinite(EVERY_HALF)].astype(np.float64)
    s = np.unique(finite)
    mid = ((s[1:] + s[:-1]) / 2).astype(np.float32)  # ties: to the even neighbour
    rng = np.random.default_rng(0)
    spread = rng.standard_normal(100_000) * 10.0 ** rng.integers(-9, 7, 100_000)
    up, down = np.nextafter(mid, np.float32(np.inf)), np.nextafter(mid, np.float32(-np.inf))
    edges = np.float32([65504, 65519.99, 65520, 1e9, -1e9, np.inf, -np.inf, -0.0, 1e-45])
    x = np.concatenate([s.astype(np.float32), mid, up, down, spread.astype(np.float32), edges])
    with np.errstate(over="ignore"):
        ref = x.astype(np.float16)
    assert np.array_equal(to_float16(x).view(np.uint16), ref.view(np.uint16))


@pytest.mark.parametrize("shape", [(), (0,), (4, 0, 3), (7,), (5, 6), (9, 11, 4)])
def test_shapes_and_strides(shape):
    rng = np.random.default_rng(1)
    x = (rng.standard_normal(shape) * 100).astype(np.float32)
    half = to_float16(x)
    assert half.shape == shape and half.dtype == np.float16 and np.array_equal(half, x.astype(np.float16))
    back = to_float32(half)
    assert back.shape == shape and back.flags.c_contiguous and np.array_equal(back, half.astype(np.float32))
    if len(shape) == 3 and x.size:  # a strided view: a channel slice of a layer
        view = half[:, ::2, :3]
        assert np.array_equal(to_float32(view), view.astype(np.float32))
