"""Materials: subsurface skin with roughness variation, textured objects, and the normal AOV.

Every material writes the shading normal in OpenCV camera coordinates to the AOV `normal_cv`
(Cycles' own Normal pass is in world space; converting in the shader keeps the layer reader free
of per-camera rotations).
"""

from __future__ import annotations

import bpy

from blender_scenes.convention import CYCLES_CAMERA_TO_OPENCV

NORMAL_AOV = "normal_cv"


def _new_material(name: str):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    _add_normal_aov(nt)
    return mat, nt, bsdf


def _add_normal_aov(nt):
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    to_cam = nt.nodes.new("ShaderNodeVectorTransform")
    to_cam.vector_type = "NORMAL"
    to_cam.convert_from = "WORLD"
    to_cam.convert_to = "CAMERA"
    flip = nt.nodes.new("ShaderNodeVectorMath")
    flip.operation = "MULTIPLY"
    flip.inputs[1].default_value = CYCLES_CAMERA_TO_OPENCV
    aov = nt.nodes.new("ShaderNodeOutputAOV")
    aov.aov_name = NORMAL_AOV
    nt.links.new(geo.outputs["Normal"], to_cam.inputs["Vector"])
    nt.links.new(to_cam.outputs["Vector"], flip.inputs[0])
    nt.links.new(flip.outputs["Vector"], aov.inputs["Color"])


def _image_node(nt, path: str, what: str, fixed_uv=None):
    try:
        img = bpy.data.images.load(path, check_existing=True)
    except RuntimeError as err:
        raise ValueError(f"{what}: cannot load image {path}: {err}") from None
    if img.size[0] == 0 or img.size[1] == 0:
        raise ValueError(f"{what}: image {path} is empty or unreadable")
    img.colorspace_settings.name = "sRGB"
    node = nt.nodes.new("ShaderNodeTexImage")
    node.image = img
    node.interpolation = "Linear"
    if fixed_uv is not None:  # one texel for the whole surface (an unlinked Vector means "the UVs")
        const = nt.nodes.new("ShaderNodeCombineXYZ")
        const.inputs["X"].default_value, const.inputs["Y"].default_value = fixed_uv
        nt.links.new(const.outputs["Vector"], node.inputs["Vector"])
        return node
    uv = nt.nodes.new("ShaderNodeUVMap")
    nt.links.new(uv.outputs["UV"], node.inputs["Vector"])
    return node


def _socket(sockets, identifier: str):
    return next(s for s in sockets if s.identifier == identifier)


def _arm_texels(nt, path: str, arm_uvs):
    """The arm's colour: the texel at arm_uvs[0] (back of the wrist) mixed into the one at
    arm_uvs[1] (palm's side) by the mesh's "palmar" point attribute."""
    mix = nt.nodes.new("ShaderNodeMix")
    mix.data_type = "RGBA"
    weight = nt.nodes.new("ShaderNodeAttribute")
    weight.attribute_type = "GEOMETRY"
    weight.attribute_name = "palmar"
    nt.links.new(weight.outputs["Fac"], _socket(mix.inputs, "Factor_Float"))
    for uv, ident in zip(arm_uvs, ("A_Color", "B_Color")):
        nt.links.new(
            _image_node(nt, path, "hand.skin_texture", uv).outputs["Color"], _socket(mix.inputs, ident)
        )
    return _socket(mix.outputs, "Result_Color")


