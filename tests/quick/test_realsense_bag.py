"""RealSense .bag recordings end to end on a recording written here (tests/fixtures/realsense_bag.py:
librealsense's topic layout, SR300 depth units of 1/8 mm, intrinsics and a colour extrinsic that
are not the SR300's): both readers (pyrealsense2's playback where it loads, rosbags), `synthhands
assets import-bag` into backgrounds the bank reads, `synthhands track`, broken files; and the bank
re-imaging captures made at other intrinsics into the SR300 depth camera."""

from __future__ import annotations

import json
import sys

import cv2
import numpy as np
import pytest
import yaml
from test_tracker_cli import checkpoint

from generator.assets import AssetStore, load_manifest
from generator.assets.cli import main as assets_main
from generator.assets.images import write_png
from generator.compositing.bank import AugmentationBank, Background
from generator.dataset.calibration import SR300_DEPTH, Intrinsics, backproject
from generator.sensor import realsense_bag as R
from generator.sensor.realsense_bag import BagError, import_pyrealsense2, open_bag
from tests.fixtures import realsense_bag as F
from tracker.cli import main as track_main

FRAMES = 5
HAVE_RS = import_pyrealsense2() is not None
READERS = [
    "rosbags",
    pytest.param("pyrealsense2", marks=pytest.mark.skipif(not HAVE_RS, reason="pyrealsense2 does not load")),
]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return F.write_realsense_bag(tmp_path_factory.mktemp("bag") / "rec.bag", frames=FRAMES)


@pytest.fixture(scope="module")
def nets(tmp_path_factory):
    d = tmp_path_factory.mktemp("nets")
    return checkpoint(d / "h.pt", "halnet"), checkpoint(d / "j.pt", "jornet")


def _interior(mask: np.ndarray, margin: int = 3) -> np.ndarray:
    """Pixels of `mask` at least `margin` px from its border and the image's (away from edges and
    mixed pixels)."""
    k = np.ones((2 * margin + 1, 2 * margin + 1), np.uint8)
    return cv2.erode(mask.astype(np.uint8), k, borderType=cv2.BORDER_CONSTANT, borderValue=0) > 0


def _surface_colour_on_depth(frame: int) -> tuple[np.ndarray, np.ndarray]:
    """The colour every depth pixel's surface point has ((H, W, 3) uint8) and where that is
    well defined ((H, W) bool: inside a checker square or the box, seen by the colour camera):
    straight from the scene description, through the depth camera only."""
    i = F.DEPTH_INTR
    z = F.scene_depth_m(frame)
    u, v = np.meshgrid(np.arange(i.width), np.arange(i.height))
    p = backproject(np.stack([u, v], -1), z, i)
    on_box = np.isclose(z, F.BOX_Z)
    expected = F.scene_color(p, on_box)
    cell = np.floor(p[..., 0] / F.CHECKER) + 2 * np.floor(p[..., 1] / F.CHECKER)
    same = np.zeros(z.shape, bool)
    for c in np.unique(cell[~on_box & (z > 0)]):
        same |= _interior((cell == c) & ~on_box & (z > 0))
    same |= _interior(on_box)
    # wall pixels beside the box that the colour camera cannot see are not compared
    box_cols = np.flatnonzero(on_box.any(0))
    same[:, box_cols[0] - 30 : box_cols[-1] + 30] &= on_box[:, box_cols[0] - 30 : box_cols[-1] + 30]
    return expected, same


# ---- the fixture is a recording librealsense plays --------------------------------------------


@pytest.mark.skipif(not HAVE_RS, reason="pyrealsense2 does not load")
def test_librealsense_plays_the_written_recording(bag):
    rs = import_pyrealsense2()
    pipe, cfg = rs.pipeline(), rs.config()
    cfg.enable_device_from_file(str(bag), repeat_playback=False)
    profile = pipe.start(cfg)
    try:
        device = profile.get_device()
        assert device.get_info(rs.camera_info.name) == "Intel RealSense SR300"
        assert np.isclose(device.first_depth_sensor().get_depth_scale(), F.DEPTH_SCALE)
        d = profile.get_stream(rs.stream.depth).as_video_stream_profile()
        assert (d.format(), d.fps(), d.width(), d.height()) == (rs.format.z16, 30, 640, 480)
        assert np.isclose(d.get_intrinsics().fx, F.DEPTH_INTR.fx)
    finally:
        pipe.stop()


