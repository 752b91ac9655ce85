"""`synthhands validate DIR`: prove a data set folder is complete and every sample is sane.

Checks, in order:
  1. manifest.json reads and does not mark the build incomplete; every shard it lists exists
     with a sidecar that agrees (size, sha256, sample count); no unlisted tar, no leftover temp
     file, nothing else in shards/ and raw/;
  2. every tar re-hashes to its sha256 (on a mismatch the per-sample hashes in the sidecar name
     the damaged samples);
  3. every tar reads to its end, with the keys the sidecar lists, in that order;
  4. every sample decodes, and its annotation is in range (`sample_problems`);
  5. its labels agree with its pixels (`pixel_label_problems`): every joint labelled visible
     projects onto its own part in the mask (the hand; the wrist may show the arm) and the
     sensor depth there lies in front of it by no more than the hand's local thickness.
Each problem is printed as `PROBLEM <file> [<key>]: <what>`; exit status 1 if there is any.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np

import handmodel
from generator.compositing import labels
from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.annotation import Annotation
from generator.dataset.calibration import SR300_DEPTH_RANGE_M
from generator.dataset.layers import MASK_FOREARM, MASK_HAND, MASK_LABELS, LayerError, validate_layers

DEPTH_RANGE_MM = tuple(round(v * 1000) for v in SR300_DEPTH_RANGE_M)
"""A valid depth pixel lies inside the SR300 range, an invalid one is 0."""

FK_TOLERANCE_M = 0.001
"""joints_3d must equal forward_kinematics(theta) within this (m); theta_world likewise."""

_VECTOR_FIELDS = {"theta": 26, "theta_world": 26, "bone_lengths": 20, "shape_scale": 3}


def _matrix(ann: dict, name: str, shape: tuple[int, ...], problems: list[str]) -> np.ndarray | None:
    try:
        a = np.asarray(ann[name], dtype=np.float64)
    except (TypeError, ValueError):
        problems.append(f"{name} is not numeric")
        return None
    if a.shape != shape:
        problems.append(f"{name} has shape {a.shape}, expected {shape}")
        return None
    if not np.all(np.isfinite(a)):
        problems.append(f"{name} holds NaN or inf")
        return None
    return a


def _intrinsics(ann: dict, name: str, problems: list[str]) -> dict | None:
    intr = ann.get(name)
    keys = ("fx", "fy", "cx", "cy", "width", "height")
    if not isinstance(intr, dict) or any(not isinstance(intr.get(k), int | float) for k in keys):
        problems.append(f"{name} must hold numbers {', '.join(keys)}")
        return None
    if intr["fx"] <= 0 or intr["fy"] <= 0 or intr["width"] < 1 or intr["height"] < 1:
        problems.append(f"{name} has non-positive focal length or size: {intr}")
        return None
    return intr


def _rigid(T: np.ndarray, name: str, problems: list[str]) -> bool:
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-4) or abs(np.linalg.det(R) - 1) > 1e-4:
        problems.append(f"{name} is not a rigid transform (rotation not orthonormal)")
        return False
    if not np.allclose(T[3], [0, 0, 0, 1], atol=1e-9):
        problems.append(f"{name} last row is {T[3].tolist()}, expected [0, 0, 0, 1]")
        return False
    return True


def annotation_problems(ann: dict, tol_px: float = 1.0, raw: bool = False) -> list[str]:
    """Range and consistency checks of one annotation; [] when it is sane."""
    problems: list[str] = []
    missing = [k for k in Annotation.required_fields(raw) if k not in ann]
    if missing:
        return [f"annotation lacks {', '.join(missing)}"]
    j3 = _matrix(ann, "joints_3d", (21, 3), problems)
    j2 = _matrix(ann, "joints_2d", (21, 2), problems)
    vec = {k: _matrix(ann, k, (n,), problems) for k, n in _VECTOR_FIELDS.items()}
    intr = _intrinsics(ann, "intrinsics", problems)
    _intrinsics(ann, "color_intrinsics", problems)
    ext = _matrix(ann, "extrinsics", (4, 4), problems)
    cfd = _matrix(ann, "color_from_depth", (4, 4), problems)
    for name, T in (("extrinsics", ext), ("color_from_depth", cfd)):
        if T is not None:
            _rigid(T, name, problems)
    if ann["object_pose"] is not None:
        pose = _matrix(ann, "object_pose", (4, 4), problems)
        if pose is not None:
            _rigid(pose, "object_pose", problems)
    vis = ann["visible"]
    if not (isinstance(vis, list) and len(vis) == 21 and all(isinstance(v, bool) for v in vis)):
        problems.append("visible must be a list of 21 booleans")
    if ann["side"] not in ("left", "right"):
        problems.append(f"side is {ann['side']!r}, expected 'left' or 'right'")
    if ann["sex"] not in ("female", "male"):
        problems.append(f"sex is {ann['sex']!r}, expected 'female' or 'male'")
    for name in ("bone_lengths", "shape_scale"):
        if vec[name] is not None and np.any(vec[name] <= 0):
            problems.append(f"{name} must be positive")
    if j3 is not None and np.any(j3[:, 2] <= 0):
        bad = [handmodel.JOINT_NAMES[i] for i in np.flatnonzero(j3[:, 2] <= 0)]
        problems.append(f"joints behind the camera (z <= 0): {', '.join(bad)}")
    elif j3 is not None and j2 is not None and intr is not None:
        uv = np.stack(
            [intr["fx"] * j3[:, 0] / j3[:, 2] + intr["cx"], intr["fy"] * j3[:, 1] / j3[:, 2] + intr["cy"]], -1
        )
        err = np.linalg.norm(uv - j2, axis=1)
        if err.max() > tol_px:
            j = int(err.argmax())
            problems.append(
                f"joints_2d disagrees with the projection of joints_3d by {err.max():.2f} px "
                f"(joint {handmodel.JOINT_NAMES[j]}; tolerance {tol_px} px)"
            )
    if not problems:
        problems += _kinematics_problems(ann, j3, vec, ext)
    return problems


def _kinematics_problems(ann: dict, j3, vec: dict, ext) -> list[str]:
    """joints_3d == FK(theta); FK(theta_world) mapped by the extrinsics == joints_3d."""
    kw = dict(side=ann["side"], shape_scale=vec["shape_scale"])
    fk = handmodel.forward_kinematics(vec["theta"], vec["bone_lengths"], **kw)
    out = []
    err = np.linalg.norm(fk - j3, axis=1).max()
    if err > FK_TOLERANCE_M:
        out.append(f"joints_3d differ from forward_kinematics(theta) by {err * 1000:.2f} mm")
    fkw = handmodel.forward_kinematics(vec["theta_world"], vec["bone_lengths"], **kw)
    cam = fkw @ ext[:3, :3].T + ext[:3, 3]
    err = np.linalg.norm(cam - j3, axis=1).max()
    if err > FK_TOLERANCE_M:
        out.append(f"theta_world through the extrinsics misses joints_3d by {err * 1000:.2f} mm")
    return out


def image_problems(images: dict[str, np.ndarray], ann: dict) -> list[str]:
    """Entries present with the right dtype, sizes matching the intrinsics, depth and mask ranges."""
    problems = []
    for name in codec.REQUIRED_IMAGES:
        if name not in images:
            problems.append(f"entry {name}.png missing")
            continue
        try:
            codec.check_image(name, images[name], ann.get("key", "?"))
        except codec.SampleError as err:
            problems.append(str(err))
    if problems:
        return problems
    intr, cintr = ann.get("intrinsics") or {}, ann.get("color_intrinsics") or {}
    hw = (intr.get("height"), intr.get("width"))
    for name in ("color_on_depth", "depth", "mask"):
        if images[name].shape[:2] != hw:
            problems.append(f"{name}.png is {images[name].shape[:2]}, intrinsics say {hw} (height, width)")
    chw = (cintr.get("height"), cintr.get("width"))
    if images["color"].shape[:2] != chw:
        problems.append(f"color.png is {images['color'].shape[:2]}, color_intrinsics say {chw}")
    depth = images["depth"]
    lo, hi = DEPTH_RANGE_MM
    bad = (depth != 0) & ((depth < lo) | (depth > hi))
    if bad.any():
        problems.append(
            f"depth.png: {int(bad.sum())} pixels outside {lo}-{hi} mm and not 0 (max {depth.max()})"
        )
    if images["mask"].max() > max(MASK_LABELS):
        problems.append(f"mask.png holds label {int(images['mask'].max())} (labels are 0..3)")
    return problems


def layer_problems(
    layers: dict[str, np.ndarray], ann: dict | None, entry: str = codec.RAW_LAYERS
) -> list[str]:
    """What is wrong with one entry's render layers; with `ann`, also their size against its
    intrinsics."""
    try:
        layers = validate_layers(layers)
    except LayerError as err:
        return [f"{entry}: {err}"]
    if ann is None:
        return []
    intr = ann.get("intrinsics") or {}
    hw = (intr.get("height"), intr.get("width"))
    if layers["depth"].shape[:2] != hw:
        return [f"{entry} depth is {layers['depth'].shape[:2]}, intrinsics say {hw}"]
    return []


DEPTH_NOISE_M = 0.008
"""Sensor noise and quantisation allowed on top of the hand's thickness (m)."""


