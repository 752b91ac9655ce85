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
    c.samples = r.resolved_samples()
    c.use_adaptive_sampling = False  # same work for every pixel: comparable timings, no seams
    c.use_denoising = False  # the compositor denoises combined and light layers (compositor.py)
    c.max_bounces = preset["max_bounces"]
    c.diffuse_bounces = min(4, preset["max_bounces"])
    c.glossy_bounces = min(4, preset["max_bounces"])
    c.transparent_max_bounces = 8
    c.use_animated_seed = False  # the render job sets the seed of every render (seeds.render_seed)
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
        width, height = spec.resolution()
        for cam in spec.cameras:
            self.cameras[cam.name] = _camera(scene, cam.name, cam.intrinsics, width, height)
            if spec.render.color_camera:
                rig = Rig.sr300(width, height, depth=Intrinsics(*cam.intrinsics, width, height))
                self.color_cameras[cam.name] = (
                    _camera(scene, f"{cam.name}.color", rig.color.params, width, height),
                    rig.color_from_depth,
                )
        r = spec.render
        self.outputs = Outputs(
            scene, denoise=r.denoise_settings(), exr_half=r.exr_half, raw_preview=r.raw_preview
        )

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
            if cam.name in self.color_cameras:
                obj, color_from_depth = self.color_cameras[cam.name]
                obj.matrix_world = Matrix(blender_camera_matrix((color_from_depth @ E).tolist()))
        return joints


def _camera(scene, name: str, intrinsics, width: int, height: int):
    """A Blender camera object with OpenCV intrinsics (fx, fy, cx, cy) at width x height."""
    data = bpy.data.cameras.new(name)
    lens = blender_lens(intrinsics, width, height)
    for key in ("lens", "sensor_width", "sensor_height", "sensor_fit", "shift_x", "shift_y"):
        setattr(data, key, lens[key])
    data.clip_start, data.clip_end = 0.01, 20.0
    obj = bpy.data.objects.new(name, data)
    scene.collection.objects.link(obj)
    return obj
