"""The 5.0 compositor graph: per-layer denoising and the two file outputs of every (frame, camera).

Cycles denoises only the combined image; the diffuse and glossy light layers (direct + indirect)
are summed and denoised here with Blender's Denoise node (OpenImageDenoise, normal guide), so a
compositor that swaps albedo afterwards still gets clean light. Outputs:

- a multilayer EXR with the layers of `generator.dataset.layers` (under Blender names,
  `EXR_LAYERS` below) that `generator.render.exr.read_layers` turns into numpy arrays;
- the SynthHands-style raw preview: the render over RGB (14, 255, 14), 8-bit sRGB PNG.
"""

from __future__ import annotations

import bpy

from blender_scenes.materials import NORMAL_AOV
from generator.dataset.colorspace import decode_srgb
from generator.dataset.layers import CHROMA_RGB, SHADING_LAYERS

EXR_LAYERS: dict[str, str] = {
    "combined": "<combined>",
    "alpha": "Alpha",
    "albedo": "Diffuse Color",
    "diffuse_light": "<diffuse light>",
    "glossy_color": "Glossy Color",
    "glossy_light": "<glossy light>",
    "emission": "Emission",
    "depth": "Depth",
    "normal": NORMAL_AOV,
    "uv": "UV",
    "index": "Object Index",
    "part": "Material Index",
}
"""EXR layer name -> Render Layers output (or a node built here, in angle brackets)."""


FLOAT_LAYERS = ("depth", "normal", "uv", "index", "part", "alpha")
"""Layers written as float32 even when the colour layers are half."""


def enable_passes(view_layer):
    view_layer.use_pass_combined = True
    view_layer.use_pass_z = True
    view_layer.use_pass_normal = True
    view_layer.use_pass_uv = True
    view_layer.use_pass_object_index = True
    view_layer.use_pass_material_index = True  # hand parts: one skin material per part
    view_layer.use_pass_diffuse_color = True
    view_layer.use_pass_diffuse_direct = True
    view_layer.use_pass_diffuse_indirect = True
    view_layer.use_pass_glossy_color = True
    view_layer.use_pass_glossy_direct = True
    view_layer.use_pass_glossy_indirect = True
    view_layer.use_pass_emit = True
    view_layer.cycles.denoising_store_passes = True  # guides for the compositor's denoisers
    if NORMAL_AOV not in view_layer.aovs:
        aov = view_layer.aovs.add()
        aov.name = NORMAL_AOV
        aov.type = "COLOR"


def _denoise(nt, image, albedo, normal, settings: dict):
    dn = nt.nodes.new("CompositorNodeDenoise")
    nt.links.new(image, dn.inputs["Image"])
    if albedo is not None:
        nt.links.new(albedo, dn.inputs["Albedo"])
    nt.links.new(normal, dn.inputs["Normal"])
    dn.inputs["HDR"].default_value = True  # light and highlights exceed 1
    dn.inputs["Prefilter"].default_value = settings["denoise_prefilter"]
    dn.inputs["Quality"].default_value = settings["denoise_quality"]
    return dn.outputs["Image"]


def _light_sum(nt, rl, kind: str, denoise: dict | None):
    add = nt.nodes.new("ShaderNodeMix")
    add.data_type = "RGBA"
    add.blend_type = "ADD"
    add.clamp_result = False
    add.inputs["Factor"].default_value = 1.0
    nt.links.new(rl.outputs[f"{kind} Direct"], add.inputs[6])  # A (colour)
    nt.links.new(rl.outputs[f"{kind} Indirect"], add.inputs[7])  # B (colour)
    summed = add.outputs[2]  # Result (colour)
    if not denoise or denoise["denoise_light_quality"] == "None":
        return summed
    # light carries no albedo: the normal is the only guide
    settings = {**denoise, "denoise_quality": denoise["denoise_light_quality"]}
    return _denoise(nt, summed, None, rl.outputs["Denoising Normal"], settings)


def _file_output(nt, directory: str, name: str, fmt: str, depth: str):
    node = nt.nodes.new("CompositorNodeOutputFile")
    node.directory = directory
    node.file_name = name
    node.format.media_type = "MULTI_LAYER_IMAGE" if fmt == "EXR" else "IMAGE"
    node.format.file_format = "OPEN_EXR_MULTILAYER" if fmt == "EXR" else "PNG"
    node.format.color_depth = depth
    if fmt == "EXR":
        node.format.exr_codec = "ZIP"
    else:
        node.format.color_mode = "RGB"
        node.format.compression = 15
    node.file_output_items.clear()
    return node


