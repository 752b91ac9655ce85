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
