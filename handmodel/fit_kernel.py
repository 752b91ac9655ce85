"""One frame of the fitting energy, compiled (numba): what `OnlineFit` runs per tracked frame.

The numpy solver (`handmodel.fitting`) is batched over frames; one frame at a time it is bound by
Python and numpy call overhead (about 60 small array operations per iteration, 0.5-1 ms), not by
arithmetic. This kernel computes the same residuals, Gauss-Newton normal equations and steps as
`_Problem.residuals` and `_step` for a single frame: the same energy, the same Jacobian
(left-multiplied rotation increments), the same LM damping and GD step rules and the same one-sided
temporal term on the rotation group. It uses that a joint's Jacobian has at most 10 non-zero
columns (the 6 global DOF and its finger's 4 angles), and takes its inputs packed in one float
array (`pack`), which keeps numba's per-call argument checks short.
`tests/quick/test_fit_kernel.py` checks it against the numpy solver.

Joint layout (SynthHands): 0 wrist, finger f (thumb..little) 1 + 4 f .. 4 + 4 f.
"""

from __future__ import annotations

import numba as nb
import numpy as np

_LIMIT_EPS = 1e-9

# offsets into the packed parameter array (see `pack`)
PALM, LENGTHS, FRAMES, ABSIGN, MIRROR, RATIO = 0, 15, 30, 75, 80, 89
TARGETS, S3, KMAT, T2, S2, LO, HI, SL, ANCHOR, ST = 90, 153, 174, 183, 225, 246, 266, 286, 287, 313
SIZE = 339
# flags: coupling, has 2D, has temporal


def pack(palm, lengths, frames, absign, mirror, ratio, targets, s3, K, t2, s2, lo, hi, sl, anchor, st):
    """Every input of `normal_equations` in one float64 array (offsets above)."""
    out = np.empty(SIZE)
    parts = ((PALM, palm), (LENGTHS, lengths), (FRAMES, frames), (ABSIGN, absign), (MIRROR, mirror),
             (RATIO, ratio), (TARGETS, targets), (S3, s3), (KMAT, K), (T2, t2), (S2, s2), (LO, lo),
             (HI, hi), (SL, sl), (ANCHOR, anchor), (ST, st))  # fmt: skip
    for offset, value in parts:
        v = np.asarray(value, np.float64).ravel()
        out[offset : offset + v.size] = v
    return out


@nb.njit(cache=True)
def rodrigues(w0, w1, w2):
    """Axis-angle -> rotation (3, 3), as `kinematics.rotation_matrix`."""
    a2 = w0 * w0 + w1 * w1 + w2 * w2
    if a2 < 1e-8:
        a, b = 1.0 - a2 / 6.0, 0.5 - a2 / 24.0
    else:
        ang = np.sqrt(a2)
        a, b = np.sin(ang) / ang, (1.0 - np.cos(ang)) / a2
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - b * (w1 * w1 + w2 * w2)
    R[1, 1] = 1.0 - b * (w0 * w0 + w2 * w2)
    R[2, 2] = 1.0 - b * (w0 * w0 + w1 * w1)
    R[0, 1] = -a * w2 + b * w0 * w1
    R[1, 0] = a * w2 + b * w0 * w1
    R[0, 2] = a * w1 + b * w0 * w2
    R[2, 0] = -a * w1 + b * w0 * w2
    R[1, 2] = -a * w0 + b * w1 * w2
    R[2, 1] = a * w0 + b * w1 * w2
    return R


