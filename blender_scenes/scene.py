"""Turn a `generator.scene.spec.SceneSpec` into a Blender scene, once; `pose_frame` updates it.

The scene holds the posed hand (WebXR GLB rig), the arm (forearm, elbow, upper arm up to the
shoulder), the object, the five cameras, the world (HDRI) and extra lights. Per frame only bone
poses, matrices and the arm's vertices change, so Cycles' persistent data reuses everything else.
"""

from __future__ import annotations

import os

import bpy
import numpy as np
from mathutils import Matrix

from blender_scenes import materials
from blender_scenes.compositor import Outputs, enable_passes
from blender_scenes.convention import blender_camera_matrix, blender_lens
from blender_scenes.hand_rig import HandRig, build_arm, set_arm_vertices
from generator.dataset.calibration import Intrinsics, Rig
from generator.dataset.layers import PART_ARM, PASS_INDEX
from generator.scene import arm
from generator.scene.spec import PRESETS, SceneSpec, arm_geometry, hand_frames, object_world_poses

GPU_BACKENDS = ("OPTIX", "CUDA", "HIP", "ONEAPI", "METAL")
CROP_MARGIN_PX = 16
"""Empty pixels kept around the geometry's projected box in a cropped render (`RenderSpec.crop`):
the pixel filter reaches 1.5 px, and OpenImageDenoise's result near the edge of its image depends
on what lies beyond it, so 16 px of empty film keep it as in a full frame (docs/render.md)."""
NEAR_M = 0.01
"""The cameras' near clipping distance (m): Cycles draws nothing nearer."""


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def configure_device(scene, device: str) -> str:
    """Select CPU or a GPU backend for Cycles; returns what was chosen ('CPU' or a backend)."""
    scene.cycles.device = "CPU"
    if device == "cpu":
        return "CPU"
    prefs = bpy.context.preferences.addons["cycles"].preferences
    for backend in GPU_BACKENDS:
        try:
            prefs.compute_device_type = backend
        except TypeError:  # backend not compiled in this build
            continue
        prefs.refresh_devices()
        gpus = [d for d in prefs.devices if d.type == backend]
        if gpus:
            for d in prefs.devices:
                d.use = d.type == backend
            scene.cycles.device = "GPU"
            return backend
    if device == "gpu":
        raise RuntimeError("render.device is 'gpu' but Cycles sees no CUDA/OptiX/HIP/oneAPI/Metal device")
    return "CPU"


def configure_render(scene, spec: SceneSpec) -> str:
    r = spec.render
    preset = PRESETS[r.preset]
    scene.render.engine = "CYCLES"
    scene.render.resolution_x, scene.render.resolution_y = spec.resolution()
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True  # alpha layer; the compositor adds backgrounds later
    scene.render.use_persistent_data = True
    scene.render.dither_intensity = 0.0  # the raw preview's green must come out exact
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    if r.threads:
        scene.render.threads_mode = "FIXED"
        scene.render.threads = r.threads
    c = scene.cycles
    view = r.view_settings()
    c.samples = view["samples"]
    c.use_adaptive_sampling = False  # same work for every pixel: comparable timings, no seams
    c.use_denoising = False  # the compositor denoises combined and light layers (compositor.py)
    c.max_bounces = view["max_bounces"]
    c.diffuse_bounces = min(4, preset["max_bounces"])
    c.glossy_bounces = min(4, preset["max_bounces"])
    c.transparent_max_bounces = 8
    c.use_animated_seed = False  # the render job sets the seed of every render (seeds.render_seed)
    # the light tree picks among a scene's lights; lit by the world alone (a build's scenes) it only
    # adds its traversal: 0.94-0.98x the CPU-s without it at the same PSNR (docs/render.md)
    c.use_light_tree = bool(spec.lighting.lights)
    return configure_device(scene, r.device)


