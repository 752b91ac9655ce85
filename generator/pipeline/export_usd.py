"""`synthhands export-usd DIR KEY OUT.usda`: one sample's scene and sequence as USD (usdview, Omniverse).

The stage is in the world (body) frame of the build: Z up, metres (`metersPerUnit` 1). Its time
codes are the rendered frame numbers of the sample's scene (`startTimeCode`..`endTimeCode`, the
key's frame field); `timeCodesPerSecond` is 30 Hz over the motion frames between two renders.
Every animated attribute also has a default value: the sample's own frame (what a viewer shows
without a time). It holds

  /World/Hand                 UsdSkel.Root
  /World/Hand/Skeleton        UsdSkel.Skeleton: the 21 joints in SynthHands order (`handmodel.JOINT_NAMES`,
                              paths W, W/T0, W/T0/T1, ... from `handmodel.PARENTS`; joint j's world
                              transform sits on the annotation's joint j), then the 4 palm joints of
                              the WebXR rig (W/Imc, W/Mmc, W/Rmc, W/Lmc) and one leaf skin joint per
                              joint (W/W_skin, W/T0/T0_skin, ...) that carries the bone's stretch:
                              these 25 deform the mesh (`skeleton_transforms`)
  /World/Hand/Animation       UsdSkel.Animation: the pose of every frame (time samples)
  /World/Hand/Mesh            UsdGeom.Mesh, the rendered hand skin (WebXR GLB cut at the wrist, as
                              the render job builds it), bound to the skeleton (4 influences a
                              vertex), UVs `st`, material /World/Looks/HandSkin (the composite's skin)
  /World/Hand/Joints, Bones   the stick skeleton (UsdGeom.Points, 21 joints, hidden joints grey;
                              BasisCurves, one per bone), time-sampled
  /World/Forearm              UsdGeom.Mesh, the arm tube (`generator.scene.arm`), points time-sampled
  /World/Object               the object mesh (time-sampled pose), with UVs and material
                              /World/Looks/Object (UsdUVTexture of the composite's object texture)
                              when one is found: `--object-mesh`, else DIR/objects/{object_id}.*,
                              else the procedural mesh from "object_params"; otherwise
  /World/ObjectPlaceholder    an Xform at the object's pose, documented as having no mesh
  /World/Cameras/{camera}     UsdGeom.Camera per depth camera of the scene (up to five), time-sampled
  /World/DepthCamera          a reference to the sample's own camera
  /World/DepthPoints          the depth images of the sample's camera back-projected (every
                              `--stride`-th pixel), coloured from color_on_depth, time-sampled

Textures are copied beside the stage into OUT_textures/. The files are written to temporary names
and renamed when complete. docs/usd.md describes the stage; tests/blender/test_export_usd.py checks it.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import handmodel
from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.calibration import Intrinsics, backproject
from generator.dataset.colorspace import srgb_to_linear

APERTURE_MM = 20.955
"""Horizontal aperture of the USD camera (USD's default filmback); the focal length follows from fx."""
LENS_UNITS_PER_MM = 0.01
"""UsdGeomCamera counts focal length and apertures in tenths of a scene unit; on our metre stage a
tenth is 100 mm, so 20.955 mm is authored as 0.20955 (what Blender's importer then shows as mm)."""
OPENCV_TO_USD_CAMERA = np.diag([1.0, -1.0, -1.0, 1.0])
"""OpenCV camera axes (x right, y down, z forward) -> USD camera axes (x right, y up, looks down -z)."""
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf")
OBJECT_ID = re.compile(r"^[A-Za-z0-9_-]+(?:/[A-Za-z0-9_-]+)*$")
MOTION_HZ = 30.0
"""Frame rate of the motions (`generator.motion`); builds render every `frame_step`-th frame."""
PALM_JOINTS = ("Imc", "Mmc", "Rmc", "Lmc")
"""Skeleton joints after the 21: the WebXR finger metacarpals, rigid in the palm (leaves of W)."""
INFLUENCES = 4
"""Joint influences per hand vertex (the GLB's skin has at most 4)."""


class UsdExportError(ValueError):
    pass


# ---------------------------------------------------------------------------------- the sequence


@dataclass
class Sequence:
    """The samples of one scene that the stage shows.

    anns[(frame, camera)]: annotation dicts; frames: sorted frame numbers; depth[frame]: (images of
    the key's camera at that frame: depth and color_on_depth when present).
    """

    key: str
    ann: dict
    anns: dict[tuple[int, str], dict]
    depth: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    @property
    def scene(self) -> str:
        return self.key.split("/")[0]

    @property
    def camera(self) -> str:
        return self.key.split("/")[1]

    @property
    def frame(self) -> int:
        return int(self.key.split("/")[2])

    @property
    def frames(self) -> list[int]:
        return sorted({f for f, _ in self.anns})

    @property
    def cameras(self) -> list[str]:
        return sorted({c for _, c in self.anns})

    def frame_ann(self, frame: int) -> dict:
        """Any camera's annotation of `frame` (the hand and object poses are per frame)."""
        return self.anns.get((frame, self.camera)) or next(a for (f, _), a in self.anns.items() if f == frame)


def _scene_shards(root: Path, scene: str) -> list[Path]:
    """The shards whose sidecar lists a key of `scene` (reads only the small sidecars)."""
    out = []
    for path in sh.shard_paths(root):
        keys = sh.read_sidecar(path.with_name(path.name + ".json")).get("keys", [])
        if any(k.startswith(scene + "/") for k in keys):
            out.append(path)
    return out


def load_sequence(root: Path, key: str) -> Sequence:
    """The sample `key` and every sample of its scene (all frames, all cameras); images are decoded
    only for the key's camera. ShardError / SampleError name the file or the key."""
    images, ann = codec.decode_sample(sh.find_sample(root, key))
    seq = Sequence(key=key, ann=ann, anns={})
    for path in _scene_shards(root, seq.scene):
        for raw in sh.iter_tar(path):
            scene, camera, frame = raw["__key__"].split("/")
            if scene != seq.scene:
                continue
            if camera == seq.camera:
                imgs, a = codec.decode_sample(raw, images=("depth", "color_on_depth"))
                seq.depth[int(frame)] = imgs
            else:
                _, a = codec.decode_sample(raw, images=())  # the annotation only
            seq.anns[(int(frame), camera)] = a
    seq.anns[(seq.frame, seq.camera)] = ann
    seq.depth.setdefault(seq.frame, images)
    return seq


def time_codes_per_second(seq: Sequence) -> float:
    """30 Hz over the motion frames between consecutive renders (`motion_frame`), else 30."""
    frames = seq.frames
    motion = [seq.frame_ann(f).get("motion_frame") for f in frames]
    if len(frames) < 2 or any(m is None for m in motion):
        return MOTION_HZ
    step = np.diff(motion) / np.diff(frames)
    return MOTION_HZ / float(np.median(step)) if np.all(step > 0) else MOTION_HZ


def world_from_camera(ann: dict) -> np.ndarray:
    """(4, 4) depth camera (OpenCV) -> world of one annotation."""
    return np.linalg.inv(np.asarray(ann["extrinsics"], float))


def to_world(points_cam: np.ndarray, ann: dict) -> np.ndarray:
    """(N, 3) depth camera frame -> (N, 3) world, metres."""
    M = world_from_camera(ann)
    return np.asarray(points_cam, float) @ M[:3, :3].T + M[:3, 3]


# ---------------------------------------------------------------------------------- USD helpers


def _gf_matrix(M: np.ndarray):
    from pxr import Gf

    return Gf.Matrix4d(np.asarray(M, float).T.tolist())  # USD uses row vectors: transpose


def _animate(attr, per_frame: dict, default_frame: int, convert) -> None:
    """Author `convert(per_frame[f])` at every time code f and as the default (`default_frame`)."""
    for f, value in sorted(per_frame.items()):
        attr.Set(convert(value), float(f))
    attr.Set(convert(per_frame[default_frame]))


def _animate_transform(prim, per_frame: dict[int, np.ndarray], default_frame: int) -> None:
    from pxr import UsdGeom

    _animate(UsdGeom.Xformable(prim).AddTransformOp().GetAttr(), per_frame, default_frame, _gf_matrix)


def _vec3f(a):
    from pxr import Vt

    return Vt.Vec3fArray.FromNumpy(np.asarray(a, np.float32).reshape(-1, 3))


def _mesh(stage, path: str, counts, indices):
    """A polygon mesh (no subdivision: USD's default, Catmull-Clark, would round the render's mesh)."""
    from pxr import UsdGeom, Vt

    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.asarray(counts, np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(np.asarray(indices, np.int32).ravel()))
    return mesh


def _uv_primvar(mesh, uv: np.ndarray, interpolation: str) -> None:
    from pxr import Sdf, UsdGeom, Vt

    pv = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, interpolation)
    pv.Set(Vt.Vec2fArray.FromNumpy(np.asarray(uv, np.float32)))


