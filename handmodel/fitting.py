"""Fitting the 26-DOF skeleton to 3D (and 2D) joint observations: the energy of the paper's Section 5.

    E(theta) = w_p3 E_pos3D + w_p2 E_pos2D + w_l E_lim + w_t E_temp

Units of the residuals (so of the weights), `FitWeights.units`:
- "mm" (the default of `fit`): E_pos3D in mm^2 (per joint), E_pos2D in px^2 (per joint, times the
  2D confidence), E_lim in degrees^2 (per angle outside its limits), E_temp in mm^2 (wrist
  translation) and degrees^2 (rotation and angles) of the deviation from constant velocity. The
  paper's weights (0.01, 5e-7, 0.03, 1e-3) then give a dominant 3D term; the 2D term is about
  1e-5 of it (a 10 mm error seen at 0.5 m is 4.8 px at 320x240: 0.01 x 100 = 1 against
  5e-7 x 22.6 = 1.1e-5), so a 2D+3D fit cannot differ from a 3D-only fit.
- "si": metres, pixels, radians. The same weights give a 2D term about 11x the 3D term for a
  lateral error (1e-6 against 1.1e-5) while depth is the 3D term's alone, limits that act as
  near-hard bounds and a smoothing a tenth of the 3D term: the sizes at which the paper's
  ablation (2D, 3D, 2D+3D fits differ) makes sense. The tracker uses "si" (docs/tracker.md).

Solvers, both on the same residuals with analytic Jacobians, batched over frames in numpy:
- ``method="lm"`` (default): Levenberg-Marquardt. It reaches a lower energy than the paper's
  conditioned gradient descent in the same 20 iterations and the same time
  (`benchmarks/bench_fit.py` prints both), so it is the default.
- ``method="gd"``: the paper's "conditioned gradient descent": a gradient step preconditioned by
  the diagonal of the Gauss-Newton matrix, with a per-frame step size that grows on success and
  halves on failure.

Both start from a closed-form initialisation: a rigid (Kabsch) fit of the palm joints, which are
fixed in the hand, then every finger's angles from its joint directions. On clean joints of a
skeleton with the same bone lengths that start is already exact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handmodel import skeleton as sk
from handmodel.joints import FINGER_JOINTS, PALM_JOINTS, PARENTS
from handmodel.kinematics import (
    MIRROR,
    RestGeometry,
    check_side,
    check_theta,
    local_joints,
    rest_geometry,
    rotation_log,
    rotation_matrix,
)

DEG = 180.0 / np.pi
_LIMIT_EPS = 1e-9
UNITS = {"mm": (1000.0, DEG), "si": (1.0, 1.0)}
"""Residual scale of (metres, radians) per `FitWeights.units`."""


def _temporal_scale(units: str) -> np.ndarray:
    m, rad = UNITS[units]
    return np.array([m] * 3 + [rad] * 23)


@dataclass(frozen=True)
class FitWeights:
    """Weights of the fitting energy (paper Section 5); units in the module docstring."""

    pos3d: float = 0.01
    """w_p3, per mm^2 of 3D joint distance."""
    pos2d: float = 5e-7
    """w_p2, per px^2 of 2D distance to the heatmap maxima (times their confidence)."""
    limits: float = 0.03
    """w_l, per degree^2 outside a joint limit."""
    temporal: float = 1e-3
    """w_t, per mm^2 / degree^2 of deviation from constant velocity."""
    units: str = "mm"
    """"mm" (mm, px, degrees) or "si" (m, px, radians): what the weights are per (module docstring)."""

    def __post_init__(self):
        if self.units not in UNITS:
            raise ValueError(f"FitWeights.units must be one of {sorted(UNITS)}, got {self.units!r}")
        for name in ("pos3d", "pos2d", "limits", "temporal"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"FitWeights.{name} must be finite and >= 0, got {value!r}")


@dataclass
class FitResult:
    """The fit of T frames. Unpacks as ``theta, joints = fit(...)``.

    theta:    (T, 26) poses
    joints:   (T, 21, 3) metres, the fitted skeleton's joints
    energy:   (T,) final energy per frame
    error_mm: (T,) mean 3D distance between fitted and observed joints, mm
    """

    theta: np.ndarray
    joints: np.ndarray
    energy: np.ndarray
    error_mm: np.ndarray
    iterations: int = 0
    method: str = "lm"
    extras: dict = field(default_factory=dict)

    def __iter__(self):
        yield self.theta
        yield self.joints


# ---------------------------------------------------------------------------------------------
# input checks
# ---------------------------------------------------------------------------------------------
def check_joints_3d(joints_3d, name: str = "joints_3d") -> np.ndarray:
    """(T, 21, 3) metres, finite, plausibly in metres; returns float64."""
    arr = np.asarray(joints_3d, dtype=float)
    if arr.ndim != 3 or arr.shape[1:] != (21, 3):
        raise ValueError(f"{name}: expected shape (T, 21, 3) in metres, got {arr.shape}")
    if arr.shape[0] == 0:
        raise ValueError(f"{name}: no frames")
    bad = ~np.isfinite(arr)
    if bad.any():
        frame, joint, _ = np.argwhere(bad)[0]
        raise ValueError(f"{name}: NaN or infinite value at frame {frame}, joint {joint}")
    spread = np.linalg.norm(arr - arr[:, :1], axis=-1).max()
    if spread > 1.0:
        raise ValueError(
            f"{name}: joints span {spread:.1f} units within one frame; expected metres "
            "(a hand spans about 0.2 m). Millimetres? Divide by 1000."
        )
    return arr


def _camera_matrix(camera) -> np.ndarray:
    K = np.asarray(camera, dtype=float)
    if K.shape == (4,):
        fx, fy, cx, cy = K
        K = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]])
    if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ValueError(f"camera: expected (fx, fy, cx, cy) or a 3x3 intrinsic matrix, got {camera!r}")
    return K


# ---------------------------------------------------------------------------------------------
# closed-form initialisation
# ---------------------------------------------------------------------------------------------
def _side_mirror(side: str) -> np.ndarray:
    return MIRROR if side == "left" else np.eye(3)


def kabsch(P: np.ndarray, Q: np.ndarray, weights=None) -> tuple[np.ndarray, np.ndarray]:
    """Rigid R (T, 3, 3), t (T, 3) minimising sum w ||R P + t - Q||^2; P (N, 3) or (T, N, 3), Q (T, N, 3)."""
    w = np.ones(Q.shape[-2]) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    P = np.broadcast_to(P, Q.shape)
    pc = np.einsum("n,tni->ti", w, P)
    qc = np.einsum("n,tni->ti", w, Q)
    H = np.einsum("n,tni,tnj->tij", w, P - pc[:, None], Q - qc[:, None])
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, -1, -2) @ np.swapaxes(U, -1, -2)))
    D = np.zeros_like(H)
    D[:, 0, 0] = 1.0
    D[:, 1, 1] = 1.0
    D[:, 2, 2] = d
    R = np.swapaxes(Vt, -1, -2) @ D @ np.swapaxes(U, -1, -2)
    t = qc - np.einsum("tij,tj->ti", R, pc)
    return R, t


def initial_theta(joints_3d: np.ndarray, rest: RestGeometry, side: str = "left") -> np.ndarray:
    """Closed-form pose `(T, 26)` from joints `(T, 21, 3)`: Kabsch on the palm, then per-finger angles."""
    T = joints_3d.shape[0]
    M = _side_mirror(side)
    palm_rest = np.concatenate([np.zeros(rest.palm.shape[:-2] + (1, 3)), rest.palm], -2) @ M  # (.., 6, 3)
    R, t = kabsch(palm_rest, joints_3d[:, list(PALM_JOINTS)])
    local = np.einsum("tji,tnj->tni", R, joints_3d - t[:, None]) @ M  # canonical right-hand frame
    theta = np.zeros((T, 26))
    theta[:, :3] = t
    theta[:, 3:6] = rotation_log(R)
    frames = np.broadcast_to(rest.frames, (T, 5, 3, 3))
    for f, idx in enumerate(FINGER_JOINTS):
        pts = local[:, list(idx)]  # (T, 4, 3) X0..X3
        segs = np.einsum("tji,tsj->tsi", frames[:, f], np.diff(pts, axis=1))  # in the finger frame
        segs /= np.linalg.norm(segs, axis=-1, keepdims=True) + 1e-12
        beta = np.arctan2(-segs[:, 0, 0], segs[:, 0, 1])
        along = -np.sin(beta)[:, None] * segs[..., 0] + np.cos(beta)[:, None] * segs[..., 1]
        c = np.arctan2(segs[..., 2], along)  # cumulative flexion per segment
        rel = np.diff(np.concatenate([np.zeros((T, 1)), c], 1), axis=1)
        rel = (rel + np.pi) % (2 * np.pi) - np.pi
        theta[:, 6 + 4 * f + 0] = rel[:, 0]
        theta[:, 6 + 4 * f + 1] = beta / sk.ABDUCTION_SIGN[f]
        theta[:, 6 + 4 * f + 2] = rel[:, 1]
        theta[:, 6 + 4 * f + 3] = rel[:, 2]
    theta[:, 6:] = np.clip(theta[:, 6:], sk.JOINT_LIMITS[:, 0], sk.JOINT_LIMITS[:, 1])
    return theta


# ---------------------------------------------------------------------------------------------
# kinematics with Jacobian
# ---------------------------------------------------------------------------------------------
_FINGER_CHAIN_ROWS = np.array([j for idx in FINGER_JOINTS for j in idx[1:]])  # X1..X3 per finger
_FINGER_BASE_ROWS = np.array([idx[0] for idx in FINGER_JOINTS])
_AR5 = np.arange(5)


def fk_with_jacobian(theta: np.ndarray, rest: RestGeometry, side: str, dip_pip_coupling: bool = False):
    """Joints `(T, 21, 3)` and their Jacobian `(T, 21, 3, 26)`.

    The Jacobian's rotation columns are for a left-multiplied rotation increment
    R <- exp([dw]) R, which is how `_apply_step` updates the pose.
    """
    T = theta.shape[0]
    a = theta[:, 6:].reshape(T, 5, 4)
    b = a[..., 1] * sk.ABDUCTION_SIGN
    k3 = a[..., 3].copy()
    if dip_pip_coupling:
        k3[:, 1:] = a[:, 1:, 2] * sk.DIP_PIP_RATIO
    c = np.cumsum(np.stack([a[..., 0], a[..., 2], k3], -1), -1)  # (T, 5, 3)
    sb, cb = np.sin(b)[..., None], np.cos(b)[..., None]
    sc, cc = np.sin(c), np.cos(c)
    frames_t = np.swapaxes(rest.frames, -1, -2)  # (.., 5, 3, 3)
    L = rest.lengths[..., None]  # (.., 5, 3, 1)

    # finger-frame vectors (T, 5, 3 segments, 3) -> hand frame, times segment length
    seg = (np.stack([-sb * cc, cb * cc, sc], -1) @ frames_t) * L
    dseg_dc = (np.stack([sb * sc, -cb * sc, cc], -1) @ frames_t) * L
    dseg_db = (np.stack([-cb * cc, -sb * cc, np.zeros_like(cc)], -1) @ frames_t) * L
    palm = np.broadcast_to(rest.palm, (T, 5, 3))

    local = np.zeros((T, 21, 3))
    local[:, _FINGER_BASE_ROWS] = palm
    local[:, _FINGER_CHAIN_ROWS] = (palm[:, :, None] + np.cumsum(seg, 2)).reshape(T, 15, 3)

    # per finger, d(X1..X3)/d(flex, abd, k2, k3): (T, 5, 3 joints, 3 xyz, 4)
    blocks = np.zeros((T, 5, 3, 3, 4))
    blocks[..., 0] = np.cumsum(dseg_dc, 2)
    blocks[..., 1] = np.cumsum(dseg_db, 2) * sk.ABDUCTION_SIGN[:, None, None]
    blocks[:, :, 1:, :, 2] = np.cumsum(dseg_dc[:, :, 1:], 2)
    blocks[:, :, 2, :, 3] = dseg_dc[:, :, 2]
    if dip_pip_coupling:
        blocks[:, 1:, 2, :, 2] += sk.DIP_PIP_RATIO * dseg_dc[:, 1:, 2]
        blocks[:, 1:, 2, :, 3] = 0.0
    per_finger = np.zeros((T, 5, 3, 3, 5, 4))
    per_finger[:, _AR5, :, :, _AR5, :] = np.moveaxis(blocks, 1, 0)
    J_local = np.zeros((T, 21, 3, 20))
    J_local[:, _FINGER_CHAIN_ROWS] = per_finger.reshape(T, 15, 3, 20)

    RM = rotation_matrix(theta[:, 3:6]) @ _side_mirror(side)
    q = local @ np.swapaxes(RM, -1, -2)  # joints relative to the wrist, camera frame
    J = np.zeros((T, 21, 3, 26))
    J[..., 0, 0] = J[..., 1, 1] = J[..., 2, 2] = 1.0
    # d(w x q)/dw = -[q]_x
    J[..., 0, 4], J[..., 0, 5] = q[..., 2], -q[..., 1]
    J[..., 1, 3], J[..., 1, 5] = -q[..., 2], q[..., 0]
    J[..., 2, 3], J[..., 2, 4] = q[..., 1], -q[..., 0]
    J[..., 6:] = RM[:, None] @ J_local
    return q + theta[:, None, :3], J


def _forward(theta, rest, side, coupling):
    local = local_joints(theta[:, 6:], rest, coupling)
    RM = rotation_matrix(theta[:, 3:6]) @ _side_mirror(side)
    return local @ np.swapaxes(RM, -1, -2) + theta[:, None, :3]


def _apply_step(theta: np.ndarray, delta: np.ndarray, coupling: bool) -> np.ndarray:
    out = theta.copy()
    out[:, :3] += delta[:, :3]
    out[:, 3:6] = rotation_log(rotation_matrix(delta[:, 3:6]) @ rotation_matrix(theta[:, 3:6]))
    out[:, 6:] += delta[:, 6:]
    if coupling:
        out[:, 6 + 4 * np.arange(1, 5) + 3] = out[:, 6 + 4 * np.arange(1, 5) + 2] * sk.DIP_PIP_RATIO
    return out


# ---------------------------------------------------------------------------------------------
# the energy
# ---------------------------------------------------------------------------------------------
@dataclass
class _Problem:
    """Observations of some frames, and the temporal anchors of each frame.

    A frame's temporal residuals are c_k (theta - anchor_k), k < 3: the second differences of the
    sequence that involve the frame, with its neighbours held fixed (see `_temporal_anchors`).
    """

    targets: np.ndarray  # (T, 21, 3) m
    conf3d: np.ndarray  # (T, 21)
    rest: RestGeometry
    side: str
    weights: FitWeights
    coupling: bool
    K: np.ndarray | None = None
    targets_2d: np.ndarray | None = None  # (T, 21, 2) px
    conf2d: np.ndarray | None = None  # (T, 21)
    anchors: np.ndarray | None = None  # (T, 3, 26)
    anchor_coef: np.ndarray | None = None  # (T, 3), 0 where a term does not exist
    iterations_done: int = 0

    def subset(self, idx) -> _Problem:
        def take(v):
            return None if v is None else v[idx]

        return _Problem(
            self.targets[idx], self.conf3d[idx], self.rest, self.side, self.weights, self.coupling, self.K,
            take(self.targets_2d), take(self.conf2d), take(self.anchors), take(self.anchor_coef),
        )  # fmt: skip

    def residuals(self, theta: np.ndarray, jacobian: bool):
        """Residuals and, if asked, the Gauss-Newton normal equations of every frame.

        Returns r (T, M) or (r, H (T, 26, 26), g (T, 26)) with H = J^T J, g = J^T r. The limit and
        temporal terms have diagonal Jacobians, so they are added to H and g directly instead of
        being stacked as rows (the batched J^T J is the hot spot of the fit).
        """
        w = self.weights
        if jacobian:
            x, Jx = fk_with_jacobian(theta, self.rest, self.side, self.coupling)
        else:
            x = _forward(theta, self.rest, self.side, self.coupling)
        T = theta.shape[0]
        metre, radian = UNITS[w.units]
        s3 = np.sqrt(w.pos3d * self.conf3d)[..., None] * metre  # (T, 21, 1)
        parts = [((x - self.targets) * s3).reshape(T, -1)]
        jrows = [(Jx * s3[..., None]).reshape(T, -1, 26)] if jacobian else []
        if self.targets_2d is not None and w.pos2d > 0:
            K = self.K
            z = np.maximum(x[..., 2], 1e-6)
            u = K[0, 0] * x[..., 0] / z + K[0, 2]
            v = K[1, 1] * x[..., 1] / z + K[1, 2]
            s2 = np.sqrt(w.pos2d * self.conf2d)[..., None]
            parts.append(((np.stack([u, v], -1) - self.targets_2d) * s2).reshape(T, -1))
            if jacobian:
                P = np.zeros(x.shape[:-1] + (2, 3))
                P[..., 0, 0] = K[0, 0] / z
                P[..., 0, 2] = -K[0, 0] * x[..., 0] / z**2
                P[..., 1, 1] = K[1, 1] / z
                P[..., 1, 2] = -K[1, 1] * x[..., 1] / z**2
                jrows.append(((P @ Jx) * s2[..., None]).reshape(T, -1, 26))
        diag_r = []  # residual blocks whose Jacobian is diagonal: (T, n), (T, n), param index
        if w.limits > 0:
            angles = theta[:, 6:]
            lo, hi = sk.JOINT_LIMITS[:, 0], sk.JOINT_LIMITS[:, 1]
            over = angles - np.clip(angles, lo, hi)
            sl = np.sqrt(w.limits) * radian
            # active on and beyond a bound: an angle resting on its limit (the closed-form start
            # clips there) must see the penalty in the linear model, or every step overshoots
            active = (angles <= lo + _LIMIT_EPS) | (angles >= hi - _LIMIT_EPS)
            diag_r.append((over * sl, active * sl, slice(6, 26)))
        if self.anchors is not None and w.temporal > 0:
            # the rotation's difference is log(R R_anchor^T), the geodesic one (axis-angle vectors
            # jump by 2 pi near an angle of pi); its Jacobian for the left-multiplied increments of
            # `_apply_step` is ~identity for the small frame-to-frame changes this term is about
            st = np.sqrt(w.temporal) * _temporal_scale(w.units) * self.anchor_coef[..., None]  # (T, 3, 26)
            R = rotation_matrix(theta[:, 3:6])
            for k in range(3):
                diff = theta - self.anchors[:, k]
                diff[:, 3:6] = rotation_log(R @ np.swapaxes(rotation_matrix(self.anchors[:, k, 3:6]), -1, -2))
                diag_r.append((diff * st[:, k], st[:, k], slice(0, 26)))
        r = np.concatenate(parts + [d[0] for d in diag_r], 1)
        if not jacobian:
            return r
        J = jrows[0] if len(jrows) == 1 else np.concatenate(jrows, 1)
        Jt = np.swapaxes(J, 1, 2)
        H = Jt @ J
        g = (Jt @ np.concatenate(parts, 1)[..., None])[..., 0]
        for rd, jd, cols in diag_r:
            idx = np.arange(26)[cols]
            H[:, idx, idx] += jd * jd
            g[:, cols] += jd * rd
        return r, H, g


def _rot(r: np.ndarray) -> np.ndarray:
    return rotation_matrix(np.asarray(r, float).reshape(-1, 3))


def _extrapolated(prev: np.ndarray, before: np.ndarray) -> np.ndarray:
    """Constant velocity from `before` to `prev` (26,) one frame on: 2 prev - before, and for the
    rotation (R_prev R_before^T) R_prev (on the rotation group, not on axis-angle vectors, which
    jump by 2 pi near an angle of pi)."""
    out = 2 * prev - before
    Rp, Rb = _rot(prev[3:6])[0], _rot(before[3:6])[0]
    out[3:6] = rotation_log(Rp @ Rb.T @ Rp)
    return out


def _midpoint(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(a + b) / 2, the rotation halfway along the geodesic from a to b."""
    out = (a + b) / 2
    Ra, Rb = _rot(a[3:6])[0], _rot(b[3:6])[0]
    out[3:6] = rotation_log(rotation_matrix(rotation_log(Rb @ Ra.T) / 2) @ Ra)
    return out


