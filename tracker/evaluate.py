"""Tracking errors, the paper's way (Sec. 6).

EgoDexter protocol: the mean absolute 3D fingertip error (mm, Euclidean, no alignment) over the
annotated fingertips only, per sequence and over all frames; plus PCK curves. Our sequences and
SynthHands: all 21 joints in 3D (mm) and 2D (px of the input frame), and the fingertips.

Frames the tracker lost have no prediction: they are left out of the errors and counted
(`lost_share`), so a tracker cannot look better by dropping hard frames unnoticed.
Jitter: the mean frame-to-frame velocity error of the fingertips (mm per frame),
||(p_t - p_{t-1}) - (g_t - g_{t-1})||, over consecutive tracked frames. Root depth: the crop's
depth (the 5x5 sensor window at the tracked root) minus the root joint's depth (`root_dz_mm`).
"""

from __future__ import annotations

import numpy as np

import handmodel as hm
from generator.dataset.calibration import SR300_DEPTH, Rig, project
from handmodel import FINGERTIPS
from training.evaluate import MM_THRESHOLDS, PX_THRESHOLDS, pck, summary

TIPS = list(FINGERTIPS)


def _mean(e) -> float:
    e = np.asarray(e, float)
    e = e[np.isfinite(e)]
    return float(e.mean()) if e.size else float("nan")


def jitter_mm(pred: np.ndarray, gt: np.ndarray) -> float:
    """(T, K, 3) predicted and true points (NaN = missing) -> mean velocity error, mm per frame."""
    dv = (pred[1:] - pred[:-1]) - (gt[1:] - gt[:-1])
    return _mean(np.linalg.norm(dv, axis=-1) * 1000.0)


def joint_errors(pred3d, pred2d, gt3d, intr) -> dict:
    """(T, 21, 3) m, (T, 21, 2) px predictions and (T, 21, 3) m ground truth -> per-joint errors."""
    gt2d = project(gt3d.reshape(-1, 3), intr).reshape(gt3d.shape[:-1] + (2,))
    e3 = np.linalg.norm(pred3d - gt3d, axis=-1) * 1000.0
    e2 = np.linalg.norm(pred2d - gt2d, axis=-1)
    return {"3d_mm": e3, "2d_px": e2}


def tips_frame(tips_3d: np.ndarray, tips_2d: np.ndarray, intr=SR300_DEPTH) -> tuple[str, dict]:
    """Which camera frame EgoDexter's 3D tips are in, decided by the data: the frame ("depth" or
    "color") whose tips, projected with the depth intrinsics, land nearer the 2D annotations
    (depth pixels). Returns the choice and the median reprojection error (px) of both."""
    ok = np.isfinite(tips_3d).all(-1) & np.isfinite(tips_2d).all(-1)
    if not ok.any():
        return "depth", {}
    t = np.asarray(Rig.sr300(intr.width, intr.height).t)
    err = {}
    for name, pts in (("depth", tips_3d[ok]), ("color", tips_3d[ok] - t)):
        err[name] = float(np.median(np.linalg.norm(project(pts, intr) - tips_2d[ok], axis=-1)))
    return min(err, key=err.get), err


def to_depth_frame(tips_3d: np.ndarray, frame: str, intr=SR300_DEPTH) -> np.ndarray:
    if frame == "depth":
        return tips_3d
    return tips_3d - np.asarray(Rig.sr300(intr.width, intr.height).t)


def sequence_metrics(track: dict, gt: dict, intr) -> dict:
    """One sequence. track: joints_3d (T, 21, 3), joints_2d (T, 21, 2), lost (T,);
    gt: joints_3d (T, 21, 3) or tips_3d (T, 5, 3) [+ tips_2d] (NaN where missing)."""
    lost = np.asarray(track["lost"], bool)
    pred3d = np.where(lost[:, None, None], np.nan, track["joints_3d"])
    pred2d = np.where(lost[:, None, None], np.nan, track["joints_2d"])
    out = {"frames": int(len(lost)), "lost_share": float(lost.mean()) if len(lost) else 0.0}
    if gt.get("joints_3d") is not None:
        e = joint_errors(pred3d, pred2d, gt["joints_3d"], intr)
        out.update(
            joints_3d_mm=_mean(e["3d_mm"]),
            tips_3d_mm=_mean(e["3d_mm"][:, TIPS]),
            joints_2d_px=_mean(e["2d_px"]),
            tips_2d_px=_mean(e["2d_px"][:, TIPS]),
            tips_jitter_mm=jitter_mm(pred3d[:, TIPS], gt["joints_3d"][:, TIPS]),
        )
        # the crop's depth (the 5x5 sensor window at the tracked root) minus the root joint's depth
        dz = (np.where(lost, np.nan, track["root_z"]) - gt["joints_3d"][:, hm.ROOT, 2]) * 1000.0
        out["root_dz_mm"] = _mean(dz)
        out["root_dz_median_mm"] = float(np.nanmedian(dz)) if np.isfinite(dz).any() else float("nan")
        out["_errors"] = {
            "3d_mm": e["3d_mm"],
            "2d_px": e["2d_px"],
            "tips_3d_mm": e["3d_mm"][:, TIPS],
            "tips_2d_px": e["2d_px"][:, TIPS],
        }
    elif gt.get("tips_3d") is not None:
        tips = gt["tips_3d"]
        e3 = np.linalg.norm(pred3d[:, TIPS] - tips, axis=-1) * 1000.0
        out.update(
            tips_3d_mm=_mean(e3),
            annotated_tips=int(np.isfinite(e3).sum()),
            annotated_frames=int(np.isfinite(tips).all(-1).any(-1).sum()),
        )
        if gt.get("tips_2d") is not None:
            e2 = np.linalg.norm(pred2d[:, TIPS] - gt["tips_2d"], axis=-1)
            out["tips_2d_px"] = _mean(e2)
            out["_errors"] = {"tips_3d_mm": e3, "tips_2d_px": e2}
        else:
            out["_errors"] = {"tips_3d_mm": e3}
    return out


def pooled(metrics: list[dict]) -> dict:
    """Errors over all frames of all sequences (not the mean of the sequences' means)."""
    keys = {k for m in metrics for k in m.get("_errors", {})}
    out = {"frames": sum(m["frames"] for m in metrics)}
    lost = sum(m["lost_share"] * m["frames"] for m in metrics)
    out["lost_share"] = lost / max(out["frames"], 1)
    for k in sorted(keys):
        arrays = [m["_errors"][k].ravel() for m in metrics if k in m.get("_errors", {})]
        out[k] = summary(np.concatenate(arrays))
    return out


def pck_curves(metrics: list[dict]) -> dict:
    """PCK (fraction at or below each threshold) of the pooled errors: 3D in mm, 2D in px."""
    curves = {}
    for k in ("3d_mm", "tips_3d_mm", "2d_px"):
        arrays = [m["_errors"][k].ravel() for m in metrics if k in m.get("_errors", {})]
        if arrays:
            th = PX_THRESHOLDS if k.endswith("px") else MM_THRESHOLDS
            curves[k] = (th, pck(np.concatenate(arrays), th))
    return curves