def textured_material(stage, path: str, texture: str | None, *, color, wrap: str, uv_transform=None):
    """A UsdPreviewSurface material: diffuse from a UsdUVTexture of `texture` (a path relative to the
    stage) read through primvar `st` (and a UsdTransform2d when `uv_transform` = (scale, rotation
    deg, (tx, ty))), else the plain linear RGB `color`."""
    from pxr import Gf, Sdf, UsdShade

    mat = UsdShade.Material.Define(stage, path)
    pbr = UsdShade.Shader.Define(stage, f"{path}/PreviewSurface")
    pbr.CreateIdAttr("UsdPreviewSurface")
    pbr.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(0.5)
    diffuse = pbr.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f)
    mat.CreateSurfaceOutput().ConnectToSource(pbr.ConnectableAPI(), "surface")
    if texture is None:
        diffuse.Set(Gf.Vec3f(*map(float, color)))
        return mat
    reader = UsdShade.Shader.Define(stage, f"{path}/st")
    reader.CreateIdAttr("UsdPrimvarReader_float2")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set("st")
    st = reader.ConnectableAPI(), "result"
    if uv_transform is not None:
        scale, rotation, translation = uv_transform
        xf = UsdShade.Shader.Define(stage, f"{path}/uvTransform")
        xf.CreateIdAttr("UsdTransform2d")
        xf.CreateInput("in", Sdf.ValueTypeNames.Float2).ConnectToSource(*st)
        xf.CreateInput("scale", Sdf.ValueTypeNames.Float2).Set(Gf.Vec2f(scale, scale))
        xf.CreateInput("rotation", Sdf.ValueTypeNames.Float).Set(float(rotation))
        xf.CreateInput("translation", Sdf.ValueTypeNames.Float2).Set(Gf.Vec2f(*map(float, translation)))
        st = xf.ConnectableAPI(), "result"
    tex = UsdShade.Shader.Define(stage, f"{path}/texture")
    tex.CreateIdAttr("UsdUVTexture")
    tex.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(texture)
    tex.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(*st)
    tex.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set("sRGB")
    for name in ("wrapS", "wrapT"):
        tex.CreateInput(name, Sdf.ValueTypeNames.Token).Set(wrap)
    diffuse.ConnectToSource(tex.ConnectableAPI(), "rgb")
    return mat