def _temporal_anchors(theta: np.ndarray, idx: np.ndarray, one_sided: bool):
    """Anchors `(n, 3, 26)` and coefficients `(n, 3)` of frames `idx` of the sequence `theta (T, 26)`.

    E_temp summed over a sequence is sum_s ||theta_{s-1} - 2 theta_s + theta_{s+1}||^2; holding the
    other frames fixed, each term in which frame t appears is c (theta_t - anchor):
      s = t-1: 1 * (theta_t - (2 theta_{t-1} - theta_{t-2}))   (the paper's online constant velocity)
      s = t:   2 * (theta_t - (theta_{t-1} + theta_{t+1}) / 2)
      s = t+1: 1 * (theta_t - (2 theta_{t+1} - theta_{t+2}))
    The global rotation's anchors and differences are taken on the rotation group (`_extrapolated`,
    `_midpoint`, `_Problem.residuals`). `one_sided` keeps only the first (online tracking: the future
    is unknown); where only one past frame exists it anchors to it (zero velocity).
    """
    T = theta.shape[0]
    n = len(idx)
    anchors = np.zeros((n, 3, 26))
    coef = np.zeros((n, 3))
    for i, t in enumerate(idx):
        if t >= 2:
            anchors[i, 0], coef[i, 0] = _extrapolated(theta[t - 1], theta[t - 2]), 1.0
        elif t == 1 and one_sided:
            anchors[i, 0], coef[i, 0] = theta[0], 1.0
        if one_sided:
            continue
        if 1 <= t <= T - 2:
            anchors[i, 1], coef[i, 1] = _midpoint(theta[t - 1], theta[t + 1]), 2.0
        if t <= T - 3:
            anchors[i, 2], coef[i, 2] = _extrapolated(theta[t + 1], theta[t + 2]), 1.0
    return anchors, coef


