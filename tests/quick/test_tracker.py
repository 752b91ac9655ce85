"""The reference tracker against known answers: oracle network outputs (the ground truth, with
noise and outliers where a test says so) through the real pipeline, the root stabilisation, the
kinematic fit, the inputs it reads (EgoDexter's published layout) and the bad input it survives."""

from __future__ import annotations

import numpy as np
import pytest

import handmodel as hm
from generator.dataset.calibration import SR300_DEPTH, Intrinsics, project
from tests.fixtures.oracle import NET, TIPS, motion, noisy_observations  # noqa: E402
from tracker.backends import NetworkError, load_network
from tracker.config import FitConfig, RootConfig, TrackerConfig
from tracker.kinematics import Kinematics
from tracker.oracle import oracle_tracker
from tracker.pipeline import RGBDFrame
from tracker.stabilize import RootStabilizer
from training import crop as C


# ---------------------------------------------------------------------------------------------
# the kinematic fit on oracle joints
# ---------------------------------------------------------------------------------------------
def run_fit(gt, obs, uv, **cfg):
    k = Kinematics(FitConfig(**cfg), "left", NET.params)
    return np.stack([k.step(obs[t], np.ones(21), uv[t], np.ones(21))[0] for t in range(len(gt))])


def tip_error_mm(pred, gt):
    return float(np.linalg.norm(pred[:, TIPS] - gt[:, TIPS], axis=-1).mean() * 1000)


def jitter(pred, gt):
    d = (pred[1:] - pred[:-1]) - (gt[1:] - gt[:-1])
    return float(np.linalg.norm(d[:, TIPS], axis=-1).mean() * 1000)


def test_fit_lowers_fingertip_error_and_jitter_of_oracle_joints():
    gt = motion()
    obs, uv = noisy_observations(gt)
    fitted = run_fit(gt, obs, uv, mode="full")
    raw_err, fit_err = tip_error_mm(obs, gt), tip_error_mm(fitted, gt)
    assert fit_err < 0.8 * raw_err, (raw_err, fit_err)
    assert jitter(fitted, gt) < 0.7 * jitter(obs, gt), (jitter(obs, gt), jitter(fitted, gt))


def test_2d_term_matters_in_si_units_and_not_in_mm():
    """In SI units (m, px, rad) the paper's weights make the 2D term count: 2D+3D differs from the
    3D-only fit, and with 2D maxima better than the 3D joints it is closer to the truth. In mm
    units the 2D term is ~1e-5 of the 3D term: both fits agree to a fraction of a millimetre once
    converged (LM here; 20 GD steps stop short of convergence, and where they stop depends on every
    term, so unconverged fits differ by a few mm whatever the units)."""
    gt = motion(30)
    obs, uv = noisy_observations(gt, outliers=0)
    full_si, only3d_si = (run_fit(gt, obs, uv, mode=m, method="lm") for m in ("full", "3d"))
    full_mm, only3d_mm = (run_fit(gt, obs, uv, mode=m, units="mm", method="lm") for m in ("full", "3d"))
    diff_si = np.linalg.norm(full_si - only3d_si, axis=-1).mean() * 1000
    diff_mm = np.linalg.norm(full_mm - only3d_mm, axis=-1).mean() * 1000
    assert diff_si > 2.0 and diff_mm < 0.2, (diff_si, diff_mm)
    true_2d = project(gt.reshape(-1, 3), NET)

    def e2(j):
        return np.linalg.norm(project(j.reshape(-1, 3), NET) - true_2d, axis=-1).mean()

    assert e2(full_si) < 0.8 * e2(only3d_si)


def test_bone_lengths_are_calibrated_from_the_first_frames():
    """A hand 8 % larger than the default: `scale` finds the factor from noisy joints, `bones`
    each bone from clean ones; both only after `calibrate_frames` frames."""
    big = motion(20)
    big = (big - big[:, :1]) * 1.08 + big[:, :1]
    obs, _ = noisy_observations(big, outliers=0)
    k = Kinematics(FitConfig(calibrate_frames=10), "left", NET.params)
    for t in range(10):
        assert k.bone_lengths is None
        k.step(obs[t], np.ones(21), project(obs[t], NET), np.ones(21))
    np.testing.assert_allclose(k.bone_lengths, 1.08 * np.asarray(hm.DEFAULT_BONE_LENGTHS), rtol=0.02)
    k = Kinematics(FitConfig(calibration="bones", calibrate_frames=5), "left", NET.params)
    for t in range(5):
        k.step(big[t], np.ones(21), project(big[t], NET), np.ones(21))
    np.testing.assert_allclose(k.bone_lengths, hm.calibrate_bone_lengths(big), atol=1e-9)