def _bind(prim, material) -> None:
    from pxr import UsdShade

    UsdShade.MaterialBindingAPI.Apply(prim).Bind(material)


# ---------------------------------------------------------------------------------- textures


class Textures:
    """Texture files copied beside the stage (into `folder`, named in the stage as `prefix/NAME`)."""

    def __init__(self, folder: Path, prefix: str):
        self.folder, self.prefix = folder, prefix

    def asset(self, asset_id: str | None, hue_deg: float = 0.0) -> str | None:
        """Stage-relative path of texture asset `asset_id` (hue-rotated as the compositor does), or
        None when it is not built (the material falls back to a plain colour)."""
        if not asset_id:
            return None
        from generator.assets import AssetStore
        from generator.assets.fetch import AssetError

        try:
            src = AssetStore().path(asset_id, check=False)
        except (AssetError, KeyError):
            print(
                f"synthhands export-usd: texture {asset_id} not built; plain colour instead", file=sys.stderr
            )
            return None
        self.folder.mkdir(exist_ok=True)
        stem = asset_id.replace("/", "_")
        if hue_deg:  # UsdPreviewSurface has no hue shift: bake it into a copy
            name = f"{stem}_hue{hue_deg:+.1f}.png"
            _write_hue_rotated(src, self.folder / name, hue_deg)
        else:
            name = f"{stem}{src.suffix}"
            shutil.copyfile(src, self.folder / name)
        return f"./{self.prefix}/{name}"


def _write_hue_rotated(src: Path, dst: Path, hue_deg: float) -> None:
    """The texture with the compositor's hue rotation (in linear RGB, `compositor.hue_matrix`)."""
    import cv2

    from generator.compositing.compositor import hue_matrix
    from generator.dataset.colorspace import linear_to_srgb

    bgr = cv2.imread(str(src), cv2.IMREAD_COLOR)
    if bgr is None:
        raise UsdExportError(f"{src}: cannot read the texture")
    lin = cv2.transform(srgb_to_linear(bgr[..., ::-1].copy()), hue_matrix(hue_deg))
    cv2.imwrite(str(dst), linear_to_srgb(np.maximum(lin, 0))[..., ::-1])


# ---------------------------------------------------------------------------------- cameras


def camera_apertures(intr: dict) -> dict[str, float]:
    """USD camera attributes reproducing pinhole intrinsics (pixel centres at integer coordinates).

    pitch = aperture / width; the optical axis sits at pixel (cx + 0.5, cy + 0.5) from the image's
    top-left corner, so the aperture window is offset by (W/2 - cx - 0.5) px right and by
    (cy + 0.5 - H/2) px up (film y points up, image v down).
    """
    w, h = intr["width"], intr["height"]
    pitch_x = APERTURE_MM * LENS_UNITS_PER_MM / w
    pitch_y = pitch_x * intr["fx"] / intr["fy"]  # non-square pixels: same focal length, other pitch
    return {
        "focalLength": intr["fx"] * pitch_x,
        "horizontalAperture": APERTURE_MM * LENS_UNITS_PER_MM,
        "verticalAperture": h * pitch_y,
        "horizontalApertureOffset": (w / 2 - intr["cx"] - 0.5) * pitch_x,
        "verticalApertureOffset": (intr["cy"] + 0.5 - h / 2) * pitch_y,
    }


def _add_cameras(stage, seq: Sequence) -> None:
    """/World/Cameras/{name} for every camera of the scene; /World/DepthCamera references the key's."""
    from pxr import Gf, UsdGeom

    UsdGeom.Xform.Define(stage, "/World/Cameras")
    for name in seq.cameras:
        poses = {
            f: world_from_camera(a) @ OPENCV_TO_USD_CAMERA for (f, c), a in seq.anns.items() if c == name
        }
        first = seq.anns[(min(poses), name)]
        cam = UsdGeom.Camera.Define(stage, f"/World/Cameras/{name}")
        _animate_transform(cam.GetPrim(), poses, seq.frame if seq.frame in poses else min(poses))
        for attr, value in camera_apertures(first["intrinsics"]).items():
            cam.GetPrim().GetAttribute(attr).Set(float(value))
        cam.CreateClippingRangeAttr(Gf.Vec2f(0.05, 10.0))
        intr = {k: float(v) for k, v in first["intrinsics"].items()}
        cam.GetPrim().SetCustomDataByKey("synthhands:intrinsics", intr)
        cam.GetPrim().SetCustomDataByKey("synthhands:camera", name)
    ref = stage.DefinePrim("/World/DepthCamera")
    ref.GetReferences().AddInternalReference(f"/World/Cameras/{seq.camera}")