def pixel_label_problems(images: dict[str, np.ndarray], ann: dict) -> list[str]:
    """Visible joints against the mask and the sensor depth at their pixels ([] when they agree).

    Uses the window of `generator.compositing.labels` (4 mm at the joint's depth): a visible joint
    needs its own label (hand; hand or arm for the wrist) in the window and, where its pixel lies
    inside that label (its 3 x 3 neighbourhood of that label with valid sensor depth), a depth
    there between the joint's depth minus the local thickness (`labels.DEPTH_SLACK_M`) and the
    joint's depth (both give or take `DEPTH_NOISE_M`). Silhouette pixels (a tip at the end of its
    finger, the sensor's flying pixels) and pixels without depth (the projector's shadow of a
    nearer finger, a dropout) are not judged by depth."""
    try:
        j3 = np.asarray(ann["joints_3d"], float)
        j2 = np.asarray(ann["joints_2d"], float)
        fx = float(ann["intrinsics"]["fx"])
        visible = np.asarray(ann["visible"], bool)
    except (KeyError, TypeError, ValueError):
        return []  # annotation_problems names what is missing
    mask, depth = images["mask"], images["depth"].astype(np.float64) / 1000.0
    H, W = mask.shape
    problems = []
    for j in np.flatnonzero(visible):
        u, v = (int(x) for x in np.rint(j2[j]))
        z = j3[j, 2]
        if not (0 <= u < W and 0 <= v < H) or z <= 0:
            problems.append(
                f"joint {handmodel.JOINT_NAMES[j]} is labelled visible but lies outside the image"
            )
            continue
        r = int(np.clip(np.ceil(labels.WINDOW_M * fx / z - 1e-9), 1, labels.MAX_WINDOW_PX))
        win = slice(max(v - r, 0), v + r + 1), slice(max(u - r, 0), u + r + 1)
        own = np.isin(mask[win], (MASK_HAND, MASK_FOREARM) if j == 0 else (MASK_HAND,))
        if not own.any():
            shown = MASK_LABELS.get(int(mask[v, u]), "?")
            problems.append(
                f"joint {handmodel.JOINT_NAMES[j]} is labelled visible but the mask shows {shown} there"
            )
            continue
        near = slice(max(v - 1, 0), v + 2), slice(max(u - 1, 0), u + 2)
        inner = np.isin(mask[near], (MASK_HAND, MASK_FOREARM) if j == 0 else (MASK_HAND,)) & (depth[near] > 0)
        if not inner.all():
            continue
        d = float(np.median(depth[near]))
        lo, hi = z - labels.DEPTH_SLACK_M[j] - DEPTH_NOISE_M, z + DEPTH_NOISE_M
        if not lo <= d <= hi:
            problems.append(
                f"joint {handmodel.JOINT_NAMES[j]} is labelled visible at {z * 1000:.0f} mm but the depth "
                f"at its pixel is {d * 1000:.0f} mm"
            )
    return problems


