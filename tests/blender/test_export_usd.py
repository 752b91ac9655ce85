"""`synthhands export-usd` on a real tiny build: the stage read back with `pxr` as usdview would.

One scene with an object, 3 frames, all five cameras, 64x48. The skeleton is checked through
UsdSkel itself (joint order, joint world transforms, skinned points), the cameras by projecting
the joints through USD's own frusta, the import by Blender's USD importer.
"""

import json
import shutil
import subprocess
import sys
from collections import Counter

import cv2
import numpy as np
import pytest

import handmodel
from generator.dataset import shards
from generator.dataset.layers import MASK_BACKGROUND
from generator.pipeline import export_usd as usd
from generator.scene.cameras import CAMERA_NAMES
from tests.blender.test_build import build, write_config

FRAMES = 3
KEY = "s000000-a0/head_centre/00000001"


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("usd")
    groups = [{"sex": "female", "with_object": True, "scenes": 1}]
    config = write_config(
        root / "usd.yaml", groups=groups, frames_per_scene=FRAMES, cameras=list(CAMERA_NAMES),
        composites_per_render=1, raw_layers=False,
    )  # fmt: skip
    build(config, root / "data")
    return root / "data"


@pytest.fixture(scope="module")
def exported(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("usd_out") / "scene.usda"
    assert usd.main([str(data), KEY, str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def stage(exported):
    from pxr import Usd

    return Usd.Stage.Open(str(exported))


@pytest.fixture(scope="module")
def anns(data):
    return {key: ann for key, _, ann in shards.iter_samples(data)}


@pytest.fixture(scope="module")
def skel_query(stage):
    from pxr import Usd, UsdSkel

    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetPrimAtPath("/World/Hand")), Usd.PrimDefaultPredicate)
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath("/World/Hand/Skeleton"))
    return cache, cache.GetSkelQuery(skel)


def world_joints(query, frame: int) -> np.ndarray:
    """(21, 3) joint positions at time code `frame`, from UsdSkel's world transforms."""
    from pxr import Usd, UsdGeom

    xf = query.ComputeJointWorldTransforms(UsdGeom.XformCache(Usd.TimeCode(frame)))
    return np.array([list(m.ExtractTranslation()) for m in xf])[:21]


def to_world(ann) -> np.ndarray:
    M = np.linalg.inv(np.asarray(ann["extrinsics"]))
    return np.asarray(ann["joints_3d"]) @ M[:3, :3].T + M[:3, 3]


def test_stage_holds_the_scene_in_metres_z_up_over_the_sequence(stage, exported):
    from pxr import UsdGeom

    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, FRAMES - 1.0)
    assert stage.GetTimeCodesPerSecond() == 30.0 / 3  # frame_step 3 of a 30 Hz motion
    types = Counter(p.GetTypeName() for p in stage.Traverse())
    assert types["SkelRoot"] == types["Skeleton"] == types["SkelAnimation"] == 1
    assert types["Mesh"] == 3  # hand, forearm, object
    assert types["Camera"] == 5 + 1  # the five cameras and the reference of the sample's own
    assert types["Points"] == 2 and types["BasisCurves"] == 1  # joints, depth; bones
    assert types["Material"] == 3
    cams = stage.GetPrimAtPath("/World/Cameras").GetChildren()
    assert sorted(c.GetName() for c in cams) == sorted(CAMERA_NAMES)
    mesh = stage.GetPrimAtPath("/World/Object")
    assert len(UsdGeom.Xformable(mesh).GetOrderedXformOps()[0].GetAttr().GetTimeSamples()) == FRAMES
    forearm = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Forearm"))
    assert len(forearm.GetPointsAttr().GetTimeSamples()) == FRAMES
    assert "the motion's elbow" in forearm.GetPrim().GetDocumentation()  # re-sampled, as rendered
    from pxr import UsdValidation

    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    assert not errors, [e.GetMessage() for e in errors]  # USD's own schema checks


def test_skeleton_joint_order_is_the_toolkits(stage, skel_query):
    from pxr import UsdSkel

    _, query = skel_query
    joints = list(UsdSkel.Skeleton(stage.GetPrimAtPath("/World/Hand/Skeleton")).GetJointsAttr().Get())
    assert [j.split("/")[-1] for j in joints[:21]] == list(handmodel.JOINT_NAMES)
    assert [j.split("/")[-1] for j in joints[21:25]] == list(usd.PALM_JOINTS)
    assert [j.split("/")[-1] for j in joints[25:]] == [f"{n}_skin" for n in handmodel.JOINT_NAMES]
    parents = list(query.GetTopology().GetParentIndices())
    assert parents[:21] == list(handmodel.PARENTS) and parents[21:25] == [0] * 4
    assert parents[25:] == list(range(21))  # a skin joint hangs off its joint
    anim = UsdSkel.Animation(stage.GetPrimAtPath("/World/Hand/Animation"))
    assert list(anim.GetJointsAttr().Get()) == joints
    assert len(anim.GetRotationsAttr().GetTimeSamples()) == FRAMES


@pytest.mark.parametrize("frame", range(FRAMES))
def test_skeleton_joints_are_the_annotated_joints(skel_query, anns, frame):
    _, query = skel_query
    expected = to_world(anns[f"s000000-a0/chest/{frame:08d}"])
    np.testing.assert_allclose(world_joints(query, frame), expected, atol=1e-4)  # 0.1 mm