# ---------------------------------------------------------------------------------- the hand


def joint_paths() -> list[str]:
    """Skeleton joint paths: the 21 SynthHands joints in order (W, W/T0, W/T0/T1, ...), then the 4
    palm joints (W/Imc, ...), then one skin joint per SynthHands joint (W/W_skin, W/T0/T0_skin, ...)."""
    paths: list[str] = []
    for j, name in enumerate(handmodel.JOINT_NAMES):
        parent = handmodel.PARENTS[j]
        paths.append(name if parent < 0 else f"{paths[parent]}/{name}")
    palm = [f"{paths[0]}/{n}" for n in PALM_JOINTS]
    skin = [f"{p}/{n}_skin" for p, n in zip(paths, handmodel.JOINT_NAMES)]
    return paths + palm + skin


SKELETON_PARENTS = tuple(handmodel.PARENTS) + (0,) * len(PALM_JOINTS) + tuple(range(21))
"""Parent of every skeleton joint (`joint_paths` order)."""


def skeleton_transforms(rest: np.ndarray, posed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rig's bones as a UsdSkel skeleton: (bind (46, 4, 4), world (T, 46, 4, 4)), skeleton order.

    rest (25, 4, 4): the bones' rigid rest frames; posed (T, 25, 4, 4): the posed frames, which
    carry the bone-length stretch S = diag(sx, sy, sz) in the bone's own axes: posed = G S with G
    rigid. Blender deforms by posed rest^-1. The 21 joints move rigidly (G, joint j on FK joint j),
    so their children stay rigid; each has a leaf skin joint with local transform S (world G S)
    that deforms the mesh with bind = rest, exactly as Blender does. The palm joints are leaves of W
    with world posed = G S. Every bind transform is rigid (importers that drop a bind's scale
    stay right) and every local transform is translate-rotate-scale (as UsdSkelAnimation stores it).
    """
    posed, rest = np.asarray(posed, float), np.asarray(rest, float)
    scale = np.linalg.norm(posed[..., :3, :3], axis=-2)  # (T, 25, 3) column norms = S
    rigid = posed.copy()
    rigid[..., :3, :3] /= scale[..., None, :]
    joints = list(handmodel.joints.WEBXR_FROM_SYNTHHANDS)
    palm = list(handmodel.joints.WEBXR_METACARPALS)
    world = np.concatenate([rigid[:, joints], posed[:, palm], posed[:, joints]], axis=1)
    bind = np.concatenate([rest[joints], rest[palm], rest[joints]])
    return bind, world


def local_transforms(world: np.ndarray) -> np.ndarray:
    """(..., J, 4, 4) world joint transforms -> local (parent^-1 world) in `SKELETON_PARENTS`."""
    out = world.copy()
    for j, p in enumerate(SKELETON_PARENTS):
        if p >= 0:
            out[..., j, :, :] = np.linalg.inv(world[..., p, :, :]) @ world[..., j, :, :]
    return out


def top_influences(weights: np.ndarray, k: int = INFLUENCES) -> tuple[np.ndarray, np.ndarray]:
    """(V, 25) WebXR bone weights -> (V, k) skin/palm joint indices and normalised weights (largest
    first)."""
    joint_of_bone = np.empty(25, np.int32)  # WebXR bone -> its skin or palm joint
    joint_of_bone[list(handmodel.joints.WEBXR_FROM_SYNTHHANDS)] = np.arange(25, 46)
    joint_of_bone[list(handmodel.joints.WEBXR_METACARPALS)] = np.arange(21, 25)
    order = np.argsort(-weights, axis=1, kind="stable")[:, :k]
    w = np.take_along_axis(weights, order, axis=1)
    if (weights > 0).sum(1).max() > k:
        raise UsdExportError(f"the hand mesh has vertices with more than {k} bone influences")
    total = w.sum(1, keepdims=True)
    if (total <= 0).any():
        raise UsdExportError("the hand mesh has vertices without bone weights")
    return joint_of_bone[order], w / total


def hand_glb(side: str) -> str | None:
    """The asset cache's rigged hand GLB of `side`, or None (with a note) when it is not built."""
    from generator.assets import AssetStore
    from generator.assets.fetch import AssetError

    asset_id = f"hand/webxr-generic-{side}"
    try:
        return str(AssetStore().path(asset_id, check=False))
    except (AssetError, KeyError) as err:
        print(f"synthhands export-usd: {err}; exporting no hand mesh and no forearm", file=sys.stderr)
        return None


def hand_skin(seq: Sequence, glb: str, thetas: np.ndarray) -> dict[str, np.ndarray]:
    """The rendered hand's skin, rest frames and per-frame posed frames (`blender_scenes.usd_hand`'s
    arrays) for poses thetas (T, 26): the GLB rig is only ever built inside Blender."""
    from generator.render.launcher import run_blender_job

    ann = seq.ann
    job = {
        "glb": glb,
        "side": ann["side"],
        "bone_lengths": list(map(float, ann["bone_lengths"])),
        "shape_scale": list(map(float, ann["shape_scale"])),
        "forearm": True,  # builds always render the arm (`HandSpec.forearm`), so the mesh is cut
        "theta": np.asarray(thetas, float).tolist(),
    }
    with tempfile.TemporaryDirectory(prefix="usd_hand") as tmp:
        src, dst = Path(tmp) / "job.json", Path(tmp) / "hand.npz"
        src.write_text(json.dumps(job))
        run_blender_job("usd_hand", [src, dst], what=f"hand skin job for {seq.key}", timeout=600)
        with np.load(dst) as data:
            return dict(data)


def _matrices(M: np.ndarray):
    """(J, 4, 4) column-vector matrices -> Vt.Matrix4dArray."""
    from pxr import Vt

    return Vt.Matrix4dArray([_gf_matrix(m) for m in M])


def _add_skeleton(stage, seq: Sequence, skin: dict):
    """/World/Hand/Skeleton (bind and rest transforms) and /World/Hand/Animation (one time sample a
    frame, the sample's frame as the default); returns the skeleton."""
    from pxr import UsdSkel

    bind, world = skeleton_transforms(skin["rest"], skin["posed"])
    local = local_transforms(world)
    at = seq.frames.index(seq.frame)
    paths = joint_paths()
    skel = UsdSkel.Skeleton.Define(stage, "/World/Hand/Skeleton")
    skel.CreateJointsAttr(paths)
    skel.CreateJointNamesAttr([p.split("/")[-1] for p in paths])
    skel.CreateBindTransformsAttr(_matrices(bind))
    skel.CreateRestTransformsAttr(_matrices(local[at]))
    anim = UsdSkel.Animation.Define(stage, "/World/Hand/Animation")
    anim.CreateJointsAttr(paths)
    for t, f in enumerate(seq.frames):
        anim.SetTransforms(_matrices(local[t]), float(f))
    anim.SetTransforms(_matrices(local[at]))  # the default
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    return skel


def _add_hand_mesh(stage, seq: Sequence, skin: dict, skel, textures: Textures) -> None:
    """/World/Hand/Mesh at the rig's rest, bound to `skel` (4 joint indices and weights a vertex)."""
    from pxr import Gf, UsdGeom, UsdSkel, Vt

    mesh = _mesh(stage, "/World/Hand/Mesh", skin["counts"], skin["indices"])
    mesh.CreatePointsAttr(_vec3f(skin["points"]))
    _uv_primvar(mesh, skin["uv"], UsdGeom.Tokens.faceVarying)
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    indices, weights = top_influences(skin["weights"])
    binding.CreateJointIndicesPrimvar(False, INFLUENCES).Set(Vt.IntArray.FromNumpy(indices.ravel()))
    binding.CreateJointWeightsPrimvar(False, INFLUENCES).Set(
        Vt.FloatArray.FromNumpy(weights.astype(np.float32).ravel())
    )
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))  # mesh points are in skeleton space
    # the composite's skin (the compositor swaps the rendered one), else the rendered one
    skin_id = (seq.ann.get("augmentation") or {}).get("skin", {}).get("id") or seq.ann.get("skin_id")
    material = textured_material(
        stage, "/World/Looks/HandSkin", textures.asset(skin_id), color=(0.8, 0.57, 0.47), wrap="mirror"
    )
    _bind(mesh.GetPrim(), material)
    mesh.GetPrim().SetDocumentation(f"the rendered hand skin (WebXR generic hand), skin {skin_id}")