# ---- readers ----------------------------------------------------------------------------------


@pytest.mark.parametrize("reader", READERS)
def test_reader_takes_the_calibration_from_the_file(bag, reader):
    rec = open_bag(bag, reader)
    assert rec.reader == reader
    cal = rec.calibration
    assert np.isclose(cal.depth_scale, F.DEPTH_SCALE, rtol=1e-6)
    for got, want in ((cal.depth, F.DEPTH_INTR), (cal.color, F.COLOR_INTR)):
        assert np.allclose(got.params, want.params, atol=1e-4) and (got.width, got.height) == (640, 480)
    assert np.allclose(cal.color_from_depth, F.COLOR_FROM_DEPTH, atol=1e-6)


@pytest.mark.parametrize("reader", READERS)
def test_reader_frames_hold_the_scene(bag, reader):
    frames = list(open_bag(bag, reader).frames())
    assert [f.index for f in frames] == list(range(FRAMES))
    for k in (0, FRAMES - 1):
        f = frames[k]
        z = F.scene_depth_m(k)
        assert f.depth_mm.dtype == np.uint16 and f.depth_mm.shape == (480, 640)
        # 5600 units of 1/8 mm: 700 mm; 9600: 1200 mm; the hole stays invalid
        assert np.array_equal(f.depth_mm, np.rint(z * 1000).astype(np.uint16))
        assert (f.depth_mm[F.HOLE] == 0).all()
        expected, where = _surface_colour_on_depth(k)
        diff = np.abs(f.color.astype(int) - expected).max(-1)
        assert where.sum() > 150_000 and (diff[where] <= 2).mean() > 0.999, (reader, k)


def test_rosbags_reader_names_missing_calibration(tmp_path):
    no_tf = F.write_realsense_bag(tmp_path / "no_tf.bag", frames=1, tf=False)
    with pytest.raises(BagError, match=r"no_tf\.bag: no colour extrinsic"):
        open_bag(no_tf, "rosbags")


