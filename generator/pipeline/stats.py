"""`synthhands stats DIR [--json OUT.json]`: counts and ranges of a data set.

Counts per camera, object, sex, side and scene; joint visibility rates (per joint and per
finger); depth ranges (valid-pixel fraction, percentiles of valid depth, hand depth from the
joints); samples per shard; mask label fractions.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

import handmodel
from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.layers import MASK_LABELS

DEPTH_HIST_EDGES_MM = np.arange(0, 1501, 10)
"""Histogram bins for the valid depth (10 mm); percentiles are read from it (10 mm resolution)."""


def _percentiles(hist: np.ndarray, edges: np.ndarray, qs=(1, 50, 99)) -> dict[str, float]:
    total = hist.sum()
    if total == 0:
        return {f"p{q}": None for q in qs}
    cdf = np.cumsum(hist) / total
    # the lower edge of the bin holding the quantile: within one bin width below the true value
    return {f"p{q}": float(edges[min(np.searchsorted(cdf, q / 100), len(edges) - 2)]) for q in qs}


def compute_stats(root: str | Path) -> dict:
    """One pass over the data set; the result is JSON-ready."""
    manifest = sh.read_manifest(root)
    counts = {k: Counter() for k in ("camera", "object", "sex", "side", "scene")}
    visible = np.zeros(21)
    hist = np.zeros(len(DEPTH_HIST_EDGES_MM) - 1, np.int64)
    labels = np.zeros(len(MASK_LABELS), np.int64)
    valid = pixels = n = 0
    depth_min, depth_max = np.inf, 0
    joint_z: list[float] = []
    for raw in sh.iter_samples(root, decode=False):
        images, ann = codec.decode_sample(raw)
        n += 1
        counts["camera"][ann["camera"]] += 1
        counts["object"][ann["object_id"] if ann["object_id"] is not None else "none"] += 1
        counts["sex"][ann["sex"]] += 1
        counts["side"][ann["side"]] += 1
        counts["scene"][raw["__key__"].split("/")[0]] += 1
        visible += np.asarray(ann["visible"], bool)
        d = images["depth"]
        v = d[d > 0]
        valid, pixels = valid + v.size, pixels + d.size
        if v.size:
            depth_min, depth_max = min(depth_min, int(v.min())), max(depth_max, int(v.max()))
            hist += np.histogram(v, DEPTH_HIST_EDGES_MM)[0]
        labels += np.bincount(images["mask"].ravel(), minlength=len(labels))[: len(labels)]
        joint_z += np.asarray(ann["joints_3d"])[:, 2].tolist()
    rate = visible / max(n, 1)
    fingers = {
        name: float(rate[list(js)].mean()) for name, js in zip(handmodel.FINGERS, handmodel.FINGER_JOINTS)
    }
    z = np.asarray(joint_z) if joint_z else np.zeros(1)
    return {
        "samples": n,
        "manifest_samples": manifest["samples"],
        "shards": {e["name"]: e["samples"] for e in manifest["shards"]},
        "raw_shards": {e["name"]: e["samples"] for e in manifest["raw_shards"]},
        **{f"per_{k}": dict(sorted(c.items())) for k, c in counts.items() if k != "scene"},
        "scenes": len(counts["scene"]),
        "visibility": {
            "all_joints": float(rate.mean()),
            "per_joint": {name: float(r) for name, r in zip(handmodel.JOINT_NAMES, rate)},
            "per_finger": fingers,
        },
        "depth_mm": {
            "valid_fraction": valid / max(pixels, 1),
            "min": None if depth_max == 0 else int(depth_min),
            "max": None if depth_max == 0 else int(depth_max),
            **_percentiles(hist, DEPTH_HIST_EDGES_MM),
        },
        "joint_depth_mm": {
            "min": float(z.min() * 1000),
            "mean": float(z.mean() * 1000),
            "max": float(z.max() * 1000),
        },
        "mask_fraction": {name: float(c / max(pixels, 1)) for name, c in zip(MASK_LABELS.values(), labels)},
    }


def format_stats(st: dict) -> str:
    lines = [f"samples: {st['samples']} in {len(st['shards'])} shards, {st['scenes']} scenes"]
    for k in ("per_camera", "per_object", "per_sex", "per_side"):
        lines.append(f"{k.replace('_', ' ')}: " + ", ".join(f"{n} {c}" for n, c in st[k].items()))
    sizes = list(st["shards"].values())
    lines.append(f"samples per shard: min {min(sizes)}, max {max(sizes)}" if sizes else "no shards")
    vis = st["visibility"]
    lines.append(f"joint visibility: {vis['all_joints']:.1%} overall; per finger: "
                 + ", ".join(f"{f} {r:.1%}" for f, r in vis["per_finger"].items()))  # fmt: skip
    lines.append("  per joint: " + " ".join(f"{j}:{r:.0%}" for j, r in vis["per_joint"].items()))
    d = st["depth_mm"]
    lines.append(f"depth: {d['valid_fraction']:.1%} valid pixels; valid range {d['min']}-{d['max']} mm; "
                 f"p1/p50/p99 {d['p1']}/{d['p50']}/{d['p99']} mm")  # fmt: skip
    j = st["joint_depth_mm"]
    lines.append(f"joint depth: {j['min']:.0f}-{j['max']:.0f} mm (mean {j['mean']:.0f})")
    lines.append("mask: " + ", ".join(f"{k} {v:.1%}" for k, v in st["mask_fraction"].items()))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="synthhands stats", description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="data set folder")
    ap.add_argument("--json", dest="json_out", help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    try:
        st = compute_stats(args.dir)
    except (sh.ShardError, codec.SampleError, KeyError) as err:
        print(f"synthhands stats: {err}", file=sys.stderr)
        return 1
    print(format_stats(st))
    if args.json_out:
        sh.write_json_atomic(args.json_out, st, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