def hdri_world(scene, hdri_path: str, rotation: float, strength: float, field: str = "lighting.hdri_path"):
    """The scene's world: an HDRI turned by `rotation` about Z (or plain grey without a path)."""
    world = bpy.data.worlds.new("world")
    scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputWorld")
    bg = nt.nodes.new("ShaderNodeBackground")
    bg.inputs["Strength"].default_value = strength
    nt.links.new(bg.outputs["Background"], out.inputs["Surface"])
    if not hdri_path:
        bg.inputs["Color"].default_value = (0.5, 0.5, 0.5, 1.0)
        return
    try:
        img = bpy.data.images.load(hdri_path, check_existing=True)
    except RuntimeError as err:
        raise ValueError(f"{field}: cannot load {hdri_path}: {err}") from None
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = img
    coords = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, rotation)
    nt.links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], env.inputs["Vector"])
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])


def build_world(scene, lighting, hdri_path: str):
    hdri_world(scene, hdri_path, lighting.rotation, lighting.strength)
    for i, ls in enumerate(lighting.lights):
        light = bpy.data.lights.new(f"light{i}", ls.type)
        light.energy = ls.power
        light.color = ls.color
        if ls.type == "AREA":
            light.size = ls.size
        elif ls.type in ("POINT", "SPOT"):
            light.shadow_soft_size = ls.size
        elif ls.type == "SUN":
            light.angle = ls.size
        obj = bpy.data.objects.new(f"light{i}", light)
        scene.collection.objects.link(obj)
        obj.location = ls.position
        # aim at the hand workspace centre (the origin of the body frame is between the shoulders)
        direction = -np.asarray(ls.position, float)
        if np.linalg.norm(direction) > 1e-9:
            from mathutils import Vector

            obj.rotation_euler = Vector(direction.tolist()).to_track_quat("-Z", "Y").to_euler()


def import_object(path: str):
    """Import an OBJ or GLB mesh as one mesh object (meshes joined); raises naming the file."""
    before = set(bpy.data.objects)
    ext = os.path.splitext(path)[1].lower()
    try:
        if ext == ".obj":
            bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
        elif ext in (".glb", ".gltf"):
            bpy.ops.import_scene.gltf(filepath=path)
        else:
            raise ValueError(f"object.mesh_path: {path}: unsupported mesh format {ext!r} (OBJ or GLB)")
    except RuntimeError as err:
        raise ValueError(f"object.mesh_path: cannot import {path}: {err}") from None
    new = [o for o in bpy.data.objects if o not in before]
    meshes = [o for o in new if o.type == "MESH"]
    for o in new:
        if o.type != "MESH":
            bpy.data.objects.remove(o, do_unlink=True)
    if not meshes:
        raise ValueError(f"object.mesh_path: {path}: no mesh in the file")
    for m in meshes:  # bake any importer transform into the vertices
        m.data.transform(m.matrix_world)
        m.parent = None
        m.matrix_world = Matrix.Identity(4)
    if len(meshes) > 1:
        with bpy.context.temp_override(active_object=meshes[0], selected_editable_objects=meshes):
            bpy.ops.object.join()
    obj = meshes[0]
    if not obj.data.uv_layers:
        raise ValueError(f"object.mesh_path: {path}: the mesh has no UVs")
    return obj


