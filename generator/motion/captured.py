"""Captured motion in builds: read and check a capture, retarget it once, cut a scene's window.

A build group with `motion.source: captured` (or `mix`) names captured inputs, each in a form
`synthhands motion retarget` reads (a SynthHands `*_joint_pos.txt` folder, `.csv`, `.npz`,
`.bvh`), or `iwer` (the three iwer@2.5.0 poses of the asset store, or a folder holding
relaxed/pinch/point.js) as a tiny real clip. Per build, before anything renders:

1. `read_capture` reads and checks every input (`check_joints`): a NaN, a missing joint (a joint
   at exactly (0, 0, 0), a missing value), a hand whose size fits no unit or a clip too short for
   one scene's window raise `RetargetInputError` naming the file and the frame.
2. `input_hash` is the sha256 of the input's bytes and the retarget settings: it names the cached
   clip (`{build}/motion/{hash}.npz`) and goes into the build record, so a changed capture is
   refused on resume.
3. `retarget_capture` fits our skeleton once (`retarget.retarget`) and resamples the pose to the
   build's motion rate (30 Hz: `frame_step` counts 30 Hz frames); the clip stays in its input
   frame and hand side.

Per scene (`scene_motion`), from the scene's MOTION stream: a clip and a window of it, mirrored to
the side the scene renders when the capture's side differs, placed in the body frame (the wrist
pose at the window's middle is a sampled arm pose, the captured wrist motion relative to it is
kept), with the scene's own bone lengths and shape (the joint angles are what is transferred).

Object groups keep only windows whose rendered frames are all grasps (`grasp_kind`: three of
the four fingers flexed, the index among them, or thumb and index/middle tips close); there the
object is placed by the grasp planner for a grasp type of the same kind and every rendered
frame's captured fingers close onto it (`close_onto`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import handmodel
from generator.motion.retarget import PALM_RANGE_M, RetargetInputError, read_joints, retarget
from generator.motion.sequence import MotionSequence

CAPTURED_VERSION = "captured-1"
"""Part of every input hash: a change of how captures are retargeted invalidates the caches."""
MOTION_FPS = 30.0
"""The build's motion rate: `frame_step` counts frames of this rate."""
IWER = "iwer"
"""The config entry that names the asset store's three iwer poses."""
IWER_HOLD_S, IWER_MOVE_S = 0.5, 0.6
"""The iwer clip holds each pose this long and moves between them in minimum-jerk this long."""

POWER_FLEXION_DEG = 70.0
"""A finger is wrapped round something when its MCP flexion + PIP reach this (power_wrap closes
to 190, the relaxed open hand is near 30)."""
PINCH_GAP_M = 0.045
"""Thumb tip to index (or middle) tip within this distance, index flexed: a precision grasp (the
pads close on an object up to the 4.5 cm that `suitable_grasps` pinches; iwer's pinch is 41 mm
apart on our skeleton, the relaxed open hand 90 mm)."""
PINCH_INDEX_DEG = 30.0


@dataclass
class Capture:
    """One captured input, read and checked (joints in metres), not yet retargeted.

    joints: (T, 21, 3) metres, input frame, SynthHands order (None for the iwer clip)
    fps:    the input's frame rate
    sha256: `input_hash` of the input and the settings
    """

    entry: str
    source: str
    joints: np.ndarray | None
    fps: float
    side: str
    sha256: str
    info: dict


# ---------------------------------------------------------------------------------------------
# reading and checking (config time, before anything renders)
# ---------------------------------------------------------------------------------------------
def _input_files(path: Path) -> list[Path]:
    """The files whose bytes make a capture (sorted), for the content hash."""
    if path.is_file():
        return [path]
    files = sorted(path.rglob("*_joint_pos.txt"))
    return files or sorted(p for p in path.rglob("*.js") if p.stem in ("relaxed", "pinch", "point"))


