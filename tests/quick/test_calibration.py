"""The calibration of the data contract: the published numbers, and the one convention for
intrinsics at other sizes, checked against what a camera and an image resampler do."""

import cv2
import numpy as np
import pytest

from generator.dataset.calibration import SR300_COLOR, SR300_DEPTH, Intrinsics, Rig, backproject, project
from training.crop import resize_depth, resize_frame


def test_published_sr300_calibration():
    # DESIGN.md 3 (SynthHands / EgoDexter): depth f=475.62, c=(311.125, 245.965); colour f=617.173,
    # c=(315.453, 242.259); colour-from-depth t=(24.7, -0.0471401, 3.72045) mm, R=I
    assert SR300_DEPTH.params == (475.62, 475.62, 311.125, 245.965)
    assert SR300_COLOR.params == (617.173, 617.173, 315.453, 242.259)
    rig = Rig.sr300(640, 480)
    np.testing.assert_allclose(rig.color_from_depth[:3, 3], [0.0247, -0.0000471401, 0.00372045])
    np.testing.assert_allclose(rig.color_from_depth[:3, :3], np.eye(3))


@pytest.mark.parametrize("size", [(320, 240), (160, 120), (64, 48)])
def test_scaled_camera_sees_the_same_field_of_view(size):
    """The image edges (continuous coordinates -0.5 and W - 0.5) bound the same rays at any size."""
    w, h = size
    small = SR300_DEPTH.scaled(w, h)
    assert small.fx == small.fy == pytest.approx(SR300_DEPTH.fx * w / 640)
    for (u0, v0), (u1, v1) in [((-0.5, -0.5), (-0.5, -0.5)), ((639.5, 479.5), (w - 0.5, h - 0.5))]:
        ray_native = backproject(np.array([u0, v0]), 1.0, SR300_DEPTH)
        ray_small = backproject(np.array([u1, v1]), 1.0, small)
        np.testing.assert_allclose(ray_small, ray_native, atol=1e-12)


def test_another_aspect_keeps_square_pixels_and_centres_the_extra_rows():
    wide = SR300_DEPTH.scaled(320, 320)
    half = SR300_DEPTH.scaled(320, 240)
    assert wide.fx == wide.fy == half.fx and wide.cx == half.cx
    assert wide.cy == pytest.approx(half.cy + 40)


def _disc_image(intr: Intrinsics, centre_3d: np.ndarray, radius_m: float, supersample: int = 8):
    """A disc in a fronto-parallel plane, drawn with `supersample`^2 samples per pixel, (H, W) float."""
    s = supersample
    offs = (np.arange(s) + 0.5) / s - 0.5
    u = (np.arange(intr.width)[:, None] + offs[None, :]).ravel()
    v = (np.arange(intr.height)[:, None] + offs[None, :]).ravel()
    x = (u[None, :] - intr.cx) / intr.fx * centre_3d[2]
    y = (v[:, None] - intr.cy) / intr.fy * centre_3d[2]
    inside = (x - centre_3d[0]) ** 2 + (y - centre_3d[1]) ** 2 < radius_m**2
    return inside.reshape(intr.height, s, intr.width, s).mean(axis=(1, 3))


def _centroid(img: np.ndarray) -> np.ndarray:
    vv, uu = np.mgrid[: img.shape[0], : img.shape[1]]
    return np.array([(uu * img).sum(), (vv * img).sum()]) / img.sum()


def test_area_resampling_agrees_with_the_scaled_intrinsics():
    """An image resized by area averaging (what training does to colour) is the image of the camera
    with the scaled intrinsics: a disc's centroid lands on the projection of its centre."""
    point = np.array([0.031, -0.017, 0.6])
    full = _disc_image(SR300_DEPTH, point, 0.02)
    np.testing.assert_allclose(_centroid(full), project(point, SR300_DEPTH), atol=0.02)
    small = cv2.resize(full.astype(np.float32), (320, 240), interpolation=cv2.INTER_AREA)
    np.testing.assert_allclose(_centroid(small), project(point, SR300_DEPTH.scaled(320, 240)), atol=0.02)


def test_depth_resize_stays_registered_to_the_scaled_intrinsics():
    point = np.array([0.031, -0.017, 0.6])
    disc = _disc_image(SR300_DEPTH, point, 0.02) > 0.5
    depth = np.where(disc, 600, 900).astype(np.uint16)
    depth[::7, ::5] = 0  # sensor holes never count
    small = resize_depth(depth, 320, 240)
    near = small < 750
    expected = project(point, SR300_DEPTH.scaled(320, 240))
    np.testing.assert_allclose(_centroid(near.astype(float)), expected, atol=0.15)
    assert small.max() == 900 and (small == 0).sum() == 0  # a block keeps its valid samples' mean
    holes = np.zeros((480, 640), np.uint16)
    assert (resize_depth(holes, 320, 240) == 0).all()  # a block with no valid sample stays invalid
    d, c = resize_frame(depth, np.zeros((480, 640, 3), np.uint8), 320, 240)
    assert d.shape == (240, 320) and c.shape == (240, 320, 3)


def test_project_and_backproject_are_inverse():
    half = SR300_DEPTH.scaled(320, 240)
    p = np.array([[0.05, -0.02, 0.45], [-0.1, 0.07, 1.2]])
    uv = project(p, half)
    np.testing.assert_allclose(uv[0], [237.81 * 0.05 / 0.45 + half.cx, 237.81 * -0.02 / 0.45 + half.cy])
    np.testing.assert_allclose(backproject(uv, p[:, 2], half), p)