@nb.njit(cache=True)
def log_rotation(R, out, at):
    """Rotation (3, 3) -> axis-angle written to out[at:at+3], angle in [0, pi] (`rotation_log`)."""
    cos = min(max((R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0, -1.0), 1.0)
    angle = np.arccos(cos)
    v0, v1, v2 = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    s = np.sin(angle)
    if s > 1e-6:
        k = angle / (2.0 * s)
        out[at], out[at + 1], out[at + 2] = v0 * k, v1 * k, v2 * k
        return
    if angle < 1.0:
        out[at], out[at + 1], out[at + 2] = 0.5 * v0, 0.5 * v1, 0.5 * v2
        return
    best, col = -1.0, 0
    for c in range(3):
        m0 = (R[0, c] + R[c, 0]) / 2.0 + (1.0 if c == 0 else 0.0)
        m1 = (R[1, c] + R[c, 1]) / 2.0 + (1.0 if c == 1 else 0.0)
        m2 = (R[2, c] + R[c, 2]) / 2.0 + (1.0 if c == 2 else 0.0)
        n = np.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
        if n > best:
            best, col = n, c
    a0 = ((R[0, col] + R[col, 0]) / 2.0 + (1.0 if col == 0 else 0.0)) / best
    a1 = ((R[1, col] + R[col, 1]) / 2.0 + (1.0 if col == 1 else 0.0)) / best
    a2 = ((R[2, col] + R[col, 2]) / 2.0 + (1.0 if col == 2 else 0.0)) / best
    sign = 1.0 if a0 * v0 + a1 * v1 + a2 * v2 + 1e-300 >= 0 else -1.0
    out[at], out[at + 1], out[at + 2] = a0 * sign * angle, a1 * sign * angle, a2 * sign * angle


@nb.njit(cache=True)
def forward(theta, P, coupling, jac, x, J):
    """Joints x (21, 3) and, with `jac`, J (21, 3, 10): each joint's Jacobian on its 10 columns
    (the 6 global DOF, then its finger's 4 angles; the wrist's last 4 are 0)."""
    ratio = P[RATIO]
    R = rodrigues(theta[3], theta[4], theta[5])
    RM = np.empty((3, 3))  # R @ mirror (mirror is diagonal)
    for r in range(3):
        for c in range(3):
            RM[r, c] = R[r, c] * P[MIRROR + 4 * c]
    local = np.zeros((21, 3))
    Jl = np.zeros((21, 3, 4))
    for f in range(5):
        a0, a2, a3 = theta[6 + 4 * f], theta[8 + 4 * f], theta[9 + 4 * f]
        sgn = P[ABSIGN + f]
        b = theta[7 + 4 * f] * sgn
        k3 = a2 * ratio if (coupling and f >= 1) else a3
        sb, cb = np.sin(b), np.cos(b)
        base = 1 + 4 * f
        for k in range(3):
            local[base, k] = P[PALM + 3 * f + k]
        c = 0.0
        for s in range(3):
            c += a0 if s == 0 else (a2 if s == 1 else k3)
            sc, cc = np.sin(c), np.cos(c)
            L = P[LENGTHS + 3 * f + s]
            row = base + 1 + s
            for k in range(3):
                F0, F1, F2 = (
                    P[FRAMES + 9 * f + 3 * k],
                    P[FRAMES + 9 * f + 3 * k + 1],
                    P[FRAMES + 9 * f + 3 * k + 2],
                )
                local[row, k] = local[row - 1, k] + (F0 * (-sb * cc) + F1 * (cb * cc) + F2 * sc) * L
                if jac:
                    dc = (F0 * (sb * sc) + F1 * (-cb * sc) + F2 * cc) * L
                    db = (F0 * (-cb * cc) + F1 * (-sb * cc)) * L
                    prev = Jl[row - 1, k]  # the base joint's row is 0
                    Jl[row, k, 0] = prev[0] + dc
                    Jl[row, k, 1] = prev[1] + db * sgn
                    Jl[row, k, 2] = (prev[2] + dc) if s >= 1 else 0.0
                    if s == 2:
                        if coupling and f >= 1:
                            Jl[row, k, 2] += ratio * dc
                        else:
                            Jl[row, k, 3] = dc
    for j in range(21):
        q0 = RM[0, 0] * local[j, 0] + RM[0, 1] * local[j, 1] + RM[0, 2] * local[j, 2]
        q1 = RM[1, 0] * local[j, 0] + RM[1, 1] * local[j, 1] + RM[1, 2] * local[j, 2]
        q2 = RM[2, 0] * local[j, 0] + RM[2, 1] * local[j, 1] + RM[2, 2] * local[j, 2]
        x[j, 0], x[j, 1], x[j, 2] = q0 + theta[0], q1 + theta[1], q2 + theta[2]
        if jac:
            for r in range(3):
                for c in range(10):
                    J[j, r, c] = 0.0
                J[j, r, r] = 1.0
            J[j, 0, 4], J[j, 0, 5] = q2, -q1
            J[j, 1, 3], J[j, 1, 5] = -q2, q0
            J[j, 2, 3], J[j, 2, 4] = q1, -q0
            for r in range(3):
                for c in range(4):
                    J[j, r, 6 + c] = RM[r, 0] * Jl[j, 0, c] + RM[r, 1] * Jl[j, 1, c] + RM[r, 2] * Jl[j, 2, c]


@nb.njit(cache=True)
def _columns(j):
    """The theta indices of joint j's 10 Jacobian columns."""
    cols = np.empty(10, np.int64)
    for c in range(6):
        cols[c] = c
    f = (j - 1) // 4 if j > 0 else 0
    for c in range(4):
        cols[6 + c] = 6 + 4 * f + c
    return cols


@nb.njit(cache=True)
def normal_equations(theta, P, flags, jac, H, g):
    """The energy of one frame; with `jac`, H (26, 26) = J^T J and g (26,) = J^T r written in place
    (`_Problem.residuals`). flags: coupling, has 2D, has temporal."""
    coupling, has2d, has_temp = flags[0] != 0, flags[1] != 0, flags[2] != 0
    x = np.empty((21, 3))
    J = np.empty((21, 3, 10))
    forward(theta, P, coupling, jac, x, J)
    if jac:
        H[:] = 0.0
        g[:] = 0.0
    energy = 0.0
    rows = np.empty((3, 10))
    res = np.empty(3)
    for j in range(21):
        cols = _columns(j)
        nc = 10 if j > 0 else 6
        s3 = P[S3 + j]
        n = 0
        for k in range(3):
            r = (x[j, k] - P[TARGETS + 3 * j + k]) * s3
            energy += r * r
            if jac:
                res[n] = r
                for c in range(nc):
                    rows[n, c] = J[j, k, c] * s3
                n += 1
        if jac:
            _accumulate(H, g, rows, res, n, cols, nc)
        if has2d:
            s2 = P[S2 + j]
            z = max(x[j, 2], 1e-6)
            fx, cx, fy, cy = P[KMAT], P[KMAT + 2], P[KMAT + 4], P[KMAT + 5]
            ru = (fx * x[j, 0] / z + cx - P[T2 + 2 * j]) * s2
            rv = (fy * x[j, 1] / z + cy - P[T2 + 2 * j + 1]) * s2
            energy += ru * ru + rv * rv
            if jac:
                p00, p02 = fx / z, -fx * x[j, 0] / (z * z)
                p11, p12 = fy / z, -fy * x[j, 1] / (z * z)
                for c in range(nc):
                    rows[0, c] = (p00 * J[j, 0, c] + p02 * J[j, 2, c]) * s2
                    rows[1, c] = (p11 * J[j, 1, c] + p12 * J[j, 2, c]) * s2
                res[0], res[1] = ru, rv
                _accumulate(H, g, rows, res, 2, cols, nc)
    sl = P[SL]
    if sl > 0:
        for k in range(20):
            a = theta[6 + k]
            lo, hi = P[LO + k], P[HI + k]
            r = (a - min(max(a, lo), hi)) * sl
            energy += r * r
            if jac and (a <= lo + _LIMIT_EPS or a >= hi - _LIMIT_EPS):
                H[6 + k, 6 + k] += sl * sl
                g[6 + k] += sl * r
    if has_temp:
        diff = np.empty(26)
        for k in range(26):
            diff[k] = theta[k] - P[ANCHOR + k]
        Ra = rodrigues(P[ANCHOR + 3], P[ANCHOR + 4], P[ANCHOR + 5])
        log_rotation(rodrigues(theta[3], theta[4], theta[5]) @ Ra.T, diff, 3)
        for k in range(26):
            st = P[ST + k]
            r = diff[k] * st
            energy += r * r
            if jac:
                H[k, k] += st * st
                g[k] += st * r
    return energy


@nb.njit(cache=True)
def _accumulate(H, g, rows, res, n, cols, nc):
    for a in range(nc):
        ca = cols[a]
        ga = 0.0
        for i in range(n):
            ga += rows[i, a] * res[i]
        g[ca] += ga
        for b in range(nc):
            h = 0.0
            for i in range(n):
                h += rows[i, a] * rows[i, b]
            H[ca, cols[b]] += h


@nb.njit(cache=True)
def apply_step(theta, delta, coupling, ratio):
    out = theta.copy()
    for k in range(3):
        out[k] += delta[k]
    log_rotation(rodrigues(delta[3], delta[4], delta[5]) @ rodrigues(theta[3], theta[4], theta[5]), out, 3)
    for k in range(6, 26):
        out[k] += delta[k]
    if coupling:
        for f in range(1, 5):
            out[6 + 4 * f + 3] = out[6 + 4 * f + 2] * ratio
    return out


@nb.njit(cache=True)
def energy_of(theta, P, flags):
    H = np.empty((1, 1))
    g = np.empty(1)
    return normal_equations(theta, P, flags, False, H, g)


@nb.njit(cache=True)
def solve(theta, damping, lm, iterations, tol, P, flags):
    """At most `iterations` damped Gauss-Newton (lm) or preconditioned gradient steps from theta
    (`fitting._step`); returns (theta, energy, damping)."""
    coupling, ratio = flags[0] != 0, P[RATIO]
    theta = theta.copy()
    damping = damping.copy()
    H = np.empty((26, 26))
    g = np.empty(26)
    energy = energy_of(theta, P, flags)
    for _ in range(iterations):
        energy = normal_equations(theta, P, flags, True, H, g)
        lam = damping[0]
        diag = np.empty(26)
        for k in range(26):
            diag[k] = H[k, k]
        if lm:
            dmax = diag.max()
            A = H.copy()
            for k in range(26):
                A[k, k] += lam * max(diag[k], 1e-9 * dmax + 1e-300)
            delta = -np.linalg.solve(A, g)
        else:
            delta = -lam * g / (diag + 1e-9)
        predicted = -(2.0 * (g @ delta) + delta @ (H @ delta))
        candidate = apply_step(theta, delta, coupling, ratio)
        cand_energy = energy_of(candidate, P, flags)
        better = cand_energy < energy
        converged = predicted >= 0.0 and predicted <= tol * max(energy, 1e-30)
        gain = (energy - cand_energy) / max(predicted, 1e-300)
        if better:
            theta = candidate
            energy = cand_energy
        if lm:
            nu = damping[1]
            shrink = max(1.0 / 3.0, 1.0 - (2.0 * min(max(gain, 0.0), 1.0) - 1.0) ** 3)
            damping[0] = min(max(lam * shrink if better else lam * nu, 1e-12), 1e12)
            damping[1] = 2.0 if better else nu * 2.0
        else:
            damping[0] = min(max(lam * 1.5 if better else lam * 0.5, 1e-6), 1e3)
        if converged:
            break
    return theta, energy, damping


@nb.njit(cache=True)
def extrapolate(prev, before):
    """Constant velocity one frame on (`fitting._extrapolated`): 2 prev - before, the rotation
    (R_prev R_before^T) R_prev."""
    out = 2.0 * prev - before
    Rp = rodrigues(prev[3], prev[4], prev[5])
    Rb = rodrigues(before[3], before[4], before[5])
    log_rotation(Rp @ Rb.T @ Rp, out, 3)
    return out


@nb.njit(cache=True)
def joints(theta, P, flags):
    """The skeleton's joints (21, 3) for theta."""
    x = np.empty((21, 3))
    J = np.empty((21, 3, 10))
    forward(theta, P, flags[0] != 0, False, x, J)
    return x
