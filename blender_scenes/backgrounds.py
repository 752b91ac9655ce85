"""Blender job: render procedural background scenes (colour + z-depth) for the RGB-D background bank.

    python -m blender_scenes.backgrounds -- JOB.json
    blender -b -P blender_scenes/backgrounds.py -- JOB.json

JOB.json (written by `generator.assets.backgrounds`, pure data):
    {"width": 640, "height": 480, "intrinsics": [fx, fy, cx, cy], "samples": 16, "threads": 0,
     "scenes": [{"out": "/path/x.exr", "seed": 1, "extrinsic": 4x4 world->camera (OpenCV),
                 "hdri": "/path/studio.exr", "hdri_rotation": rad, "hdri_strength": 1.0,
                 "lights": [{"type": "AREA", "position": [x, y, z], "power": W, "size": m,
                             "color": [r, g, b]}],
                 "primitives": [{"shape": "box|cylinder|sphere", "size": [sx, sy, sz],
                                 "location": [x, y, z], "rotation": [rx, ry, rz],
                                 "material": {"color": [r, g, b] linear, "roughness": r,
                                              "metallic": m, "noise_scale": s, "noise_mix": k}}]}]}

Each scene is written as one multilayer EXR holding the denoised `Combined` pass and `Depth` (Cycles'
Z pass: z-depth along the optical axis). Turning that into `color.png` / `depth.png` (sRGB encoding,
millimetres, 0 where nothing was hit) is numpy work and lives in `generator.assets.backgrounds`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import bpy
from mathutils import Euler, Matrix, Vector

if __package__ in (None, ""):  # run as `blender -P blender_scenes/backgrounds.py`
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from blender_scenes.convention import blender_camera_matrix, blender_lens  # noqa: E402
from blender_scenes.scene import hdri_world  # noqa: E402


def parse_args(argv: list[str]) -> argparse.Namespace:
    argv = argv[argv.index("--") + 1 :] if "--" in argv else argv
    ap = argparse.ArgumentParser(prog="blender_scenes.backgrounds", description=__doc__.split("\n")[0])
    ap.add_argument("job", help="JOB.json")
    return ap.parse_args(argv)


def _unit_meshes() -> dict:
    """One shared unit mesh per shape (1 m extents, centred); objects scale them."""
    import bmesh

    meshes = {}
    for shape in ("box", "cylinder", "sphere"):
        bm = bmesh.new()
        if shape == "box":
            bmesh.ops.create_cube(bm, size=1.0)
        elif shape == "cylinder":
            bmesh.ops.create_cone(bm, cap_ends=True, segments=32, radius1=0.5, radius2=0.5, depth=1.0)
        else:
            bmesh.ops.create_uvsphere(bm, u_segments=32, v_segments=16, radius=0.5)
        mesh = bpy.data.meshes.new(f"unit_{shape}")
        bm.to_mesh(mesh)
        bm.free()
        if shape != "box":
            for poly in mesh.polygons:
                poly.use_smooth = True
        meshes[shape] = mesh
    return meshes


def _material(spec: dict, name: str):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    color = list(spec.get("color", (0.5, 0.5, 0.5))) + [1.0]
    bsdf.inputs["Base Color"].default_value = color
    bsdf.inputs["Roughness"].default_value = float(spec.get("roughness", 0.6))
    bsdf.inputs["Metallic"].default_value = float(spec.get("metallic", 0.0))
    scale = float(spec.get("noise_scale", 0.0))
    if scale > 0:  # subtle surface variation so large planes do not look flat
        noise = nt.nodes.new("ShaderNodeTexNoise")
        noise.inputs["Scale"].default_value = scale
        noise.inputs["Detail"].default_value = 6.0
        coords = nt.nodes.new("ShaderNodeTexCoord")
        nt.links.new(coords.outputs["Object"], noise.inputs["Vector"])
        mix = nt.nodes.new("ShaderNodeMix")
        mix.data_type = "RGBA"
        mix.blend_type = "MULTIPLY"
        mix.inputs["Factor"].default_value = float(spec.get("noise_mix", 0.3))
        mix.inputs["A"].default_value = color
        nt.links.new(noise.outputs["Color"], mix.inputs["B"])
        nt.links.new(mix.outputs["Result"], bsdf.inputs["Base Color"])
    return mat


def build_scene(job: dict, item: dict):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    r = scene.render
    r.engine = "CYCLES"
    r.resolution_x, r.resolution_y = int(job["width"]), int(job["height"])
    r.resolution_percentage = 100
    r.film_transparent = False
    r.dither_intensity = 0.0
    if job.get("threads"):
        r.threads_mode = "FIXED"
        r.threads = int(job["threads"])
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    c = scene.cycles
    c.device = "CPU"
    c.samples = int(job["samples"])
    c.use_adaptive_sampling = False
    c.use_denoising = True
    c.denoiser = "OPENIMAGEDENOISE"
    # short light paths: backgrounds are diffuse clutter, and the bank must build in minutes on a CPU
    c.max_bounces = 3
    c.diffuse_bounces = 2
    c.glossy_bounces = 1
    c.transmission_bounces = 1
    c.transparent_max_bounces = 2
    c.caustics_reflective = False
    c.caustics_refractive = False
    c.seed = int(item.get("seed", 0)) % (2**31)
    scene.view_layers[0].use_pass_z = True
    r.image_settings.media_type = "MULTI_LAYER_IMAGE"
    r.image_settings.file_format = "OPEN_EXR_MULTILAYER"
    r.image_settings.color_depth = "32"

    rotation, strength = float(item.get("hdri_rotation", 0.0)), float(item.get("hdri_strength", 1.0))
    hdri_world(scene, item["hdri"], rotation, strength, field="hdri")
    units = _unit_meshes()
    for i, prim in enumerate(item["primitives"]):
        mesh = units[prim["shape"]]
        if not mesh.materials:
            mesh.materials.append(None)  # one slot; each object fills it with its own material
        obj = bpy.data.objects.new(f"{prim['shape']}{i}", mesh)
        obj.scale = Vector(prim["size"])
        obj.rotation_euler = Euler(prim.get("rotation", (0.0, 0.0, 0.0)), "XYZ")
        obj.location = Vector(prim["location"])
        scene.collection.objects.link(obj)
        slot = obj.material_slots[0]
        slot.link = "OBJECT"
        slot.material = _material(prim.get("material", {}), f"mat{i}")
    for i, ls in enumerate(item.get("lights", [])):
        light = bpy.data.lights.new(f"light{i}", ls["type"])
        light.energy = float(ls["power"])
        light.color = ls.get("color", (1.0, 1.0, 1.0))
        if ls["type"] == "AREA":
            light.size = float(ls.get("size", 0.5))
        else:
            light.shadow_soft_size = float(ls.get("size", 0.1))
        obj = bpy.data.objects.new(f"light{i}", light)
        obj.location = Vector(ls["position"])  # area lights face down (-Z), like ceiling lamps
        scene.collection.objects.link(obj)
    cam_data = bpy.data.cameras.new("camera")
    for key, value in blender_lens(job["intrinsics"], r.resolution_x, r.resolution_y).items():
        setattr(cam_data, key, value)
    cam_data.clip_start = 0.05
    cam_data.clip_end = 100.0
    cam = bpy.data.objects.new("camera", cam_data)
    cam.matrix_world = Matrix(blender_camera_matrix(item["extrinsic"]))
    scene.collection.objects.link(cam)
    scene.camera = cam
    return scene


def render(job: dict) -> int:
    for k, item in enumerate(job["scenes"]):
        t0 = time.perf_counter()
        scene = build_scene(job, item)
        out = item["out"]
        tmp = out + ".part.exr"
        scene.render.filepath = tmp
        bpy.ops.render.render(write_still=True)
        if not os.path.isfile(tmp):
            raise RuntimeError(f"Blender wrote no file for {out}")
        os.replace(tmp, out)
        print(f"background {k + 1}/{len(job['scenes'])} {out} {time.perf_counter() - t0:.1f} s", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    with open(args.job) as f:
        job = json.load(f)
    for key in ("width", "height", "intrinsics", "samples", "scenes"):
        if key not in job:
            print(f"{args.job}: missing key {key!r}", file=sys.stderr)
            return 2
    return render(job)


if __name__ == "__main__":
    sys.exit(main())