def sample_problems(raw: dict, tol_px: float = 1.0) -> list[str]:
    """Decode one raw tar sample and list what is wrong with it."""
    is_raw = codec.RAW_LAYERS in raw
    try:
        data, ann = codec.decode_any(raw)
    except codec.SampleError as err:
        return [str(err)]
    problems = []
    if ann.get("key") != raw["__key__"]:
        problems.append(f"annotation key {ann.get('key')!r} differs from the sample key")
    problems += annotation_problems(ann, tol_px, raw=is_raw)
    if is_raw:
        problems += layer_problems(data, ann)
        try:
            color_layers = codec.decode_raw_color_layers(raw)
        except codec.SampleError as err:
            return problems + [str(err)]
        return problems + (
            [] if color_layers is None else layer_problems(color_layers, None, codec.RAW_COLOR_LAYERS)
        )
    image = image_problems(data, ann)
    return problems + image + ([] if image else pixel_label_problems(data, ann))


class Report:
    """Problem lines, printed as they are found (echo) or only collected (worker processes)."""

    def __init__(self, echo: bool = True):
        self.problems: list[str] = []
        self.echo = echo

    def add(self, where: str, what: str) -> None:
        line = f"PROBLEM {where}: {what}"
        self.problems.append(line)
        if self.echo:
            print(line, file=sys.stdout, flush=True)

    def extend(self, lines: list[str]) -> None:
        for line in lines:
            self.problems.append(line)
            if self.echo:
                print(line, file=sys.stdout, flush=True)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def check_folder(folder: Path, entries: list[dict], report: Report) -> list[tuple[Path, dict]]:
    """Files of shards/ or raw/ against the manifest entries. Returns (tar, sidecar) to read."""
    listed = {e["name"] for e in entries}
    present = {p.name for p in folder.iterdir()} if folder.is_dir() else set()
    for name in sorted(present):
        stem_ok = name in listed or (name.endswith(".json") and name[: -len(".json")] in listed)
        if not stem_ok:
            what = "leftover temp file of an interrupted write" if name.endswith(".partial") else "extra file"
            what += " (tar not listed in the manifest)" if name.endswith(".tar") else ""
            report.add(str(folder / name), what)
    todo = []
    for e in entries:
        tar = folder / e["name"]
        if not tar.is_file():
            report.add(str(tar), "shard listed in the manifest is missing")
            continue
        try:
            side = sh.read_sidecar(tar.with_name(tar.name + ".json"))
        except sh.ShardError as err:
            report.add(str(tar), str(err))
            continue
        for field in ("samples", "sha256", "size"):
            if e.get(field) != side[field]:
                report.add(str(tar), f"manifest {field}={e.get(field)!r}, sidecar {field}={side[field]!r}")
        size = tar.stat().st_size
        if size != side["size"]:
            report.add(str(tar), f"size {size} bytes, sidecar says {side['size']} (truncated or appended)")
        todo.append((tar, side))
    return todo