def test_skinned_mesh_is_blenders_hand_and_faces_outwards(stage, skel_query, data):
    """UsdSkel's skinning of the bound mesh gives the vertices Blender deforms for the render."""
    from pxr import Usd, UsdGeom

    cache, query = skel_query
    seq = usd.load_sequence(data, KEY)
    thetas = np.stack([seq.frame_ann(f)["theta_world"] for f in seq.frames])
    blender = usd.hand_skin(seq, usd.hand_glb("left"), thetas)["deformed"]
    prim = stage.GetPrimAtPath("/World/Hand/Mesh")
    skinning = cache.GetSkinningQuery(prim)
    mesh = UsdGeom.Mesh(prim)
    counts = np.array(mesh.GetFaceVertexCountsAttr().Get())
    assert set(counts) == {3}
    tris = np.array(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
    for t, frame in enumerate(seq.frames):
        time = Usd.TimeCode(frame)
        points = mesh.GetPointsAttr().Get(time)
        assert skinning.ComputeSkinnedPoints(query.ComputeSkinningTransforms(time), points, time)
        P = np.array(points)
        np.testing.assert_allclose(P, blender[t], atol=1e-4)
        # outward-facing triangles (counter-clockwise, USD's default orientation) enclose a
        # positive volume; an inside-out mesh gives a negative one
        a, b, c = (P[tris[:, k]] - P.mean(0) for k in range(3))
        assert np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6 > 5e-5  # m^3; a hand is ~3e-4


@pytest.mark.parametrize("camera", CAMERA_NAMES)
def test_every_camera_projects_the_joints_onto_its_joints_2d(stage, skel_query, anns, camera):
    from pxr import Gf, Usd, UsdGeom

    _, query = skel_query
    usd_cam = UsdGeom.Camera(stage.GetPrimAtPath(f"/World/Cameras/{camera}"))
    for frame in range(FRAMES):
        ann = anns[f"s000000-a0/{camera}/{frame:08d}"]
        w, h = ann["intrinsics"]["width"], ann["intrinsics"]["height"]
        frustum = usd_cam.GetCamera(Usd.TimeCode(frame)).frustum
        view, proj = frustum.ComputeViewMatrix(), frustum.ComputeProjectionMatrix()
        uv = []
        for p in world_joints(query, frame):
            q = proj.Transform(view.Transform(Gf.Vec3d(*map(float, p))))
            uv.append(((q[0] + 1) / 2 * w - 0.5, (1 - q[1]) / 2 * h - 0.5))
        np.testing.assert_allclose(uv, ann["joints_2d"], atol=0.01)
    # physical lens: focal length and aperture in tenths of a scene unit (mm / 100 on a metre stage)
    assert usd_cam.GetHorizontalApertureAttr().Get() == pytest.approx(0.20955)
    assert usd_cam.GetFocalLengthAttr().Get() == pytest.approx(
        ann["intrinsics"]["fx"] * 0.20955 / w, rel=1e-6
    )


def test_object_has_its_pose_and_texture(stage, anns, exported):
    from pxr import Usd, UsdGeom, UsdShade

    prim = stage.GetPrimAtPath("/World/Object")
    for frame in range(FRAMES):
        ann = anns[f"s000000-a0/head_side/{frame:08d}"]
        expected = np.linalg.inv(np.asarray(ann["extrinsics"])) @ np.asarray(ann["object_pose"])
        got = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode(frame))).T
        np.testing.assert_allclose(got, expected, atol=1e-5)
    material, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
    tex = UsdShade.Shader(stage.GetPrimAtPath(f"{material.GetPath()}/texture"))
    assert tex.GetIdAttr().Get() == "UsdUVTexture"
    path = exported.parent / tex.GetInput("file").Get().path
    assert path.is_file() and cv2.imread(str(path)) is not None
    assert anns[KEY]["augmentation"]["object_texture"]["id"].replace("/", "_") in path.name


def test_blender_imports_the_stage_where_the_sample_shows_the_scene(exported, data, tmp_path):
    """Blender's USD importer (bpy.ops.wm.usd_import), rendered from the imported depth camera:
    hand, forearm and object cover the sample's mask (4x supersampled, then per pixel)."""
    png = tmp_path / "scene.png"
    cmd = [sys.executable, "-m", "blender_scenes.usd_render", str(exported), str(png), "--frame", "1",
           "--width", "256", "--height", "192", "--hide", "DepthPoints,Joints,Bones"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["objects"]["ARMATURE"] == 1 and report["objects"]["MESH"] == 3
    assert report["objects"]["CAMERA"] == 6
    img = cv2.imread(str(png)).astype(int)
    drawn = (np.abs(img - img[0, 0]).sum(-1) > 30).astype(np.float32)  # the world is one flat colour
    mask = cv2.imdecode(np.frombuffer(shards.find_sample(data, KEY)["mask.png"], np.uint8), -1)
    drawn = cv2.resize(drawn, mask.shape[::-1], interpolation=cv2.INTER_AREA) > 0.5
    scene = mask != MASK_BACKGROUND
    iou = (drawn & scene).sum() / (drawn | scene).sum()
    assert iou > 0.8, iou


def test_bad_input_is_named(data, tmp_path, capsys):
    out = tmp_path / "x" / "scene.usda"
    out.parent.mkdir()
    assert usd.main([str(data), "s000000-a0/head_centre/00000099", str(out)]) == 1
    assert "no sample with key" in capsys.readouterr().err
    broken = tmp_path / "broken"
    shutil.copytree(data, broken, ignore=shutil.ignore_patterns("work", "logs"))
    tar = next((broken / "shards").glob("*.tar"))
    tar.write_bytes(tar.read_bytes()[: tar.stat().st_size // 2])
    assert usd.main([str(broken), KEY, str(out)]) == 1
    assert str(tar) in capsys.readouterr().err
    assert not list(out.parent.iterdir())  # nothing half written
    proc = subprocess.run(
        [sys.executable, "-m", "synthhands", "export-usd", str(broken), KEY, str(out)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 1 and str(tar) in proc.stderr
