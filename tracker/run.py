"""Track sequences and write what a user keeps: per sequence `track.npz` (arrays over frames),
`frames.jsonl` (one JSON line per frame), `overlay.mp4`, `sheet.jpg` and, where the input has
ground truth, `metrics.json`; over all sequences `summary.json`.

track.npz: names (T,), lost (T,) bool, joints_3d (T, 21, 3) m (depth camera), joints_2d (T, 21, 2)
px, raw_joints_3d (T, 21, 3) m (JORNet before the fit), theta (T, 26) (NaN without a fit),
confidence (T, 21), root_uv (T, 2) px, root_z (T,) m, root_confident (T,) bool, root_peak (T,),
timings_ms (T, len(STAGES) + 1): the stages of `tracker.pipeline.STAGES`, then the total.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from generator.dataset.calibration import project
from tracker.evaluate import sequence_metrics, tips_frame, to_depth_frame
from tracker.overlay import VideoOut, compose, write_sheet
from tracker.pipeline import STAGES, RGBDFrame, Tracker, TrackResult
from tracker.sources import Sequence

SHEET_TILES = 12


def _safe(name: str) -> str:
    return name.replace("/", "__")


def _finite(x):
    """Nested lists with NaN as None (JSON has no NaN)."""
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return None if isinstance(x, float) and not np.isfinite(x) else x


def _jsonable(r: TrackResult) -> dict:
    f = lambda a: None if a is None else _finite(np.round(np.asarray(a, float), 6).tolist())  # noqa: E731
    return {
        "name": r.name,
        "lost": r.lost,
        "message": r.message,
        "joints_3d": f(r.joints_3d) if not r.lost else None,
        "joints_2d": f(r.joints_2d) if not r.lost else None,
        "theta": f(r.theta),
        "confidence": f(r.confidence),
        "root_uv": f(r.root_uv),
        "root_z": r.root_z if np.isfinite(r.root_z) else None,
        "root_confident": r.root_confident,
        "timings_ms": {k: round(v * 1000, 3) for k, v in r.timings.items()},
    }


def track_sequence(
    tracker: Tracker,
    seq: Sequence,
    out: Path | None,
    *,
    video: bool = True,
    max_frames: int = 0,
    progress=None,
    tips: str = "auto",
) -> dict:
    """Track one sequence from its first frame; returns {"track": arrays, "gt": ..., "metrics": ...}."""
    tracker.reset()
    results, gts, tips3, tips2, names, intr = [], [], [], [], [], None
    folder = None
    if out is not None:
        folder = Path(out) / _safe(seq.name)
        folder.mkdir(parents=True, exist_ok=True)
    writer = VideoOut(folder / "overlay.mp4") if folder is not None and video else None
    lines = open(folder / "frames.jsonl", "w") if folder is not None else None  # noqa: SIM115
    tiles, total = [], len(seq) if not max_frames else min(len(seq), max_frames)
    pick = set(np.linspace(0, max(total - 1, 0), SHEET_TILES).round().astype(int).tolist())
    try:
        # the hint reads the size of the latest frame when the stream breaks off (late binding wanted)
        for t, item in enumerate(_frames(seq, intr_hint=lambda: intr)):  # noqa: B023
            if max_frames and t >= max_frames:
                break
            if item.error:
                if intr is not None:  # draw the unreadable frame at the sequence's size
                    blank = np.zeros((intr.height, intr.width), np.uint16)
                    item.frame = RGBDFrame(blank, None, intr, item.frame.name)
                r = tracker._lost(item.frame, item.error)
            else:
                oracle = getattr(tracker, "oracle", None)
                if oracle is not None:  # oracle networks answer with this frame's ground truth
                    oracle.truth, oracle.intrinsics = item.joints_3d, item.frame.intrinsics
                r = tracker.step(item.frame)
            intr = item.frame.intrinsics
            results.append(r)
            names.append(item.frame.name)
            gts.append(item.joints_3d)
            tips3.append(item.tips_3d)
            tips2.append(item.tips_2d)
            if lines is not None:
                lines.write(json.dumps(_jsonable(r), allow_nan=False) + "\n")
            if writer is not None or t in pick:
                gt2d = project(item.joints_3d, intr) if item.joints_3d is not None else None
                img = compose(item.frame, r, gt2d, item.joints_3d)
                if writer is not None:
                    writer.write(img)
                if t in pick:
                    tiles.append(img)
            if progress is not None:
                progress.update(1)
    finally:
        if lines is not None:
            lines.close()
        if writer is not None:
            writer.close()
    track = stack_results(results, names)
    gt, chosen = {}, None
    if gts and all(g is not None for g in gts):
        gt["joints_3d"] = np.stack(gts)
    elif tips3 and all(g is not None for g in tips3):
        t3, t2 = np.stack(tips3), np.stack(tips2)
        chosen, reproj = tips_frame(t3, t2, intr) if tips == "auto" else (tips, {})
        gt.update(tips_3d=to_depth_frame(t3, chosen, intr), tips_2d=t2)
    metrics = sequence_metrics(track, gt, intr) if gt else None
    if metrics is not None and chosen:
        metrics["tips_frame"] = chosen
        if tips == "auto":
            metrics["tips_reprojection_px"] = reproj
    if folder is not None:
        np.savez_compressed(folder / "track.npz", **track)
        if tiles:
            write_sheet(folder / "sheet.jpg", tiles)
        if metrics is not None:
            public = {k: v for k, v in metrics.items() if not k.startswith("_")}
            (folder / "metrics.json").write_text(json.dumps(public, indent=1))
    return {"name": seq.name, "track": track, "gt": gt, "metrics": metrics}


def _frames(seq: Sequence, intr_hint):
    """The sequence's frames; a stream that breaks off (a truncated recording) ends with one lost
    frame that says why, instead of an exception."""
    from tracker.sources import SequenceFrame, SourceError

    it = iter(seq)
    while True:
        try:
            item = next(it)
        except StopIteration:
            return
        except SourceError as err:
            intr = intr_hint()
            if intr is None:
                raise
            yield SequenceFrame(RGBDFrame(np.zeros((intr.height, intr.width), np.uint16), None, intr,
                                          f"{seq.name}/end"), error=str(err))  # fmt: skip
            return
        yield item


def stack_results(results: list[TrackResult], names: list[str]) -> dict:
    T = len(results)
    theta = np.full((T, 26), np.nan)
    for i, r in enumerate(results):
        if r.theta is not None:
            theta[i] = r.theta
    timings = np.array([[r.timings.get(s, np.nan) for s in (*STAGES, "total")] for r in results]) * 1000.0
    return {
        "names": np.array(names),
        "lost": np.array([r.lost for r in results], bool),
        "joints_3d": np.stack([r.joints_3d for r in results]) if T else np.zeros((0, 21, 3)),
        "joints_2d": np.stack([r.joints_2d for r in results]) if T else np.zeros((0, 21, 2)),
        "raw_joints_3d": np.stack([r.raw_joints_3d for r in results]) if T else np.zeros((0, 21, 3)),
        "theta": theta,
        "confidence": np.stack([r.confidence for r in results]) if T else np.zeros((0, 21)),
        "root_uv": np.stack([r.root_uv for r in results]) if T else np.zeros((0, 2)),
        "root_z": np.array([r.root_z for r in results]),
        "root_peak": np.array([r.root_peak for r in results]),
        "root_confident": np.array([r.root_confident for r in results], bool),
        "timings_ms": timings.reshape(T, len(STAGES) + 1),
    }
