"""Where the labelled joints sit on the posed WebXR mesh (used by the blender test tier).

    python -m blender_scenes.landmark_check HAND.glb --side left --poses 5 --seed 0

Poses the rig (random in-limit poses) and prints one JSON line with, per SynthHands joint, the mean
and largest distance (mm) from the FK joint (the label) to its landmark on the deformed mesh:

    tips (X3)      the end of the finger: the mesh's furthest point along the distal bone,
                   its distance along the bone and sideways from the bone's axis;
    other joints   how far off the middle of the finger the joint lies: the distance from the
                   joint to the centre of the finger's cross-section through it, perpendicular to
                   the bone leaving it (the finger's vertices within 2 mm of that plane and 12 mm
                   of the joint): for an MCP the middle of the finger's base under the knuckle,
                   for the thumb's CMC the base of its metacarpal inside the thenar.
"""

from __future__ import annotations

import argparse
import json
import sys

import bpy
import numpy as np

import handmodel as hm
from blender_scenes.hand_rig import HandRig
from generator.dataset.layers import HAND_PARTS, JOINT_PARTS, part_of_webxr_joint


def _owners(rig: HandRig) -> np.ndarray:
    """(V,) part id of every mesh vertex (its heaviest vertex group)."""
    me = rig.mesh.data
    names = [g.name for g in rig.mesh.vertex_groups]
    parts = np.zeros(len(me.vertices), np.int32)
    for v in me.vertices:
        if v.groups:
            parts[v.index] = part_of_webxr_joint(names[max(v.groups, key=lambda g: g.weight).group])
    return parts


def _finger_parts(j: int) -> list[int]:
    """Part ids of the whole finger (metacarpal to tip) that SynthHands joint j belongs to."""
    w = hm.joints.WEBXR_FROM_SYNTHHANDS[j]
    first = 1 if w < 5 else 5 * (w // 5)
    return [k + 1 for k in range(first, 5 if w < 5 else first + 5)]


def landmarks(rig: HandRig, theta: np.ndarray, owners: np.ndarray) -> np.ndarray:
    """(21,) distance (m) of every FK joint from its mesh landmark for one pose."""
    joints = rig.pose(theta)
    bpy.context.view_layer.update()
    mesh = rig.mesh.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    co = np.array([v.co[:] for v in mesh.vertices]) @ np.array(rig.mesh.matrix_world)[:3, :3].T
    out = np.zeros(21)
    for j in range(1, 21):
        p = hm.PARENTS[j]
        own = np.isin(owners, list(JOINT_PARTS[j]))
        if j in hm.FINGERTIPS:
            axis = joints[j] - joints[p]
            axis /= np.linalg.norm(axis)
            along = (co[own] - joints[j]) @ axis
            end = co[own][along.argmax()]
            out[j] = np.linalg.norm(end - joints[j])
            continue
        child = next(k for k in range(21) if hm.PARENTS[k] == j)
        axis = joints[child] - joints[j]
        axis /= np.linalg.norm(axis)
        finger = np.isin(owners, _finger_parts(j))
        rel = co - joints[j]
        t = rel @ axis
        ring = finger & (np.abs(t) <= 0.002) & (np.linalg.norm(rel - t[:, None] * axis, axis=1) <= 0.012)
        out[j] = np.linalg.norm(co[ring].mean(0) - joints[j]) if ring.sum() >= 3 else np.nan
    return out


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    p = argparse.ArgumentParser(prog="landmark_check")
    p.add_argument("glb")
    p.add_argument("--side", default="left", choices=("left", "right"))
    p.add_argument("--poses", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = HandRig(args.glb, args.side)
    owners = _owners(rig)
    rng = np.random.default_rng(args.seed)
    poses = [np.zeros(20)] + list(hm.sample_in_limits(rng, args.poses - 1, margin=0.1) * 0.7)
    d = np.stack([landmarks(rig, np.concatenate([np.zeros(6), a]), owners) for a in poses]) * 1000.0
    names = hm.JOINT_NAMES
    print(json.dumps({
        "mean_mm": {names[j]: round(float(np.nanmean(d[:, j])), 2) for j in range(1, 21)},
        "max_mm": {names[j]: round(float(np.nanmax(d[:, j])), 2) for j in range(1, 21)},
        "parts": len(HAND_PARTS),
    }))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
