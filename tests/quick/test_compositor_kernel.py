"""The compiled compositor kernels (`generator.compositing._kernel`) give the numpy reference path's
bytes: every output array, the draws and the labels read off the pixels, on the synthetic
ray-cast layers (rendered and captured backgrounds, the colour view rendered, warped and off,
chroma export) and, where the benchmark's real Blender render is cached, on that."""

from pathlib import Path

import numpy as np
import pytest

import handmodel
from generator.compositing import _kernel
from generator.compositing.bank import AugmentationBank
from generator.compositing.compositor import CompositeConfig, chroma_export, composite
from generator.compositing.labels import hand_visible_share, joint_occlusion
from generator.compositing.synthetic import hand_object_layers, hand_pose, write_bank
from generator.dataset.calibration import Rig, project
from generator.dataset.layers import validate_layers

W, H = 160, 120
ARRAYS = ("color", "color_on_depth", "color_depth_view", "depth", "depth_m", "depth_true", "mask", "part")


def run(kernel: str, monkeypatch, fn, *args, **kw):
    """`fn(*args, **kw)` with the compositor path `kernel` ('numba' or 'numpy')."""
    monkeypatch.setenv(_kernel.ENV, kernel)
    return fn(*args, **kw)


def labels(out: dict, joints: np.ndarray, intr) -> tuple:
    """(occlusion codes (21,), visible share): the labels a build reads off a composite."""
    px = project(joints, intr)
    codes = joint_occlusion(joints, px, out["part"], out["mask"], out["depth_true"], intr)
    return codes, hand_visible_share(out["part"], out["mask"] == 1)


def assert_same(a: dict, b: dict, keys=ARRAYS) -> None:
    for k in keys:
        if a[k] is None:
            assert b[k] is None, k
            continue
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), f"{k} differs"
    if "params" in a:
        assert a["params"] == b["params"]


@pytest.fixture(scope="module")
def banks(tmp_path_factory):
    root = tmp_path_factory.mktemp("bank")
    return {
        kind: AugmentationBank.from_folders(**write_bank(root / kind, seed=3, captured=kind == "captured"))
        for kind in ("rendered", "captured")
    }


@pytest.mark.parametrize("kind", ["rendered", "captured"])
@pytest.mark.parametrize("view", ["rendered", "warped", "off"])
def test_kernels_match_numpy_byte_for_byte(banks, kind, view, monkeypatch):
    rig = Rig.sr300(W, H)
    layers = validate_layers(hand_object_layers(W, H))
    color_layers = validate_layers(hand_object_layers(W, H, intr=rig.color)) if view == "rendered" else None
    config = CompositeConfig()
    config.color.color_view = view != "off"
    joints = handmodel.forward_kinematics(hand_pose(), side="left")
    for seed in range(6):
        kw = dict(seed=seed, bank=banks[kind], config=config, rig=rig, color_layers=color_layers)
        ref = run("numpy", monkeypatch, composite, layers, **kw)
        got = run("numba", monkeypatch, composite, layers, **kw)
        assert_same(ref, got)
        codes_ref, share_ref = labels(ref, joints, rig.depth)
        codes, share = labels(got, joints, rig.depth)
        assert np.array_equal(codes_ref, codes) and share_ref == share


def test_chroma_export_matches(monkeypatch):
    layers = validate_layers(hand_object_layers(W, H))
    ref = run("numpy", monkeypatch, chroma_export, layers, seed=4)
    got = run("numba", monkeypatch, chroma_export, layers, seed=4)
    assert_same(ref, got, ("color", "color_on_depth", "depth", "depth_m", "mask"))


def test_kernel_switch_rejects_unknown_values(monkeypatch):
    monkeypatch.setenv(_kernel.ENV, "cuda")
    with pytest.raises(ValueError, match=_kernel.ENV):
        _kernel.enabled()


REAL = Path.home() / ".cache" / "synthhands" / "bench_composite" / "320x240" / "render" / "head_centre"


@pytest.mark.skipif(
    not (REAL / "000000_color.exr").is_file(), reason="no cached real render (bench_composite)"
)
def test_kernels_match_numpy_on_a_real_render(banks, monkeypatch):
    from generator.render.exr import read_layers

    layers = validate_layers(read_layers(REAL / "000000.exr"))
    color_layers = validate_layers(read_layers(REAL / "000000_color.exr"))
    for seed in range(4):
        kw = dict(seed=seed, bank=banks["rendered"], color_layers=color_layers)
        assert_same(
            run("numpy", monkeypatch, composite, layers, **kw),
            run("numba", monkeypatch, composite, layers, **kw),
        )


# ---------------------------------------------------------------- the kernels one by one
# Each compiled path against the numpy reference on inputs that reach its corner cases (holes,
# saturation, half-pixel map coordinates, the image border), not only on whole composites.


def both(monkeypatch, fn, *args, **kw):
    """(numpy result, numba result) of `fn(*args, **kw)`."""
    return run("numpy", monkeypatch, fn, *args, **kw), run("numba", monkeypatch, fn, *args, **kw)


def assert_arrays_equal(a, b) -> None:
    if isinstance(a, tuple | list):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_arrays_equal(x, y)
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