class BuiltScene:
    """Everything built from a spec; `pose_frame(t)` moves it to frame index t."""

    def __init__(self, spec: SceneSpec):
        self.spec = spec
        reset()
        scene = bpy.context.scene
        self.scene = scene
        self.device = configure_render(scene, spec)
        enable_passes(bpy.context.view_layer)
        build_world(scene, spec.lighting, spec.lighting.hdri_path)
        h = spec.hand
        self.rig = HandRig(h.mesh_path, h.side, h.lengths(), h.scale())
        if h.forearm:
            self.rig.cut_beyond_wrist(arm.HAND_MESH_CUT)
        skin = materials.skin_material(h.skin_texture, h.skin_color, h.roughness, h.subsurface_radius_mm)
        materials.assign_parts(self.rig.mesh, skin, self.rig.face_parts())
        self.rig.mesh.pass_index = PASS_INDEX["hand"]
        self.hand_frames = hand_frames(spec)
        self.forearm = None
        if h.forearm:
            self.arm_shape = arm.ArmShape.for_hand(self.rig.thickness)
            self.elbows, self.shoulder = arm_geometry(spec)
            n = self.arm_shape.ring_points
            self.forearm = build_arm(self._arm_vertices(0), arm.arm_faces(n), n)
            arm_skin = materials.skin_material(
                h.skin_texture,
                h.skin_color,
                h.roughness,
                h.subsurface_radius_mm,
                arm_uvs=(self.rig.wrist_uv("dorsal"), self.rig.wrist_uv("palmar")),
                name="forearm_skin",
                subsurface_method=spec.render.arm_subsurface.upper(),
            )
            arm_skin.pass_index = PART_ARM
            materials.assign(self.forearm, arm_skin)
            self.forearm.pass_index = PASS_INDEX["forearm"]
        self.object = None
        self.object_poses = object_world_poses(spec)
        if spec.object is not None:
            o = spec.object
            self.object = import_object(o.mesh_path)
            mat = materials.textured_material(
                "object", o.texture_path, o.color, o.roughness, "object.texture_path"
            )
            materials.assign(self.object, mat)
            self.object.pass_index = PASS_INDEX["object"]
        self.cameras, self.color_cameras = {}, {}
        self.view_K: dict[str, np.ndarray] = {}  # camera object name -> K (3, 3)
        self.view_E: dict[str, np.ndarray] = {}  # camera object name -> world -> camera (4, 4), this frame
        width, height = spec.resolution()
        for cam in spec.cameras:
            self.cameras[cam.name] = _camera(scene, cam.name, cam.intrinsics, width, height)
            self.view_K[cam.name] = cam.K()
            if spec.render.color_camera:
                rig = Rig.sr300(width, height, depth=Intrinsics(*cam.intrinsics, width, height))
                self.color_cameras[cam.name] = (
                    _camera(scene, f"{cam.name}.color", rig.color.params, width, height),
                    rig.color_from_depth,
                )
                self.view_K[f"{cam.name}.color"] = rig.color.K
        self._vertices = None
        r = spec.render
        self.outputs = Outputs(
            scene, denoise=r.denoise_settings(), exr_half=r.exr_half, raw_preview=r.raw_preview
        )

    def set_view(self, geometry: bool) -> None:
        """Render the next view as a geometry view (`RenderSpec.depth_view`: one sample, no
        bounces, no denoising, its colour and light layers left zero) or with the preset's
        settings. Persistent data survive either."""
        settings = self.spec.render.view_settings(geometry)
        self.scene.cycles.samples = settings["samples"]
        self.scene.cycles.max_bounces = settings["max_bounces"]
        self.outputs.set_denoising(not geometry)
        self.outputs.set_shading(not geometry)

    def _arm_vertices(self, t: int) -> np.ndarray:
        return arm.arm_vertices(self.hand_frames[t], self.elbows[t], self.shoulder, self.arm_shape)

    def pose_frame(self, t: int) -> np.ndarray:
        """Move hand, forearm, object and cameras to frame index t; returns the FK joints (21, 3)."""
        joints = self.rig.pose(self.spec.hand.theta_array[t])
        if self.forearm is not None:
            set_arm_vertices(self.forearm, self._arm_vertices(t))
        if self.object is not None:
            pose = self.object_poses[t].copy()
            pose[:3, :3] *= self.spec.object.scale
            self.object.matrix_world = Matrix(pose.tolist())
        for cam in self.spec.cameras:
            E = cam.extrinsics_array[t]
            self.cameras[cam.name].matrix_world = Matrix(blender_camera_matrix(E.tolist()))
            self.view_E[cam.name] = E
            if cam.name in self.color_cameras:
                obj, color_from_depth = self.color_cameras[cam.name]
                obj.matrix_world = Matrix(blender_camera_matrix((color_from_depth @ E).tolist()))
                self.view_E[obj.name] = color_from_depth @ E
        self._vertices = None
        return joints

    def world_meshes(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per rendered mesh (hand as posed, arm, object) this frame: vertices in world (N, 3)
        and edges (E, 2) as vertex indices."""
        if self._vertices is None:
            depsgraph = bpy.context.evaluated_depsgraph_get()
            self._vertices = []
            for obj in (self.rig.mesh, self.forearm, self.object):
                if obj is None:
                    continue
                evaluated = obj.evaluated_get(depsgraph)
                mesh = evaluated.to_mesh()
                co = np.empty(len(mesh.vertices) * 3, np.float32)
                mesh.vertices.foreach_get("co", co)
                edges = np.empty(len(mesh.edges) * 2, np.int32)
                mesh.edges.foreach_get("vertices", edges)
                M = np.array(evaluated.matrix_world)
                evaluated.to_mesh_clear()
                world = co.reshape(-1, 3).astype(np.float64) @ M[:3, :3].T + M[:3, 3]
                self._vertices.append((world, edges.reshape(-1, 2)))
        return self._vertices

    def content_window(self, camera) -> tuple[int, int, int, int] | None:
        """(x0, y0, x1, y1) pixels (top-left origin, exclusive ends) holding everything `camera`
        sees of this frame: `CROP_MARGIN_PX` around the projected box of what lies beyond the
        camera's near plane, clipped to the frame; None when that is the whole frame.

        What Cycles draws of a triangle is the part beyond the near plane, a polygon whose corners
        are the triangle's corners beyond it and the points where its edges cross it, so the box
        of those points' projections holds it."""
        E, K = self.view_E[camera.name], self.view_K[camera.name]
        w, h = self.spec.resolution()
        points = []
        for vertices, edges in self.world_meshes():
            p = vertices @ E[:3, :3].T + E[:3, 3]
            front = p[:, 2] > NEAR_M
            points.append(p[front])
            a, b = p[edges[:, 0]], p[edges[:, 1]]
            crossing = front[edges[:, 0]] != front[edges[:, 1]]
            a, b = a[crossing], b[crossing]
            t = (NEAR_M - a[:, 2:]) / (b[:, 2:] - a[:, 2:])
            on_plane = a + t * (b - a)
            on_plane[:, 2] = NEAR_M
            points.append(on_plane)
        p = np.concatenate(points)
        if len(p) == 0:  # nothing beyond the near plane: the smallest window there is
            return (0, 0, 1, 1)
        uv = (p[:, :2] / p[:, 2:]) * (K[0, 0], K[1, 1]) + (K[0, 2], K[1, 2])
        # pixel (i, j) covers [i - 0.5, i + 0.5] (OpenCV centres at integers)
        x0, y0 = np.floor(uv.min(0) + 0.5).astype(int) - CROP_MARGIN_PX
        x1, y1 = np.ceil(uv.max(0) + 0.5).astype(int) + CROP_MARGIN_PX
        x0, y0, x1, y1 = max(0, int(x0)), max(0, int(y0)), min(w, int(x1)), min(h, int(y1))
        if x1 <= x0 or y1 <= y0:  # all of it outside the frame
            return (0, 0, 1, 1)
        return None if (x0, y0, x1, y1) == (0, 0, w, h) else (x0, y0, x1, y1)


def _camera(scene, name: str, intrinsics, width: int, height: int):
    """A Blender camera object with OpenCV intrinsics (fx, fy, cx, cy) at width x height."""
    data = bpy.data.cameras.new(name)
    lens = blender_lens(intrinsics, width, height)
    for key in ("lens", "sensor_width", "sensor_height", "sensor_fit", "shift_x", "shift_y"):
        setattr(data, key, lens[key])
    data.clip_start, data.clip_end = NEAR_M, 20.0
    obj = bpy.data.objects.new(name, data)
    scene.collection.objects.link(obj)
    return obj