# ---------------------------------------------------------------------------------------------
# root stabilisation
# ---------------------------------------------------------------------------------------------
def test_stabiliser_rejects_injected_root_outliers():
    path = np.stack([np.linspace(100, 200, 50), np.linspace(120, 140, 50)], 1)
    s = RootStabilizer(RootConfig(), scale=1.0)
    out = []
    for t, p in enumerate(path):
        if t in (10, 11, 30):  # a weak maximum far away: a spurious peak
            uv, ok = s.step(p + [90, -60], 0.05)
            assert not ok
        else:
            uv, ok = s.step(p, 0.8)
            assert ok
        out.append(uv)
    err = np.linalg.norm(np.array(out) - path, axis=1)
    assert err.max() < 4.0  # the root moves on along its direction by a fading unit step
    weak_near = s.step(path[-1] + [5, 0], 0.05)  # weak but close: accepted
    assert weak_near[1]


def test_stabiliser_guards_without_a_direction():
    s = RootStabilizer(RootConfig(), scale=1.0)
    s.step([50, 50], 0.9)
    uv, ok = s.step([150, 150], 0.01)  # one confident maximum only: stay
    assert not ok and np.allclose(uv, [50, 50])
    s.step([50, 50], 0.9)  # two equal confident maxima: zero direction, stay
    uv, ok = s.step([150, 150], 0.01)
    assert not ok and np.allclose(uv, [50, 50])


# ---------------------------------------------------------------------------------------------
# the whole pipeline with oracle networks
# ---------------------------------------------------------------------------------------------
def render_frame(joints: np.ndarray, intr: Intrinsics, hand: bool = True) -> RGBDFrame:
    """Depth: a wall at 0.9 m and, with `hand`, a disc of skin 1 cm in front of every joint."""
    h, w = intr.height, intr.width
    depth = np.full((h, w), 900, np.uint16)
    color = np.full((h, w, 3), 90, np.uint8)
    if hand:
        uv = project(joints, intr)
        vv, uu = np.mgrid[0:h, 0:w]
        for (u, v), z in zip(uv, joints[:, 2]):
            disc = (uu - u) ** 2 + (vv - v) ** 2 <= (0.012 * intr.fx / z) ** 2
            depth[disc] = np.minimum(depth[disc], int(round((z - 0.01) * 1000)))
            color[disc] = (200, 150, 120)
    return RGBDFrame(depth, color, intr, "frame")


def oracle(noise_mm: float = 0.0):
    """The tracker with oracle networks (tracker/oracle.py) at the 160x120 frame, no 2D noise."""
    t = oracle_tracker(TrackerConfig(fit=FitConfig(calibration="off")), frame=(160, 120), crop=64,
                       noise_mm=noise_mm, noise_px=0.0, outliers=0.0)  # fmt: skip
    t.oracle.intrinsics = SR300_DEPTH
    return t


def test_pipeline_with_oracle_networks_tracks_the_ground_truth():
    """Every coordinate step of the pipeline (resize 640 -> 160, root pixel and 5x5 depth, crop,
    back-projection, 2D maxima back to the frame, the fit) together: with exact network outputs
    the tracked joints land on the truth within the fit's and the pixel grid's error."""
    gt = motion(12)
    tracker = oracle()
    errs, errs2d = [], []
    for t in range(len(gt)):
        tracker.oracle.truth = gt[t]
        r = tracker.step(render_frame(gt[t], SR300_DEPTH))
        assert not r.lost, r.message
        errs.append(np.linalg.norm(r.joints_3d - gt[t], axis=-1).mean() * 1000)
        errs2d.append(np.linalg.norm(r.joints_2d - project(gt[t], SR300_DEPTH), axis=-1).mean())
        assert r.root_confident
    assert np.mean(errs) < 6.0, errs  # the default skeleton vs the true one, 2D at 160x120 px
    assert np.mean(errs2d) < 6.0, errs2d  # px at 640x480


def test_lost_frames_name_the_frame_and_tracking_recovers():
    gt = motion(8)
    tracker = oracle()
    tracker.oracle.truth = gt[0]
    assert not tracker.step(render_frame(gt[0], SR300_DEPTH)).lost
    empty = RGBDFrame(np.zeros((480, 640), np.uint16), np.zeros((480, 640, 3), np.uint8), SR300_DEPTH, "f1")
    r = tracker.step(empty)
    assert r.lost and "f1" in r.message and "no valid depth" in r.message
    nan = RGBDFrame(np.full((480, 640), np.nan), None, SR300_DEPTH, "f2")
    r = tracker.step(nan)
    assert r.lost and "f2" in r.message
    tracker.oracle.truth = None  # the hand left the view: HALNet finds nothing
    r = tracker.step(render_frame(gt[3], SR300_DEPTH, hand=False))
    assert r.lost and "no hand" in r.message
    tracker.oracle.truth = gt[4]
    back = tracker.step(render_frame(gt[4], SR300_DEPTH))
    assert not back.lost and np.linalg.norm(back.joints_3d - gt[4], axis=-1).mean() < 0.01
    bad_size = RGBDFrame(np.zeros((480, 640), np.uint16), None, SR300_DEPTH.scaled(320, 240), "f5")
    assert "640x480" in tracker.step(bad_size).message


