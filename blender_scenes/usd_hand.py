"""The rendered hand's skin as arrays, for `synthhands export-usd` (UsdSkel needs what only Blender has).

    python -m blender_scenes.usd_hand IN.json OUT.npz
    blender -b -P blender_scenes/usd_hand.py -- IN.json OUT.npz

IN.json: {"glb": path, "side": "left"|"right", "bone_lengths": [20] or [], "shape_scale": [3] or [],
"forearm": bool, "theta": [[26] per frame]} (theta in the world frame, as `HandSpec.theta`).

The hand is built exactly as the render job builds it (`blender_scenes.hand_rig.HandRig`, the mesh
cut at the wrist when there is a forearm), so the arrays describe the rendered skin:

    points   (V, 3)     rest mesh vertices (the GLB's bind pose, Blender world = rig space), m
    counts   (F,)       vertices per polygon;  indices (sum counts,) polygon vertex indices
    uv       (sum counts, 2) face-varying UVs (the skin textures' UV space)
    weights  (V, 25)    vertex-group weights per WebXR bone (`handmodel.WEBXR_JOINT_NAMES` order)
    rest     (25, 4, 4) the bones' rest frames (Blender bone matrix_local)
    posed    (T, 25, 4, 4) the bones' posed matrices per frame (with the bone-length stretch)
    deformed (T, V, 3)  Blender's own armature-deformed vertices per frame (a check for the tests)
    thickness ()        the hand's thickness over the GLB's (`HandRig.thickness`; the arm tube's size)

Deformation in Blender is deformed = sum_j w_j posed_j rest_j^-1 v / sum_j w_j (armature modifier).
No numpy post-processing beyond reading the data out (DESIGN.md 2); the USD maths lives in
`generator.pipeline.export_usd`. A failure prints `usd_hand: IN: reason` and exits 1.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script (blender -P): make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import handmodel as hm  # noqa: E402
from blender_scenes.hand_rig import HandRig  # noqa: E402
from generator.scene import arm  # noqa: E402


def mesh_arrays(mesh_obj) -> dict[str, np.ndarray]:
    """Rest vertices, polygons, face-varying UVs and per-bone weights of the hand mesh."""
    me = mesh_obj.data
    mw = np.array(mesh_obj.matrix_world)
    co = np.array([v.co[:] for v in me.vertices])
    counts = np.array([len(p.vertices) for p in me.polygons], np.int32)
    indices = np.array([i for p in me.polygons for i in p.vertices], np.int32)
    uv_layer = me.uv_layers.active.data
    uv = np.array([uv_layer[li].uv[:] for p in me.polygons for li in p.loop_indices])
    group_bone = {g.index: hm.WEBXR_JOINT_NAMES.index(g.name) for g in mesh_obj.vertex_groups
                  if g.name in hm.WEBXR_JOINT_NAMES}  # fmt: skip
    weights = np.zeros((len(me.vertices), 25))
    for v in me.vertices:
        for g in v.groups:
            if g.group in group_bone:
                weights[v.index, group_bone[g.group]] = g.weight
    return {
        "points": co @ mw[:3, :3].T + mw[:3, 3],
        "counts": counts,
        "indices": indices,
        "uv": uv,
        "weights": weights,
    }


def deformed_points(rig: HandRig) -> np.ndarray:
    """(V, 3) the armature-deformed mesh vertices of the current pose (world)."""
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = rig.mesh.evaluated_get(depsgraph)
    me = evaluated.to_mesh()
    co = np.array([v.co[:] for v in me.vertices])
    evaluated.to_mesh_clear()
    mw = np.array(rig.mesh.matrix_world)
    return co @ mw[:3, :3].T + mw[:3, 3]


def run(job: dict) -> dict[str, np.ndarray]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    lengths = np.asarray(job["bone_lengths"], float) if job.get("bone_lengths") else None
    scale = np.asarray(job["shape_scale"], float) if job.get("shape_scale") else None
    rig = HandRig(job["glb"], job["side"], lengths, scale)
    if job.get("forearm", True):
        rig.cut_beyond_wrist(arm.HAND_MESH_CUT)  # as `blender_scenes.scene.BuiltScene` does
    out = mesh_arrays(rig.mesh)
    rest = np.stack([np.array(rig.armature.data.bones[n].matrix_local) for n in hm.WEBXR_JOINT_NAMES])
    posed, deformed = [], []
    for theta in np.asarray(job["theta"], float):
        frames, _ = rig.target_frames(theta)
        rig.pose(theta)
        posed.append(frames)
        deformed.append(deformed_points(rig))
    out.update(
        rest=rest, posed=np.stack(posed), deformed=np.stack(deformed), thickness=np.array(rig.thickness)
    )
    return out


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    if len(argv) != 2:
        print("usage: python -m blender_scenes.usd_hand IN.json OUT.npz", file=sys.stderr)
        return 2
    src, dst = argv
    try:
        job = json.loads(Path(src).read_text())
        arrays = run(job)
    except (OSError, ValueError, KeyError) as err:
        print(f"usd_hand: {src}: {err}", file=sys.stderr)
        return 1
    np.savez(dst, **arrays)
    return 0


if __name__ == "__main__":
    sys.exit(main())
