"""Captured motion into our rig: read 21-joint sequences or BVH, calibrate bone lengths, fit.

Inputs (`read_joints`):
- a SynthHands folder: every `*_joint_pos.txt` below it (sorted), each 63 comma-separated
  floats, millimetres, depth-camera frame (DESIGN.md 4);
- a CSV file: one frame per line, 63 numbers (x, y, z per joint in SynthHands order), an optional
  leading frame-index column (64 numbers) and an optional header line;
- an NPZ file: array `joints` (T, 21, 3) (or its only array);
- a BVH file with finger joints (bvh.py).

Units: `units="m" | "mm" | "cm" | "auto"`. Auto reads the median wrist -> middle-MCP distance
(an adult's is 70-100 mm): 0.03-0.2 means metres, 30-200 millimetres, 3-20 centimetres;
anything else is an error. Given units that contradict the data (a 78 m palm) are an error too.

`retarget(joints)` calibrates the bone lengths (`handmodel.calibrate_bone_lengths`, the median
of every bone over the frames), fits every frame (`handmodel.fit`, batch mode with the temporal
term) and reports the per-frame error in mm. The theta stays in the input's frame (camera frame
for SynthHands folders); `MotionSequence.metadata['frame']` says so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import handmodel
from generator.motion.sequence import MotionSequence

UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001}
PALM_RANGE_M = (0.03, 0.2)
"""Plausible wrist -> middle MCP distances, metres."""


class RetargetInputError(ValueError):
    """Unreadable or implausible captured motion; the message names the file and the frame."""


def _check_frames(values: np.ndarray, source: str, what: str = "frame") -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    bad = ~np.isfinite(arr)
    if bad.any():
        frame = int(np.argwhere(bad)[0][0])
        raise RetargetInputError(f"{source}: {what} {frame}: NaN or infinite value")
    return arr


def _read_joint_pos_folder(folder: Path) -> tuple[np.ndarray, list[str]]:
    files = sorted(folder.rglob("*_joint_pos.txt"))
    if not files:
        raise RetargetInputError(f"{folder}: no *_joint_pos.txt files (SynthHands layout)")
    frames = []
    for f in files:
        text = f.read_text().replace("\n", ",")
        try:
            vals = [float(v) for v in text.split(",") if v.strip()]
        except ValueError as err:
            raise RetargetInputError(f"{f}: not comma-separated numbers ({err})") from err
        if len(vals) != 63:
            raise RetargetInputError(f"{f}: {len(vals)} numbers, expected 63 (21 joints x 3)")
        frames.append(vals)
    arr = np.array(frames).reshape(-1, 21, 3)
    for i, f in enumerate(files):
        if not np.all(np.isfinite(arr[i])):
            raise RetargetInputError(f"{f}: frame {i}: NaN or infinite value")
    return arr, [str(f) for f in files]


def _read_csv(path: Path) -> np.ndarray:
    rows = []
    for lineno, line in enumerate(path.read_text().splitlines()):
        if not line.strip():
            continue
        parts = [p for p in line.replace(";", ",").split(",") if p.strip()]
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            if not rows and lineno == 0:
                continue  # a header line
            raise RetargetInputError(f"{path}: line {lineno + 1}: not numbers") from None
        if len(vals) == 64:
            vals = vals[1:]
        if len(vals) != 63:
            raise RetargetInputError(
                f"{path}: frame {len(rows)} (line {lineno + 1}): {len(vals)} values, "
                "expected 63 (21 joints x 3)"
            )
        rows.append(vals)
    if not rows:
        raise RetargetInputError(f"{path}: no frames")
    return _check_frames(np.array(rows), str(path)).reshape(-1, 21, 3)


def _read_npz(path: Path) -> np.ndarray:
    try:
        with np.load(path, allow_pickle=False) as data:
            key = "joints" if "joints" in data.files else (data.files[0] if len(data.files) == 1 else None)
            if key is None:
                raise RetargetInputError(f"{path}: no 'joints' array (found {data.files})")
            arr = np.asarray(data[key], dtype=float)
    except (OSError, ValueError) as err:
        if isinstance(err, RetargetInputError):
            raise
        raise RetargetInputError(f"{path}: not a readable .npz ({err})") from err
    if arr.ndim == 2 and arr.shape[1] == 63:
        arr = arr.reshape(-1, 21, 3)
    if arr.ndim != 3 or arr.shape[1:] != (21, 3):
        raise RetargetInputError(
            f"{path}: joints shaped {arr.shape}; expected (T, 21, 3) in SynthHands order"
        )
    return _check_frames(arr, str(path))


def detect_units(joints: np.ndarray, source: str = "<joints>") -> str:
    """'m', 'cm' or 'mm' from the median wrist -> middle MCP distance; error if none fits."""
    palm = float(np.median(np.linalg.norm(joints[:, 9] - joints[:, 0], axis=-1)))
    for unit in ("m", "cm", "mm"):
        lo, hi = (v / UNIT_SCALE[unit] for v in PALM_RANGE_M)
        if lo <= palm <= hi:
            return unit
    raise RetargetInputError(
        f"{source}: frames 0-{len(joints) - 1}: wrist to middle MCP is {palm:.4g} units (median); "
        "no unit (m, cm, mm) makes that a hand "
        f"({PALM_RANGE_M[0] * 1000:.0f}-{PALM_RANGE_M[1] * 1000:.0f} mm). Wrong joint order or units?"
    )


def to_metres(joints: np.ndarray, units: str, source: str) -> tuple[np.ndarray, str]:
    """Scale joints into metres; checks given units against the data."""
    if units not in (*UNIT_SCALE, "auto"):
        raise RetargetInputError(f"{source}: units must be m, cm, mm or auto, got {units!r}")
    detected = detect_units(joints, source)
    if units != "auto" and units != detected:
        raise RetargetInputError(
            f"{source}: --units {units} but the hand is {detected}-sized "
            f"(wrist to middle MCP {np.median(np.linalg.norm(joints[:, 9] - joints[:, 0], axis=-1)):.4g}); "
            "wrong units?"
        )
    return joints * UNIT_SCALE[detected], detected


def read_joints(
    path: str | Path, *, units: str = "auto", fmt: str = "auto", side: str = "left", mapping=None
):
    """Captured joints of a file or folder: `(joints (T, 21, 3) m, info dict)`."""
    path = Path(path)
    if not path.exists():
        raise RetargetInputError(f"{path}: not found")
    if fmt == "auto":
        fmt = "joint_pos" if path.is_dir() else path.suffix.lower().lstrip(".")
    info: dict = {"source": str(path), "format": fmt}
    if fmt == "joint_pos":
        joints, files = _read_joint_pos_folder(path)
        info["files"] = len(files)
    elif fmt == "csv":
        joints = _read_csv(path)
    elif fmt == "npz":
        joints = _read_npz(path)
    elif fmt == "bvh":
        from generator.motion.bvh import bvh_joints21, parse_bvh

        bvh = parse_bvh(path)
        joints = bvh_joints21(bvh, mapping, side)
        info["fps"] = 1.0 / bvh.frame_time if bvh.frame_time > 0 else None
    else:
        raise RetargetInputError(f"{path}: unknown format {fmt!r} (joint_pos folder, csv, npz, bvh)")
    joints, unit = to_metres(joints, units, str(path))
    info["units"] = unit
    return joints, info


def retarget(
    joints: np.ndarray,
    *,
    side: str = "left",
    fps: float = 30.0,
    iterations: int = 20,
    bone_lengths=None,
    source: str = "<joints>",
    sequence: bool = True,
) -> tuple[MotionSequence, np.ndarray]:
    """Fit our skeleton to joints `(T, 21, 3)` metres. Returns the sequence and per-frame error (T,) mm.

    sequence: the frames are a time sequence (the fit's temporal term smooths them); False for
    independent poses.
    """
    joints = np.asarray(joints, dtype=float)
    lengths = handmodel.calibrate_bone_lengths(joints) if bone_lengths is None else np.asarray(bone_lengths)
    res = handmodel.fit(
        joints, bone_lengths=lengths, side=side, iterations=iterations, sequence=sequence and len(joints) > 1
    )
    theta = handmodel.clip_to_limits(np.atleast_2d(res.theta))
    fitted = handmodel.forward_kinematics(theta, lengths, side=side)
    error = np.linalg.norm(fitted - joints.reshape(-1, 21, 3), axis=-1).mean(-1) * 1000.0  # after clipping
    seq = MotionSequence(
        theta=theta,
        fps=fps,
        side=side,
        bone_lengths=lengths,
        metadata={
            "source": source,
            "frame": "input",
            "retarget_error_mm": {"mean": float(error.mean()), "max": float(error.max())},
            "retarget_error_per_frame_mm": [round(float(e), 4) for e in error],
        },
    )
    return seq, error
