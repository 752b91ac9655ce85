"""The render job's cameras agree with `project()` to a tenth of a pixel: a small sphere at a known
3D point, rendered by the real job through the depth camera and the SR300 colour camera, has its
image centroid (coverage-weighted, from the alpha layer) at the projection of its centre.

The silhouette of a sphere off the optical axis is an ellipse whose centre lies slightly outward
of the projected centre (by 0.1 px for the off-axis sphere at 640x480): the expected centroid is
that ellipse's centre, computed exactly (`silhouette_centre`). The pixel filter is symmetric, so it
does not move the centroid.
"""

from pathlib import Path

import numpy as np
import pytest

from generator.dataset.calibration import SR300_DEPTH, Intrinsics, Rig, project
from generator.render.demo import hand_glb
from generator.render.exr import read_layers
from generator.render.launcher import run_render_job
from generator.scene import cameras as cams
from generator.scene.spec import (
    CameraSpec,
    HandSpec,
    LightingSpec,
    ObjectSpec,
    RenderSpec,
    SceneSpec,
    save_spec,
)
from handmodel import rest_pose_theta

RADIUS = 0.015
POINTS = [(0.0, 0.0, 0.5), (0.05, -0.03, 0.45)]
"""Sphere centres in the depth camera frame (m): on the optical axis, and off it."""


def write_sphere_obj(path: Path, radius: float, n_u: int = 96, n_v: int = 48) -> Path:
    """A UV sphere about the origin (OBJ with texture coordinates)."""
    lines, uvs, faces = [], [], []
    for j in range(n_v + 1):
        th = np.pi * j / n_v
        for i in range(n_u + 1):
            ph = 2 * np.pi * i / n_u
            lines.append(f"v {radius * np.sin(th) * np.cos(ph):.7f} {radius * np.sin(th) * np.sin(ph):.7f} "
                         f"{radius * np.cos(th):.7f}")  # fmt: skip
            uvs.append(f"vt {i / n_u:.6f} {1 - j / n_v:.6f}")
    for j in range(n_v):
        for i in range(n_u):
            a, b = j * (n_u + 1) + i + 1, (j + 1) * (n_u + 1) + i + 1
            faces.append(f"f {a}/{a} {b}/{b} {b + 1}/{b + 1} {a + 1}/{a + 1}")
    path.write_text("\n".join(lines + uvs + faces) + "\n")
    return path


def silhouette_centre(point: np.ndarray, radius: float, intr: Intrinsics) -> np.ndarray:
    """Pixel of the centre of a sphere's image (an ellipse): along the direction of its offset from
    the axis, midway between the images of the two rims, tan(theta - alpha) and tan(theta + alpha)."""
    off = np.hypot(point[0], point[1])
    theta = np.arctan2(off, point[2])
    alpha = np.arcsin(radius / np.linalg.norm(point))
    r = (np.tan(theta + alpha) + np.tan(theta - alpha)) / 2
    n = point[:2] / off if off > 0 else np.zeros(2)
    return np.array([intr.fx * r * n[0] + intr.cx, intr.fy * r * n[1] + intr.cy])


def centroid(weight: np.ndarray) -> np.ndarray:
    vv, uu = np.mgrid[: weight.shape[0], : weight.shape[1]]
    return np.array([(uu * weight).sum(), (vv * weight).sum()]) / weight.sum()


@pytest.fixture(scope="module", params=[(320, 240), (640, 480)], ids=["320x240", "640x480"])
def rendered(request, tmp_path_factory):
    width, height = request.param
    tmp = tmp_path_factory.mktemp(f"subpixel{width}")
    mesh = write_sphere_obj(tmp / "sphere.obj", RADIUS)
    E = cams.look_at([0.0, 0.0, 0.0], [0.0, 1.0, 0.0])  # the depth camera at the origin, looking along +y
    world_from_cam = np.linalg.inv(E)
    poses = []
    for p in POINTS:
        pose = np.eye(4)
        pose[:3, 3] = world_from_cam[:3, :3] @ p + world_from_cam[:3, 3]
        poses.append(pose.tolist())
    theta = rest_pose_theta((0.0, -0.6, 0.0))  # the hand behind the camera: out of view
    spec = SceneSpec(
        hand=HandSpec(mesh_path=hand_glb("left"), theta=[theta.tolist()] * len(POINTS), forearm=False),
        object=ObjectSpec(mesh_path=str(mesh), poses=poses, color=[0.7, 0.7, 0.7]),
        cameras=[
            CameraSpec("cam", list(SR300_DEPTH.scaled(width, height).params), [E.tolist()] * len(POINTS))
        ],
        lighting=LightingSpec(strength=1.0),
        render=RenderSpec(
            resolution=[width, height], samples=64, denoise=False, color_camera=True, raw_preview=False
        ),
        output=str(tmp / "out"),
    )
    run_render_job(save_spec(spec, tmp / "spec.json"), env={"OMP_NUM_THREADS": "1"}, timeout=600)
    return spec, width, height


@pytest.mark.parametrize("which", ["depth", "color"])
def test_sphere_centroid_is_the_projection_of_its_centre(rendered, which):
    spec, width, height = rendered
    rig = Rig.sr300(width, height, depth=Intrinsics(*spec.cameras[0].intrinsics, width, height))
    for t, p in enumerate(POINTS):
        suffix = "" if which == "depth" else "_color"
        layers = read_layers(Path(spec.output) / "cam" / f"{t:06d}{suffix}.exr")
        point = np.asarray(p)
        if which == "color":
            point = rig.color_from_depth[:3, :3] @ point + rig.color_from_depth[:3, 3]
        intr = rig.depth if which == "depth" else rig.color
        expected = silhouette_centre(point, RADIUS, intr)
        assert np.linalg.norm(expected - project(point, intr)) < 0.15  # the perspective shift
        got = centroid(layers["alpha"].astype(np.float64))
        assert layers["mask_object"].sum() > 20
        err = np.linalg.norm(got - expected)
        print(f"{which} {width}x{height} point {t}: centroid {got} vs projection {expected}: {err:.3f} px")
        assert err < 0.1, (which, t, got, expected)
