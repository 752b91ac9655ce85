"""Import an exported stage with Blender's USD importer and render it (docs picture, import check).

    python -m blender_scenes.usd_render SCENE.usda OUT.png [--camera head_centre] [--frame 1]
        [--width 640] [--height 480] [--engine workbench|cycles] [--samples 8] [--hide DepthPoints,...]
    blender -b -P blender_scenes/usd_render.py -- SCENE.usda OUT.png [...]

`--camera` names an imported camera (a /World/Cameras/{name} prim; default: the stage's
/World/DepthCamera) or `overview`: a camera 0.45 m from the hand, turned 40 degrees from the
sample's camera, so that hand, forearm, object and that camera's depth points all show. Prints one JSON line
with the imported objects by type, the frame and the camera used. A failure prints
`usd_render: SCENE: reason` and exits 1.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script (blender -P): make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402


def parse_args(argv: list[str]) -> argparse.Namespace:
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    p = argparse.ArgumentParser(prog="usd_render", description="Render an exported USD stage.")
    p.add_argument("usd")
    p.add_argument("out")
    p.add_argument("--camera", default="DepthCamera")
    p.add_argument("--frame", type=int, default=None, help="time code to show (default: the stage's start)")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--engine", choices=("workbench", "cycles"), default="workbench")
    p.add_argument("--samples", type=int, default=8)
    p.add_argument("--hide", default="", help="comma-separated object names not to render")
    return p.parse_args(argv)


def overview_camera(scene, seen_from) -> bpy.types.Object:
    """A camera 0.45 m from the hand's centre, turned 40 degrees about the vertical from the
    camera `seen_from` (so the depth points of that camera lie on the visible side of the hand)."""
    from mathutils import Matrix

    hand = bpy.data.objects["Mesh"]
    depsgraph = bpy.context.evaluated_depsgraph_get()
    me = hand.evaluated_get(depsgraph).to_mesh()
    centre = sum((hand.matrix_world @ v.co for v in me.vertices), Vector()) / len(me.vertices)
    away = (seen_from.matrix_world.translation - centre).normalized()
    cam = bpy.data.objects.new("overview", bpy.data.cameras.new("overview"))
    scene.collection.objects.link(cam)
    cam.location = centre + 0.45 * (Matrix.Rotation(0.7, 3, "Z") @ away)
    cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Z").to_euler()
    cam.data.lens = 30.0
    return cam


def colour_points() -> None:
    """Point clouds show their imported `displayColor` (the importer gives them no material)."""
    for obj in bpy.data.objects:
        if obj.type != "POINTCLOUD" or "displayColor" not in obj.data.attributes:
            continue
        mat = bpy.data.materials.new(f"{obj.name}_displayColor")
        mat.use_nodes = True
        nt = mat.node_tree
        attr = nt.nodes.new("ShaderNodeAttribute")
        attr.attribute_name = "displayColor"
        bsdf = nt.nodes["Principled BSDF"]
        nt.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
        if not obj.material_slots:
            obj.data.materials.append(None)
        # linked to the object: the cache modifier's evaluated points carry no data materials
        obj.material_slots[0].link = "OBJECT"
        obj.material_slots[0].material = mat


def setup_render(scene, args) -> None:
    scene.render.resolution_x, scene.render.resolution_y = args.width, args.height
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"  # AgX would wash out the point colours
    if args.engine == "workbench":
        scene.render.engine = "BLENDER_WORKBENCH"
        shading = scene.display.shading
        shading.light = "STUDIO"
        shading.color_type = "TEXTURE"  # image textures where the material has one, else its colour
        shading.show_cavity = False
        shading.show_backface_culling = True  # an inside-out mesh would show as holes
    else:
        scene.render.engine = "CYCLES"
        scene.cycles.samples = args.samples
        scene.cycles.device = "CPU"
        colour_points()
    world = bpy.data.worlds.new("world")
    world.color = (0.05, 0.05, 0.06)
    scene.world = world
    if args.engine == "cycles":  # a dim world and a light from the camera's side
        light = bpy.data.objects.new("key", bpy.data.lights.new("key", "SUN"))
        light.data.energy = 2.0
        light.rotation_euler = scene.camera.rotation_euler
        scene.collection.objects.link(light)
        world.use_nodes = True
        world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0


def main(argv: list[str] | None = None) -> int:
    args = parse_args(list(sys.argv[1:] if argv is None else argv))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        result = bpy.ops.wm.usd_import(filepath=args.usd)
    except RuntimeError as err:
        print(f"usd_render: {args.usd}: {str(err).strip()}", file=sys.stderr)
        return 1
    if "FINISHED" not in result:
        print(f"usd_render: {args.usd}: the USD import did not finish", file=sys.stderr)
        return 1
    if args.camera == "overview" and "Mesh" not in bpy.data.objects:
        print(
            f"usd_render: {args.usd}: no hand mesh to frame (exported with --no-hand-mesh?)", file=sys.stderr
        )
        return 1
    scene = bpy.context.scene
    scene.frame_set(scene.frame_start if args.frame is None else args.frame)
    for name in filter(None, args.hide.split(",")):
        if name in bpy.data.objects:
            bpy.data.objects[name].hide_render = True
    if args.camera == "overview":
        scene.camera = overview_camera(scene, bpy.data.objects["DepthCamera"])
    elif args.camera in bpy.data.objects and bpy.data.objects[args.camera].type == "CAMERA":
        scene.camera = bpy.data.objects[args.camera]
    else:
        print(f"usd_render: {args.usd}: no camera {args.camera!r}", file=sys.stderr)
        return 1
    setup_render(scene, args)
    scene.render.filepath = str(Path(args.out).resolve())
    bpy.ops.render.render(write_still=True)
    types: dict[str, int] = {}
    for o in bpy.data.objects:
        types[o.type] = types.get(o.type, 0) + 1
    print(json.dumps({"objects": types, "frame": scene.frame_current, "camera": scene.camera.name}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
