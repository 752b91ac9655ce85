"""`synthhands export-usd DIR KEY OUT.usda`: the scene of one sample as USD (usdview, Omniverse, Blender).

The stage is in the world (body) frame of the build: Z up, metres. It holds
  /World/DepthCamera      UsdGeom.Camera at the sample's depth camera pose, with its intrinsics
                          (focal length and apertures from fx, fy, width, height; the principal
                          point as aperture offsets); the exact intrinsics also in customData;
  /World/Hand/Joints      UsdGeom.Points, the 21 joints (SynthHands order; hidden joints grey);
  /World/Hand/Bones       UsdGeom.BasisCurves (linear), one 2-point curve per bone;
  /World/Object           the object mesh at its pose when one is found: `--object-mesh`, else
                          DIR/objects/{object_id}.{obj,ply,stl,glb,gltf}, else the procedural
                          mesh rebuilt from the annotation's "object_params" (family = last part
                          of object_id, `generator.assets.objects.make_object`); otherwise
  /World/ObjectPlaceholder an Xform at the object's pose, documented as having no mesh;
  /World/DepthPoints      the depth image back-projected (every `--stride`-th pixel), coloured
                          from color_on_depth.
The file is written to a temp name and renamed when complete.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

import handmodel
from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.calibration import Intrinsics, backproject

APERTURE_MM = 20.955
"""Horizontal aperture of the USD camera (USD's default filmback); the focal length follows from fx."""
LENS_UNITS_PER_MM = 0.01
"""UsdGeomCamera counts focal length and apertures in tenths of a scene unit; on our metre stage a
tenth is 100 mm, so 20.955 mm is authored as 0.20955 (what Blender's importer then shows as mm)."""
OPENCV_TO_USD_CAMERA = np.diag([1.0, -1.0, -1.0, 1.0])
"""OpenCV camera axes (x right, y down, z forward) -> USD camera axes (x right, y up, looks down -z)."""
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf")
OBJECT_ID = re.compile(r"^[A-Za-z0-9_-]+(?:/[A-Za-z0-9_-]+)*$")


class UsdExportError(ValueError):
    pass


def _gf_matrix(M: np.ndarray):
    from pxr import Gf

    return Gf.Matrix4d(np.asarray(M, float).T.tolist())  # USD uses row vectors: transpose


def _set_transform(prim, M: np.ndarray) -> None:
    from pxr import UsdGeom

    UsdGeom.Xformable(prim).AddTransformOp().Set(_gf_matrix(M))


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


def depth_points(depth_mm: np.ndarray, intr: dict, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """Valid depth pixels (every stride-th) -> ((N, 3) camera-frame metres, (N, 2) int pixel (v, u))."""
    v, u = np.mgrid[0 : depth_mm.shape[0] : stride, 0 : depth_mm.shape[1] : stride]
    z = depth_mm[v, u].astype(np.float64) / 1000.0
    ok = z > 0
    u, v, z = u[ok], v[ok], z[ok]
    pts = backproject(np.stack([u, v], -1), z, Intrinsics.from_dict(intr))
    return pts, np.stack([v, u], -1)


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
    """The object's procedural mesh from its family and "object_params", or None if not possible."""
    params = ann.get("object_params")
    if not isinstance(params, dict) or not isinstance(ann.get("object_id"), str):
        return None
    from generator.assets import objects

    family = ann["object_id"].split("/")[-1]
    if family not in objects.OBJECT_FAMILIES or set(params) != set(objects.PARAM_RANGES[family]):
        return None  # a partial set would be completed with random values: not the rendered object
    try:
        return objects.make_object(family, params)
    except (ValueError, KeyError, TypeError):
        return None  # parameters of another toolkit version: fall back to the placeholder


def _add_object(stage, ann: dict, world_from_cam: np.ndarray, mesh_path: Path | None) -> None:
    from pxr import UsdGeom, Vt

    if ann.get("object_id") is None or ann.get("object_pose") is None:
        return
    pose = world_from_cam @ np.asarray(ann["object_pose"], float)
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
        _set_transform(xf.GetPrim(), pose)
        xf.GetPrim().SetDocumentation(
            f"object {ann['object_id']!r}: no mesh stored with the data set; only its pose is exported"
        )
        return
    usd_mesh = UsdGeom.Mesh.Define(stage, "/World/Object")
    _set_transform(usd_mesh.GetPrim(), pose)
    usd_mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(mesh.vertices, np.float32)))
    faces = np.asarray(mesh.faces, np.int32)
    usd_mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, np.int32)))
    usd_mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.ravel()))
    usd_mesh.GetPrim().SetDocumentation(f"object {ann['object_id']!r} from {source}")


