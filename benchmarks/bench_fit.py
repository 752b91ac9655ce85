"""Speed of the 20-iteration skeleton fit on one core, against scipy.optimize.least_squares.

Noisy joints (5 mm per coordinate) of random in-limit poses are fitted by
- our Levenberg-Marquardt (the default) and the paper's conditioned gradient descent, one frame
  per call (`fit`'s numpy solver), batched (all frames in one call) and `online`: one frame per
  call through the compiled one-frame kernel (`OnlineFit`, `handmodel.fit_kernel`), what the
  tracker runs per frame, reset before each problem (so from the same closed-form start, no warm
  start from the previous problem);
- scipy's least_squares (trust-region reflective, one frame per call) on the SAME residuals from
  the SAME start: the residual function is the plain forward kinematics (no Jacobian), and the
  analytic Jacobian is computed only when scipy asks for it (`jac=`).

Every timed solver is warmed up first and then timed `--repeats` times (the same count for all,
interleaved round by round so that load from other processes hits them alike); figures are
medians, with min-max beside them.

Equal stopping energy: ours runs first; scipy is then stopped, per problem, as soon as one of its
residual evaluations reaches ours' final energy of that problem (within 0.1 %); the target is the
highest of ours' three modes' energies, so it is reached by all of them. The ratio
`speedup_vs_scipy_*` is scipy's time to that energy over ours. Problems where scipy never gets
there are counted (scipy then runs to its own convergence, which is what is timed for them).
scipy is also run to its own convergence, and the per-problem final energies of ours (one frame
per call and batched) are compared with it. Prints `FIGURE name value unit` lines for make bench.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"  # one core, before numpy loads

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

import handmodel as hm  # noqa: E402
from handmodel.fitting import DEG, OnlineFit, _apply_step, _forward, fk_with_jacobian, initial_theta  # noqa: E402
from handmodel.kinematics import rest_geometry  # noqa: E402
from handmodel.skeleton import JOINT_LIMITS  # noqa: E402

RTOL = 1e-3  # "reaches ours' energy": within 0.1 %
MODES = ("single", "batched", "online")
"""One frame per call (numpy solver), all frames in one call, one frame per call compiled."""


def make_data(n: int, seed: int = 0, noise_m: float = 0.005):
    rng = np.random.default_rng(seed)
    theta = np.zeros((n, 26))
    theta[:, :3] = rng.normal([0.0, 0.0, 0.5], 0.05, (n, 3))
    theta[:, 3:6] = rng.normal(0, 1.0, (n, 3))
    theta[:, 6:] = hm.sample_in_limits(rng, n, margin=0.05)
    joints = hm.forward_kinematics(theta)
    return joints + rng.normal(0, noise_m, joints.shape)


class _Reached(Exception):
    pass


class ScipyFit:
    """least_squares per frame on our residuals (3D + limits, the energy `fit` reports with
    sequence=False), parameterised as an increment from the same closed-form start as ours
    (rotation composed on the left, like our solver)."""

    def __init__(self, targets: np.ndarray, weights: hm.FitWeights):
        self.rest = rest_geometry()
        self.targets = targets
        self.s3 = np.sqrt(weights.pos3d) * 1000.0
        self.sl = np.sqrt(weights.limits) * DEG
        self.theta0 = initial_theta(targets, self.rest)

    def _theta(self, d, i):
        return _apply_step(self.theta0[i : i + 1], d[None], False)

    def residual(self, d, i):
        th = self._theta(d, i)
        x = _forward(th, self.rest, "left", False)  # plain forward kinematics
        a = th[0, 6:]
        over = a - np.clip(a, JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        return np.concatenate([((x[0] - self.targets[i]) * self.s3).ravel(), over * self.sl])

    def jacobian(self, d, i):
        th = self._theta(d, i)
        _, J = fk_with_jacobian(th, self.rest, "left")
        a = th[0, 6:]
        over = a - np.clip(a, JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        Jl = np.zeros((20, 26))
        Jl[np.arange(20), 6 + np.arange(20)] = (over != 0) * self.sl
        return np.concatenate([J[0].reshape(63, 26) * self.s3, Jl])

    def run(self, target_energy=None):
        """Solve every frame; with `target_energy` (per frame) stop a frame at the first residual
        evaluation whose energy is within RTOL of its target. Returns (seconds, energies, reached)."""
        n = len(self.targets)
        energies = np.empty(n)
        reached = np.zeros(n, bool)
        start = time.perf_counter()
        for i in range(n):
            if target_energy is None:
                fun = self.residual
            else:
                goal = target_energy[i] * (1.0 + RTOL)

                def fun(d, i=i, goal=goal):
                    r = self.residual(d, i)
                    e = float(r @ r)
                    if e <= goal:
                        energies[i] = e
                        raise _Reached
                    return r

            try:
                sol = least_squares(
                    fun, np.zeros(26), jac=self.jacobian, method="trf", x_scale="jac", args=(i,)
                )
                energies[i] = float((sol.fun**2).sum())
            except _Reached:
                reached[i] = True
        return time.perf_counter() - start, energies, reached


def spread(xs) -> str:
    return f"median {statistics.median(xs) * 1e3:.3f} ms (min {min(xs) * 1e3:.3f}, max {max(xs) * 1e3:.3f})"


def compare(name: str, ours: np.ndarray, ref: np.ndarray) -> None:
    rel = ours / ref - 1.0
    print(
        f"  {name}: mean energy {ours.mean():.4f} vs scipy {ref.mean():.4f}; per problem ours/scipy - 1: "
        f"median {np.median(rel) * 100:+.3f} %, worst {rel.max() * 100:+.3f} %, "
        f"best {rel.min() * 100:+.3f} %; "
        f"ours within 0.1 % of scipy or lower on {(rel <= RTOL).mean() * 100:.0f} % of {len(rel)} problems"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer frames and repeats")
    parser.add_argument("--full", action="store_true")
    parser.add_argument(
        "--repeats", type=int, default=0, help="timed runs per solver (default 3 quick, 7 full)"
    )
    parser.add_argument("--per-problem", action="store_true", help="print every problem's energies")
    args = parser.parse_args()
    n_single = 40 if args.quick else 200
    n_batch = 200 if args.quick else 1000
    repeats = args.repeats or (3 if args.quick else 7)
    weights = hm.FitWeights()
    data = make_data(max(n_single, n_batch))
    single = data[:n_single]
    sp = ScipyFit(single, weights)

    def per_frame(method):
        return np.array([hm.fit(j, method=method, sequence=False).energy for j in single])

    def batched(method):
        return hm.fit(data[:n_batch], method=method, sequence=False)

    fitters = {m: OnlineFit(method=m) for m in ("lm", "gd")}

    def online(method):
        f, out = fitters[method], np.empty(len(single))
        for i, j in enumerate(single):
            f.reset()  # no warm start from the previous problem
            f.step(j)
            out[i] = f.final_energy
        return out

    # ours first (warm-up, energies), then scipy's targets from them
    energy, res_b = {}, {}
    for method in ("lm", "gd"):
        energy[method, "single"] = per_frame(method)
        res_b[method] = batched(method)
        energy[method, "batched"] = res_b[method].energy[:n_single]
        energy[method, "online"] = online(method)
    targets = {m: np.max([energy[m, md] for md in MODES], axis=0) for m in ("lm", "gd")}
    # scipy warm-up: one full pass to convergence (its energies are the reference)
    _, e_scipy, _ = sp.run()

    jobs = {
        ("lm", "single"): lambda: per_frame("lm"),
        ("lm", "batched"): lambda: batched("lm"),
        ("gd", "single"): lambda: per_frame("gd"),
        ("gd", "batched"): lambda: batched("gd"),
        ("lm", "online"): lambda: online("lm"),
        ("gd", "online"): lambda: online("gd"),
        ("scipy", "converged"): lambda: sp.run(),
        ("scipy", "to_lm"): lambda: sp.run(targets["lm"]),
        ("scipy", "to_gd"): lambda: sp.run(targets["gd"]),
    }
    per = {k: (n_batch if k[1] == "batched" else n_single) for k in jobs}
    times = {k: [] for k in jobs}
    reached = {}
    for _ in range(repeats):  # interleaved rounds
        for key, fn in jobs.items():
            start = time.perf_counter()
            out = fn()
            times[key].append((time.perf_counter() - start) / per[key])
            if key[0] == "scipy":
                reached[key] = out[2]
    med = {k: statistics.median(v) for k, v in times.items()}

    print(
        f"{n_single} frames one per call, {n_batch} batched; {repeats} timed runs after a warm-up, per frame:"
    )
    for method in ("lm", "gd"):
        for mode in MODES:
            print(f"{method} {mode}: {spread(times[method, mode])}")
            print(f"FIGURE fit_{method}_{mode}_ms {med[method, mode] * 1e3:.3f} ms/frame")
        print(f"FIGURE fit_{method}_energy {energy[method, 'single'].mean():.4f} energy")
        print(f"FIGURE fit_{method}_batched_energy {energy[method, 'batched'].mean():.4f} energy")
        print(f"  {method} batched mean 3D error to the noisy targets {res_b[method].error_mm.mean():.2f} mm")
    print(f"scipy least_squares (trf, plain FK residuals, analytic J on request), to convergence: "
          f"{spread(times['scipy', 'converged'])}, mean energy {e_scipy.mean():.4f}")  # fmt: skip
    print(f"FIGURE fit_scipy_ms {med['scipy', 'converged'] * 1e3:.3f} ms/frame")
    print(f"FIGURE fit_scipy_energy {e_scipy.mean():.4f} energy")

    print(f"final energies per problem (first {n_single} frames), ours vs scipy run to convergence:")
    for method in ("lm", "gd"):
        for mode in MODES:
            compare(f"{method} {mode}", energy[method, mode], e_scipy)
            rel = energy[method, mode] / e_scipy - 1.0
            print(f"FIGURE fit_{method}_{mode}_energy_over_scipy_median {np.median(rel) * 100:+.4f} %")
            print(f"FIGURE fit_{method}_{mode}_energy_over_scipy_worst {rel.max() * 100:+.4f} %")
    if args.per_problem:
        print("problem  " + "  ".join(f"{m}_{md:>7}" for m in ("lm", "gd") for md in MODES) + "  scipy")
        for i in range(n_single):
            row = [energy[m, md][i] for m in ("lm", "gd") for md in MODES] + [e_scipy[i]]
            print(f"{i:7d}  " + "  ".join(f"{v:9.4f}" for v in row))

    print("time to the same energy (scipy stopped at ours' final energy, per problem, within 0.1 %):")
    for method in ("lm", "gd"):
        key = ("scipy", f"to_{method}")
        ok = reached[key]
        rest = "" if ok.all() else " (the rest ran to scipy's own convergence, above ours' energy)"
        print(
            f"scipy to {method}'s energy: {spread(times[key])}; "
            f"reached on {ok.sum()}/{len(ok)} problems{rest}"
        )
        print(f"FIGURE fit_scipy_to_{method}_energy_ms {med[key] * 1e3:.3f} ms/frame")
        print(f"FIGURE fit_scipy_reached_{method}_energy {ok.mean() * 100:.1f} %")
        for mode in MODES:
            ratio = med[key] / med[method, mode]
            lo = min(times[key]) / max(times[method, mode])
            hi = max(times[key]) / min(times[method, mode])
            print(f"  scipy / {method} {mode}: {ratio:.2f}x (range {lo:.2f}-{hi:.2f}x over the runs)")
            print(f"FIGURE speedup_vs_scipy_{method}_{mode} {ratio:.2f} x (no target; same energy)")


if __name__ == "__main__":
    main()
