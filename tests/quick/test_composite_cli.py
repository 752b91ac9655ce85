"""`synthhands composite`: files written, same bytes as the library call, clear errors."""

import json

import cv2
import numpy as np

from generator.compositing.cli import main
from generator.compositing.compositor import AugmentationBank, chroma_export, composite
from generator.compositing.synthetic import hand_object_layers, write_bank
from generator.dataset.layers import SHADING_LAYERS


def test_cli_writes_samples_sheet_and_chroma(tmp_path, capsys):
    layers = hand_object_layers(96, 72)
    npz = tmp_path / "layers.npz"
    np.savez(npz, **layers)
    folders = write_bank(tmp_path / "bank", seed=1, textures=2, skins=2, backgrounds=1)
    out = tmp_path / "out"
    argv = [str(npz), "--out", str(out), "--n", "2", "--seed", "5", "--sheet", str(tmp_path / "sheet.png"),
            "--textures", str(folders["textures"]), "--skins", str(folders["skins"]),
            "--backgrounds", str(folders["backgrounds"]), "--chroma"]  # fmt: skip
    assert main(argv) == 0
    for i in range(2):
        for key in ("color", "color_on_depth", "depth", "mask"):
            assert (out / f"{i:03d}_{key}.png").is_file()
        assert json.loads((out / f"{i:03d}_params.json").read_text())["seed"] == 5 + i
    depth = cv2.imread(str(out / "001_depth.png"), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16 and depth.shape == (72, 96)
    bank = AugmentationBank.from_folders(**folders)
    assert np.array_equal(depth, composite(layers, seed=6, bank=bank)["depth"])
    chroma = cv2.imread(str(out / "chroma_color_on_depth.png"))[..., ::-1]
    assert (chroma[0, 0] == (14, 255, 14)).all()
    sheet = cv2.imread(str(tmp_path / "sheet.png"))
    assert sheet.shape[1] == 2 * 2 * 96 + 4 and sheet.shape[0] == 72
    assert not list(out.glob(".*"))  # no temporary files left
    assert "wrote 2 composites" in capsys.readouterr().out


def test_cli_composites_with_the_colour_cameras_render(tmp_path):
    from generator.dataset.calibration import Rig

    layers = hand_object_layers(96, 72)
    color_layers = hand_object_layers(96, 72, intr=Rig.sr300(96, 72).color)
    np.savez(tmp_path / "depth.npz", **layers)
    np.savez(tmp_path / "color.npz", **color_layers)
    folders = write_bank(tmp_path / "bank", seed=1, textures=2, skins=2, backgrounds=1)
    bank_args = ["--textures", str(folders["textures"]), "--skins", str(folders["skins"]),
                 "--backgrounds", str(folders["backgrounds"])]  # fmt: skip
    argv = [str(tmp_path / "depth.npz"), "--n", "1", "--seed", "3", *bank_args]
    colour = ["--color-layers", str(tmp_path / "color.npz"), "--chroma"]
    assert main([*argv, "--out", str(tmp_path / "c"), *colour]) == 0
    assert main([*argv, "--out", str(tmp_path / "w"), "--chroma"]) == 0  # auto: an .npz has no sibling
    bank = AugmentationBank.from_folders(**folders)
    want = composite(layers, seed=3, bank=bank, color_layers=color_layers)["color"]
    got, warped = (cv2.imread(str(tmp_path / d / "000_color.png"))[..., ::-1] for d in ("c", "w"))
    assert np.array_equal(got, want) and not np.array_equal(warped, want)
    # the chroma export's colour is the colour camera's render too (a geometry view has none)
    want = chroma_export(layers, seed=3, color_layers=color_layers)["color"]
    got, warped = (cv2.imread(str(tmp_path / d / "chroma_color.png"))[..., ::-1] for d in ("c", "w"))
    assert np.array_equal(got, want) and not np.array_equal(warped, want)
    assert main([*argv, "--out", str(tmp_path / "x"), "--color-layers", str(tmp_path / "none.exr")]) == 2


def test_cli_errors_are_clear(tmp_path, capsys):
    assert main([str(tmp_path / "nope.exr"), "--out", str(tmp_path / "o")]) == 2
    assert "nope.exr" in capsys.readouterr().err
    assert main(["synthetic:64x48", "--out", str(tmp_path / "o"), "--set", "sensor.bogus=1"]) == 2
    assert "sensor.bogus" in capsys.readouterr().err
    assert main(["synthetic:64x48", "--out", str(tmp_path / "o"), "--set", "color.blur_prob=2"]) == 2
    assert "color.blur_prob" in capsys.readouterr().err
    bad = tmp_path / "bad.npz"
    layers = hand_object_layers(64, 48)
    del layers["normal"]
    np.savez(bad, **layers)
    assert main([str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "normal" in capsys.readouterr().err
    geometry = hand_object_layers(64, 48)  # a geometry view's: no colour or light
    geometry.update({k: np.zeros_like(geometry[k]) for k in SHADING_LAYERS})
    np.savez(tmp_path / "geometry.npz", **geometry)
    assert main([str(tmp_path / "geometry.npz"), "--out", str(tmp_path / "o"), "--color-layers", "none"]) == 2
    assert "--color-layers" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # nothing left behind by a failed run


def test_cli_without_colour_view(tmp_path):
    out = tmp_path / "o"
    assert main(["synthetic:64x48", "--out", str(out), "--n", "1", "--set", "color.color_view=false"]) == 0
    assert (out / "000_color_on_depth.png").is_file() and not (out / "000_color.png").exists()
