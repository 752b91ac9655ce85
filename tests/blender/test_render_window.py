"""Cropped renders (`RenderSpec.crop`): the window holds everything the camera sees.

The demo scene from all five cameras and their colour cameras, rendered once cropped to each
view's window and once full frame, same seeds. Every pixel the full frame covers lies inside the
window, the geometry layers agree exactly, and the denoised layers differ from the full frame's
less than a render with other seeds does (OpenImageDenoise's HDR auto-exposure and its wide
context see a different image, so the denoised values move a little), and the raw preview comes
back at full size, green outside.
"""

from pathlib import Path

import numpy as np
import OpenEXR
import pytest
from PIL import Image

from generator.dataset.layers import CHROMA_RGB, parse_window_note
from generator.render.demo import demo_spec
from generator.render.exr import read_layers
from generator.render.launcher import run_render_job
from generator.scene.spec import save_spec

ENV = {"OMP_NUM_THREADS": "1"}
EXACT = ("albedo", "glossy_color", "depth", "normal", "uv", "part", "alpha", "mask_hand", "mask_forearm",
         "mask_object")  # fmt: skip
"""Layers without denoising: the same samples of the same pixels give the same values."""


def render(tmp: Path, crop: bool, seed: int = 0):
    spec = demo_spec(tmp, frames=1, resolution=(160, 120), color_camera=True, crop=crop)
    spec.seed = seed  # Cycles' sampling seeds only: the same pose, cameras and assets
    run_render_job(save_spec(spec, tmp / "spec.json"), env=ENV, timeout=600)
    return sorted(Path(spec.output).rglob("*.exr"))


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return render(tmp_path_factory.mktemp("cropped"), True), render(tmp_path_factory.mktemp("full"), False)


@pytest.fixture(scope="module")
def reseeded(tmp_path_factory):
    return render(tmp_path_factory.mktemp("reseeded"), False, seed=1)


def window_of(path: Path):
    note = OpenEXR.File(str(path)).parts[0].header.get("Note", "")
    return parse_window_note(note, str(path))[0] if note else None


def test_most_views_render_a_window_smaller_than_the_frame(pair):
    cropped, full = pair
    assert len(cropped) == len(full) == 10  # 5 cameras x (depth view, colour camera)
    windows = [window_of(p) for p in cropped]
    assert all(window_of(p) is None for p in full)
    areas = [(x1 - x0) * (y1 - y0) / (160 * 120) for x0, y0, x1, y1 in filter(None, windows)]
    print("window area / frame:", [f"{a:.2f}" for a in areas])
    assert len(areas) >= 6 and np.mean(areas) < 0.8


def mse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean((np.clip(a, 0, 1) - np.clip(b, 0, 1)) ** 2))


def test_the_window_holds_every_covered_pixel_and_the_layers_agree(pair, reseeded):
    for c, f, r in zip(*pair, reseeded):
        a, b, other = read_layers(c), read_layers(f), read_layers(r)
        window = window_of(c)
        if window is not None:
            x0, y0, x1, y1 = window
            outside = np.ones(b["alpha"].shape, bool)
            outside[y0:y1, x0:x1] = False
            assert not (b["alpha"][outside] > 0).any(), f"{c}: the full frame covers pixels outside {window}"
        for name in EXACT:
            assert np.array_equal(a[name], b[name]), f"{c}: layer {name} differs from the full frame"
        covered = b["alpha"] > 0
        for name in ("combined", "diffuse_light", "glossy_light"):
            ours, theirs, reseeded = (x[name][covered] for x in (a, b, other))
            cropping, noise = mse(ours, theirs), mse(reseeded, theirs)
            print(f"{c.parent.name}/{c.stem} {name}: MSE cropped {cropping:.2e}, other seeds {noise:.2e}")
            assert cropping < noise / 4, f"{c}: cropping moves {name} as much as other seeds do"


def test_raw_preview_is_full_size_and_green_outside_the_render(pair):
    for c, f in zip(*pair):
        stem = c.with_name(c.stem + "_raw.png")
        raw, ref = np.asarray(Image.open(stem)), np.asarray(Image.open(f.with_name(f.stem + "_raw.png")))
        assert raw.shape == ref.shape == (120, 160, 3)
        empty = read_layers(f)["alpha"] == 0
        assert (raw[empty] == CHROMA_RGB).all()
        assert np.abs(raw.astype(int) - ref).mean() < 1.0