def _add_stick_skeleton(stage, seq: Sequence) -> None:
    """/World/Hand/Joints (points) and /World/Hand/Bones (linear curves), time-sampled."""
    from pxr import Sdf, UsdGeom, Vt

    joints = {f: to_world(seq.frame_ann(f)["joints_3d"], seq.frame_ann(f)) for f in seq.frames}
    pts = UsdGeom.Points.Define(stage, "/World/Hand/Joints")
    _animate(pts.CreatePointsAttr(), joints, seq.frame, _vec3f)
    pts.CreateWidthsAttr(Vt.FloatArray([0.01] * 21))
    own = {f: seq.anns.get((f, seq.camera), seq.frame_ann(f)) for f in seq.frames}  # the key's camera
    visible = {f: np.asarray(a.get("visible", [True] * 21), bool) for f, a in own.items()}
    pv = UsdGeom.PrimvarsAPI(pts).CreatePrimvar(
        "displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex
    )
    _animate(
        pv.GetAttr(),
        visible,
        seq.frame,
        lambda v: _vec3f(np.where(v[:, None], [[1.0, 0.9, 0.2]], [[0.5, 0.5, 0.5]])),
    )
    pts.GetPrim().CreateAttribute("synthhands:jointNames", Sdf.ValueTypeNames.StringArray).Set(
        list(handmodel.JOINT_NAMES)
    )
    bones = [(p, j) for j, p in enumerate(handmodel.PARENTS) if p >= 0]
    curves = UsdGeom.BasisCurves.Define(stage, "/World/Hand/Bones")
    curves.CreateTypeAttr(UsdGeom.Tokens.linear)
    curves.CreateCurveVertexCountsAttr(Vt.IntArray([2] * len(bones)))
    _animate(curves.CreatePointsAttr(), joints, seq.frame, lambda J: _vec3f([[J[p], J[j]] for p, j in bones]))
    curves.CreateWidthsAttr(Vt.FloatArray([0.005]))
    curves.SetWidthsInterpolation(UsdGeom.Tokens.constant)


