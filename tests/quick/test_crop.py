"""The demo's preprocessing and crop against hand-computed cases."""

import numpy as np
import pytest
import torch

from training import crop as C
from training.losses import from_heatmap_coords, gaussian_heatmaps, to_heatmap_coords


def test_depth_and_colour_preprocessing():
    d = C.preprocess_depth(np.array([[0, 500, 1000, 1001, 4000]], np.uint16))
    np.testing.assert_allclose(d, [[1.0, 0.5, 1.0, 1.0, 1.0]])
    assert C.preprocess_color(np.full((1, 1, 3), 255, np.uint8)).max() == 1.0


def test_crop_half_size_hand_computed():
    # demo: z = 500 mm -> round(1.15 * 23500 / 500) = round(54.05) = 54 -> a 109 px square
    assert C.crop_half_size(0.5) == 54
    assert C.make_crop(100, 80, 0.5).side == 109
    assert C.crop_half_size(0.3) == round(1.15 * 23500 / 300) == 90
    assert C.crop_half_size(0.5, frame_width=160) == 27  # scaled with the frame
    with pytest.raises(ValueError, match="root depth"):
        C.crop_half_size(float("nan"))


def test_root_depth_is_the_mean_of_valid_pixels_in_5x5():
    d = np.full((20, 20), 1.0, np.float32)
    d[8:13, 8:13] = 0.4
    d[8, 8] = 1.0  # invalid pixel inside the window: ignored
    d[9, 9] = 0.5
    expected = (23 * 0.4 + 0.5) / 24
    assert C.root_depth(d, 10, 10) == pytest.approx(expected)
    assert np.isnan(C.root_depth(np.ones((9, 9), np.float32), 4, 4))


def test_crop_pads_subtracts_root_and_maps_pixels():
    # a 40x30 frame, depth = 0.5 + 0.001 * column where valid; one far pixel
    h, w = 30, 40
    depth = np.tile(0.5 + 0.001 * np.arange(w, dtype=np.float32), (h, 1))
    depth[3, 3] = 1.0
    color = np.random.default_rng(0).random((h, w, 3)).astype(np.float32)
    r = C.crop_half_size(2.0, frame_width=w)  # round(1.15 * 23500 / 2000 / 8) = round(1.689) = 2
    assert r == 2
    crop = C.make_crop(1, 3, 2.0, frame_width=w, size=5)  # size = side: no resampling, exact values
    assert (crop.x0, crop.y0, crop.side) == (-1, 1, 5)
    d, c = C.crop_inputs(depth, color, crop)
    # column 0 of the crop is x = -1: padding -> depth 1.0 (not shifted), colour 0
    assert np.all(d[:, 0] == 1.0) and np.all(c[:, 0] == 0)
    # crop (row 2, col 3) = frame (y 3, x 2): 0.502 - 2.0
    assert d[2, 3] == pytest.approx(0.502 - 2.0)
    assert d[2, 4] == 1.0  # frame (3, 3) is far: stays 1.0
    np.testing.assert_allclose(c[:, 1:], color[1:6, 0:4])
    uv = np.array([[2.0, 3.0], [10.5, 7.25]])
    np.testing.assert_allclose(crop.to_crop(uv)[0], [3, 2])
    big = C.make_crop(20, 15, 0.5, frame_width=w, size=128)
    np.testing.assert_allclose(big.to_frame(big.to_crop(uv)), uv)


def test_crop_resize_nearest_depth_bilinear_colour():
    depth = np.zeros((10, 10), np.float32) + 0.6
    depth[:, 5:] = 1.0
    color = np.zeros((10, 10, 3), np.float32)
    color[:, 5:] = 1.0
    crop = C.Crop(x0=0, y0=0, side=10, size=20, z=0.5)
    d, c = C.crop_inputs(depth, color, crop)
    np.testing.assert_allclose(np.unique(d), [0.1, 1.0], rtol=1e-6)  # nearest: no mixed depth values
    assert 0 < c[5, 9, 0] < 1  # bilinear colour blends across the edge


def test_root_from_heatmap_and_gaussian_targets():
    uv = np.array([[152.0, 81.0]])  # frame pixels at 320x240
    hm = gaussian_heatmaps(to_heatmap_coords(uv), 30, 40, sigma=1.0)
    assert hm.shape == (1, 30, 40) and hm.max() <= 1.0
    root = C.root_from_heatmap(torch.from_numpy(hm), 240, 320)[0].numpy()
    assert np.abs(root - uv[0]).max() <= 1.0
    np.testing.assert_allclose(from_heatmap_coords(to_heatmap_coords(uv)), uv)
    assert gaussian_heatmaps(np.array([[np.nan, np.nan]]), 4, 4).sum() == 0


SIZES = [((480, 640), (320, 240)), ((480, 640), (160, 120)), ((360, 480), (160, 120))]


@pytest.mark.parametrize("shape,size", SIZES)
def test_resize_depth_is_the_mean_of_each_blocks_valid_samples(shape, size):
    """Random depth with holes, every integer factor path (2, 4: area averaging; 3: block sums)
    against the definition: per block the rounded mean of its non-zero samples, 0 for none."""
    rng = np.random.default_rng(1)
    d = rng.integers(0, 65535, shape).astype(np.uint16)
    d[rng.random(shape) < 0.4] = 0
    d[: shape[0] // size[1] * 2, : shape[1] // size[0] * 2] = 0  # whole blocks without depth
    W, H = size
    ky, kx = shape[0] // H, shape[1] // W
    expect = np.zeros((H, W), np.uint16)
    for r in range(H):
        for c in range(W):
            block = d[r * ky : (r + 1) * ky, c * kx : (c + 1) * kx]
            valid = block[block > 0]
            expect[r, c] = np.rint(valid.mean()) if valid.size else 0
    np.testing.assert_array_equal(C.resize_depth(d, W, H), expect)
