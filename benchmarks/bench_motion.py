"""Motion synthesis: speed, smoothness, speed bounds, grasp contact figures, retargeting error.

Over a set of seeds (free-hand) and every object family x both sides x random hand shapes
(grasps), prints per-sequence timings and the issue's figures:
- mean squared jerk of the joint angles relative to a random walk with the same per-frame speed;
- peak finger-joint and wrist speeds against the stated bounds;
- deepest penetration over whole grasp sequences (reach, close, hold, manipulate, release and the
  free motion after it) and the number of fingers in contact while held;
- the retarget round-trip error (FK -> retarget) and the three iwer poses' retarget errors.
`FIGURE name value unit` lines feed `make bench`. `--quick` (default under make bench) uses
fewer sequences.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from real_render import built_store  # noqa: E402

import handmodel  # noqa: E402
from generator.motion import iwer, sample_motion, sequence_contact  # noqa: E402
from generator.motion.collision import finger_overlap  # noqa: E402
from generator.motion.retarget import retarget  # noqa: E402
from generator.motion.synthesis import SPEED_LIMITS  # noqa: E402
from generator.motion.taxonomy import GRASPS  # noqa: E402


def msj(a: np.ndarray, fps: float) -> float:
    return float(((np.diff(a, n=3, axis=0) * fps**3) ** 2).mean())


def main(argv=None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true")
    p.add_argument("--full", action="store_true")
    args = p.parse_args(argv)
    n_free, n_grasp_seeds, frames = (4, 1, 150) if args.quick else (20, 4, 300)
    rng = np.random.default_rng(0)

    t0 = time.perf_counter()
    free = [sample_motion(s, frames) for s in range(n_free)]
    t_free = (time.perf_counter() - t0) / n_free
    ratios, fspeed, wspeed, overlap = [], [], [], []
    for seq in free:
        a = np.rad2deg(seq.theta[:, 6:])
        walk = np.cumsum(rng.normal(size=a.shape) * np.diff(a, axis=0).std(0), axis=0)
        ratios.append(msj(a, seq.fps) / msj(walk, seq.fps))
        fspeed.append(np.rad2deg(np.abs(np.diff(seq.theta[:, 6:], axis=0))).max() * seq.fps)
        wspeed.append(np.linalg.norm(np.diff(seq.theta[:, :3], axis=0), axis=1).max() * seq.fps)
        overlap.append(finger_overlap(seq.joints()).max())
    print(f"free motion: {n_free} sequences x {frames} frames, {t_free * 1000:.0f} ms each")
    print(f"FIGURE free_sequence_time {t_free * 1000:.1f} ms/{frames}frames")
    print(f"FIGURE jerk_vs_random_walk_max {max(ratios):.4f} ratio")
    print(f"FIGURE finger_speed_peak {max(fspeed):.0f} deg/s (bound {SPEED_LIMITS.finger_deg_s:.0f})")
    print(f"FIGURE wrist_speed_peak {max(wspeed):.2f} m/s (bound {SPEED_LIMITS.wrist_m_s:.1f})")
    print(f"FIGURE finger_core_overlap_max {max(overlap) * 1000:.2f} mm (<=0: none)")

    from generator.assets.objects import OBJECT_FAMILIES, make_object

    pens, held_min, times, types = [], [], [], {}
    for family in OBJECT_FAMILIES:
        for s in range(n_grasp_seeds):
            for side in ("left", "right"):
                mesh = make_object(family, seed=s)
                scale = handmodel.shape_scale_for("female" if s % 2 else "male", rng.uniform(0.8, 1.2, 3))
                t0 = time.perf_counter()
                seq = sample_motion(100 + s, frames, side=side, object_mesh=mesh, shape_scale=scale)
                times.append(time.perf_counter() - t0)
                pen, touch = sequence_contact(seq, mesh)
                held = np.isin(seq.grasp, ("hold", "manipulate"))
                kind = GRASPS[seq.grasp_type].kind
                pens.append(pen.max())
                fingers = int(touch[held].sum(1).min())
                ok = fingers >= 3 if kind == "power" else bool(touch[held, 0].all())
                held_min.append(ok)
                types[seq.grasp_type] = types.get(seq.grasp_type, 0) + 1
                if pen.max() > 0.002:
                    bad = sorted(set(seq.grasp[pen > 0.002]))
                    print(f"  ! penetration above 2 mm in phases {bad}")
                print(
                    f"  {family:7s} seed {s} {side:5s} {seq.grasp_type:12s} penetration "
                    f"{pen.max() * 1000:.2f} mm, fingers touching while held >= {fingers} "
                    f"({'ok' if ok else 'FAIL'}), {times[-1]:.2f} s"
                )
    print(f"grasp types used: {types}")
    print(f"FIGURE grasp_sequences {len(pens)} count")
    print(f"FIGURE grasp_sequence_time_mean {np.mean(times):.2f} s/{frames}frames")
    print(f"FIGURE grasp_penetration_max {max(pens) * 1000:.2f} mm (bound 2)")
    print(f"FIGURE grasp_contact_criteria_met {sum(held_min)}/{len(held_min)} sequences")

    seq = sample_motion(9, 60)
    t0 = time.perf_counter()
    _, err = retarget(seq.joints())
    t_rt = (time.perf_counter() - t0) / 60
    print(f"FIGURE retarget_roundtrip_error_max {err.max():.3f} mm")
    print(f"FIGURE retarget_time {t_rt * 1000:.1f} ms/frame")
    # the three iwer poses come from the npm registry (a fresh machine's asset cache lacks them)
    for name, path in iwer.iwer_paths(built_store(("motion",))).items():
        rt = iwer.retarget_iwer(iwer.parse_iwer_pose(path))
        print(f"iwer {name}: bone direction error mean {rt.bone_angle_deg.mean():.1f} deg")
        print(f"FIGURE iwer_{name}_error {rt.error_mm:.2f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
