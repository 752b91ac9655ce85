"""Check the posed rig against handmodel FK inside Blender (used by the blender test tier).

    python -m blender_scenes.rig_check HAND.glb --side left --poses 5 --seed 0

Poses the GLB rig with random in-limit poses (random wrist position and rotation) and prints one
JSON line: the largest distance (mm) between the posed Blender bone heads and the FK joints, the
skeleton fit error of the GLB's rest joints, the posed mesh's extent, and for the mesh cut at the
wrist (`HandRig.cut_beyond_wrist`, as the render job does with an arm) how far it still reaches
beyond the wrist joint and the largest (x / rx)^2 + (z / rz)^2 of its vertices there against the
arm tube's wrist ellipse (below 1: the tube hides the cut).
"""

from __future__ import annotations

import argparse
import json
import sys

import bpy
import numpy as np

import handmodel as hm
from blender_scenes.hand_rig import HandRig
from generator.scene import arm


def _cut(rig: HandRig) -> tuple[float, float]:
    """Cut the mesh as the render job does; in the hand frame at the rest pose: how far (m) its
    vertices reach beyond the wrist (-y), and their largest ellipse value against the tube."""
    rig.cut_beyond_wrist(arm.HAND_MESH_CUT)
    rig.pose(np.zeros(26))
    bpy.context.view_layer.update()
    mesh = rig.mesh.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    co = (
        np.array([v.co[:] for v in mesh.vertices]) - rig.wrist_frame(np.zeros(26))[:3, 3]
    ) @ rig.wrist_frame(np.zeros(26))[:3, :3]
    rx, rz = arm.ArmShape.for_hand(rig.thickness).wrist
    stub = co[co[:, 1] < 0]
    inside = float(((stub[:, 0] / rx) ** 2 + (stub[:, 2] / rz) ** 2).max()) if len(stub) else 0.0
    return float(-co[:, 1].min()), inside


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    p = argparse.ArgumentParser(prog="rig_check")
    p.add_argument("glb")
    p.add_argument("--side", default="left", choices=("left", "right"))
    p.add_argument("--poses", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = HandRig(args.glb, args.side)
    rng = np.random.default_rng(args.seed)
    worst, extents = 0.0, []
    for angles in hm.sample_in_limits(rng, args.poses):
        theta = np.concatenate([rng.uniform(-0.3, 0.3, 3), rng.normal(0, 1.0, 3), angles])
        fk = rig.pose(theta)
        heads = hm.from_webxr(rig.posed_heads())
        worst = max(worst, float(np.linalg.norm(heads - fk, axis=-1).max()) * 1000.0)
        mesh = rig.mesh.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
        co = np.array([v.co[:] for v in mesh.vertices])
        extents.append(float(np.linalg.norm(co - fk[hm.ROOT], axis=-1).max()))
    beyond, ellipse = _cut(rig)
    print(json.dumps({
        "max_error_mm": worst, "fit_error_mm": rig.fit_error_mm, "max_vertex_reach_m": max(extents),
        "beyond_wrist_m": beyond, "cut_in_tube": ellipse,
    }))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