# ---------------------------------------------------------------------------------- forearm


def _scene_plan(config, ann: dict):
    """The build's plan of the annotation's scene, re-drawn from the build config and the asset
    catalogue (`generator.pipeline.plan.plan_scene`, as the build drew it)."""
    from generator.assets import AssetStore
    from generator.assets.objects import OBJECT_FAMILIES
    from generator.pipeline import plan as planning

    store = AssetStore()
    catalogue = {kind: sorted(store.ids(kind)) for kind in ("skin", "hdri", "texture")}
    catalogue["object_family"] = sorted(OBJECT_FAMILIES)
    return planning.plan_scene(config, int(ann["scene"].lstrip("s")), catalogue)


def motion_elbow(root: Path, ann: dict) -> np.ndarray | None:
    """The elbow (3,) about which the scene's procedural motion turned the hand, re-sampled from the
    build config and the scene seed (the annotation does not carry it), or None when that does not
    reproduce the annotation's pose (captured motion, another toolkit version, not a build)."""
    try:
        from generator.assets import objects
        from generator.config import from_dict
        from generator.dataset import seeds
        from generator.pipeline import runner
        from generator.pipeline.config import BuildConfig

        config = from_dict(BuildConfig, sh.read_manifest(root)["config"])
        plan = _scene_plan(config, ann)
        if plan.seed != ann["scene_seed"]:
            return None
        mesh = None
        if plan.object_family:
            seed = seeds.object_mesh_seed(plan.seed)
            mesh = objects.make_object(plan.object_family, plan.object_params, seed=seed)
        motion, _ = runner.scene_motion(config, plan, mesh)
        theta = motion.theta[int(ann["motion_frame"])]
    except Exception:  # noqa: BLE001 - any failure means: not a build we can re-sample
        return None
    if not np.allclose(theta, ann["theta_world"], atol=1e-5) or "elbow" not in motion.metadata:
        return None
    return np.asarray(motion.metadata["elbow"], float)


def forearm_vertices(seq: Sequence, thickness: float, elbow_pivot) -> dict[int, np.ndarray]:
    """Per frame (V, 3) vertices of the arm tube, as the render job computes them (world, m)."""
    from generator.scene import arm
    from generator.scene.spec import theta_frames

    frames = seq.frames
    hands = theta_frames(np.stack([seq.frame_ann(f)["theta_world"] for f in frames]))
    shoulder = arm.shoulder(seq.ann["side"])
    elbows = arm.elbow_positions(hands, arm.FOREARM_LENGTH, elbow_pivot, shoulder)
    shape = arm.ArmShape.for_hand(thickness)
    return {f: arm.arm_vertices(hands[t], elbows[t], shoulder, shape) for t, f in enumerate(frames)}


def _add_forearm(stage, seq: Sequence, thickness: float, elbow_pivot, textures: Textures) -> None:
    from generator.scene import arm

    verts = forearm_vertices(seq, thickness, elbow_pivot)
    faces = arm.arm_faces(arm.ArmShape().ring_points)
    mesh = _mesh(stage, "/World/Forearm", [len(f) for f in faces], [i for f in faces for i in f])
    _animate(mesh.CreatePointsAttr(), verts, seq.frame, _vec3f)
    how = "the motion's elbow" if elbow_pivot is not None else "an elbow solved from the shoulder"
    mesh.GetPrim().SetDocumentation(f"the arm tube (generator.scene.arm), forearm towards {how}")
    _bind(
        mesh.GetPrim(),
        textured_material(stage, "/World/Looks/Forearm", None, color=(0.8, 0.57, 0.47), wrap="repeat"),
    )


# ---------------------------------------------------------------------------------- object


def find_object_mesh(root: Path, object_id: str | None, explicit: str | None) -> Path | None:
    if explicit:
        p = Path(explicit)
        if not p.is_file():
            raise UsdExportError(f"{p}: object mesh not found")
        return p
    if object_id is None or not OBJECT_ID.match(object_id) or ".." in object_id.split("/"):
        return None  # never look outside DIR/objects for an odd id
    for suffix in MESH_SUFFIXES:
        p = root / "objects" / f"{object_id}{suffix}"
        if p.is_file():
            return p
    return None


def procedural_mesh(ann: dict):
    """The object's procedural mesh from its family and "object_params" (with the scene's mesh seed,
    as the build made it), or None if not possible."""
    params = ann.get("object_params")
    if not isinstance(params, dict) or not isinstance(ann.get("object_id"), str):
        return None
    from generator.assets import objects
    from generator.dataset import seeds

    family = ann["object_id"].split("/")[-1]
    if family not in objects.OBJECT_FAMILIES or set(params) != set(objects.PARAM_RANGES[family]):
        return None  # a partial set would be completed with random values: not the rendered object
    seed = seeds.object_mesh_seed(ann["scene_seed"]) if isinstance(ann.get("scene_seed"), int) else 0
    try:
        return objects.make_object(family, params, seed=seed)
    except (ValueError, KeyError, TypeError):
        return None  # parameters of another toolkit version: fall back to the placeholder