def _step(problem: _Problem, theta: np.ndarray, damping: np.ndarray, method: str, tol: float):
    """One damped Gauss-Newton (LM) or preconditioned gradient step for every frame, kept where
    it lowers that frame's energy. Returns theta, energy, damping, converged (per frame).

    damping (T, 2): LM's lambda and Nielsen's growth factor nu (lambda shrinks with the ratio of
    actual to predicted gain, grows by nu on a failed step); for GD the step size and 0.
    A frame has converged when the linear model predicts a relative gain below `tol`.
    """
    r, H, g = problem.residuals(theta, True)
    energy = (r**2).sum(1)
    diag = np.diagonal(H, axis1=1, axis2=2)
    lam = damping[:, 0]
    if method == "lm":
        eye = np.eye(26)
        scale = np.maximum(diag, 1e-9 * diag.max(1, keepdims=True) + 1e-300)
        delta = -np.linalg.solve(H + lam[:, None, None] * (scale[:, :, None] * eye), g[..., None])[..., 0]
    else:
        delta = -lam[:, None] * g / (diag + 1e-9)
    # E(delta) ~ E + 2 g.delta + delta' H delta under the Gauss-Newton model
    predicted = -(2.0 * (g * delta).sum(1) + (delta[:, None, :] @ H @ delta[..., None])[:, 0, 0])
    candidate = _apply_step(theta, delta, problem.coupling)
    cand_energy = (problem.residuals(candidate, False) ** 2).sum(1)
    better = cand_energy < energy
    # (a gradient step that overshoots predicts a loss: not converged, the step size shrinks)
    converged = (predicted >= 0.0) & (predicted <= tol * np.maximum(energy, 1e-30))
    theta = np.where(better[:, None], candidate, theta)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # a vanishing prediction
        gain_ratio = (energy - cand_energy) / np.maximum(predicted, 1e-300)
    energy = np.where(better, cand_energy, energy)
    damping = damping.copy()
    if method == "lm":
        nu = damping[:, 1]
        shrink = np.maximum(1.0 / 3.0, 1.0 - (2.0 * np.clip(gain_ratio, 0.0, 1.0) - 1.0) ** 3)
        damping[:, 0] = np.clip(np.where(better, lam * shrink, lam * nu), 1e-12, 1e12)
        damping[:, 1] = np.where(better, 2.0, nu * 2.0)
    else:
        damping[:, 0] = np.clip(np.where(better, lam * 1.5, lam * 0.5), 1e-6, 1e3)
    return theta, energy, damping, converged