def input_hash(files: list[Path], settings: dict, root: Path | None = None) -> str:
    """sha256 of the settings and every file's path (relative to `root`, else its name) and bytes:
    the content, not where it lies, so a moved capture keeps its cached clip."""
    h = hashlib.sha256(repr(sorted(settings.items())).encode())
    for f in files:
        h.update(str(f.relative_to(root) if root else f.name).encode() + b"\0")
        h.update(hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def check_joints(joints: np.ndarray, source: str, frame_names: list[str] | None = None) -> None:
    """Refuse joints `(T, 21, 3)` metres with a missing joint or a frame that is not a hand.

    A joint at exactly (0, 0, 0) is how EgoDexter-style files mark a joint not seen; a frame
    whose palm (wrist to middle MCP) leaves the plausible range although the clip's median fits
    mixes units or swapped joints. `frame_names`: per frame, the file it came from (folders).
    """
    where = (lambda t: frame_names[t]) if frame_names else (lambda t: source)
    zero = np.all(joints == 0.0, axis=-1)  # (T, 21)
    zero[:, 0] &= not zero[:, 0].all()  # a wrist-centred capture has its wrist at 0 in every frame
    if zero.any():
        t, j = (int(v) for v in np.argwhere(zero)[0])
        raise RetargetInputError(
            f"{where(t)}: frame {t}: joint {j} ({handmodel.JOINT_NAMES[j]}) is missing (at 0, 0, 0)"
        )
    palm = np.linalg.norm(joints[:, 9] - joints[:, 0], axis=-1)
    bad = (palm < PALM_RANGE_M[0]) | (palm > PALM_RANGE_M[1])
    if bad.any():
        t = int(np.argmax(bad))
        raise RetargetInputError(
            f"{where(t)}: frame {t}: wrist to middle MCP is {palm[t] * 1000:.1f} mm, not a hand "
            f"({PALM_RANGE_M[0] * 1000:.0f}-{PALM_RANGE_M[1] * 1000:.0f} mm); mixed units or a wrong joint?"
        )


def _iwer_paths(entry: str, path: Path) -> dict[str, Path] | None:
    from generator.motion import iwer

    if entry == IWER:
        return iwer.iwer_paths()
    if path.is_dir() and not any(path.rglob("*_joint_pos.txt")):
        try:
            return iwer.iwer_paths_in(path)
        except iwer.IwerParseError:
            return None
    return None


def read_capture(entry: str, *, units: str, fps: float, side: str, min_frames: int) -> Capture:
    """Read and check one config entry (a path or `iwer`); `min_frames` is one scene's window
    at 30 Hz. Raises `RetargetInputError` naming the file and the frame."""
    path = Path(entry)
    settings = dict(version=CAPTURED_VERSION, units=units, fps=float(fps), side=side)
    if entry != IWER and not path.exists():
        raise RetargetInputError(f"{entry}: captured motion not found")
    iwer_paths = _iwer_paths(entry, path)
    if iwer_paths is not None:
        files = [iwer_paths[k] for k in sorted(iwer_paths)]
        sha = input_hash(files, {**settings, "format": "iwer"})
        return Capture(entry, str(files[0].parent), None, MOTION_FPS, "left", sha, {"format": "iwer"})
    joints, info = read_joints(path, units=units, side=side)
    names = None
    if info["format"] == "joint_pos":
        names = [str(f) for f in sorted(path.rglob("*_joint_pos.txt"))]
    check_joints(joints, str(path), names)
    fps_in = float(info.get("fps") or fps)
    frames_30 = int(np.floor((len(joints) - 1) * MOTION_FPS / fps_in + 1e-9)) + 1
    if frames_30 < min_frames:
        last = names[-1] if names else str(path)
        raise RetargetInputError(
            f"{last}: frame {len(joints) - 1} is the last; the clip has {frames_30} frames at 30 Hz, "
            f"fewer than one scene needs ((frames_per_scene - 1) x frame_step + 1 = {min_frames})"
        )
    root = path if path.is_dir() else None
    sha = input_hash(_input_files(path), {**settings, "format": info["format"]}, root)
    return Capture(entry, str(path), joints, fps_in, side, sha, info)


# ---------------------------------------------------------------------------------------------
# retargeting (once per build, cached by the input hash)
# ---------------------------------------------------------------------------------------------
def resample(theta: np.ndarray, fps_in: float, fps_out: float = MOTION_FPS) -> np.ndarray:
    """Poses `(T, 26)` at `fps_in` -> `(T', 26)` at `fps_out`: translation and joint angles
    linearly, the global rotation along the geodesic (slerp) between neighbouring frames."""
    theta = np.asarray(theta, float)
    if len(theta) == 1 or fps_in == fps_out:
        return theta.copy()
    n = int(np.floor((len(theta) - 1) * fps_out / fps_in + 1e-9)) + 1
    s = np.minimum(np.arange(n) * fps_in / fps_out, len(theta) - 1)  # a rounded BVH frame time overshoots
    k = np.minimum(np.floor(s).astype(int), len(theta) - 2)
    w = (s - k)[:, None]
    out = theta[k] * (1 - w) + theta[k + 1] * w
    R0, R1 = handmodel.rotation_matrix(theta[k, 3:6]), handmodel.rotation_matrix(theta[k + 1, 3:6])
    step = handmodel.rotation_log(np.swapaxes(R0, 1, 2) @ R1)
    out[:, 3:6] = handmodel.rotation_log(R0 @ handmodel.rotation_matrix(step * w))
    return out


def _iwer_clip(paths: dict[str, Path]) -> np.ndarray:
    """Poses `(T, 26)` at 30 Hz: relaxed, pinch, point, each held, minimum-jerk in between (the
    wrist stays where iwer puts the relaxed hand)."""
    from generator.motion import iwer
    from generator.motion.synthesis import min_jerk

    poses = [iwer.retarget_iwer(iwer.parse_iwer_pose(paths[n])).theta for n in iwer.IWER_POSES]
    hold, move = int(IWER_HOLD_S * MOTION_FPS), int(IWER_MOVE_S * MOTION_FPS)
    frames = [np.repeat(poses[0][None], hold, 0)]
    for a, b in zip(poses[:-1], poses[1:]):
        s = min_jerk(np.arange(1, move + 1) / move)[:, None]
        frames += [a[None] + s * (b - a)[None], np.repeat(b[None], hold, 0)]
    theta = np.concatenate(frames)
    theta[:, :6] = poses[0][:6]
    return handmodel.clip_to_limits(theta)


def retarget_capture(capture: Capture) -> MotionSequence:
    """The capture fitted to our skeleton at 30 Hz, in its input frame and side."""
    meta = {"source": capture.source, "entry": capture.entry, "sha256": capture.sha256,
            "fps_in": capture.fps, "frame": "input", "captured": CAPTURED_VERSION}  # fmt: skip
    if capture.joints is None:
        from generator.motion import iwer

        paths = iwer.iwer_paths() if capture.entry == IWER else iwer.iwer_paths_in(capture.entry)
        return MotionSequence(theta=_iwer_clip(paths), side="left", metadata=meta)
    seq, err = retarget(capture.joints, side=capture.side, fps=capture.fps, source=capture.source)
    meta["retarget_error_mm"] = seq.metadata["retarget_error_mm"]
    return MotionSequence(
        theta=resample(seq.theta, capture.fps),
        side=capture.side,
        bone_lengths=seq.bone_lengths,
        metadata=meta,
    )


def cache_path(folder: str | Path, sha256: str) -> Path:
    return Path(folder) / f"{sha256[:24]}.npz"


# ---------------------------------------------------------------------------------------------
# grasps in a captured pose
# ---------------------------------------------------------------------------------------------
def grasp_kind(angles: np.ndarray, side: str = "left") -> np.ndarray:
    """Per frame `(T,)`: 'power', 'precision' or '' for joint angles `(T, 20)` rad.

    Power: three of the four fingers, the index among them, flexed by `POWER_FLEXION_DEG`
    (MCP + PIP), as round a handle or a ball (a pointing hand curls the other three, not the
    index). Precision: the thumb tip within `PINCH_GAP_M` of the index or middle tip with the
    index flexed (`PINCH_INDEX_DEG`), as in a pinch or tripod. Anything else (open,
    pointing, relaxed) is no grasp.
    """
    angles = np.atleast_2d(angles)
    flex = np.rad2deg(angles[:, [4, 8, 12, 16]] + angles[:, [6, 10, 14, 18]])
    theta = np.zeros((len(angles), 26))
    theta[:, 6:] = angles
    j = handmodel.forward_kinematics(theta, side=side)
    gap = np.minimum(np.linalg.norm(j[:, 4] - j[:, 8], axis=-1), np.linalg.norm(j[:, 4] - j[:, 12], axis=-1))
    power = ((flex >= POWER_FLEXION_DEG).sum(1) >= 3) & (flex[:, 0] >= POWER_FLEXION_DEG)
    precision = (gap <= PINCH_GAP_M) & (flex[:, 0] >= PINCH_INDEX_DEG)
    return np.where(power, "power", np.where(precision, "precision", ""))


def window_starts(n_frames: int, frames: int, step: int, kinds: np.ndarray | None = None) -> np.ndarray:
    """Window starts `(K,)` in a clip of `n_frames`: every start whose `frames` rendered frames
    (`step` apart) fit, and with `kinds` (per clip frame) only those where all are grasps."""
    span = (frames - 1) * step + 1
    starts = np.arange(max(0, n_frames - span + 1))
    if kinds is None or not len(starts):
        return starts
    rendered = starts[:, None] + np.arange(frames)[None] * step
    return starts[(kinds[rendered] != "").all(1)]


# ---------------------------------------------------------------------------------------------
# one scene
# ---------------------------------------------------------------------------------------------
MIRROR = np.diag([-1.0, 1.0, 1.0])


def mirror(theta: np.ndarray) -> np.ndarray:
    """Poses `(T, 26)` of one side -> the other side's mirror image (x -> -x): the joint angles
    stay, the wrist moves to -x and the rotation is conjugated by the mirror."""
    out = np.array(theta, float)
    out[:, :3] = out[:, :3] @ MIRROR
    R = handmodel.rotation_matrix(out[:, 3:6])
    out[:, 3:6] = handmodel.rotation_log(MIRROR @ R @ MIRROR)
    return out


def place(theta: np.ndarray, anchor: int, world6: np.ndarray) -> np.ndarray:
    """Poses `(T, 26)` of any frame moved rigidly so frame `anchor` has the global pose `world6`
    (6,) [wrist m, axis-angle]: the captured wrist motion relative to that frame is kept."""
    out = np.array(theta, float)
    Ra = handmodel.rotation_matrix(world6[3:6])
    A = Ra @ handmodel.rotation_matrix(theta[anchor, 3:6]).T  # input frame -> world
    out[:, :3] = world6[:3] + (theta[:, :3] - theta[anchor, :3]) @ A.T
    out[:, 3:6] = handmodel.rotation_log(A @ handmodel.rotation_matrix(theta[:, 3:6]))
    return out


def close_onto(surface, start: np.ndarray, spec, side: str, lengths, scale) -> np.ndarray:
    """The captured fingers `start` (20,) rad closed onto the object (`surface`, in the hand frame).

    A finger that cuts into the object (the capture closed round something smaller, or nothing)
    is first opened towards the grasp's pre-shape, just enough to clear it (bisection, per
    finger: the others keep their captured angles); then every finger closes towards
    `spec.closed` until it touches (`grasp._close_fingers`, the planner's auto-grasp)."""
    from generator.motion.grasp import _close_fingers, _segment_clearance, hand_joints

    pre = np.deg2rad(spec.preshape)

    def angles(w: np.ndarray) -> np.ndarray:  # w (5,): per finger, 0 = captured, 1 = pre-shape
        w20 = np.repeat(w, 4)
        return (1 - w20) * start + w20 * pre

    def clear(w: np.ndarray) -> np.ndarray:  # (5,) bool: each finger clear of the object
        j = hand_joints(angles(w), side, lengths, scale)
        return _segment_clearance(surface, j, with_fingers=False)[0].reshape(5, 3).min(1) >= 0.0

    lo, hi = np.zeros(5), np.where(clear(np.zeros(5)), 0.0, 1.0)
    for _ in range(10):
        mid = np.where(hi > 0, (lo + hi) / 2, 0.0)
        ok = clear(mid)
        hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
    return _close_fingers(surface, angles(hi), np.deg2rad(spec.closed), side, lengths, scale)[-1]


@dataclass
class Window:
    clip: int
    start: int
    mirrored: bool


def draw_window(rng, clips: list[MotionSequence], side: str, frames: int, step: int, grasp: bool) -> Window:
    """A clip (uniform among those with a usable window) and a window start (uniform)."""
    options = []
    for i, clip in enumerate(clips):
        kinds = grasp_kind(clip.theta[:, 6:], clip.side) if grasp else None
        starts = window_starts(clip.n_frames, frames, step, kinds)
        if len(starts):
            options.append((i, starts))
    if not options:
        raise RetargetInputError(
            f"no captured clip has a window of {frames} frames {step} apart"
            + (" where every rendered frame is a grasp" if grasp else "")
            + f" (clips: {', '.join(c.metadata.get('source', '?') for c in clips)})"
        )
    i, starts = options[int(rng.integers(len(options)))]
    return Window(i, int(starts[rng.integers(len(starts))]), clips[i].side != side)


def scene_motion(
    rng: np.random.Generator,
    clips: list[MotionSequence],
    *,
    side: str,
    frames: int,
    step: int,
    shape_scale,
    object_mesh=None,
    object_family: str | None = None,
    object_params: dict | None = None,
) -> MotionSequence:
    """One scene's captured motion, world (body) frame, 30 Hz, exactly one window long:
    `(frames - 1) * step + 1` frames, rendered every `step`-th. `metadata['captured']` names the
    clip, the window's first clip frame (30 Hz) and whether it was mirrored."""
    from generator.motion.synthesis import SHOULDER_X, Arm

    win = draw_window(rng, clips, side, frames, step, object_mesh is not None)
    clip = clips[win.clip]
    span = (frames - 1) * step + 1
    theta = clip.theta[win.start : win.start + span]
    if win.mirrored:
        theta = mirror(theta)
    sx = -1.0 if side == "left" else 1.0
    arm = Arm(side, np.array([sx * SHOULDER_X * rng.uniform(0.9, 1.2), rng.uniform(0.0, 0.08), -0.28]))
    theta = place(theta, span // 2, arm.theta_global(arm.sample(rng)))
    meta = {
        "captured": {"source": clip.metadata.get("source"), "entry": clip.metadata.get("entry"),
                     "sha256": clip.metadata.get("sha256"), "clip_start": win.start,
                     "mirrored": win.mirrored, "fps_in": clip.metadata.get("fps_in")},
        "elbow": [float(v) for v in arm.elbow],
    }  # fmt: skip
    seq = dict(theta=handmodel.clip_to_limits(theta), side=side, shape_scale=np.asarray(shape_scale, float))
    if object_mesh is None:
        return MotionSequence(**seq, metadata=meta)
    return _grasping(rng, seq, meta, step, object_mesh, object_family, object_params)


def _grasping(rng, seq: dict, meta: dict, step: int, mesh, family, params) -> MotionSequence:
    """The window's hand holding the object: a grasp of the captured pose's kind (at the window's
    middle) places the object in the hand; every rendered frame's fingers close onto it, the
    frames between follow the capture plus the interpolated closing."""
    from generator.motion.grasp import _Surface, plan_grasp
    from generator.motion.synthesis import _hand_matrix, suitable_grasps
    from generator.motion.taxonomy import GRASPS

    theta, side, scale = seq["theta"], seq["side"], seq["shape_scale"]
    lengths = handmodel.DEFAULT_BONE_LENGTHS
    kind = grasp_kind(theta[len(theta) // 2, 6:][None], side)[0]
    names = suitable_grasps(mesh)
    same = [n for n in names if GRASPS[n].kind == kind] or names
    surface = _Surface(mesh)
    grasp = None
    for name in [same[i] for i in rng.permutation(len(same))] + [n for n in names if n not in same]:
        grasp = plan_grasp(mesh, name, side=side, bone_lengths=lengths, shape_scale=scale, surface=surface)
        if grasp.report["ok"]:
            break
    held = surface.moved(grasp.object_in_hand)
    rendered = np.arange(0, len(theta), step)
    closed = np.stack([close_onto(held, theta[t, 6:], GRASPS[grasp.grasp_type], side, lengths, scale)
                       for t in rendered])  # fmt: skip
    delta = closed - theta[rendered, 6:]
    t_all = np.arange(len(theta))
    theta = theta.copy()
    theta[:, 6:] += np.stack([np.interp(t_all, rendered, delta[:, k]) for k in range(20)], -1)
    theta = handmodel.clip_to_limits(theta)
    meta = dict(meta, grasp_report=grasp.report, grasp_kind=str(kind))
    return MotionSequence(
        theta=theta, side=side, shape_scale=scale, object_pose=_hand_matrix(theta) @ grasp.object_in_hand,
        object_family=family, object_params=params, grasp=np.array(["hold"] * len(theta)),
        grasp_type=grasp.grasp_type, metadata=meta,
    )  # fmt: skip