def check_shard(tar: Path, side: dict, report: Report, tol_px: float) -> int:
    """Hash, read and check every sample of one shard; returns the number of samples read."""
    digest_ok = _sha256(tar) == side["sha256"]
    if not digest_ok:
        report.add(str(tar), f"sha256 differs from the sidecar ({side['sha256'][:12]}...)")
    hashes = dict(zip(side["keys"], side.get("sample_sha256") or [None] * len(side["keys"])))
    keys_read: list[str] = []
    try:
        for raw in sh.iter_tar(tar):
            key = raw["__key__"]
            keys_read.append(key)
            where = f"{tar} [{key}]"
            if key not in hashes:
                report.add(where, "sample not listed in the sidecar")
            elif hashes[key] is not None and _sample_digest(raw) != hashes[key]:
                report.add(where, "sample bytes differ from the hash recorded at write time")
            for what in sample_problems(raw, tol_px):
                report.add(where, what)
    except sh.ShardError as err:
        nxt = _next_key(side["keys"], keys_read)
        report.add(str(tar) + (f" [{nxt}]" if nxt else ""), f"cannot read on: {err}")
    missing = [k for k in side["keys"] if k not in set(keys_read)]
    if missing:
        report.add(str(tar), f"{len(missing)} samples of the sidecar not in the tar, first {missing[0]!r}")
    elif keys_read != side["keys"]:
        report.add(str(tar), "samples are not in the order the sidecar lists")
    return len(keys_read)


