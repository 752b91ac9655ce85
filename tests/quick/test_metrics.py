"""The evaluation metrics on hand-made cases: values, not only counts."""

import numpy as np
import pytest

from generator.dataset.calibration import SR300_DEPTH, project
from tracker.evaluate import jitter_mm, pooled, sequence_metrics
from training.ablation_report import _fig, _verdict
from training.evaluate import pck, summary


def test_pck_and_summary_of_known_errors():
    e = np.array([0.5, 1.5, np.nan, 3.0])
    np.testing.assert_allclose(pck(e, np.array([0.0, 1.0, 2.0, 3.0])), [0, 1 / 3, 2 / 3, 1])
    s = summary(e)
    assert s["n"] == 3 and s["mean"] == pytest.approx(5 / 3) and s["median"] == 1.5
    assert s["std"] == pytest.approx(np.std([0.5, 1.5, 3.0]))


def test_jitter_is_the_velocity_error():
    gt = np.cumsum(np.full((6, 5, 3), 0.004), axis=0)  # moving at 4 mm per axis and frame
    assert jitter_mm(gt + 0.02, gt) == pytest.approx(0.0, abs=1e-9)  # a constant offset is no jitter
    shake = gt.copy()
    shake[::2, :, 0] += 0.001  # +1 mm on every other frame: velocity off by 1 mm each frame
    assert jitter_mm(shake, gt) == pytest.approx(1.0)


def test_sequence_metrics_of_a_known_track():
    gt = np.tile(np.linspace(0, 0.1, 21)[:, None] * [1, 0, 0] + [0, 0, 0.5], (4, 1, 1))
    track_3d = gt + [0.0, 0.0, 0.010]  # 10 mm behind
    track = {
        "joints_3d": track_3d,
        "joints_2d": project(track_3d.reshape(-1, 3), SR300_DEPTH).reshape(4, 21, 2),
        "lost": np.array([False, True, False, False]),
        "root_z": np.array([0.48, 0.0, 0.48, 0.49]),
    }
    m = sequence_metrics(track, {"joints_3d": gt}, SR300_DEPTH)
    assert m["lost_share"] == 0.25 and m["frames"] == 4
    assert m["joints_3d_mm"] == pytest.approx(10.0) and m["tips_3d_mm"] == pytest.approx(10.0)
    assert m["root_dz_mm"] == pytest.approx((-20 - 20 - 10) / 3)
    assert m["tips_jitter_mm"] == pytest.approx(0.0, abs=1e-9)
    p = pooled([m, m])
    assert p["3d_mm"]["n"] == 2 * 3 * 21 and p["lost_share"] == 0.25


def test_ablation_verdicts():
    assert _verdict([2.0, 2.2], [3.0, 3.1]) == "holds"
    assert _verdict([3.0, 3.1], [2.0, 2.2]) == "does not hold"
    assert _verdict([2.0, 2.6], [2.3, 2.4]) == "within noise"  # 0.05 apart, half-ranges 0.3
    assert _verdict([2.0], [3.0]) == "holds (one seed: no spread)"
    assert _verdict([], [3.0]) == "not measured"
    assert _fig([2.0, 3.0], "px") == "2.50 px (2.00-3.00)" and _fig([1.5], "mm") == "1.50 mm"