def scene_depth(seed: int) -> np.ndarray:
    """(H, W) float32: the synthetic render's depth with holes and a near patch (depth edges,
    disocclusions, projector shadow)."""
    rng = np.random.default_rng(seed)
    d = validate_layers(hand_object_layers(W, H))["depth"].copy()
    d[d == 0] = np.float32(1.2)
    d[rng.random(d.shape) < 0.02] = 0
    d[40:60, 10:40] = np.float32(0.25)
    return d


@pytest.mark.parametrize("sigma", [0.6, 3.0, 40.0])
def test_add_noise_kernel(monkeypatch, sigma):
    from generator.sensor.color import add_noise

    img = np.random.default_rng(1).integers(0, 256, (H, W, 3), dtype=np.uint8)
    img[:10] = 0
    img[10:20] = 255  # saturation both ways
    ref, got = both(monkeypatch, lambda: add_noise(img, sigma, np.random.default_rng(5)))
    assert_arrays_equal(ref, got)


@pytest.mark.parametrize("seed", range(3))
def test_colour_registration_kernels(monkeypatch, seed):
    from generator.sensor.color import color_camera_view, color_view_depth, register_to_depth

    rig = Rig.sr300(W, H)
    depth = scene_depth(seed)
    assert_arrays_equal(*both(monkeypatch, color_view_depth, depth, rig))
    color = np.random.default_rng(seed).integers(0, 256, (H, W, 3), dtype=np.uint8)
    bg = (color, depth)
    ref, got = both(monkeypatch, color_camera_view, depth, rig, bg)  # holes, edges, the splat
    assert_arrays_equal(ref, got)
    view, zc = ref
    for shift in ((0.0, 0.0), (0.5, -1.5), (3.25, 2.0)):  # half-pixel lookups of the z-test
        for occlusion in (True, False):
            kw = dict(shift_px=shift, occlusion_test=occlusion)
            assert_arrays_equal(*both(monkeypatch, register_to_depth, view, zc, depth, rig, **kw))


@pytest.mark.parametrize("offset", [-0.045, -0.02, 0.045])
def test_projector_shadow_kernel(monkeypatch, offset):
    from generator.sensor.sr300 import projector_shadow

    depth = scene_depth(4)
    assert_arrays_equal(*both(monkeypatch, projector_shadow, depth, Rig.sr300(W, H).depth, offset))


@pytest.mark.parametrize("captured", [False, True])
@pytest.mark.parametrize("sigma", [0.0, 0.08])
def test_sensor_kernels(monkeypatch, captured, sigma):
    from generator.sensor.sr300 import SR300Config, dropout_probability, simulate_depth

    intr = Rig.sr300(W, H).depth
    cfg = SR300Config(disparity_sigma_px=sigma, random_dropout_prob=0.05)
    depth = scene_depth(5)
    rng = np.random.default_rng(2)
    kw = dict(intr=intr, config=cfg)
    if captured:
        mask = np.zeros(depth.shape, bool)
        mask[20:100, 30:140] = rng.random((80, 110)) < 0.7
        kw.update(noise_mask=mask, albedo_lum=rng.random(depth.shape, dtype=np.float32) * np.float32(0.05))
    else:
        kw.update(
            dropout_p=dropout_probability(
                intr, cfg, None, rng.random(depth.shape, dtype=np.float32), chance=False
            )
        )
    ref, got = both(monkeypatch, lambda: simulate_depth(depth, rng=np.random.default_rng(9), **kw))
    assert_arrays_equal(ref[0], got[0])
    assert ref[1] == got[1]


@pytest.mark.parametrize("tile", [True, False])
def test_texture_lookup_kernel(monkeypatch, tile):
    from generator.compositing.compositor import _lookup

    rng = np.random.default_rng(3)
    L = {
        "uv": rng.uniform(-2, 3, (H, W, 2)).astype(np.float32),
        "alpha": rng.random((H, W), dtype=np.float32),
    }
    L["alpha"][::3] = 1.0
    L["alpha"][::7] = 0.0
    texture = rng.random((64, 48, 3), dtype=np.float32)
    region = (slice(20, 110), slice(5, 150))
    ref, got = both(monkeypatch, _lookup, L, region, texture, 1.7, -33.0, (0.25, 0.8), tile=tile)
    assert_arrays_equal(ref, got)


def test_small_kernels(monkeypatch):
    from generator.compositing import compositor as C

    rng = np.random.default_rng(6)
    big = rng.integers(0, 256, (H + 20, W + 20, 3), dtype=np.uint8)
    cp = dict(exposure_stops=0.4, wb_gains=[1.05, 1.0, 0.93])
    assert_arrays_equal(*both(monkeypatch, C._camera_lut, big[10:-10, 7:-13], cp))  # a strided view
    native = rng.integers(0, 12001, (H, W)).astype(np.int32)
    assert_arrays_equal(*both(monkeypatch, C._native_outputs, native, CompositeConfig().sensor))
    img = rng.random((H, W, 3), dtype=np.float32)[5:100, 3:200]
    m = rng.random(img.shape[:2]) < 0.4
    assert_arrays_equal(*both(monkeypatch, C._masked_channels, img, m, int(np.count_nonzero(m))))