def _initial_damping(n: int, method: str) -> np.ndarray:
    out = np.empty((n, 2))
    out[:, 0] = 1e-3 if method == "lm" else 1.0
    out[:, 1] = 2.0
    return out


def _solve_batch(
    problem: _Problem, theta: np.ndarray, iterations: int, method: str, temporal: bool, tol: float
):
    """All frames at once. With the temporal term the frames are coupled; they are updated in
    three interleaved groups (t mod 3), each against its neighbours' latest estimates: a block
    Gauss-Seidel sweep, which converges for any temporal weight (the energy is a sum of squares
    and every block update lowers it), where updating all frames at once can oscillate."""
    T = theta.shape[0]
    theta = theta.copy()
    damping = _initial_damping(T, method)
    energy = np.zeros(T)
    groups = [np.arange(c, T, 3) for c in range(3)] if temporal else [np.arange(T)]
    for step in range(iterations):
        problem.iterations_done = step + 1
        converged = np.zeros(T, bool)
        for idx in groups:
            sub = problem.subset(idx)
            if temporal:
                sub.anchors, sub.anchor_coef = _temporal_anchors(theta, idx, one_sided=False)
            theta[idx], energy[idx], damping[idx], converged[idx] = _step(
                sub, theta[idx], damping[idx], method, tol
            )
        if converged.all():
            break
    if iterations == 0 or temporal:  # report every frame's energy at the final estimate
        for idx in groups:
            sub = problem.subset(idx)
            if temporal:
                sub.anchors, sub.anchor_coef = _temporal_anchors(theta, idx, one_sided=False)
            energy[idx] = (sub.residuals(theta[idx], False) ** 2).sum(1)
    return theta, energy


