"""The WebXR generic hand as a rig driven by `handmodel` forward kinematics.

The GLB (DESIGN.md 7) imports as one armature of 25 root bones (one per WebXR joint, head at the
joint), a skinned mesh and some leftovers (an Icosphere, `xr_standard_*` empties) that we delete.
The importer's bone orientations are guesses, so at build time we give every bone a rest frame in
OUR convention (`handmodel.joint_frames`: columns flexion axis, bone direction, flexion side),
found by fitting the 26-DOF skeleton to the GLB's own joints:

    rest frame of bone j:   origin = GLB joint j, Y = towards the GLB's child joint, X/Z from the fit
    posed bone j:           origin = FK joint j, Y = towards the FK child joint, X/Z from FK frames,
                            scaled along Y by (our bone length / GLB bone length)

Blender's armature deformation is (posed @ rest^-1), so each skin vertex follows its bones from the
GLB's bind pose to our skeleton, with our bone lengths. Every bone is a root, so each is posed
independently in world space (no parent chain to keep consistent), and every joint lands exactly
on the FK joint. The four WebXR finger metacarpal joints sit on the wrist -> MCP segments
(`handmodel.to_webxr`), so the palm stretches to our palm too.
"""

from __future__ import annotations

import bpy
import numpy as np
from mathutils import Matrix

import handmodel as hm
from generator.scene import arm

# WebXR chains: 0 wrist; 1..4 thumb; then (metacarpal, proximal, intermediate, distal, tip) x 4
CHILD: dict[int, list[int]] = {i: [] for i in range(25)}
for _f in range(5):
    _chain = [1, 2, 3, 4] if _f == 0 else [5 * _f + k for k in range(5)]
    for _a, _b in zip(_chain[:-1], _chain[1:]):
        CHILD[_a].append(_b)
NEXT = {a: bs[0] for a, bs in CHILD.items() if bs}
"""WebXR joint -> the next joint along its finger (tips and the wrist have none)."""
PREV = {b: a for a, b in NEXT.items()}


def import_glb(path: str):
    """Import the hand GLB; returns (armature, mesh). Deletes the importer's leftovers."""
    before = set(bpy.data.objects)
    try:
        bpy.ops.import_scene.gltf(filepath=path)
    except RuntimeError as err:
        raise ValueError(f"hand.mesh_path: cannot import {path}: {str(err).strip()}") from None
    new = [o for o in bpy.data.objects if o not in before]
    arms = [o for o in new if o.type == "ARMATURE"]
    meshes = [o for o in new if o.type == "MESH" and o.name.endswith("handMeshNode")]
    if len(arms) != 1 or len(meshes) != 1:
        raise ValueError(
            f"{path}: expected one armature and one *handMeshNode mesh, found {[o.name for o in new]}"
        )
    for o in new:
        if o not in (arms[0], meshes[0]):
            bpy.data.objects.remove(o, do_unlink=True)
    arm, mesh = arms[0], meshes[0]
    names = [b.name for b in arm.data.bones]
    missing = [n for n in hm.WEBXR_JOINT_NAMES if n not in names]
    if missing:
        raise ValueError(f"{path}: armature lacks WebXR joints {missing}")
    if not mesh.data.uv_layers:
        raise ValueError(f"{path}: hand mesh has no UV layer")
    return arm, mesh