def build_stage(path: Path, images: dict, ann: dict, *, stride: int = 2, mesh_path: Path | None = None):
    """Write the stage of one sample to `path` (a .usda name)."""
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt

    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World").GetPrim()
    stage.SetDefaultPrim(world)
    world.SetCustomDataByKey("synthhands:key", ann["key"])
    world_from_cam = np.linalg.inv(np.asarray(ann["extrinsics"], float))

    intr = ann["intrinsics"]
    cam = UsdGeom.Camera.Define(stage, "/World/DepthCamera")
    _set_transform(cam.GetPrim(), world_from_cam @ OPENCV_TO_USD_CAMERA)
    for name, value in camera_apertures(intr).items():
        cam.GetPrim().GetAttribute(name).Set(float(value))
    cam.CreateClippingRangeAttr(Gf.Vec2f(0.05, 10.0))
    cam.GetPrim().SetCustomDataByKey("synthhands:intrinsics", {k: float(v) for k, v in intr.items()})
    cam.GetPrim().SetCustomDataByKey("synthhands:camera", ann.get("camera", ""))

    joints_cam = np.asarray(ann["joints_3d"], float)
    joints = joints_cam @ world_from_cam[:3, :3].T + world_from_cam[:3, 3]
    UsdGeom.Xform.Define(stage, "/World/Hand").GetPrim().SetCustomDataByKey("synthhands:side", ann["side"])
    pts = UsdGeom.Points.Define(stage, "/World/Hand/Joints")
    pts.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(joints.astype(np.float32)))
    pts.CreateWidthsAttr(Vt.FloatArray([0.01] * 21))
    visible = np.asarray(ann.get("visible", [True] * 21), bool)
    colors = np.where(visible[:, None], [[1.0, 0.9, 0.2]], [[0.5, 0.5, 0.5]]).astype(np.float32)
    pv = UsdGeom.PrimvarsAPI(pts).CreatePrimvar(
        "displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex
    )
    pv.Set(Vt.Vec3fArray.FromNumpy(colors))
    pts.GetPrim().CreateAttribute("synthhands:jointNames", Sdf.ValueTypeNames.StringArray).Set(
        list(handmodel.JOINT_NAMES)
    )
    bones = [(p, j) for j, p in enumerate(handmodel.PARENTS) if p >= 0]
    curves = UsdGeom.BasisCurves.Define(stage, "/World/Hand/Bones")
    curves.CreateTypeAttr(UsdGeom.Tokens.linear)
    curves.CreateCurveVertexCountsAttr(Vt.IntArray([2] * len(bones)))
    seg = np.array([[joints[p], joints[j]] for p, j in bones], np.float32).reshape(-1, 3)
    curves.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(seg))
    curves.CreateWidthsAttr(Vt.FloatArray([0.005]))
    curves.SetWidthsInterpolation(UsdGeom.Tokens.constant)

    _add_object(stage, ann, world_from_cam, mesh_path)

    if "depth" in images:
        cloud, vu = depth_points(images["depth"], intr, stride)
        world_pts = cloud @ world_from_cam[:3, :3].T + world_from_cam[:3, 3]
        dp = UsdGeom.Points.Define(stage, "/World/DepthPoints")
        dp.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(world_pts.astype(np.float32)))
        width = float(np.median(cloud[:, 2]) * stride / intr["fx"]) if len(cloud) else 0.002
        dp.CreateWidthsAttr(Vt.FloatArray([width]))
        dp.SetWidthsInterpolation(UsdGeom.Tokens.constant)
        if "color_on_depth" in images and len(cloud):
            rgb = images["color_on_depth"][vu[:, 0], vu[:, 1]].astype(np.float32) / 255.0
            pv = UsdGeom.PrimvarsAPI(dp).CreatePrimvar(
                "displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex
            )
            pv.Set(Vt.Vec3fArray.FromNumpy(rgb))
    stage.GetRootLayer().Save()
    return stage


def export_usd(
    root: str | Path, key: str, out: str | Path, *, stride: int = 2, object_mesh: str | None = None
) -> Path:
    """Export sample `key` of data set `root` to `out` (.usda)."""
    root, out = Path(root), Path(out)
    if out.suffix != ".usda":
        raise UsdExportError(f"{out}: the output must be a .usda file")
    if stride < 1:
        raise UsdExportError(f"stride must be >= 1, got {stride}")
    if not out.resolve().parent.is_dir():
        raise UsdExportError(f"{out}: its folder does not exist")
    raw = sh.find_sample(root, key)
    images, ann = codec.decode_sample(raw)
    mesh = find_object_mesh(root, ann.get("object_id"), object_mesh)
    tmp = out.with_name(f".{out.stem}.partial.usda")
    tmp.unlink(missing_ok=True)
    try:
        build_stage(tmp, images, ann, stride=stride, mesh_path=mesh)
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="synthhands export-usd", description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="data set folder")
    ap.add_argument("key", help="sample key, {scene}/{camera}/{frame:08d}")
    ap.add_argument("out", help="output .usda file")
    ap.add_argument("--stride", type=int, default=2, help="keep every n-th depth pixel per axis (default 2)")
    ap.add_argument("--object-mesh", help="mesh file of the sample's object (else DIR/objects/{object_id}.*)")
    args = ap.parse_args(argv)
    try:
        out = export_usd(args.dir, args.key, args.out, stride=args.stride, object_mesh=args.object_mesh)
    except (UsdExportError, sh.ShardError, codec.SampleError, KeyError) as err:
        print(f"synthhands export-usd: {err}", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