def _fit_sequential(problem: _Problem, theta0, iterations, method, temporal, tol):
    """Frame by frame, as an online tracker: warm start from the previous fit (unless the closed
    form starts lower) and the one-sided constant-velocity term against the fitted past."""
    T = theta0.shape[0]
    theta = np.zeros((T, 26))
    energy = np.zeros(T)
    for t in range(T):
        sub = problem.subset(slice(t, t + 1))
        if temporal and t > 0:
            sub.anchors, sub.anchor_coef = _temporal_anchors(theta, [t], one_sided=True)
        start = theta0[t : t + 1]
        if t > 0:
            warm = theta[t - 1 : t]
            if (sub.residuals(warm, False) ** 2).sum() < (sub.residuals(start, False) ** 2).sum():
                start = warm
        th, damping = start, _initial_damping(1, method)
        en = (sub.residuals(th, False) ** 2).sum(1)
        for _ in range(iterations):
            th, en, damping, converged = _step(sub, th, damping, method, tol)
            if converged[0]:
                break
        theta[t], energy[t] = th[0], en[0]
    return theta, energy


class OnlineFit:
    """Frame-by-frame fitting, as a tracker runs it: each frame warm-starts from the last fit
    (unless the closed form starts lower) with the one-sided constant-velocity term against the
    two frames fitted before it (the paper's E_temp), at most `iterations` steps.

        fitter = OnlineFit(side="left", weights=FitWeights(units="si"), camera=(fx, fy, cx, cy))
        theta, joints = fitter.step(joints_3d, confidence=c3, joints_2d=uv, confidence_2d=c2)
        fitter.reset()   # the hand was lost: no warm start, no temporal term

    joints_3d (21, 3) m; confidence (21,) weights of the 3D terms; joints_2d (21, 2) px with
    `camera`; confidence_2d (21,). Returns theta (26,) and the fitted joints (21, 3).
    GD's step size carries over from frame to frame like the pose (restarting it at 1 every frame
    left 20 steps too few, and the constant-velocity term then carried the unconverged rest on: a
    drift of 3 cm in depth over 60 frames, tests/quick/test_tracker.py); LM's damping restarts.
    """

    def __init__(self, *, bone_lengths=None, shape_scale=None, side: str = "left", weights=None,
                 camera=None, iterations: int = 20, method: str = "gd", dip_pip_coupling: bool = False,
                 tol: float = 1e-7, compiled: bool = True):  # fmt: skip
        check_side(side)
        if method not in ("lm", "gd"):
            raise ValueError(f"method must be 'lm' or 'gd', got {method!r}")
        self.side, self.method, self.iterations, self.tol = side, method, int(iterations), tol
        self.weights = weights or FitWeights()
        self.coupling = dip_pip_coupling
        self.K = None if camera is None else _camera_matrix(camera)
        self.set_bone_lengths(bone_lengths, shape_scale)
        self.history: list[np.ndarray] = []
        self.final_energy: float | None = None
        self.compiled = compiled
        """Solve with the compiled one-frame kernel (`handmodel.fit_kernel`, numba); False: the
        numpy solver (same energy and steps; about 20x slower per frame)."""

    def set_bone_lengths(self, bone_lengths=None, shape_scale=None) -> None:
        """Use these bone lengths from the next frame on (a user's calibration)."""
        self.rest = rest_geometry(bone_lengths, shape_scale)
        self.bone_lengths = None if bone_lengths is None else np.asarray(bone_lengths, float)

    def reset(self) -> None:
        self.history = []
        self.final_energy = None

    def step(self, joints_3d, *, confidence=None, joints_2d=None, confidence_2d=None):
        targets = check_joints_3d(np.asarray(joints_3d, dtype=float).reshape(1, 21, 3))
        problem = _Problem(targets, _per_joint(confidence, 1, "confidence"), self.rest, self.side,
                           self.weights, self.coupling)  # fmt: skip
        if joints_2d is not None:
            if self.K is None:
                raise ValueError("joints_2d given without camera intrinsics (OnlineFit(camera=...))")
            t2 = np.asarray(joints_2d, dtype=float).reshape(1, 21, 2)
            if not np.all(np.isfinite(t2)):
                raise ValueError(
                    "joints_2d: NaN or infinite values (give confidence_2d=0 for missing joints)"
                )
            problem.K, problem.targets_2d = self.K, t2
            problem.conf2d = _per_joint(confidence_2d, 1, "confidence_2d")
        if self.history and self.weights.temporal > 0:
            past = self.history[-2:]
            if len(past) == 1:
                anchor = past[0]
            elif self.compiled:
                from handmodel import fit_kernel as K

                anchor = K.extrapolate(past[1], past[0])
            else:
                anchor = _extrapolated(past[1], past[0])
            problem.anchors, problem.anchor_coef = anchor[None, None].repeat(3, 1), np.array([[1.0, 0, 0]])
        carry = self.history and self.method == "gd"
        damping = self.damping if carry else _initial_damping(1, self.method)
        if self.compiled:
            theta, damping, joints = self._solve_compiled(problem, targets, damping[0])
        else:
            theta, damping = self._solve_numpy(problem, targets, damping)
            joints = _forward(theta[None], self.rest, self.side, self.coupling)[0]
        self.damping = damping
        self.history = (self.history + [theta])[-2:]
        return theta, joints

    def _start(self, energy_of, targets):
        """The last fit when it still explains this frame about as well as it did its own (energy
        at most 4x the last frame's final energy), else the closed-form start or the last fit,
        whichever has the lower energy (a fast move, or the first frame)."""
        closed = lambda: initial_theta(targets, self.rest, self.side)  # noqa: E731
        if not self.history:
            return closed()
        warm = self.history[-1][None]
        e_warm = energy_of(warm)
        if self.final_energy is not None and e_warm <= 4.0 * self.final_energy:
            return warm
        start = closed()
        return warm if e_warm < energy_of(start) else start

    def _solve_numpy(self, problem: _Problem, targets, damping):
        th = self._start(lambda t: (problem.residuals(t, False) ** 2).sum(), targets)
        energy = None
        for _ in range(self.iterations):
            th, energy, damping, converged = _step(problem, th, damping, self.method, self.tol)
            if converged[0]:
                break
        self.final_energy = None if energy is None else float(energy[0])
        return th[0], damping

    def _solve_compiled(self, problem: _Problem, targets, damping):
        from handmodel import fit_kernel as K

        params, flags = kernel_arrays(problem)
        th = self._start(lambda t: K.energy_of(t[0], params, flags), targets)
        theta, energy, damp = K.solve(th[0].copy(), damping.copy(), self.method == "lm", self.iterations,
                                      float(self.tol), params, flags)  # fmt: skip
        self.final_energy = float(energy)
        return theta, damp[None], K.joints(theta, params, flags)


