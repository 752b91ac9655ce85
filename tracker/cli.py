"""`synthhands track`: the reference tracker on recorded RGB-D.

    synthhands track INPUT --halnet CKPT --jornet CKPT --out DIR [--backend torch|onnx]
        [--sequence REGEX] [--max-frames N] [--config tracker.yaml] [--set fit.mode=3d]
        [--kind auto|dataset|synthhands|egodexter|bag] [--tips auto|depth|color] [--no-video]

INPUT: a data set of ours, a SynthHands- or EgoDexter-layout folder, or a RealSense .bag
(generator/sensor/realsense_bag.py). Writes per sequence DIR/<sequence>/ (tracker/run.py) and
DIR/summary.json; prints one line per sequence (errors where the input has ground truth).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from generator.config import ConfigError, from_dict, load_config, merge, parse_override
from tracker.backends import NetworkError
from tracker.config import TrackerConfig
from tracker.sources import SourceError, open_sequences


def add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", help="data set, SynthHands or EgoDexter folder, or .bag")
    p.add_argument("--halnet", help="HALNet checkpoint (synthhands train halnet)")
    p.add_argument("--jornet", help="JORNet checkpoint (synthhands train jornet)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--backend", choices=("torch", "onnx"), help="network backend (default: the config's)")
    p.add_argument("--threads", type=int, help="network threads (default: the config's)")
    p.add_argument("--sequence", help="only sequences whose name matches this regular expression")
    p.add_argument("--max-frames", type=int, default=0, help="at most N frames per sequence (0 = all)")
    p.add_argument("--config", help="tracker config YAML (tracker/config.py)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config value")
    p.add_argument("--kind", default="auto", choices=("auto", "dataset", "synthhands", "egodexter", "bag"))
    p.add_argument(
        "--tips",
        default="auto",
        choices=("auto", "depth", "color"),
        help="EgoDexter: camera frame of the 3D fingertips (auto: the one their 2D annotations agree with)",
    )


def tracker_config(args) -> TrackerConfig:
    overrides: dict = {}
    for item in args.set:
        overrides = merge(overrides, parse_override(item))
    if args.backend:
        overrides = merge(overrides, {"backend": args.backend})
    if args.threads is not None:
        overrides = merge(overrides, {"threads": args.threads})
    if args.config:
        return load_config(args.config, TrackerConfig, overrides)
    return from_dict(TrackerConfig, overrides, source="--set")


def prepare(args):
    """(config, sequences, output folder) of a `track` / `eval-tracker` command line; raises
    ConfigError / SourceError naming what is wrong."""
    config = tracker_config(args)
    seqs = open_sequences(args.input, args.kind, args.sequence)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    return config, seqs, out


def fmt(v) -> str:
    return "-" if v is None or v != v else f"{v:.1f}"


def describe(m: dict | None) -> str:
    if not m:
        return "(no ground truth)"
    parts = [f"lost {100 * m['lost_share']:.0f} %"]
    for k, unit in (
        ("joints_3d_mm", "mm 3D"),
        ("tips_3d_mm", "mm tips 3D"),
        ("joints_2d_px", "px 2D"),
        ("tips_jitter_mm", "mm/frame tip jitter"),
    ):
        if k in m:
            parts.append(f"{fmt(m[k])} {unit}")
    return ", ".join(parts)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="synthhands track", description=__doc__.split("\n\n")[0])
    add_common(p)
    p.add_argument("--no-video", action="store_true", help="skip overlay.mp4 (the sheet is still written)")
    args = p.parse_args(argv)
    if not (args.halnet and args.jornet):
        p.error("give --halnet and --jornet checkpoints")
    from tqdm import tqdm

    from tracker.pipeline import Tracker
    from tracker.run import track_sequence

    try:
        config, seqs, out = prepare(args)
        tracker = Tracker.from_checkpoints(args.halnet, args.jornet, config, cache_dir=out / "onnx")
    except (ConfigError, SourceError, NetworkError) as err:
        print(f"synthhands track: {err}", file=sys.stderr)
        return 2
    summary, failed = {}, 0
    total = sum(min(len(s), args.max_frames) if args.max_frames else len(s) for s in seqs) or None
    with tqdm(total=total, unit="frame", disable=None, file=sys.stderr) as bar:
        for seq in seqs:
            try:
                res = track_sequence(
                    tracker, seq, out, video=not args.no_video, max_frames=args.max_frames, progress=bar,
                    tips=args.tips,
                )  # fmt: skip
            except SourceError as err:
                tqdm.write(f"synthhands track: {err}", file=sys.stderr)
                failed += 1
                continue
            m = res["metrics"]
            summary[seq.name] = {k: v for k, v in (m or {}).items() if not k.startswith("_")}
            summary[seq.name]["frames"] = int(len(res["track"]["lost"]))
            tqdm.write(f"{seq.name}: {len(res['track']['lost'])} frames; {describe(m)}", file=sys.stderr)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(f"wrote {out}/ ({len(seqs) - failed} sequences)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