def skin_material(
    texture: str,
    color,
    roughness: float,
    subsurface_radius_mm: float,
    arm_uvs=None,
    name="skin",
    subsurface_method="RANDOM_WALK",
):
    """Principled skin: albedo from `texture` (or `color`), subsurface scattering (Cycles'
    `subsurface_method`), noisy roughness.

    arm_uvs: (dorsal, palmar) UVs of the hand texture for the arm, which has no place in it: its
    back takes the colour of the back of the wrist, its inner side that of the palm's side
    (`_arm_texels`), instead of the texture through its own UVs.
    """
    mat, nt, bsdf = _new_material(name)
    if texture:
        if arm_uvs is None:
            albedo = _image_node(nt, texture, "hand.skin_texture").outputs["Color"]
        else:
            albedo = _arm_texels(nt, texture, arm_uvs)
        nt.links.new(albedo, bsdf.inputs["Base Color"])
    else:
        bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    # roughness varies over the skin (pores, oilier and drier areas): noise in object space
    noise = nt.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 180.0
    noise.inputs["Detail"].default_value = 3.0
    ramp = nt.nodes.new("ShaderNodeMapRange")
    ramp.inputs["To Min"].default_value = max(0.0, roughness - 0.12)
    ramp.inputs["To Max"].default_value = min(1.0, roughness + 0.12)
    nt.links.new(noise.outputs["Fac"], ramp.inputs["Value"])
    nt.links.new(ramp.outputs["Result"], bsdf.inputs["Roughness"])
    bsdf.subsurface_method = subsurface_method
    bsdf.inputs["Subsurface Weight"].default_value = 1.0 if subsurface_radius_mm > 0 else 0.0
    # skin scatters red furthest (Jensen et al. 2001 ratios), scaled to the requested radius
    bsdf.inputs["Subsurface Radius"].default_value = (1.0, 0.35, 0.2)
    bsdf.inputs["Subsurface Scale"].default_value = subsurface_radius_mm / 1000.0
    bsdf.inputs["IOR"].default_value = 1.4
    return mat


def textured_material(name: str, texture: str, color, roughness: float, what: str):
    """Diffuse(albedo) + Fresnel-weighted glossy, albedo from `texture` at the mesh UVs (or `color`).

    Not Principled: its dielectric layering scales the diffuse weight by (1 - specular albedo),
    about 0.96, so Cycles' Diffuse Color pass would not be the texture. With an Add shader the
    Diffuse Color layer IS the texture (tests/blender/test_render_layers.py checks it), and the
    Fresnel term goes to the Glossy Color layer.
    """
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    glossy = nt.nodes.new("ShaderNodeBsdfAnisotropic")  # the Glossy BSDF
    glossy.inputs["Roughness"].default_value = roughness
    fresnel = nt.nodes.new("ShaderNodeFresnel")
    fresnel.inputs["IOR"].default_value = 1.5
    nt.links.new(fresnel.outputs["Fac"], glossy.inputs["Color"])
    add = nt.nodes.new("ShaderNodeAddShader")
    nt.links.new(diffuse.outputs["BSDF"], add.inputs[0])
    nt.links.new(glossy.outputs["BSDF"], add.inputs[1])
    nt.links.new(add.outputs["Shader"], out.inputs["Surface"])
    if texture:
        tex = _image_node(nt, texture, what)
        nt.links.new(tex.outputs["Color"], diffuse.inputs["Color"])
    else:
        diffuse.inputs["Color"].default_value = (*color, 1.0)
    _add_normal_aov(nt)
    return mat


def assign(obj, mat):
    obj.data.materials.clear()
    obj.data.materials.append(mat)


def assign_parts(obj, base, face_parts):
    """One copy of `base` per hand part, with the part's id as its pass index, on the faces of
    that part: the Material Index pass (written from one sample per pixel, never blended) then
    labels every pixel with the part it shows. The copies shade exactly like `base`.

    face_parts: (F,) part id per polygon of obj's mesh (`generator.dataset.layers.HAND_PARTS`).
    """
    parts = sorted({int(p) for p in face_parts})
    me = obj.data
    me.materials.clear()
    slot = {}
    for p in parts:
        mat = base.copy()
        mat.name = f"{base.name}.part{p:02d}"
        mat.pass_index = p
        me.materials.append(mat)
        slot[p] = len(me.materials) - 1
    me.polygons.foreach_set("material_index", [slot[int(p)] for p in face_parts])
    me.update()