def kernel_arrays(problem: _Problem) -> tuple[np.ndarray, np.ndarray]:
    """The compiled kernel's inputs for a one-frame problem: (packed float64 parameters,
    int64 flags: coupling, has 2D, has temporal); `fit_kernel.pack`."""
    from handmodel import fit_kernel as K

    w = problem.weights
    metre, radian = UNITS[w.units]
    rest = problem.rest
    has2d = problem.targets_2d is not None and w.pos2d > 0
    has_temp = problem.anchors is not None and w.temporal > 0 and problem.anchor_coef[0, 0] > 0
    params = K.pack(
        rest.palm, rest.lengths, rest.frames, sk.ABDUCTION_SIGN, _side_mirror(problem.side), sk.DIP_PIP_RATIO,
        problem.targets[0], np.sqrt(w.pos3d * problem.conf3d[0]) * metre,
        problem.K if has2d else np.eye(3), problem.targets_2d[0] if has2d else np.zeros((21, 2)),
        np.sqrt(w.pos2d * problem.conf2d[0]) if has2d else np.zeros(21),
        sk.JOINT_LIMITS[:, 0], sk.JOINT_LIMITS[:, 1], np.sqrt(w.limits) * radian if w.limits > 0 else 0.0,
        problem.anchors[0, 0] if has_temp else np.zeros(26),
        np.sqrt(w.temporal) * _temporal_scale(w.units) * (problem.anchor_coef[0, 0] if has_temp else 0.0),
    )  # fmt: skip
    return params, np.array([problem.coupling, has2d, has_temp], np.int64)


