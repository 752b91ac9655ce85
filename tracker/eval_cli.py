"""`synthhands eval-tracker`: track sequences with ground truth and report the paper's errors.

    synthhands eval-tracker INPUT --halnet CKPT --jornet CKPT --out DIR [--ablation] [track's options]

EgoDexter (INPUT an EgoDexter folder): the mean absolute 3D fingertip error (mm, no alignment)
over the annotated fingertips, per sequence and over all of them, the paper's protocol (32.6 mm
in the paper). Our data sets and SynthHands: all joints and the fingertips in 3D (mm) and 2D
(px), and the fingertips' jitter. `--ablation` runs the kinematic ablation: no fit, 3D-only,
2D-only and 2D + 3D fits in SI units, and the 3D-only and 2D + 3D fits in mm units.

Writes DIR/metrics.json (per configuration: per sequence and pooled), DIR/table.csv, DIR/pck.png
(PCK curves of the pooled errors) and prints the table.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from dataclasses import replace

import numpy as np

from generator.config import ConfigError
from tracker.backends import NetworkError
from tracker.cli import add_common, prepare
from tracker.sources import SourceError

ABLATION = {
    "no fit (raw)": {"mode": "raw"},
    "3D fit (si)": {"mode": "3d"},
    "2D fit (si)": {"mode": "2d"},
    "2D+3D fit (si)": {"mode": "full"},
    "3D fit (mm)": {"mode": "3d", "units": "mm"},
    "2D+3D fit (mm)": {"mode": "full", "units": "mm"},
}
COLUMNS = [
    ("lost_share", "lost %", 100.0),
    ("joints_3d_mm", "3D mm", 1.0),
    ("tips_3d_mm", "tips 3D mm", 1.0),
    ("joints_2d_px", "2D px", 1.0),
    ("tips_2d_px", "tips 2D px", 1.0),
    ("tips_jitter_mm", "tip jitter mm/frame", 1.0),
]


def evaluate(tracker, seqs, max_frames: int, tips: str, progress=None) -> dict:
    from tracker.evaluate import pooled
    from tracker.run import track_sequence

    per = [
        track_sequence(tracker, s, None, video=False, max_frames=max_frames, progress=progress, tips=tips)
        for s in seqs
    ]
    metrics = [r["metrics"] for r in per if r["metrics"] is not None]
    if not metrics:
        raise SourceError(
            "the input has no ground truth (joints or annotated fingertips) to evaluate against"
        )
    overall = pooled(metrics)
    flat = {"lost_share": overall["lost_share"]}
    for key, src in (
        ("joints_3d_mm", "3d_mm"),
        ("tips_3d_mm", "tips_3d_mm"),
        ("joints_2d_px", "2d_px"),
        ("tips_2d_px", "tips_2d_px"),
    ):
        if src in overall:
            flat[key] = overall[src]["mean"]  # over all frames, not the mean of the sequences' means
    jitter = [m["tips_jitter_mm"] for m in metrics if np.isfinite(m.get("tips_jitter_mm", np.nan))]
    if jitter:
        flat["tips_jitter_mm"] = float(np.mean(jitter))
    return {
        "sequences": {
            r["name"]: {k: v for k, v in r["metrics"].items() if not k.startswith("_")}
            for r in per
            if r["metrics"] is not None
        },
        "overall": flat,
        "pooled": overall,
        "_metrics": metrics,
    }


def _oracle(seqs, config, noise_mm: float, noise_px: float):
    """Oracle networks at the paper's 320x240 frame (or the input's size when it is smaller)."""
    from tracker.oracle import oracle_tracker

    item = next(iter(seqs[0]))
    if item.joints_3d is None:
        raise SourceError(f"{seqs[0].name}: --oracle needs sequences with all 21 ground-truth joints")
    first = item.frame.intrinsics
    frame = (320, 240) if first.width >= 320 else (first.width, first.height)
    crop = 128 * frame[0] // 320
    return oracle_tracker(config, frame=frame, crop=crop, noise_mm=noise_mm, noise_px=noise_px)


def table(results: dict) -> str:
    cols = [c for c in COLUMNS if any(c[0] in r["overall"] for r in results.values())]
    head = ["configuration"] + [c[1] for c in cols]
    rows = [
        [name] + [("-" if r["overall"].get(k) is None else f"{r['overall'][k] * s:.1f}") for k, _, s in cols]
        for name, r in results.items()
    ]
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    line = lambda row: "  ".join(str(x).ljust(w) for x, w in zip(row, widths))  # noqa: E731
    return "\n".join([line(head), line(["-" * w for w in widths])] + [line(r) for r in rows])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="synthhands eval-tracker", description=__doc__.split("\n\n")[0])
    add_common(p)
    p.add_argument("--ablation", action="store_true", help="run the kinematic ablation (six fit settings)")
    p.add_argument(
        "--oracle", type=float, metavar="MM",
        help="instead of networks, the ground truth with this mean 3D error (tracker/oracle.py)",
    )  # fmt: skip
    p.add_argument("--oracle-px", type=float, default=1.0, help="oracle 2D noise per axis (network px)")
    args = p.parse_args(argv)
    if args.oracle is None and not (args.halnet and args.jornet):
        p.error("give --halnet and --jornet checkpoints, or --oracle MM")
    from tqdm import tqdm

    from tracker.evaluate import pck_curves
    from tracker.pipeline import Tracker
    from training.plots import pck_figure

    try:
        base, seqs, out = prepare(args)
        if args.oracle is not None:
            tracker = _oracle(seqs, base, args.oracle, args.oracle_px)
        else:
            tracker = Tracker.from_checkpoints(args.halnet, args.jornet, base, cache_dir=out / "onnx")
    except (ConfigError, SourceError, NetworkError) as err:
        print(f"synthhands eval-tracker: {err}", file=sys.stderr)
        return 2
    runs = ABLATION if args.ablation else {f"{base.fit.mode} fit ({base.fit.units})": {}}
    results = {}
    frames = sum(min(len(s), args.max_frames) if args.max_frames else len(s) for s in seqs)
    with tqdm(total=frames * len(runs) or None, unit="frame", disable=None, file=sys.stderr) as bar:
        for name, change in runs.items():
            tracker.config = replace(base, fit=replace(base.fit, **change))
            try:
                results[name] = evaluate(tracker, seqs, args.max_frames, args.tips, bar)
            except SourceError as err:
                print(f"synthhands eval-tracker: {err}", file=sys.stderr)
                return 2
    text = table(results)
    print(text)
    (out / "table.txt").write_text(text + "\n")
    with open(out / "table.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["configuration"] + [c[0] for c in COLUMNS])
        for name, r in results.items():
            w.writerow([name] + [r["overall"].get(c[0]) for c in COLUMNS])
    panels = []
    for key, title, xlabel, x_max in (
        ("tips_3d_mm", "fingertips, 3D", "error (mm)", 100),
        ("3d_mm", "all joints, 3D", "error (mm)", 100),
        ("2d_px", "all joints, 2D", "error (px)", 30),
    ):
        curves = [
            (name, *pck_curves(r["_metrics"])[key])
            for name, r in results.items()
            if key in pck_curves(r["_metrics"])
        ]
        if curves:
            panels.append({"title": title, "xlabel": xlabel, "x_max": x_max, "curves": curves})
    if panels:
        pck_figure(out / "pck.png", panels)
    public = {n: {k: v for k, v in r.items() if not k.startswith("_")} for n, r in results.items()}
    (out / "metrics.json").write_text(json.dumps(public, indent=1, default=float))
    print(f"wrote {out}/metrics.json, table.csv, pck.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
