"""Procedural natural hand motion at 30 Hz: keyframes, minimum-jerk transitions, grasp phases, tremor.

`sample_motion(seed, n_frames, ...)` is deterministic for a seed. A sequence is built from two
independent parts, both piecewise minimum-jerk (Flash & Hogan 1985, "The coordination of arm
movements", J. Neurosci. 5(7)): x(s) = x0 + (x1 - x0)(10 s^3 - 15 s^4 + 6 s^5), rest to rest.

- The ARM state: wrist position (metres, in the workspace in front of the chest), forearm
  rotation (pronation/supination, the paper's 180-degree "arm rotation" range: -90..90 degrees
  from thumb-up) and wrist rotation (flexion/extension and radial/ulnar deviation inside a
  70-degree cone: at most 35 degrees from the forearm axis, the paper's "wrist rotation" range).
  The forearm points from an elbow under the shoulder to the wrist, so the hand turns naturally
  as it moves across the workspace.
- The FINGERS: taxonomy keyframes varied along three synergies (taxonomy.py), or, with an object,
  the grasp phases approach -> close -> hold -> manipulate -> release of a planned grasp.

Speed limits (`SPEED_LIMITS`) stretch every transition to stay below them; physiological tremor
(8-12 Hz, sub-millimetre) is added last; DIP = 2/3 PIP on every frame; every angle is clipped
into `handmodel.JOINT_LIMITS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import handmodel
from generator.motion import collision as col
from generator.motion import taxonomy as tx
from generator.motion.grasp import MAX_PENETRATION, Grasp, GraspError, _Surface, plan_grasp
from generator.motion.sequence import MotionSequence

GENERATOR_VERSION = "motion-1"

SHOULDER_X = 0.18
WORKSPACE = {"y": (0.25, 0.55), "z": (-0.45, 0.05), "x_medial": 0.05, "x_lateral": 0.30}
"""Wrist box (metres, body frame). x is mirrored per side: a left hand spans x in [-0.30, 0.05]."""

PRONATION_RANGE_DEG = (-90.0, 90.0)
"""Forearm rotation from thumb-up: +90 palm down, -90 palm up (the paper's 180-degree arm range)."""
WRIST_CONE_DEG = 35.0
"""Wrist flexion/deviation stays inside a cone of this half-angle (the paper's 70-degree range)."""


@dataclass(frozen=True)
class SpeedLimits:
    """Physiological speed bounds every transition respects (peak of the minimum-jerk profile).

    Sources: the fastest voluntary thumb-index pinches take about 90 ms (Cole & Abbs 1986,
    J. Neurophysiol. 55(6)), peak finger-joint speeds near 1000 deg/s; natural grasping and
    gestures run at well under half that (Li et al. 2023, "Finger kinematics during human hand
    grip and release", Biomimetics 8(2) 244, for rapid grip and release), so fingers are held
    below 600 deg/s. Reach-to-grasp wrist speeds peak at about 0.5-1 m/s (Jeannerod 1984,
    J. Motor Behavior 16(3)); forearm and wrist rotations below 300 deg/s.
    """

    finger_deg_s: float = 600.0
    wrist_m_s: float = 1.0
    rotation_deg_s: float = 300.0


SPEED_LIMITS = SpeedLimits()

TREMOR_HZ = (8.0, 12.0)
"""Physiological tremor band (Elble & Koller 1990, "Tremor")."""
TREMOR_WRIST_M = 0.0002
TREMOR_ROT_DEG = 0.05
TREMOR_FINGER_DEG = 0.1
MIN_JERK_PEAK = 1.875
"""Peak speed of a rest-to-rest minimum-jerk move = 1.875 x distance / duration."""


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk position profile on s in [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


# ---------------------------------------------------------------------------------------------
# arm state: [wrist x, y, z (m), pronation, wrist flexion, wrist deviation (rad)]
# ---------------------------------------------------------------------------------------------
@dataclass
class Arm:
    side: str
    elbow: np.ndarray  # (3,) body frame

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        sx = -1.0 if self.side == "left" else 1.0
        x = sx * rng.uniform(-WORKSPACE["x_medial"], WORKSPACE["x_lateral"])
        y = rng.uniform(*WORKSPACE["y"])
        z = rng.uniform(*WORKSPACE["z"])
        pron = np.deg2rad(rng.uniform(*PRONATION_RANGE_DEG))
        r = np.deg2rad(WRIST_CONE_DEG) * np.sqrt(rng.uniform())
        a = rng.uniform(0, 2 * np.pi)
        return np.array([x, y, z, pron, r * np.cos(a), r * np.sin(a)])

    def rotation(self, state: np.ndarray) -> np.ndarray:
        """Hand frame -> world rotations `(..., 3, 3)` for arm states `(..., 6)`."""
        state = np.asarray(state, dtype=float)
        fore = state[..., :3] - self.elbow
        fore = fore / np.linalg.norm(fore, axis=-1, keepdims=True)
        medial = np.array([1.0, 0.0, 0.0]) if self.side == "left" else np.array([-1.0, 0.0, 0.0])
        z = medial - fore * (fore @ medial)[..., None]
        z /= np.linalg.norm(z, axis=-1, keepdims=True)
        x = np.cross(fore, z)
        R0 = np.stack([x, fore, z], axis=-1)  # thumb up, palm medial, fingers along the forearm
        sign = 1.0 if self.side == "left" else -1.0
        pron = handmodel.rotation_matrix(np.array([0.0, 1.0, 0.0]) * (sign * state[..., 3:4]))
        flex = handmodel.rotation_matrix(np.array([1.0, 0.0, 0.0]) * state[..., 4:5])
        dev = handmodel.rotation_matrix(np.array([0.0, 0.0, 1.0]) * state[..., 5:6])
        return R0 @ pron @ flex @ dev

    def theta_global(self, state: np.ndarray) -> np.ndarray:
        """(..., 6) [wrist translation, axis-angle] for arm states `(..., 6)`."""
        return np.concatenate([state[..., :3], handmodel.rotation_log(self.rotation(state))], -1)


def _transition_time(delta_arm: np.ndarray | None, delta_fingers: np.ndarray | None, nominal: float) -> float:
    """Seconds for a rest-to-rest move: at least `nominal`, long enough for every speed limit."""
    t = nominal
    lim = SPEED_LIMITS
    if delta_arm is not None:
        t = max(t, MIN_JERK_PEAK * np.linalg.norm(delta_arm[:3]) / lim.wrist_m_s)
        t = max(t, MIN_JERK_PEAK * np.rad2deg(np.abs(delta_arm[3:]).max()) / lim.rotation_deg_s)
    if delta_fingers is not None:
        t = max(t, MIN_JERK_PEAK * np.rad2deg(np.abs(delta_fingers).max()) / lim.finger_deg_s)
    return float(t)


@dataclass
class _Track:
    """A piecewise trajectory being built: values per frame and labels."""

    fps: float
    values: list = field(default_factory=list)
    labels: list = field(default_factory=list)

    @property
    def last(self):
        return self.values[-1]

    def hold(self, seconds: float, label: str):
        n = max(1, int(round(seconds * self.fps)))
        self.values += [self.last.copy() for _ in range(n)]
        self.labels += [label] * n

    def move(self, target, seconds: float, label: str):
        n = max(1, int(round(seconds * self.fps)))
        start = self.last
        s = min_jerk(np.arange(1, n + 1) / n)
        self.values += [start + si * (target - start) for si in s]
        self.labels += [label] * n

    def follow(self, path: np.ndarray, seconds: float, label: str):
        """Along a recorded path (K, D) with minimum-jerk timing (the grasp's closing path)."""
        n = max(1, int(round(seconds * self.fps)))
        s = min_jerk(np.arange(1, n + 1) / n) * (len(path) - 1)
        k = np.minimum(np.floor(s).astype(int), len(path) - 2)
        w = (s - k)[:, None]
        pts = path[k] * (1 - w) + path[k + 1] * w
        self.values += list(pts)
        self.labels += [label] * n


def _path_time(path: np.ndarray, nominal: float) -> float:
    """Duration for following a path so its fastest joint stays below the finger limit."""
    steps = np.abs(np.diff(path, axis=0))
    total = np.rad2deg(steps.sum(0)).max() if len(steps) else 0.0
    return max(nominal, MIN_JERK_PEAK * total / SPEED_LIMITS.finger_deg_s)


# ---------------------------------------------------------------------------------------------
# free motion
# ---------------------------------------------------------------------------------------------
def _free_fingers(rng, keys: dict[str, np.ndarray], track: _Track, n_frames: int, label: str = "none"):
    names = sorted(keys)
    while len(track.values) < n_frames:
        target = tx.vary(keys[names[rng.integers(len(names))]], rng, amount=0.4)
        nominal = rng.uniform(0.4, 1.0)
        track.move(target, _transition_time(None, target - track.last, nominal), label)
        track.hold(rng.uniform(0.1, 0.6), label)


def _free_arm(rng, arm: Arm, track: _Track, n_frames: int):
    while len(track.values) < n_frames:
        target = arm.sample(rng)
        # keep consecutive arm poses near each other: natural motion drifts, it does not jump
        target = track.last + 0.5 * (target - track.last)
        track.move(target, _transition_time(target - track.last, None, rng.uniform(0.8, 1.6)), "none")
        track.hold(rng.uniform(0.0, 0.4), "none")


# ---------------------------------------------------------------------------------------------
# the public entry point
# ---------------------------------------------------------------------------------------------
def sample_motion(
    seed: int,
    n_frames: int,
    *,
    side: str = "left",
    grasp_type: str | None = None,
    object_mesh=None,
    object_family: str | None = None,
    object_params: dict | None = None,
    fps: float = 30.0,
    bone_lengths=None,
    shape_scale=None,
    extra_keyframes: dict[str, np.ndarray] | None = None,
    tremor: bool = True,
) -> MotionSequence:
    """A natural hand motion of `n_frames` at `fps`, deterministic for `seed`.

    object_mesh:  trimesh.Trimesh in metres (object frame) to grasp, or None for free motion
    grasp_type:   a `taxonomy.GRASPS` name; None picks one that suits the object
    extra_keyframes: more free-hand keyframes `{name: (20,) rad}` (e.g. `iwer.iwer_keyframes`)
    Returns a `MotionSequence` in the body frame (world), with object poses when an object is held.
    """
    if not isinstance(n_frames, int | np.integer) or n_frames < 1:
        raise ValueError(f"n_frames must be a positive integer, got {n_frames!r}")
    handmodel.kinematics.check_side(side)
    if grasp_type is not None and grasp_type not in tx.GRASPS:
        raise ValueError(f"grasp_type {grasp_type!r} unknown; choose one of {sorted(tx.GRASPS)}")
    if grasp_type is not None and object_mesh is None:
        raise ValueError(f"grasp_type {grasp_type!r} needs an object mesh")
    rng = np.random.default_rng(np.random.SeedSequence(int(seed)))
    lengths = handmodel.DEFAULT_BONE_LENGTHS if bone_lengths is None else np.asarray(bone_lengths, float)
    scale = np.ones(3) if shape_scale is None else np.asarray(shape_scale, float)
    keys = tx.keyframes_rad(extra_keyframes)
    meta = {
        "seed": int(seed),
        "generator": GENERATOR_VERSION,
        "speed_limits": SPEED_LIMITS.__dict__,
        "keyframes": sorted(keys),
    }
    args = dict(side=side, lengths=lengths, scale=scale, keys=keys, fps=fps, tremor=tremor)
    if object_mesh is None:
        theta, labels, _, elbow = _build(rng, n_frames, None, **args)
        meta["elbow"] = [float(v) for v in elbow]
        return _sequence(theta, labels, None, None, meta, object_family, object_params, **args)
    surface = _Surface(object_mesh)
    best = None
    # the reach and the moves after the release are searched for paths clear of the object; where
    # a draw finds none, the whole grasp is drawn again (the same seed gives the same retries)
    for attempt in range(GRASP_ATTEMPTS):
        grasp = _plan(object_mesh, grasp_type, side, lengths, scale, rng, surface)
        theta, labels, object_pose, elbow = _build(rng, n_frames, (grasp, surface), **args)
        m = dict(meta, grasp_report=grasp.report, attempts=attempt + 1, elbow=[float(v) for v in elbow])
        seq = _sequence(
            theta, labels, object_pose, grasp, m, object_family, object_params, surface=surface, **args
        )
        if best is None or seq.metadata["max_penetration_mm"] < best.metadata["max_penetration_mm"]:
            best = seq
        if seq.metadata["max_penetration_mm"] <= MAX_PENETRATION * 1000:
            break
    return best


GRASP_ATTEMPTS = 4


def _build(rng, n_frames, grasping, *, side, lengths, scale, keys, fps, tremor):
    """theta (T, 26), labels (T,), object poses (T, 4, 4) or None, for one draw."""
    sx = -1.0 if side == "left" else 1.0
    arm = Arm(side, np.array([sx * SHOULDER_X * rng.uniform(0.9, 1.2), rng.uniform(0.0, 0.08), -0.28]))
    grasp = None
    if grasping is None:
        fingers, arm_states, labels = _free_sequence(rng, arm, keys, n_frames, fps)
    else:
        grasp, surface = grasping
        obstacle = _Obstacle(grasp, surface, arm, lengths, scale)
        fingers, arm_states, labels, rest_pose = _grasp_sequence(
            rng, arm, keys, grasp, n_frames, fps, obstacle
        )
    held = np.isin(labels, ("close", "hold", "manipulate"))
    theta = np.zeros((n_frames, 26))
    theta[:, :6] = arm.theta_global(arm_states)
    theta[:, 6:] = fingers
    if tremor:
        _add_tremor(rng, theta, fps, held, grasp)
    theta = handmodel.clip_to_limits(theta)
    # DIP = 2/3 PIP after clipping: a PIP in [0, 100] degrees gives a DIP inside its limits
    theta[:, 6:] = np.deg2rad(tx.couple(np.rad2deg(theta[:, 6:])))
    free = ~np.isin(labels, ("close", "hold", "manipulate", "release"))
    _separate_fingers(theta, free, keys["relaxed_open"], lengths, side, scale)
    object_pose = None if grasp is None else _object_poses(theta, labels, grasp, rest_pose)
    return theta, labels, object_pose, arm.elbow


def _sequence(theta, labels, object_pose, grasp, meta, family, params, *, side, lengths, scale, fps,
              surface=None, **_) -> MotionSequence:  # fmt: skip
    joints = handmodel.forward_kinematics(theta, lengths, side=side, shape_scale=scale)
    meta["max_finger_overlap_mm"] = float(col.finger_overlap(joints).max() * 1000)
    if grasp is not None:
        meta["max_penetration_mm"] = float(_sequence_penetration(surface, joints, object_pose) * 1000)
    return MotionSequence(
        theta=theta,
        fps=fps,
        side=side,
        bone_lengths=lengths,
        shape_scale=scale,
        object_pose=object_pose,
        object_family=family,
        object_params=params,
        grasp=np.array(labels),
        grasp_type=None if grasp is None else grasp.grasp_type,
        dip_pip_coupling=True,
        metadata=meta,
    )


def _free_sequence(rng, arm: Arm, keys, n_frames: int, fps: float):
    ft = _Track(fps, [tx.vary(keys["relaxed_open"], rng, 0.3)], ["none"])
    _free_fingers(rng, keys, ft, n_frames)
    at = _Track(fps, [arm.sample(rng)], ["none"])
    _free_arm(rng, arm, at, n_frames)
    return np.array(ft.values[:n_frames]), np.array(at.values[:n_frames]), ft.labels[:n_frames]


def suitable_grasps(mesh) -> list[str]:
    """Grasp types that suit an object, best first, from its oriented-box extents (metres)."""
    from generator.motion.grasp import _oriented_frame

    _, e = _oriented_frame(mesh)
    long_, mid, short = e
    out = []
    if short <= 0.07 and long_ >= 1.8 * mid:
        out += ["power_wrap", "hook"] if short <= 0.04 else ["power_wrap"]
    if long_ <= 0.11 and long_ <= 1.6 * short:
        out.append("power_sphere")
    if short <= 0.045:
        out += ["tip_pinch", "tripod"]
    out += ["power_wrap", "power_sphere"]
    return list(dict.fromkeys(out))


def _plan(mesh, grasp_type, side, lengths, scale, rng, surface) -> Grasp:
    """The requested grasp, or the first suitable one that meets the contact criteria."""
    if grasp_type is not None:
        g = plan_grasp(mesh, grasp_type, side=side, bone_lengths=lengths, shape_scale=scale, surface=surface)
        if not g.report["ok"]:
            raise GraspError(f"{grasp_type}: grasp fails its criteria on this object: {g.report}")
        return g
    tried = []
    names = suitable_grasps(mesh)
    # a random order among the suitable types: a knife is wrapped, hooked or pinched across scenes
    for name in [names[i] for i in rng.permutation(len(names))]:
        g = plan_grasp(mesh, name, side=side, bone_lengths=lengths, shape_scale=scale, surface=surface)
        if g.report["ok"]:
            return g
        tried.append((name, g.report))
    raise GraspError(f"no grasp type meets the criteria on this object; tried {tried}")


APPROACH_DISTANCE = 0.10
"""The open hand's last straight move onto the object, and its withdrawal after release (m)."""
CLEARANCE_TOL = 0.0005
"""Away from the grasp the hand may touch the resting object by this much (m), no more."""
FREE_MARGIN = 0.02
"""After the release, free moves keep the hand this far (m) from the object left behind."""


class _Obstacle:
    """The object resting in the world: how deep a stretch of hand motion cuts into it."""

    def __init__(self, grasp: Grasp, mesh_surface, arm: Arm, lengths, scale):
        self.surface, self.arm, self.lengths, self.scale = mesh_surface, arm, lengths, scale
        self.side = arm.side

    def at(self, object_world: np.ndarray) -> _Obstacle:
        out = _Obstacle.__new__(_Obstacle)
        out.__dict__.update(self.__dict__)
        out.surface = self.surface.moved(object_world)
        return out

    def penetration(self, fingers: np.ndarray, states: np.ndarray, margin: float = 0.0) -> float:
        """Deepest skin/palm point inside the object (grown by `margin`, m) over frames:
        fingers (n, 20), states (n, 6)."""
        theta = np.concatenate([self.arm.theta_global(states), fingers], -1)
        joints = handmodel.forward_kinematics(theta, self.lengths, side=self.side, shape_scale=self.scale)
        pts, radii, _ = col.skin_points(joints)
        d = (self.surface.distance(pts) - radii).min() - margin
        dp = (self.surface.distance(col.palm_points(joints)) - col.PALM_HALF_THICKNESS).min() - margin
        return float(max(0.0, -d, -dp))


def _arm_matrix(arm: Arm, state: np.ndarray) -> np.ndarray:
    H = np.eye(4)
    H[:3, :3] = arm.rotation(state)
    H[:3, 3] = state[:3]
    return H


def _grasp_sequence(rng, arm: Arm, keys, grasp: Grasp, n_frames: int, fps: float, obstacle: _Obstacle):
    """Fingers (T, 20), arm states (T, 6), labels (T,) of one grasp, then free motion, and the
    object's resting pose (4, 4) before the grasp.

    The object rests where the hand will grasp it; the reach is chosen (among a few random starts)
    so the hand does not cut through it, and after the release the hand moves on around it.
    """
    grip = arm.sample(rng)
    rest_pose = _arm_matrix(arm, grip) @ grasp.object_in_hand
    rest = obstacle.at(rest_pose)
    # the object comes towards the palm along `approach` (hand frame): the hand starts that far back
    pre_grip = grip.copy()
    pre_grip[:3] += arm.rotation(grip) @ grasp.approach * APPROACH_DISTANCE
    relaxed = tx.vary(keys["relaxed_open"], rng, 0.3)
    best = None
    for attempt in range(12):
        candidate = pre_grip + (0.6 - 0.04 * attempt) * (arm.sample(rng) - pre_grip)
        ft = _Track(fps, [relaxed.copy()], ["approach"])
        at = _Track(fps, [candidate], ["approach"])
        t = _transition_time(pre_grip - candidate, grasp.preshape - relaxed, rng.uniform(0.7, 1.1))
        at.move(pre_grip, t, "approach")
        ft.move(grasp.preshape, t, "approach")
        t = _transition_time(grip - pre_grip, None, rng.uniform(0.3, 0.45))
        at.move(grip, t, "approach")
        ft.hold(t, "approach")
        pen = rest.penetration(np.array(ft.values[:-1]), np.array(at.values[:-1]))
        if best is None or pen < best[0]:
            best = (pen, ft, at)
        if pen <= CLEARANCE_TOL:
            break
    _, ft, at = best
    # close along the planned path (every step of it was checked against the object)
    t = _path_time(grasp.closing_path, rng.uniform(0.35, 0.55))
    ft.follow(grasp.closing_path, t, "close")
    at.hold(t, "close")
    t = rng.uniform(0.3, 0.6)
    ft.hold(t, "hold")
    at.hold(t, "hold")
    # manipulate: lift and turn the held object
    target = grip.copy()
    target[2] = np.clip(grip[2] + rng.uniform(0.04, 0.10), *WORKSPACE["z"])
    target[1] = np.clip(grip[1] + rng.uniform(-0.05, 0.05), *WORKSPACE["y"])
    target[3] = np.clip(grip[3] + np.deg2rad(rng.uniform(-35, 35)), *np.deg2rad(PRONATION_RANGE_DEG))
    wrist = grip[4:] + np.deg2rad(rng.uniform(-15, 15, 2))
    r = np.linalg.norm(wrist)
    target[4:] = wrist if r <= np.deg2rad(WRIST_CONE_DEG) else wrist * np.deg2rad(WRIST_CONE_DEG) / r
    t = _transition_time(target - grip, None, rng.uniform(0.8, 1.4))
    at.move(target, t, "manipulate")
    ft.hold(t, "manipulate")
    t = rng.uniform(0.2, 0.4)
    at.hold(t, "hold")
    ft.hold(t, "hold")
    # release: open along the closing path backwards, then withdraw the way the hand came
    back = grasp.closing_path[::-1]
    t = _path_time(back, rng.uniform(0.35, 0.5))
    ft.follow(back, t, "release")
    at.hold(t, "release")
    placed = obstacle.at(_arm_matrix(arm, at.last) @ grasp.object_in_hand)
    away = at.last.copy()
    away[:3] += arm.rotation(at.last) @ grasp.approach * APPROACH_DISTANCE
    t = _transition_time(away - at.last, None, rng.uniform(0.3, 0.5))
    at.move(away, t, "release")
    ft.hold(t, "release")
    _free_fingers(rng, keys, ft, n_frames)
    _free_arm_around(rng, arm, at, np.array(ft.values), n_frames, placed)
    n = n_frames
    return np.array(ft.values[:n]), np.array(at.values[:n]), (ft.labels + ["none"] * n)[:n], rest_pose


def _free_arm_around(rng, arm: Arm, track: _Track, fingers: np.ndarray, n_frames: int, obstacle: _Obstacle):
    """Free arm motion after a release that does not pass through the object left behind.

    Each move is drawn at random; where it would cut into the object (the free fingers keep
    moving, so even holding still can), moves straight away from the object are tried, and
    failing all, the least penetrating candidate is taken (`sample_motion` reports the figure).
    """
    centre = obstacle.surface.pose[:3, 3]
    while len(track.values) < n_frames:
        here = track.last
        start = len(track.values)
        best = None
        for attempt in range(12):
            if attempt < 8:
                target = here + 0.5 * (arm.sample(rng) - here)
            else:  # back away from the object, keeping the hand's orientation
                away = here[:3] - centre
                target = here.copy()
                target[:3] += away / max(np.linalg.norm(away), 1e-9) * 0.04 * (attempt - 6)
            seg = _Track(track.fps, [here], ["none"])
            seg.move(target, _transition_time(target - here, None, rng.uniform(0.8, 1.6)), "none")
            seg.hold(rng.uniform(0.0, 0.4), "none")
            states = np.array(seg.values[1:])
            idx = np.minimum(np.arange(start, start + len(states)), len(fingers) - 1)
            # keep a margin: the next move starts where this one ends, and the fingers go on moving
            pen = obstacle.penetration(fingers[idx], states, margin=FREE_MARGIN)
            if best is None or pen < best[0]:
                best = (pen, seg)
            if pen <= CLEARANCE_TOL:
                break
        track.values += best[1].values[1:]
        track.labels += best[1].labels[1:]


FINGER_MARGIN = 0.0005
"""Free frames keep finger cores at least this far apart (m)."""


def _separate_fingers(theta, free, relaxed, lengths, side, scale) -> None:
    """Where two fingers' cores come closer than `FINGER_MARGIN` (in free frames), blend the angles
    towards the relaxed open hand just enough, with a smooth weight over the neighbouring frames."""
    joints = handmodel.forward_kinematics(theta, lengths, side=side, shape_scale=scale)
    bad = (col.finger_overlap(joints) > -FINGER_MARGIN) & free
    if not bad.any():
        return
    weight = np.zeros(len(theta))
    for t in np.flatnonzero(bad):
        lo, hi = 0.0, 1.0
        for _ in range(10):
            w = (lo + hi) / 2
            th = theta[t].copy()
            th[6:] = (1 - w) * th[6:] + w * relaxed
            j = handmodel.forward_kinematics(th, lengths, side=side, shape_scale=scale)
            lo, hi = (w, hi) if col.finger_overlap(j)[0] > -FINGER_MARGIN else (lo, w)
        weight[t] = hi
    # spread each weight over +-6 frames with a smooth (raised-cosine) bump, never below its peak
    bump = 0.5 + 0.5 * np.cos(np.linspace(-np.pi, np.pi, 13))
    spread = np.zeros_like(weight)
    for t in np.flatnonzero(weight):
        idx = np.arange(max(0, t - 6), min(len(weight), t + 7))
        spread[idx] = np.maximum(spread[idx], weight[t] * bump[idx - t + 6])
    spread *= free
    theta[:, 6:] = (1 - spread[:, None]) * theta[:, 6:] + spread[:, None] * relaxed


def _sequence_penetration(surface, joints: np.ndarray, object_pose: np.ndarray) -> float:
    """Deepest skin or palm point inside the object over all frames (m)."""
    inv = np.linalg.inv(object_pose)
    local = np.einsum("tij,tnj->tni", inv[:, :3, :3], joints) + inv[:, None, :3, 3]
    pts, radii, _ = col.skin_points(local)
    d = (surface.distance(pts) - radii).min()
    dp = (surface.distance(col.palm_points(local)) - col.PALM_HALF_THICKNESS).min()
    return max(0.0, -float(d), -float(dp))


def _hand_matrix(theta: np.ndarray) -> np.ndarray:
    """Hand frame -> world (T, 4, 4) from theta (T, 26)."""
    H = np.tile(np.eye(4), (len(theta), 1, 1))
    H[:, :3, :3] = handmodel.rotation_matrix(theta[:, 3:6])
    H[:, :3, 3] = theta[:, :3]
    return H


def _object_poses(theta, labels, grasp: Grasp, rest_pose: np.ndarray) -> np.ndarray:
    """Object -> world per frame: rigid with the hand while held, at rest before and after."""
    labels = np.asarray(labels)
    H = _hand_matrix(theta) @ grasp.object_in_hand
    held = np.isin(labels, ("close", "hold", "manipulate"))
    out = H.copy()
    if held.any():
        first, last = np.flatnonzero(held)[[0, -1]]
        out[:first] = H[first]
        out[last + 1 :] = H[last]
    else:  # the sequence ends before the fingers close: the object waits where it will be grasped
        out[:] = rest_pose
    return out


def _add_tremor(rng, theta: np.ndarray, fps: float, held: np.ndarray, grasp: Grasp | None):
    """Band-limited tremor (sum of sinusoids in the tremor band), in place."""
    T = len(theta)
    t = np.arange(T) / fps

    def band(n_channels: int, amplitude: float) -> np.ndarray:
        f = rng.uniform(*TREMOR_HZ, size=(3, n_channels))
        ph = rng.uniform(0, 2 * np.pi, size=(3, n_channels))
        env = 1.0 + 0.3 * np.sin(2 * np.pi * 0.5 * t[:, None] + rng.uniform(0, 6.3, n_channels))
        return amplitude / np.sqrt(3) * env * np.sin(2 * np.pi * f[None] * t[:, None, None] + ph[None]).sum(1)

    theta[:, :3] += band(3, TREMOR_WRIST_M)
    rot = band(3, np.deg2rad(TREMOR_ROT_DEG))
    theta[:, 3:6] = handmodel.rotation_log(
        handmodel.rotation_matrix(rot) @ handmodel.rotation_matrix(theta[:, 3:6])
    )
    finger = band(20, np.deg2rad(TREMOR_FINGER_DEG))
    if grasp is not None:
        # fingers pressed on the object do not tremble against it
        touching = np.repeat(grasp.contacts, 4)
        finger[np.ix_(held, touching)] = 0.0
    theta[:, 6:] += finger