def fit(
    joints_3d,
    *,
    bone_lengths=None,
    shape_scale=None,
    side: str = "left",
    confidence=None,
    joints_2d=None,
    confidence_2d=None,
    camera=None,
    weights: FitWeights | None = None,
    iterations: int = 20,
    method: str = "lm",
    mode: str = "batch",
    init=None,
    dip_pip_coupling: bool = False,
    sequence: bool = True,
    tol: float = 1e-7,
) -> FitResult:
    """Fit the skeleton to observed joints.

    joints_3d:     (T, 21, 3) metres (or (21, 3) for one frame), camera frame, SynthHands order
    confidence:    optional (T, 21) weights of the 3D terms (0 drops a joint)
    joints_2d:     optional (T, 21, 2) pixel targets (heatmap maxima), with `camera`
                   (fx, fy, cx, cy) or 3x3 K and optional `confidence_2d` (T, 21)
    bone_lengths:  (20,) metres; default skeleton if None (see `calibrate_bone_lengths`)
    sequence:      the T frames are a time sequence, so the temporal term applies; pass False
                   for independent frames
    mode:          "batch": all frames at once, the temporal term over the whole sequence (an
                   offline smoother of the same energy). "sequential": frame by frame with warm
                   start, the temporal term against the fitted past frames only (what a tracker
                   does online).
    iterations:    at most this many steps (the paper: 20); a frame stops early once a step
                   lowers its energy by less than `tol` (relative); tol=0 always runs them all
    Returns a `FitResult` (unpacks as theta (T, 26), joints (T, 21, 3)).
    """
    check_side(side)
    if method not in ("lm", "gd"):
        raise ValueError(f"method must be 'lm' or 'gd', got {method!r}")
    if mode not in ("batch", "sequential"):
        raise ValueError(f"mode must be 'batch' or 'sequential', got {mode!r}")
    if not isinstance(iterations, int | np.integer) or iterations < 0:
        raise ValueError(f"iterations must be a non-negative integer, got {iterations!r}")
    single = np.ndim(joints_3d) == 2
    targets = check_joints_3d(np.asarray(joints_3d, dtype=float)[None] if single else joints_3d)
    T = targets.shape[0]
    weights = weights or FitWeights()
    rest = rest_geometry(bone_lengths, shape_scale)
    problem = _Problem(
        targets, _per_joint(confidence, T, "confidence"), rest, side, weights, dip_pip_coupling
    )
    if joints_2d is not None:
        if camera is None:
            raise ValueError("joints_2d given without camera intrinsics (camera=(fx, fy, cx, cy))")
        t2 = np.asarray(joints_2d, dtype=float)
        t2 = t2[None] if single else t2
        if t2.shape != (T, 21, 2):
            raise ValueError(f"joints_2d: expected shape ({T}, 21, 2) in pixels, got {t2.shape}")
        if not np.all(np.isfinite(t2)):
            raise ValueError("joints_2d: NaN or infinite values (give confidence_2d=0 for missing joints)")
        problem.K = _camera_matrix(camera)
        problem.targets_2d = t2
        problem.conf2d = _per_joint(confidence_2d, T, "confidence_2d")
    if init is None:
        theta0 = initial_theta(targets, rest, side)
    else:
        theta0 = check_theta(np.array(init, dtype=float).reshape(T, 26), "init")
    temporal = sequence and weights.temporal > 0 and T > 1
    if mode == "batch":
        theta, energy = _solve_batch(problem, theta0, iterations, method, temporal, tol)
    else:
        theta, energy = _fit_sequential(problem, theta0, iterations, method, temporal, tol)
    joints = _forward(theta, rest, side, dip_pip_coupling)
    error_mm = np.linalg.norm(joints - targets, axis=-1).mean(-1) * 1000.0
    if single:
        return FitResult(theta[0], joints[0], energy[0], error_mm[0], iterations, method)
    return FitResult(theta, joints, energy, error_mm, iterations, method)


