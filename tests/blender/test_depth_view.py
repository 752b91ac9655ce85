"""The geometry depth view (`RenderSpec.depth_view: geometry`): one sample, no bounces, no
denoising for the depth camera's own render, the colour camera's render as before.

The demo scene from two cameras, rendered once with a shaded and once with a geometry depth view,
same seeds. Cycles writes the depth and index passes from the first sample only, so the geometry
view's depth, masks and parts are the shaded view's to the bit; the colour camera's render does not
change; the geometry view has no colour or light layers (zero: the colour camera's render makes
every colour, and a geometry view composited without it is refused) and one sample covers a pixel
or not (its coverage is 0 or 1). A composite reads the same labels off either.
"""

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from generator.compositing.compositor import composite
from generator.config import ConfigError
from generator.dataset.calibration import Rig
from generator.dataset.layers import SHADING_LAYERS, LayerError
from generator.render.demo import demo_spec
from generator.render.exr import read_layers
from generator.render.launcher import run_render_job
from generator.scene.spec import save_spec

ENV = {"OMP_NUM_THREADS": "1"}
CAMERAS = ("head_centre", "chest")
GEOMETRY = ("depth", "mask_hand", "mask_forearm", "mask_object", "part")


def render(tmp: Path, depth_view: str) -> Path:
    spec = demo_spec(tmp, frames=1, resolution=(160, 120), camera_names=CAMERAS, color_camera=True,
                     depth_view=depth_view)  # fmt: skip
    run_render_job(save_spec(spec, tmp / "spec.json"), env=ENV, timeout=600)
    return Path(spec.output)


@pytest.fixture(scope="module")
def views(tmp_path_factory):
    return {v: render(tmp_path_factory.mktemp(v), v) for v in ("shaded", "geometry")}


@pytest.mark.parametrize("camera", CAMERAS)
def test_geometry_view_has_the_shaded_views_labels_and_depth(views, camera):
    shaded = read_layers(views["shaded"] / camera / "000000.exr")
    geometry = read_layers(views["geometry"] / camera / "000000.exr")
    assert shaded["mask_hand"].sum() > 100
    for k in GEOMETRY:
        assert np.array_equal(shaded[k], geometry[k]), k
    assert set(np.unique(geometry["alpha"])) <= {0.0, 1.0}  # one sample per pixel
    assert len(np.unique(shaded["alpha"])) > 2  # anti-aliased edges
    # no colour or light: the colour camera's render makes every colour; the albedo stays (one
    # sample's, the IR reflectance)
    for k in SHADING_LAYERS:
        assert not geometry[k].any(), k
        assert shaded[k].any() or k == "emission", k  # nothing in the scene emits
    covered = geometry["alpha"] > 0
    assert (geometry["albedo"][covered].max(-1) > 0).mean() > 0.99
    # and no raw preview of a colour it does not have; the colour camera's and a shaded view's stay
    assert not (views["geometry"] / camera / "000000_raw.png").exists()
    assert (views["geometry"] / camera / "000000_color_raw.png").is_file()
    assert (views["shaded"] / camera / "000000_raw.png").is_file()


def test_a_geometry_view_is_composited_only_with_the_colour_render(views, tmp_path):
    from generator.compositing.bank import AugmentationBank
    from generator.compositing.compositor import chroma_export

    L = read_layers(views["geometry"] / "chest" / "000000.exr")
    with pytest.raises(LayerError, match="color_layers"):
        composite(L, seed=0, bank=AugmentationBank())
    with pytest.raises(LayerError, match="color_layers"):
        chroma_export(L, seed=0)
    C = read_layers(views["geometry"] / "chest" / "000000_color.exr")
    assert composite(L, seed=0, bank=AugmentationBank(), color_layers=C)["color"].any()


@pytest.mark.parametrize("camera", CAMERAS)
def test_colour_cameras_render_does_not_change(views, camera):
    a = read_layers(views["shaded"] / camera / "000000_color.exr")
    b = read_layers(views["geometry"] / camera / "000000_color.exr")
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_composite_reads_the_same_labels_off_either_view(views, tmp_path):
    from generator.compositing.bank import AugmentationBank
    from generator.compositing.synthetic import write_bank

    bank = AugmentationBank.from_folders(**write_bank(tmp_path, seed=1, textures=2, skins=2, backgrounds=2))
    rig = Rig.sr300(160, 120)
    out = {}
    for v, root in views.items():
        L = read_layers(root / "chest" / "000000.exr")
        C = read_layers(root / "chest" / "000000_color.exr")
        out[v] = composite(L, seed=9, bank=bank, rig=rig, color_layers=C)
    for k in ("mask", "part", "depth_true"):
        assert np.array_equal(out["shaded"][k], out["geometry"][k]), k
    assert out["geometry"]["params"]["color"] == out["shaded"]["params"]["color"]  # metered on C


def test_geometry_view_needs_the_colour_camera(tmp_path):
    with pytest.raises(ConfigError, match="render.depth_view"):
        demo_spec(tmp_path, frames=1, color_camera=False, depth_view="geometry")


def test_composite_cli_takes_the_colour_render_beside_the_exr(views, tmp_path):
    from generator.compositing.bank import AugmentationBank
    from generator.compositing.cli import main
    from generator.compositing.synthetic import write_bank

    folders = write_bank(tmp_path / "bank", seed=2, textures=2, skins=2, backgrounds=1)
    exr = views["geometry"] / "chest" / "000000.exr"
    args = ["--textures", str(folders["textures"]), "--skins", str(folders["skins"]),
            "--backgrounds", str(folders["backgrounds"]), "--n", "1", "--seed", "4"]  # fmt: skip
    assert main([str(exr), "--out", str(tmp_path / "out"), *args]) == 0
    bank = AugmentationBank.from_folders(**folders)
    C = read_layers(exr.with_name("000000_color.exr"))
    want = composite(read_layers(exr), seed=4, bank=bank, color_layers=C)["color"]
    got = np.asarray(Image.open(tmp_path / "out" / "000_color.png"))
    assert np.array_equal(got, want)


@pytest.mark.parametrize("camera", CAMERAS)
def test_compositor_kernels_match_numpy_on_the_real_render(views, camera, tmp_path, monkeypatch):
    """The compiled compositor (`generator.compositing._kernel`) gives the numpy path's bytes on
    a real render as a build composites it: the geometry view with the colour camera's render."""
    from generator.compositing import _kernel
    from generator.compositing.bank import AugmentationBank
    from generator.compositing.synthetic import write_bank

    bank = AugmentationBank.from_folders(**write_bank(tmp_path, seed=3, textures=2, skins=2, backgrounds=2))
    L = read_layers(views["geometry"] / camera / "000000.exr")
    C = read_layers(views["geometry"] / camera / "000000_color.exr")
    for seed in range(3):
        out = {}
        for kernel in ("numpy", "numba"):
            monkeypatch.setenv(_kernel.ENV, kernel)
            out[kernel] = composite(L, seed=seed, bank=bank, color_layers=C)
        for k in ("color", "color_on_depth", "depth", "depth_m", "depth_true", "mask", "part"):
            assert np.array_equal(out["numpy"][k], out["numba"][k]), k
        assert out["numpy"]["params"] == out["numba"]["params"]