def _orthonormal(y: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) with columns x, y, z: y given, z as close to `z_hint` as possible."""
    y = y / np.linalg.norm(y)
    z = z_hint - (z_hint @ y) * y
    if np.linalg.norm(z) < 1e-9:
        z = np.cross(y, [1.0, 0.0, 0.0])
    z = z / np.linalg.norm(z)
    return np.stack([np.cross(y, z), y, z], axis=1)


def webxr_frames(
    positions21: np.ndarray, rotations21: np.ndarray, points25: np.ndarray | None = None, metacarpals=None
):
    """Per WebXR joint a 4x4 frame (25, 4, 4) in our convention from SynthHands joint frames.

    positions21 (21, 3), rotations21 (21, 3, 3) from `handmodel.joint_frames`; points25 (25, 3)
    replaces the positions (the GLB's own joints) while the orientations come from the skeleton;
    metacarpals (4, 3) in the hand frame (wrist origin) place the four finger metacarpal joints.
    Y always points at the next joint along the finger (a tip keeps its parent's frame).
    """
    pts = hm.to_webxr(positions21) if points25 is None else points25.copy()
    if metacarpals is not None:
        pts[list(hm.joints.WEBXR_METACARPALS)] = positions21[0] + metacarpals @ rotations21[0].T
    rot25 = np.zeros((25, 3, 3))
    idx = np.array(hm.joints.WEBXR_FROM_SYNTHHANDS)
    rot25[idx] = rotations21
    for m in hm.joints.WEBXR_METACARPALS:  # rigid palm points: the hand frame
        rot25[m] = rotations21[0]
    out = np.tile(np.eye(4), (25, 1, 1))
    for j in range(25):
        if j in NEXT:
            R = _orthonormal(pts[NEXT[j]] - pts[j], rot25[j][:, 2])
        elif j in PREV:  # tip: the parent bone's frame
            R = _orthonormal(pts[j] - pts[PREV[j]], rot25[PREV[j]][:, 2])
        else:  # wrist
            R = rot25[j]
        out[j, :3, :3] = R
        out[j, :3, 3] = pts[j]
    return out


def segment_lengths(points25: np.ndarray) -> np.ndarray:
    """Length (25,) of the segment leaving each WebXR joint (0 for tips and the wrist)."""
    out = np.zeros(25)
    for a, b in NEXT.items():
        out[a] = np.linalg.norm(points25[b] - points25[a])
    return out


class HandRig:
    """The imported hand with rest frames in our convention; `pose(theta)` drives it."""

    def __init__(self, path: str, side: str, bone_lengths=None, shape_scale=None):
        self.side = side
        self.bone_lengths = bone_lengths
        self.shape_scale = shape_scale
        self.armature, self.mesh = import_glb(path)
        self.armature.matrix_world = Matrix.Identity(4)
        self.mesh.matrix_world = Matrix.Identity(4)
        heads = {b.name: np.array(b.head_local) for b in self.armature.data.bones}
        self.glb_points = np.stack([heads[n] for n in hm.WEBXR_JOINT_NAMES])  # (25, 3)
        self._tips_to_mesh_end()
        glb21 = hm.from_webxr(self.glb_points)
        self.glb_lengths = hm.calibrate_bone_lengths(glb21[None])
        fitted = hm.fit(glb21[None], bone_lengths=self.glb_lengths, side=side, sequence=False, iterations=30)
        self.fit_error_mm = float(fitted.error_mm[0])
        pos, rot = hm.joint_frames(fitted.theta[0], self.glb_lengths, side=side)
        self.rest = webxr_frames(pos, rot, self.glb_points)
        # the finger metacarpal joints, rigid in the palm, in the rest hand frame (wrist origin)
        mc = self.glb_points[list(hm.joints.WEBXR_METACARPALS)]
        self.metacarpals_local = (mc - self.glb_points[0]) @ self.rest[0, :3, :3]
        self.rest_seg = segment_lengths(self.glb_points)
        ours = hm.effective_bone_lengths(bone_lengths, shape_scale)
        # fingers and palm get thicker with the hand: ratio of the middle finger's chain lengths
        self.thickness = float(ours[8:12].sum() / self.glb_lengths[8:12].sum())
        self._set_rest()

    def _tips_to_mesh_end(self):
        """Move the GLB's tip joints (inside the finger pad) to the end of the finger mesh.

        Our skeleton's tips (X3) are the ends of the fingers, so the distal bone must be measured
        to the mesh's end, or stretching it to our distal length would turn the tips into needles.
        """
        co = np.array([v.co[:] for v in self.mesh.data.vertices])
        groups = {g.index: g.name for g in self.mesh.vertex_groups}
        owner = np.array(
            [
                groups[max(v.groups, key=lambda g: g.weight).group] if v.groups else ""
                for v in self.mesh.data.vertices
            ]
        )
        names = hm.WEBXR_JOINT_NAMES
        for tip in (4, 9, 14, 19, 24):
            distal = PREV[tip]
            d = self.glb_points[tip] - self.glb_points[distal]
            d /= np.linalg.norm(d)
            near = co[(owner == names[distal]) | (owner == names[tip])]
            reach = float(((near - self.glb_points[distal]) @ d).max())
            self.glb_points[tip] = self.glb_points[distal] + reach * d

    def cut_beyond_wrist(self, depth: float) -> None:
        """Delete the mesh's vertices further than `depth` (m) beyond the wrist joint (rest hand
        frame y < -depth; scaled with the hand's thickness): the arm's tube takes over there."""
        import bmesh

        me = self.mesh.data
        bm = bmesh.new()
        bm.from_mesh(me)
        origin, R = self.glb_points[0], self.rest[0, :3, :3]
        cut = -depth / max(self.thickness, 1e-6)  # the GLB is at rest scale; the pose scales it
        drop = [v for v in bm.verts if float((np.array(v.co) - origin) @ R[:, 1]) < cut]
        bmesh.ops.delete(bm, geom=drop, context="VERTS")
        bm.to_mesh(me)
        bm.free()
        me.update()

    def wrist_uv(self, side: str) -> tuple[float, float]:
        """UV of the skin next to the wrist on the back of the hand (`side` "dorsal") or on the
        palm's side ("palmar"): the arm's two skin tones."""
        me = self.mesh.data
        wrist_group = self.mesh.vertex_groups["wrist"].index
        palmar = self.rest[0, :3, 2]  # rest frames: z = palmar side
        facing = palmar if side == "palmar" else -palmar
        wrist = self.glb_points[0]
        best, best_d = None, np.inf
        for v in me.vertices:
            w = {g.group: g.weight for g in v.groups}
            if w.get(wrist_group, 0.0) < 0.5 or np.dot(v.normal, facing) < 0.7:
                continue
            d = np.linalg.norm(np.array(v.co) - wrist)
            if d < best_d:
                best, best_d = v.index, d
        if best is None:
            return (0.5, 0.5)
        uv = me.uv_layers.active.data
        for loop in me.loops:
            if loop.vertex_index == best:
                return tuple(uv[loop.index].uv)
        return (0.5, 0.5)

    def face_parts(self) -> np.ndarray:
        """(F,) part id of every mesh polygon: the WebXR bone that weighs most on its vertices
        (`generator.dataset.layers.part_of_webxr_joint`)."""
        from generator.dataset.layers import part_of_webxr_joint

        me = self.mesh.data
        names = [g.name for g in self.mesh.vertex_groups]
        weights = np.zeros((len(me.vertices), len(names)))
        for v in me.vertices:
            for g in v.groups:
                weights[v.index, g.group] = g.weight
        parts = np.array([part_of_webxr_joint(n) for n in names])
        return np.array([parts[weights[list(p.vertices)].sum(0).argmax()] for p in me.polygons])

    def _set_rest(self):
        bpy.context.view_layer.objects.active = self.armature
        bpy.ops.object.mode_set(mode="EDIT")
        for j, name in enumerate(hm.WEBXR_JOINT_NAMES):
            eb = self.armature.data.edit_bones[name]
            eb.use_connect = False
            eb.parent = None
            eb.matrix = Matrix(self.rest[j].tolist())
            eb.length = max(self.rest_seg[j], 0.01)
        bpy.ops.object.mode_set(mode="OBJECT")
        for pb in self.armature.pose.bones:
            pb.rotation_mode = "QUATERNION"

    def target_frames(self, theta: np.ndarray):
        """Posed frames (25, 4, 4) in world (with scale) and the FK joints (21, 3) for one theta (26,)."""
        pos, rot = hm.joint_frames(theta, self.bone_lengths, side=self.side, shape_scale=self.shape_scale)
        thick = self.thickness
        frames = webxr_frames(pos, rot, metacarpals=self.metacarpals_local * thick)
        seg = segment_lengths(frames[:, :3, 3])
        for j in range(25):
            sy = seg[j] / self.rest_seg[j] if j in NEXT else thick
            frames[j, :3, :3] = frames[j, :3, :3] @ np.diag([thick, sy, thick])
        return frames, pos

    def pose(self, theta: np.ndarray) -> np.ndarray:
        """Pose every bone from FK; returns the FK joints (21, 3) (world, metres)."""
        frames, pos = self.target_frames(np.asarray(theta, dtype=float))
        bones = self.armature.pose.bones
        for j, name in enumerate(hm.WEBXR_JOINT_NAMES):
            bones[name].matrix = Matrix(frames[j].tolist())
        return pos

    def wrist_frame(self, theta: np.ndarray) -> np.ndarray:
        """Hand frame -> world (4, 4) at the wrist, for the forearm."""
        pos, rot = hm.joint_frames(theta, self.bone_lengths, side=self.side, shape_scale=self.shape_scale)
        out = np.eye(4)
        out[:3, :3] = rot[0]
        out[:3, 3] = pos[0]
        return out

    def posed_heads(self) -> np.ndarray:
        """World positions (25, 3) of the posed bone heads, read back from Blender (for tests)."""
        bpy.context.view_layer.update()
        mw = np.array(self.armature.matrix_world)
        heads = np.stack([np.array(self.armature.pose.bones[n].head) for n in hm.WEBXR_JOINT_NAMES])
        return heads @ mw[:3, :3].T + mw[:3, 3]


def build_arm(vertices: np.ndarray, faces, ring_points: int) -> object:
    """The arm mesh (`generator.scene.arm`): fixed topology, vertices moved per frame by
    `set_arm_vertices`; a cylindrical UV unwrap from the tube's rings and the point attribute
    "palmar" (`arm.palmar_weights`: 0 on the back of the arm, 1 on the palm's side), which mixes
    the arm's two skin tones."""
    mesh = bpy.data.meshes.new("arm")
    mesh.from_pydata([tuple(v) for v in vertices], [], [tuple(f) for f in faces])
    uv = mesh.uv_layers.new(name="UVMap")
    n_ring, rings = len(vertices) - 2, (len(vertices) - 2) // ring_points
    for poly in mesh.polygons:
        for li in poly.loop_indices:
            v = mesh.loops[li].vertex_index
            around, along = v % ring_points / ring_points, v // ring_points / rings
            uv.data[li].uv = (0.5, 0.5) if v >= n_ring else (around, along)
    palmar = mesh.attributes.new(name="palmar", type="FLOAT", domain="POINT")
    palmar.data.foreach_set("value", arm.palmar_weights(ring_points).astype(np.float32))
    for p in mesh.polygons:
        p.use_smooth = True
    mesh.update()
    obj = bpy.data.objects.new("arm", mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def set_arm_vertices(obj, vertices: np.ndarray) -> None:
    obj.data.vertices.foreach_set("co", np.asarray(vertices, np.float32).ravel())
    obj.data.update()