def _per_joint(values, T: int, name: str) -> np.ndarray:
    if values is None:
        return np.ones((T, 21))
    arr = np.asarray(values, dtype=float)
    if arr.shape == (21,):
        arr = np.broadcast_to(arr, (T, 21))
    if arr.shape != (T, 21) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name}: expected finite non-negative weights shaped ({T}, 21), got {arr.shape}")
    return np.array(arr)


def fitting_energy(theta, joints_3d, *, weights: FitWeights | None = None, **kwargs) -> np.ndarray:
    """The energy `(T,)` of poses `(T, 26)` against joints `(T, 21, 3)` (no temporal term)."""
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    targets = check_joints_3d(np.asarray(joints_3d, dtype=float).reshape(-1, 21, 3))
    rest = rest_geometry(kwargs.get("bone_lengths"), kwargs.get("shape_scale"))
    problem = _Problem(
        targets,
        np.ones(targets.shape[:2]),
        rest,
        kwargs.get("side", "left"),
        weights or FitWeights(),
        kwargs.get("dip_pip_coupling", False),
    )
    return (problem.residuals(theta, False) ** 2).sum(1)


def limit_energy(theta) -> np.ndarray:
    """E_lim in degrees^2 per pose `(..., 26)` (unweighted): squared excess beyond every limit."""
    a = np.rad2deg(np.asarray(theta, dtype=float)[..., 6:])
    lo, hi = sk.JOINT_LIMITS_DEG[:, 0], sk.JOINT_LIMITS_DEG[:, 1]
    return (np.clip(lo - a, 0, None) ** 2 + np.clip(a - hi, 0, None) ** 2).sum(-1)


def calibrate_bone_lengths(joints_3d) -> np.ndarray:
    """Bone lengths `(20,)` metres from observed joints `(T, 21, 3)`: the median length of every bone.

    This is the paper's per-user calibration step: a user holds the hand in view for a few
    frames, and each joint-to-parent distance is taken as the median over frames (robust to the
    occasional bad detection).
    """
    joints = check_joints_3d(np.asarray(joints_3d, dtype=float).reshape(-1, 21, 3))
    child = np.arange(1, 21)
    parent = np.array(PARENTS)[1:]
    lengths = np.linalg.norm(joints[:, child] - joints[:, parent], axis=-1)  # (T, 20)
    return np.median(lengths, axis=0)