# ---------------------------------------------------------------------------------------------
# inputs and checkpoints
# ---------------------------------------------------------------------------------------------
def write_egodexter(root, frames: int = 3, tips_in_color_frame: bool = True):
    """A sequence folder in EgoDexter's published layout (DESIGN.md 4) with known fingertips."""
    import cv2

    from generator.dataset.calibration import Rig

    seq = root / "data" / "Desk"
    for sub in ("color", "depth", "color_on_depth"):
        (seq / sub).mkdir(parents=True)
    gt = motion(frames)
    lines2, lines3 = [], []
    t = np.asarray(Rig.sr300(640, 480).t)
    for i in range(frames):
        f = render_frame(gt[i], SR300_DEPTH)
        cv2.imwrite(str(seq / "depth" / f"image_{i:05d}_depth.png"), f.depth_mm)
        cv2.imwrite(str(seq / "color_on_depth" / f"image_{i:05d}_color_on_depth.png"), f.color)
        cv2.imwrite(str(seq / "color" / f"image_{i:05d}_color.png"), f.color)
        tips = gt[i][TIPS]
        uv = project(tips, SR300_DEPTH)
        pub = (tips + t) if tips_in_color_frame else tips
        miss = i == 1  # frame 1: the little finger not annotated
        lines2.append(
            "".join("-1,-1;" if (miss and k == 4) else f"{u:.2f},{v:.2f};" for k, (u, v) in enumerate(uv))
        )
        lines3.append(
            "".join(
                "0,0,0;" if (miss and k == 4) else f"{x:.3f},{y:.3f},{z:.3f};"
                for k, (x, y, z) in enumerate(pub * 1000)
            )
        )
    (seq / "annotation.txt").write_text("\n".join(lines2) + "\n")
    (seq / "annotation.txt_3D.txt").write_text("\n".join(lines3) + "\n")
    return gt


def test_egodexter_layout_is_read_and_its_tip_frame_found(tmp_path):
    from tracker.evaluate import tips_frame
    from tracker.sources import detect_kind, open_sequences

    gt = write_egodexter(tmp_path)
    assert detect_kind(tmp_path) == "egodexter"
    (seq,) = open_sequences(tmp_path)
    items = list(seq)
    assert seq.name == "Desk" and len(items) == 3
    assert np.isnan(items[1].tips_3d[4]).all() and np.isfinite(items[1].tips_3d[:4]).all()
    t3 = np.stack([i.tips_3d for i in items])
    t2 = np.stack([i.tips_2d for i in items])
    frame, err = tips_frame(t3, t2)
    assert frame == "color" and err["color"] < 0.05 < err["depth"]
    np.testing.assert_allclose(t3[0] - np.array([0.0247, -0.0000471401, 0.00372045]), gt[0][TIPS], atol=2e-6)


def test_checkpoint_errors_name_the_file(tmp_path):
    with pytest.raises(NetworkError, match="not found"):
        load_network(tmp_path / "none.pt", "halnet")
    broken = tmp_path / "broken.pt"
    broken.write_bytes(b"not a checkpoint")
    with pytest.raises(NetworkError, match="broken.pt"):
        load_network(broken, "halnet")


def test_heatmap_maxima_read_heatmaps_as_training_does():
    """The tracker's OpenCV read-out against training's torch one (`crop.heatmap_peaks`)."""
    import cv2
    import torch

    from tracker.pipeline import heatmap_maxima

    rng = np.random.default_rng(4)
    for J, (h, w), (H, W) in ((21, (16, 16), (128, 128)), (1, (15, 20), (120, 160)), (6, (8, 8), (64, 64))):
        maps = np.stack(
            [cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), 1.0) for _ in range(J)]
        )
        uv, values = heatmap_maxima(maps, H, W)
        ref = C.heatmap_peaks(torch.from_numpy(maps)[None], H, W)[0].numpy()
        np.testing.assert_array_equal(uv, ref)
        up = torch.nn.functional.interpolate(torch.from_numpy(maps)[None], size=(H, W), mode="bicubic")[0]
        np.testing.assert_allclose(values, up.flatten(1).max(1).values.numpy(), atol=1e-6)