def _object_material(stage, ann: dict, textures: Textures):
    """The composite's object texture (`augmentation.object_texture`: id, UV scale, rotation, offset,
    hue), else a grey material."""
    p = (ann.get("augmentation") or {}).get("object_texture") or {}
    tex = textures.asset(p.get("id"), float(p.get("hue_deg", 0.0))) if p else None
    uv_transform = (
        float(p.get("scale", 1.0)),
        float(p.get("rotation_deg", 0.0)),
        p.get("offset", (0.0, 0.0)),
    )
    return textured_material(
        stage, "/World/Looks/Object", tex, color=(0.5, 0.5, 0.5), wrap="repeat", uv_transform=uv_transform
    )


def _add_object(stage, seq: Sequence, mesh_path: Path | None, textures: Textures) -> None:
    ann = seq.ann
    if ann.get("object_id") is None or ann.get("object_pose") is None:
        return
    from pxr import UsdGeom

    poses = {
        f: world_from_camera(seq.frame_ann(f)) @ np.asarray(seq.frame_ann(f)["object_pose"], float)
        for f in seq.frames
        if seq.frame_ann(f).get("object_pose") is not None
    }
    if mesh_path is not None:
        import trimesh

        try:
            mesh = trimesh.load(mesh_path, force="mesh")
        except Exception as err:  # trimesh raises many types for broken files
            raise UsdExportError(f"{mesh_path}: cannot load the object mesh: {err}") from err
        source = mesh_path.name
    else:
        mesh = procedural_mesh(ann)
        source = f"object_params ({json.dumps(ann.get('object_params'), sort_keys=True)})"
    if mesh is None:
        xf = UsdGeom.Xform.Define(stage, "/World/ObjectPlaceholder")
        _animate_transform(xf.GetPrim(), poses, seq.frame)
        xf.GetPrim().SetDocumentation(
            f"object {ann['object_id']!r}: no mesh stored with the data set; only its pose is exported"
        )
        return
    faces = np.asarray(mesh.faces, np.int32)
    usd_mesh = _mesh(stage, "/World/Object", np.full(len(faces), 3), faces)
    _animate_transform(usd_mesh.GetPrim(), poses, seq.frame)
    usd_mesh.CreatePointsAttr(_vec3f(mesh.vertices))
    uv = getattr(mesh.visual, "uv", None)
    if uv is not None and len(uv) == len(mesh.vertices):
        _uv_primvar(usd_mesh, uv, UsdGeom.Tokens.vertex)
        _bind(usd_mesh.GetPrim(), _object_material(stage, ann, textures))
    usd_mesh.GetPrim().SetDocumentation(f"object {ann['object_id']!r} from {source}")


# ---------------------------------------------------------------------------------- depth