def _shard_job(job: tuple[Path, dict, float]) -> tuple[list[str], int]:
    """check_shard in a worker process: (problem lines, samples read)."""
    tar, side, tol_px = job
    report = Report(echo=False)
    n = check_shard(tar, side, report, tol_px)
    return report.problems, n


def _next_key(keys: list[str], read: list[str]) -> str | None:
    return keys[len(read)] if len(read) < len(keys) else None


def _sample_digest(raw: dict) -> str:
    d = hashlib.sha256()
    for ext in sorted(e for e in raw if not e.startswith("__")):
        d.update(f"{ext}\0{len(raw[ext])}\0".encode())
        d.update(raw[ext])
    return d.hexdigest()


def validate(root: str | Path, tol_px: float = 1.0, quiet: bool = False, workers: int = 1) -> list[str]:
    """Validate a data set folder; returns the problem lines (also printed).

    workers > 1 checks shards in that many processes (results printed in shard order).
    """
    root = Path(root)
    report = Report()
    try:
        manifest = sh.read_manifest(root)
    except sh.ShardError as err:
        report.add(str(root / sh.MANIFEST), str(err))
        return report.problems
    for name in sorted(p.name for p in root.glob(".*.partial")):
        report.add(str(root / name), "leftover temp file of an interrupted write")
    jobs = []
    for folder, field in ((sh.SHARDS_DIR, "shards"), (sh.RAW_DIR, "raw_shards")):
        jobs += [(tar, side, tol_px) for tar, side in check_folder(root / folder, manifest[field], report)]
    total, shards = 0, len(jobs)
    if workers > 1 and len(jobs) > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(min(workers, len(jobs))) as pool:
            for lines, n in pool.map(_shard_job, jobs):
                report.extend(lines)
                total += n
    else:
        for tar, side, _ in jobs:
            total += check_shard(tar, side, report, tol_px)
    if manifest.get("samples") != sum(e.get("samples", 0) for e in manifest["shards"]):
        report.add(str(root / sh.MANIFEST), "'samples' is not the sum of the shards' sample counts")
    if not manifest["shards"]:
        report.add(str(root / sh.MANIFEST), "the data set has no shards")
    if manifest.get("complete") is False:  # written by `synthhands build` for a partial run
        expected = manifest.get("shards_expected", "?")
        report.add(
            str(root / sh.MANIFEST),
            f"the build is incomplete: {len(manifest['shards'])} of {expected} shards",
        )
    if not quiet:
        state = "OK" if not report.problems else f"{len(report.problems)} problem(s)"
        print(f"validate {root}: {shards} shards, {total} samples read: {state}")
    return report.problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="synthhands validate", description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="data set folder (holds manifest.json and shards/)")
    ap.add_argument("--tolerance-px", type=float, default=1.0, help="2D vs projected 3D tolerance (px)")
    ap.add_argument("--quiet", action="store_true", help="print problems only, no summary")
    ap.add_argument("--workers", type=int, default=1, help="check shards in this many processes")
    args = ap.parse_args(argv)
    if args.workers < 1:
        print("synthhands validate: --workers must be >= 1", file=sys.stderr)
        return 2
    if not Path(args.dir).is_dir():
        print(f"synthhands validate: {args.dir}: not a folder", file=sys.stderr)
        return 2
    return 1 if validate(args.dir, args.tolerance_px, args.quiet, args.workers) else 0
