"""A cropped render's EXR (`layers.WINDOW_NOTE`) goes back into its full frame, or fails clearly."""

import numpy as np
import pytest

from generator.dataset.layers import (
    LAYER_SPEC,
    LayerError,
    Layers,
    framed_layers,
    parse_window_note,
    validate_layers,
    window_note,
)
from generator.render.exr import _window


def _cut_layers(h, w, seed=0):
    """Every layer of the contract at (h, w), with content everywhere."""
    rng = np.random.default_rng(seed)
    out = {}
    for name, (tail, kind) in LAYER_SPEC.items():
        shape = (h, w) + tail
        if kind == "f":
            out[name] = rng.random(shape, np.float32) + 0.5
        elif kind == "b":
            out[name] = rng.random(shape) > 0.5
        else:
            out[name] = rng.integers(1, 20, shape, dtype=np.uint8)
    return out


def test_window_note_round_trips():
    note = window_note((3, 4, 10, 9), 16, 12)
    assert note == "synthhands_window 3 4 10 9 16 12"
    assert parse_window_note(note, "x.exr") == ((3, 4, 10, 9), 16, 12)


@pytest.mark.parametrize(
    "note",
    ["synthhands_window 3 4 10", "synthhands_window a b c d e f", "synthhands_window 3 4 20 9 16 12",
     "synthhands_window 5 4 5 9 16 12"],
)  # fmt: skip
def test_a_bad_note_names_the_file(note):
    with pytest.raises(LayerError, match="frame7.exr"):
        parse_window_note(note, "frame7.exr")


def test_layers_are_placed_in_the_window_and_empty_outside():
    cut = _cut_layers(5, 7)
    cut["albedo"] = cut["albedo"].astype(np.float16)  # a half-float layer comes back float32
    out = framed_layers(cut, 4, 3, 12, 16, where="f.exr")
    assert isinstance(out, Layers) and set(out) == set(LAYER_SPEC)
    assert out["depth"].shape == (12, 16) and out["albedo"].shape == (12, 16, 3)
    assert out["albedo"].dtype == np.float32 and out["mask_hand"].dtype == bool
    for name, a in cut.items():
        want = np.zeros((12, 16) + a.shape[2:], out[name].dtype)
        want[4:9, 3:10] = a
        assert np.array_equal(out[name], want), name
    assert validate_layers(dict(out)).keys() == out.keys()  # the full frame passes the full check
    tiny = framed_layers(_cut_layers(1, 1), 0, 15, 12, 16)  # too small to check alone
    assert tiny["depth"][0, 15] > 0 and np.count_nonzero(tiny["depth"]) == 1


def test_a_bad_window_or_a_nan_inside_it_is_named():
    cut = _cut_layers(5, 7)
    with pytest.raises(LayerError, match="f.exr: a .* box at row 8, column 3 does not fit the 16x12 frame"):
        framed_layers(cut, 8, 3, 12, 16, where="f.exr")
    cut["glossy_light"][2, 3, 1] = np.nan
    with pytest.raises(LayerError, match="f.exr: layer 'glossy_light': 1 NaN"):
        framed_layers(cut, 4, 3, 12, 16, where="f.exr")
    cut["glossy_light"][2, 3, 1] = 0.0
    cut["depth"][0, 0] = -1.0
    with pytest.raises(LayerError, match="f.exr: layer 'depth': negative"):
        framed_layers(cut, 4, 3, 12, 16, where="f.exr")


def test_a_channel_of_the_wrong_size_is_refused():
    with pytest.raises(LayerError, match=r"f.exr: channel 'depth.V' is 7x4"):
        _window({"depth.V": np.zeros((4, 7), np.float32)}, window_note((3, 4, 10, 9), 16, 12), "f.exr")