def depth_points(depth_mm: np.ndarray, intr: dict, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """Valid depth pixels (every stride-th) -> ((N, 3) camera-frame metres, (N, 2) int pixel (v, u))."""
    v, u = np.mgrid[0 : depth_mm.shape[0] : stride, 0 : depth_mm.shape[1] : stride]
    z = depth_mm[v, u].astype(np.float64) / 1000.0
    ok = z > 0
    u, v, z = u[ok], v[ok], z[ok]
    pts = backproject(np.stack([u, v], -1), z, Intrinsics.from_dict(intr))
    return pts, np.stack([v, u], -1)


def _add_depth_points(stage, seq: Sequence, stride: int) -> None:
    from pxr import Sdf, UsdGeom, Vt

    clouds, colours = {}, {}
    for f, images in seq.depth.items():
        if "depth" not in images:
            continue
        ann = seq.anns[(f, seq.camera)]
        cloud, vu = depth_points(images["depth"], ann["intrinsics"], stride)
        clouds[f] = to_world(cloud, ann)
        if "color_on_depth" in images:
            # displayColor is linear RGB (USD's rendering space); the PNG is sRGB
            colours[f] = srgb_to_linear(images["color_on_depth"][vu[:, 0], vu[:, 1]])
    if seq.frame not in clouds:
        return
    dp = UsdGeom.Points.Define(stage, "/World/DepthPoints")
    _animate(dp.CreatePointsAttr(), clouds, seq.frame, _vec3f)
    intr = seq.ann["intrinsics"]
    z = np.linalg.norm(clouds[seq.frame] - world_from_camera(seq.ann)[:3, 3], axis=1)
    width = float(np.median(z) * stride / intr["fx"]) if len(z) else 0.002
    dp.CreateWidthsAttr(Vt.FloatArray([width]))
    dp.SetWidthsInterpolation(UsdGeom.Tokens.constant)
    if seq.frame in colours and len(colours) == len(clouds):
        pv = UsdGeom.PrimvarsAPI(dp).CreatePrimvar(
            "displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex
        )
        _animate(pv.GetAttr(), colours, seq.frame, _vec3f)


# ---------------------------------------------------------------------------------- the stage


def build_stage(
    path: Path,
    seq: Sequence,
    *,
    stride: int = 2,
    mesh_path: Path | None = None,
    skin: dict | None = None,
    elbow_pivot=None,
    textures: Textures | None = None,
):
    """Write the stage of `seq` to `path` (a .usda name). skin: `hand_skin`'s arrays (None: the
    stick skeleton only, no hand mesh and no forearm)."""
    from pxr import Usd, UsdGeom, UsdSkel

    textures = textures or Textures(path.parent / "textures", "textures")
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    frames = seq.frames
    stage.SetStartTimeCode(float(frames[0]))
    stage.SetEndTimeCode(float(frames[-1]))
    fps = time_codes_per_second(seq)
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    world = UsdGeom.Xform.Define(stage, "/World").GetPrim()
    stage.SetDefaultPrim(world)
    world.SetCustomDataByKey("synthhands:key", seq.key)
    world.SetCustomDataByKey("synthhands:frame", seq.frame)
    UsdGeom.Scope.Define(stage, "/World/Looks")
    _add_cameras(stage, seq)
    hand = UsdSkel.Root.Define(stage, "/World/Hand").GetPrim()
    hand.SetCustomDataByKey("synthhands:side", seq.ann["side"])
    _add_stick_skeleton(stage, seq)
    if skin is not None:
        _add_hand_mesh(stage, seq, skin, _add_skeleton(stage, seq, skin), textures)
        _add_forearm(stage, seq, float(skin["thickness"]), elbow_pivot, textures)
    _add_object(stage, seq, mesh_path, textures)
    _add_depth_points(stage, seq, stride)
    stage.GetRootLayer().Save()
    return stage


def _replace(tmp: Path, dst: Path) -> None:
    """Move `tmp` (file or folder) to `dst`, replacing an older one."""
    if dst.is_dir() and not dst.is_symlink():
        shutil.rmtree(dst)
    tmp.replace(dst)


def export_usd(
    root: str | Path,
    key: str,
    out: str | Path,
    *,
    stride: int = 2,
    object_mesh: str | None = None,
    hand_mesh: bool = True,
    hand_glb_path: str | None = None,
) -> Path:
    """Export the scene of sample `key` of data set `root` to `out` (.usda; textures in OUT_textures/)."""
    root, out = Path(root), Path(out)
    if out.suffix != ".usda":
        raise UsdExportError(f"{out}: the output must be a .usda file")
    if stride < 1:
        raise UsdExportError(f"stride must be >= 1, got {stride}")
    if not out.resolve().parent.is_dir():
        raise UsdExportError(f"{out}: its folder does not exist")
    if hand_glb_path is not None and not Path(hand_glb_path).is_file():
        raise UsdExportError(f"{hand_glb_path}: hand GLB not found")
    seq = load_sequence(root, key)
    mesh = find_object_mesh(root, seq.ann.get("object_id"), object_mesh)
    skin = elbow = None
    glb = hand_glb(seq.ann["side"]) if hand_mesh and hand_glb_path is None else hand_glb_path
    if hand_mesh and glb is not None:
        thetas = np.stack([seq.frame_ann(f)["theta_world"] for f in seq.frames])
        skin = hand_skin(seq, glb, thetas)
        elbow = motion_elbow(root, seq.ann)
    tmp = out.with_name(f".{out.stem}.partial.usda")
    tex_dir, tex_tmp = out.with_name(f"{out.stem}_textures"), out.with_name(f".{out.stem}.partial_textures")
    for p in (tmp, tex_tmp):
        _remove(p)
    try:
        build_stage(
            tmp,
            seq,
            stride=stride,
            mesh_path=mesh,
            skin=skin,
            elbow_pivot=elbow,
            textures=Textures(tex_tmp, tex_dir.name),
        )
        if tex_tmp.exists():
            _replace(tex_tmp, tex_dir)
        tmp.replace(out)
    finally:
        for p in (tmp, tex_tmp):
            _remove(p)
    return out


def _remove(path: Path) -> None:
    if path.is_dir():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def main(argv: list[str] | None = None) -> int:
    from generator.assets.fetch import AssetError
    from generator.render.launcher import BlenderJobError

    ap = argparse.ArgumentParser(prog="synthhands export-usd", description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="data set folder")
    ap.add_argument("key", help="sample key, {scene}/{camera}/{frame:08d}")
    ap.add_argument("out", help="output .usda file (textures go to OUT_textures/ beside it)")
    ap.add_argument("--stride", type=int, default=2, help="keep every n-th depth pixel per axis (default 2)")
    ap.add_argument("--object-mesh", help="mesh file of the sample's object (else DIR/objects/{object_id}.*)")
    ap.add_argument("--hand-glb", help="the rigged hand GLB (default: the asset cache's webxr-generic hand)")
    ap.add_argument(
        "--no-hand-mesh",
        action="store_true",
        help="only the stick skeleton: no skinned hand mesh and no forearm (no Blender job)",
    )
    args = ap.parse_args(argv)
    try:
        out = export_usd(
            args.dir,
            args.key,
            args.out,
            stride=args.stride,
            object_mesh=args.object_mesh,
            hand_mesh=not args.no_hand_mesh,
            hand_glb_path=args.hand_glb,
        )
    except (UsdExportError, sh.ShardError, codec.SampleError, KeyError, AssetError, BlenderJobError) as err:
        print(f"synthhands export-usd: {err}", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