class Outputs:
    """The compositor graph; `point_to(directory, stem)` retargets the file outputs per render."""

    def __init__(self, scene, *, denoise: dict | None, exr_half: bool, raw_preview: bool):
        """denoise: None, or the preset's OIDN settings (`denoise_prefilter`, `denoise_quality`
        for the combined image, `denoise_light_quality` for the light layers).

        Cycles' own denoiser is off: the combined image is denoised here too (albedo and normal
        guides), where the prefilter and quality can be chosen per preset.
        """
        self.nt = nt = bpy.data.node_groups.new("synthhands_layers", "CompositorNodeTree")
        scene.compositing_node_group = nt
        rl = nt.nodes.new("CompositorNodeRLayers")
        rl.scene = scene
        built = {
            "<diffuse light>": _light_sum(nt, rl, "Diffuse", denoise),
            "<glossy light>": _light_sum(nt, rl, "Glossy", denoise),
            "<combined>": rl.outputs["Image"],
        }
        if denoise:
            built["<combined>"] = _denoise(
                nt,
                rl.outputs["Image"],
                rl.outputs["Denoising Albedo"],
                rl.outputs["Denoising Normal"],
                denoise,
            )
        # one multilayer EXR: at half depth Blender still writes FLOAT and VECTOR sockets (depth,
        # normals, UV, index, alpha) as float32 and only the colour layers as half
        self.exr_node = _file_output(nt, "//", "x", "EXR", "16" if exr_half else "32")
        self.shading = {}  # EXR input -> its source, for the SHADING_LAYERS (`set_shading`)
        for key, src in EXR_LAYERS.items():
            sock = built[src] if src in built else rl.outputs[src]
            socket_type = "VECTOR" if key in ("normal", "uv") else "FLOAT" if key in FLOAT_LAYERS else "RGBA"
            self.exr_node.file_output_items.new(socket_type, key)
            nt.links.new(sock, self.exr_node.inputs[key])
            if key in SHADING_LAYERS:
                self.shading[key] = sock
        self.png_node = None
        if raw_preview:
            green = (*[float(decode_srgb(c / 255.0)) for c in CHROMA_RGB], 1.0)
            over = nt.nodes.new("CompositorNodeAlphaOver")
            over.inputs["Background"].default_value = green
            nt.links.new(built["<combined>"], over.inputs["Foreground"])
            # the denoiser leaks faint colour into empty pixels: force exact green where alpha is 0
            covered = nt.nodes.new("ShaderNodeMath")
            covered.operation = "GREATER_THAN"
            covered.inputs[1].default_value = 0.0
            nt.links.new(rl.outputs["Alpha"], covered.inputs[0])
            pick = nt.nodes.new("ShaderNodeMix")
            pick.data_type = "RGBA"
            pick.inputs[6].default_value = green  # A
            nt.links.new(covered.outputs["Value"], pick.inputs["Factor"])
            nt.links.new(over.outputs["Image"], pick.inputs[7])  # B
            self.png_node = _file_output(nt, "//", "x", "PNG", "8")
            self.png_node.file_output_items.new("RGBA", "raw")
            nt.links.new(pick.outputs[2], self.png_node.inputs["raw"])

    def set_denoising(self, on: bool) -> None:
        """Denoise the next render (when the graph has denoisers) or pass its layers through as
        rendered: a muted Denoise node hands its Image input on."""
        for node in self.nt.nodes:
            if node.bl_idname == "CompositorNodeDenoise":
                node.mute = not on

    def set_shading(self, on: bool) -> None:
        """Write the next render's `SHADING_LAYERS` (its colour and light) and its raw preview, or
        leave those layers zero in the EXR and write no preview (a geometry view's: its one-sample
        colours are noise nothing reads): an unlinked input of the file output writes its
        default, black, a muted output writes nothing, and nothing upstream is evaluated."""
        if self.png_node is not None:
            self.png_node.mute = not on
        for key, sock in self.shading.items():
            inp = self.exr_node.inputs[key]
            if on and not inp.is_linked:
                self.nt.links.new(sock, inp)
            elif not on:
                for link in list(inp.links):
                    self.nt.links.remove(link)
                inp.default_value = (0.0, 0.0, 0.0, 0.0)

    def point_to(self, directory: str, stem: str):
        """Next render writes `{directory}/{stem}.exr` and `{directory}/{stem}_raw.png`."""
        self.exr_node.directory = directory
        self.exr_node.file_name = stem
        if self.png_node is not None:
            self.png_node.directory = directory
            self.png_node.file_name = f"{stem}_"  # Blender appends the item name ("raw")
