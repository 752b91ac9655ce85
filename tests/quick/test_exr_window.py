"""A cropped render's EXR (`layers.WINDOW_NOTE`) goes back into its full frame, or fails clearly."""

import numpy as np
import pytest

from generator.dataset.layers import LayerError, parse_window_note, window_note
from generator.render.exr import _into_frame, _window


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
    depth = np.arange(35, dtype=np.float32).reshape(5, 7) + 1
    rgb = np.ones((5, 7, 3), np.float32)
    mask = depth > 20
    note = window_note((3, 4, 10, 9), 16, 12)
    window = _window({"depth.V": depth, "albedo": rgb}, note, "f.exr")
    out = _into_frame({"depth": depth, "albedo": rgb, "mask_hand": mask}, window)
    assert out["depth"].shape == (12, 16) and out["albedo"].shape == (12, 16, 3)
    assert out["mask_hand"].dtype == bool and out["mask_hand"].sum() == mask.sum()
    assert np.array_equal(out["depth"][4:9, 3:10], depth)
    assert out["depth"].sum() == depth.sum() and out["albedo"].sum() == rgb.sum()


def test_a_channel_of_the_wrong_size_is_refused():
    with pytest.raises(LayerError, match=r"f.exr: channel 'depth.V' is 7x4"):
        _window({"depth.V": np.zeros((4, 7), np.float32)}, window_note((3, 4, 10, 9), 16, 12), "f.exr")