def test_without_either_package_the_error_says_what_to_install(bag, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(R, "import_pyrealsense2", lambda: None)
    monkeypatch.setitem(sys.modules, "rosbags", None)  # import rosbags -> ImportError
    with pytest.raises(BagError, match=r"rec\.bag: reading \.bag files needs pyrealsense2 or rosbags"):
        open_bag(bag)
    assert assets_main(["import-bag", str(bag), str(tmp_path / "out")]) == 1
    assert "pip install 'synthhands[sensors]'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


# ---- import-bag -> backgrounds -----------------------------------------------------------------


def _build_user_backgrounds(tmp_path, folder, prefix="rec"):
    data = yaml.safe_load(load_manifest().path.read_text())
    data["assets"] = [a for a in data["assets"] if a["kind"] == "hand"]
    data.pop("background_bank", None)
    data["user_folders"] = [{"kind": "background", "path": str(folder), "prefix": prefix}]
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    store = AssetStore(tmp_path / "cache", load_manifest(path))
    ids = store.ids("background")
    store.build(ids)
    return store, ids


def _sr300_pixel(x: float, y: float, z: float) -> tuple[int, int]:
    """The SR300 depth pixel (u, v) nearest to the projection of (x, y, z) m (DESIGN.md 3)."""
    return round(475.62 * x / z + 311.125), round(475.62 * y / z + 245.965)


@pytest.mark.parametrize("reader", READERS)
def test_import_bag_gives_backgrounds_at_the_files_depth_scale(bag, reader, tmp_path, capsys):
    out = tmp_path / "captures"
    two = ["import-bag", str(bag), str(tmp_path / "two"), "--every", "1", "--limit", "2", "--reader", reader]
    assert assets_main(two) == 0
    assert "wrote 2 colour/depth pairs" in capsys.readouterr().out
    assert len(list((tmp_path / "two").glob("*_depth.png"))) == 2
    assert assets_main(["import-bag", str(bag), str(out), "--every", "2", "--reader", reader]) == 0
    assert "wrote 3 colour/depth pairs" in capsys.readouterr().out
    info = json.loads((out / "recording.json").read_text())
    assert info["reader"] == reader and np.isclose(info["depth_scale_m"], F.DEPTH_SCALE)
    store, ids = _build_user_backgrounds(tmp_path, out)
    assert ids == ["background/rec-000000", "background/rec-000001", "background/rec-000002"]
    bg = Background.load(store.path(ids[1]))  # recording frame 2
    assert bg.intrinsics == SR300_DEPTH and bg.depth_mm.shape == (480, 640) and not bg.ideal
    x0, x1 = F.box_x(2)
    box = _sr300_pixel((x0 + x1) / 2, sum(F.BOX_Y) / 2, F.BOX_Z)
    wall = _sr300_pixel(0.35, -0.2, F.WALL_Z)
    assert bg.depth_mm[box[1], box[0]] == 700 and bg.depth_mm[wall[1], wall[0]] == 1200
    assert np.abs(bg.color[box[1], box[0]].astype(int) - F.BOX_COLOR).max() <= 2
    assert (bg.depth_mm == 0).sum() >= 36  # the hole is inside the SR300's view
    bank = AugmentationBank.from_folders(backgrounds=store.location(ids[0]).parent)
    prepared = bank.background(0, SR300_DEPTH.scaled(320, 240), pad=0)
    assert prepared.depth.shape == (240, 320) and np.isclose(prepared.depth.max(), 1.2)


def test_track_runs_on_the_bag(bag, nets, tmp_path):
    h, j = nets
    out = tmp_path / "track"
    args = [str(bag), "--halnet", str(h), "--jornet", str(j), "--out", str(out), "--set", "root.lost_peak=0"]
    assert track_main([*args, "--no-video"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rec"]["frames"] == FRAMES
    z = np.load(out / "rec" / "track.npz")
    assert z["joints_3d"].shape == (FRAMES, 21, 3)
    lines = [json.loads(x) for x in (out / "rec" / "frames.jsonl").read_text().splitlines()]
    assert [x["name"] for x in lines] == [f"rec/{k:06d}" for k in range(FRAMES)]


# ---- broken recordings ------------------------------------------------------------------------


def _broken(kind: str, bag, tmp_path):
    if kind == "truncated":
        return F.truncate(bag, tmp_path / "cut.bag", 0.6)
    if kind == "not a bag":
        p = tmp_path / "notes.bag"
        p.write_text("not a recording\n")
        return p
    return F.write_realsense_bag(tmp_path / "short_frame.bag", frames=4, broken_frame=2)


@pytest.mark.parametrize("reader", READERS)
@pytest.mark.parametrize("kind", ["truncated", "not a bag", "short frame"])
def test_broken_bag_names_the_file_and_leaves_nothing(bag, kind, reader, tmp_path, capsys):
    broken = _broken(kind, bag, tmp_path)
    out = tmp_path / "imports" / "captures"
    assert assets_main(["import-bag", str(broken), str(out), "--every", "1", "--reader", reader]) == 1
    err = capsys.readouterr().err
    assert str(broken) in err and "error" in err
    if kind == "short frame":
        assert "depth frame 2" in err  # frames 0 and 1 were written, then removed
    assert not out.exists()
    assert not (out.parent.exists() and any(out.parent.iterdir()))  # no .part folder either


def test_track_on_broken_bags_names_the_file(bag, nets, tmp_path, capsys):
    h, j = nets

    def track(broken):
        out = tmp_path / broken.stem
        args = [str(broken), "--halnet", str(h), "--jornet", str(j), "--out", str(out), "--no-video"]
        return track_main(args), out

    cut = _broken("truncated", bag, tmp_path)
    rc, _ = track(cut)
    assert rc == 2 and str(cut) in capsys.readouterr().err  # cannot be opened: nothing tracked
    # breaks off at frame 2: frames 0 and 1 are tracked, then one lost frame says why (tracker.run)
    short = _broken("short frame", bag, tmp_path)
    rc, out = track(short)
    assert rc == 0
    lines = [json.loads(x) for x in (out / short.stem / "frames.jsonl").read_text().splitlines()]
    assert len(lines) == 3 and lines[-1]["lost"] and str(short) in lines[-1]["message"]
    assert "depth frame 2" in lines[-1]["message"]


# ---- the bank re-images captures into the SR300 depth camera ------------------------------------


def test_capture_at_other_intrinsics_lands_at_sr300_pixels_and_depths(tmp_path):
    """A wall at 1.0 m with a green marker square and a red card at 0.6 m, captured by an 848x480
    camera that is not the SR300: after the build, every point lies where the SR300 sees it,
    at its own depth (expected pixels computed by hand from the SR300 numbers)."""
    cam = Intrinsics(421.0, 420.0, 430.7, 236.2, 848, 480)
    u, v = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
    xn, yn = (u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy
    card = (np.abs(xn * 0.6) <= 0.1) & (np.abs(yn * 0.6) <= 0.08)
    marker = (np.abs(xn * 1.0 - 0.3) <= 0.03) & (np.abs(yn * 1.0 + 0.2) <= 0.03) & ~card
    depth = np.where(card, 600, 1000).astype(np.uint16)
    colour = np.full((cam.height, cam.width, 3), 128, np.uint8)
    colour[card] = (220, 20, 20)
    colour[marker] = (20, 200, 20)
    root = tmp_path / "cap"
    root.mkdir()
    write_png(root / "a_color.png", colour)
    write_png(root / "a_depth.png", depth)
    (root / "intrinsics.json").write_text(json.dumps(cam.to_dict()))
    store, ids = _build_user_backgrounds(tmp_path, root, prefix="lab")
    bg = Background.load(store.path(ids[0]))
    assert bg.intrinsics == SR300_DEPTH and bg.color.shape == (480, 640, 3)
    # the card: x = +-0.1, y = +-0.08 at 0.6 m -> u = 475.62 x / 0.6 + 311.125 in [231.86, 390.39],
    # v = 475.62 y / 0.6 + 245.965 in [182.55, 309.38]. The capture resolves its edge to half of
    # its own pixel (0.56 SR300 px here), so the pixels next to the edge may go either way (and
    # bilinear colour mixes the two surfaces over one capture pixel).
    card_u, card_v = (233, 389), (184, 308)
    assert (bg.depth_mm[card_v[0] : card_v[1] + 1, card_u[0] : card_u[1] + 1] == 600).all()
    assert (bg.color[card_v[0] : card_v[1] + 1, card_u[0] : card_u[1] + 1] == (220, 20, 20)).all()
    for uu, vv in ((card_u[0] - 3, 246), (card_u[1] + 3, 246), (311, card_v[0] - 3), (311, card_v[1] + 3)):
        assert bg.depth_mm[vv, uu] == 1000 and (bg.color[vv, uu] == 128).all(), (uu, vv)
    # the marker: x in [0.27, 0.33], y in [-0.23, -0.17] at 1.0 m -> u in [439.5, 468.1], v in
    # [136.6, 165.1]; its centre (0.3, -0.2) lands at (453.8, 150.8)
    assert (bg.color[138:165, 441:468] == (20, 200, 20)).all()
    assert (bg.color[151, [437, 470]] == 128).all() and (bg.color[[134, 167], 454] == 128).all()
    assert (bg.depth_mm[138:165, 441:468] == 1000).all()
    # the whole SR300 view lies inside this wider camera's: nothing is left invalid
    assert (bg.depth_mm > 0).all()
