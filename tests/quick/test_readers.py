"""Readers of the published layouts: SynthHands (read + write) and EgoDexter (read)."""

import cv2
import numpy as np
import pytest

from generator.dataset.readers import egodexter
from generator.dataset.readers import synthhands as layout


def _png(img):
    return cv2.imencode(".png", img)[1].tobytes()


def test_synthhands_layout_written_by_hand_reads_back(tmp_path):
    rng = np.random.default_rng(0)
    joints = rng.uniform(-0.1, 0.1, (21, 3)) + [0, 0, 0.5]
    depth = rng.integers(0, 1500, (48, 64)).astype(np.uint16)
    color = rng.integers(0, 255, (48, 64, 3)).astype(np.uint8)
    stem = layout.frame_stem(tmp_path, "male", True, 3, 5, 2, 1234)
    assert stem == tmp_path / "male_object/seq03/cam05/02/00001234"
    layout.write_frame(
        stem, joints_m=joints, png={"depth": _png(depth), "color_on_depth": _png(color[..., ::-1])}
    )
    text = (tmp_path / "male_object/seq03/cam05/02/00001234_joint_pos.txt").read_text()
    assert len(text.strip().split(",")) == 63  # one line of 63 values, mm
    assert float(text.split(",")[2]) == pytest.approx(joints[0, 2] * 1000, abs=1e-4)
    reader = layout.SynthHandsReader(tmp_path)
    assert len(reader) == 1
    frame = reader[0]
    ref = frame["ref"]
    assert (ref.group, ref.seq, ref.cam, ref.chunk, ref.frame) == ("male_object", 3, 5, 2, 1234)
    np.testing.assert_allclose(frame["joints_3d"], joints, atol=1e-7)
    assert np.array_equal(frame["depth"], depth) and np.array_equal(frame["color_on_depth"], color)
    assert frame["color"] is None  # optional entry absent


def test_synthhands_errors_name_the_file(tmp_path):
    with pytest.raises(layout.SynthHandsError, match="not SynthHands"):
        layout.SynthHandsReader(tmp_path)
    bad = tmp_path / "female_noobject/seq01/cam01/01/00000000_joint_pos.txt"
    bad.parent.mkdir(parents=True)
    bad.write_text(",".join(["1.0"] * 62))
    with pytest.raises(layout.SynthHandsError, match="00000000_joint_pos.txt: expected 63"):
        layout.read_joint_pos(bad)
    stray = tmp_path / "female_noobject/seq01/extra_joint_pos.txt"
    stray.write_text("")
    with pytest.raises(layout.SynthHandsError, match="does not follow the SynthHands layout"):
        layout.SynthHandsReader(tmp_path)
    stray.unlink()
    bad.write_text(",".join(["1.0"] * 63))
    with pytest.raises(layout.SynthHandsError, match="_depth.png: missing"):
        layout.SynthHandsReader(tmp_path)[0]
    with pytest.raises(layout.SynthHandsError, match="finite"):
        layout.format_joint_pos(np.full((21, 3), np.nan))


def _egodexter(root, n=3):
    seq = root / "data" / "Desk"
    for kind in ("color", "depth", "color_on_depth"):
        (seq / kind).mkdir(parents=True)
    for i in range(n):
        img = np.full((48, 64, 3), 10 * i, np.uint8)
        cv2.imwrite(str(seq / "color" / f"image_{i:05d}_color.png"), img)
        cv2.imwrite(str(seq / "color_on_depth" / f"image_{i:05d}_color_on_depth.png"), img)
        cv2.imwrite(str(seq / "depth" / f"image_{i:05d}_depth.png"), np.full((48, 64), 400 + i, np.uint16))
    lines_2d = ["10,20;30,40;-1,-1;50,60;70,80;", ";;;;;", "1,2;3,4;5,6;7,8;9,10;"][:n]
    lines_3d = ["1, 2, 300;0, 0, 0;3, 4, 500;5, 6, 600;7, 8, 700;", "0, 0, 0;" * 5, "1, 1, 1;" * 5][:n]
    (seq / "annotation.txt").write_text("\n".join(lines_2d) + "\n")
    (seq / "annotation.txt_3D.txt").write_text("\n".join(lines_3d) + "\n")
    return seq


def test_egodexter_reader(tmp_path):
    _egodexter(tmp_path)
    seqs = egodexter.open_egodexter(tmp_path)
    assert list(seqs) == ["Desk"] and len(seqs["Desk"]) == 3
    f0 = seqs["Desk"][0]
    assert f0["depth"].dtype == np.uint16 and f0["depth"][0, 0] == 400
    np.testing.assert_array_equal(f0["annotated"], [True, True, False, True, True])
    np.testing.assert_allclose(f0["tips_2d"][0], [10, 20])
    assert np.isnan(f0["tips_2d"][2]).all()
    np.testing.assert_allclose(f0["tips_3d"][0], [0.001, 0.002, 0.3])
    assert np.isnan(f0["tips_3d"][1]).all()  # 0,0,0 = not annotated
    f1 = seqs["Desk"][1]
    assert not f1["annotated"].any() and np.isnan(f1["tips_3d"]).all()
    assert seqs["Desk"][2]["color"].shape == (48, 64, 3)


def test_egodexter_errors(tmp_path):
    with pytest.raises(egodexter.EgoDexterError, match="none of the sequences"):
        egodexter.open_egodexter(tmp_path)
    seq = _egodexter(tmp_path)
    (seq / "annotation.txt").write_text("10,20;x,4;\n;;\n1,2;\n")
    with pytest.raises(egodexter.EgoDexterError, match=r"annotation.txt:1: tip 2: not numbers"):
        egodexter.open_egodexter(tmp_path)
    (seq / "annotation.txt").write_text("10,20;\n")
    with pytest.raises(egodexter.EgoDexterError, match="1 lines for 3 frames"):
        egodexter.open_egodexter(tmp_path)
