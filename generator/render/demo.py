"""The demo scene: a posed left hand gripping a textured can, seen by the five egocentric cameras.

`demo_spec` is what `synthhands render --demo`, the tests and the render benchmark build their
scenes from (assets from the store: built on first use, no download but the hand's npm package).
`write_contact_sheet` shows the layers of one rendered frame; `write_rig_diagram` the camera mounts.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from generator.dataset.calibration import SR300_DEPTH
from generator.scene import cameras as cams
from generator.scene.spec import (
    CameraSpec,
    HandSpec,
    LightingSpec,
    LightSpec,
    ObjectSpec,
    RenderSpec,
    SceneSpec,
)

GRIP_ANGLES_DEG = (
    # thumb cmc flex, abd, mcp, ip; then per finger mcp flex, abd, pip, dip (handmodel.ANGLE_NAMES)
    (20, 35, 20, 25),
    (55, 0, 65, 35),
    (60, 0, 65, 35),
    (62, 0, 62, 35),
    (65, 0, 58, 35),
)
"""A power grip around a can about 6 cm across, as joint angles (deg)."""


def grip_theta(frames: int, side: str = "left", wrist=(-0.12, 0.36, -0.22), seed: int = 0) -> np.ndarray:
    """(frames, 26) poses: a gripping hand in front of the chest that drifts and turns slowly."""
    from handmodel import rotation_log

    rng = np.random.default_rng(seed)
    mirror = -1.0 if side == "left" else 1.0
    fingers = np.array([0.35 * mirror, 0.9, 0.25])  # hand y (towards the fingers) in the world
    palm = np.array([-mirror, 0.3, -0.6])  # palm normal: towards the midline and down
    y = fingers / np.linalg.norm(fingers)
    z = palm - (palm @ y) * y
    z /= np.linalg.norm(z)
    R = np.stack([np.cross(y, z), y, z], axis=1)
    angles = np.deg2rad(np.array(GRIP_ANGLES_DEG, float).reshape(20))
    out = np.zeros((frames, 26))
    for t in range(frames):
        a = 0.15 * np.sin(0.4 * t)
        turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        out[t, :3] = np.asarray(wrist, float) * np.array(
            [1 if side == "left" else -1, 1, 1]
        ) + 0.01 * np.array([np.sin(0.3 * t), np.cos(0.5 * t) - 1, 0.5 * np.sin(0.7 * t)])
        out[t, 3:6] = rotation_log(turn @ R)
        out[t, 6:] = angles + rng.normal(0, np.deg2rad(2.0), 20)
    return out


def checker_texture(path: Path, size: int = 256, squares: int = 8, seed: int = 0) -> Path:
    """A coloured checker PNG (sRGB), so albedo and UV layers are easy to check by eye and by test."""
    from PIL import Image

    rng = np.random.default_rng(seed)
    colours = rng.integers(40, 230, size=(squares, squares, 3), dtype=np.uint8)
    idx = np.arange(size) * squares // size
    img = colours[idx[:, None], idx[None, :]]
    tmp = path.with_name(f".{path.name}.tmp")
    Image.fromarray(img).save(tmp, format="PNG")
    os.replace(tmp, path)
    return path


def demo_object(folder: Path, family: str = "can", seed: int = 0) -> tuple[Path, Path]:
    """An object mesh (OBJ with UVs) and its texture (PNG) from `generator.assets.objects`."""
    from generator.assets.objects import make_object, write_obj

    folder.mkdir(parents=True, exist_ok=True)
    mesh_path = folder / f"{family}.obj"
    write_obj(make_object(family, None, seed), mesh_path)
    return mesh_path, checker_texture(folder / f"{family}_albedo.png", seed=seed)


def _asset(asset_id: str) -> str:
    """Path of an asset of the store, built on first use (a fresh machine's cache is empty)."""
    from generator.assets import AssetStore

    store = AssetStore()
    store.ensure([asset_id])
    return str(store.path(asset_id))


def hand_glb(side: str) -> str:
    return _asset(f"hand/webxr-generic-{side}")


def skin_texture(skin_id: str) -> str:
    """Path of a skin albedo texture."""
    return _asset(skin_id)


def hdri(name: str = "studio") -> str:
    return _asset(f"hdri/{name}")


def demo_spec(
    out: str | Path,
    *,
    frames: int = 2,
    resolution=(320, 240),
    preset: str = "draft",
    side: str = "left",
    with_object: bool = True,
    camera_names=cams.CAMERA_NAMES,
    seed: int = 0,
    hdri_name: str = "studio",
    skin_id: str = "skin/male-2",
    **render,
) -> SceneSpec:
    """A posed hand gripping a can, seen from the five egocentric cameras (assets from the store)."""
    import handmodel as hm

    out = Path(out)
    theta = grip_theta(frames, side, seed=seed)
    joints = hm.forward_kinematics(theta, side=side)
    rig = cams.sample_rig(np.random.default_rng(seed), frames, side, hand_points=joints[:, hm.ROOT])
    width, height = resolution
    K = SR300_DEPTH.scaled(width, height).params
    obj = None
    if with_object:
        mesh_path, tex_path = demo_object(out / "assets", family="can", seed=seed)
        # the can lies across the palm: its axis (z) along the hand's x, 3.5 cm out of the palm
        pose = np.eye(4)
        pose[:3, :3] = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)
        pose[:3, 3] = (0.0 if side == "left" else 0.0, 0.075, 0.035)
        obj = ObjectSpec(
            mesh_path=str(mesh_path),
            texture_path=str(tex_path),
            asset_id="object/can",
            poses=[pose.tolist()] * frames,
            attached_to_hand=True,
        )
    return SceneSpec(
        name="demo",
        seed=seed,
        output=str(out / "render"),
        hand=HandSpec(
            mesh_path=hand_glb(side),
            theta=theta.tolist(),
            side=side,
            asset_id=f"hand/webxr-generic-{side}",
            skin_id=skin_id or "plain",
            skin_texture=skin_texture(skin_id) if skin_id else "",
        ),
        object=obj,
        cameras=[CameraSpec(name=n, intrinsics=list(K), extrinsics=rig[n].tolist()) for n in camera_names],
        lighting=LightingSpec(
            hdri_path=hdri(hdri_name) if hdri_name else "",
            hdri_id=f"hdri/{hdri_name}" if hdri_name else "",
            strength=1.0,
            lights=[LightSpec(type="AREA", position=[0.3, 0.6, 0.6], power=6.0, size=0.3)],
        ),
        render=RenderSpec(resolution=[width, height], preset=preset, **render),
    )


SHEET_COLUMNS = ("combined", "albedo", "diffuse_light", "glossy_light", "depth", "normal", "uv", "masks")


def write_contact_sheet(
    spec: SceneSpec, path: Path, frame_index: int = 0, cameras=None, crop: bool = True, tile_height: int = 120
) -> Path:
    """Contact sheet of one frame: a row per camera, a column per layer (PNG).

    crop: cut every row to the hand and object (plus a margin) and scale it to `tile_height`.
    """
    from PIL import Image

    from generator.render.exr import contact_sheet, preview_tiles, read_layers

    frame = spec.frame_numbers()[frame_index]
    names = cameras or [c.name for c in spec.cameras]
    rows = []
    for n in names:
        layers = read_layers(Path(spec.output) / n / f"{frame:06d}.exr")
        tiles = preview_tiles(layers)
        if crop:
            ys, xs = np.nonzero(layers["mask_hand"] | layers["mask_object"])
            if len(ys):
                m = 8
                y0, y1 = max(ys.min() - m, 0), min(ys.max() + m + 1, layers["alpha"].shape[0])
                x0, x1 = max(xs.min() - m, 0), min(xs.max() + m + 1, layers["alpha"].shape[1])
                side = max(y1 - y0, x1 - x0)  # square crops: rows line up
                cy, cx = (y0 + y1) // 2, (x0 + x1) // 2
                H, W = layers["alpha"].shape
                y0, x0 = (
                    int(np.clip(cy - side // 2, 0, max(H - side, 0))),
                    int(np.clip(cx - side // 2, 0, max(W - side, 0))),
                )
                box = (x0, y0, min(x0 + side, W), min(y0 + side, H))
                tiles = {
                    k: np.asarray(
                        Image.fromarray(v).crop(box).resize((tile_height, tile_height), Image.NEAREST)
                    )
                    for k, v in tiles.items()
                }
        rows.append(tiles)
    sheet = contact_sheet(rows, list(SHEET_COLUMNS))
    tmp = path.with_name(f".{path.name}.tmp")
    Image.fromarray(sheet).save(tmp, format="PNG")
    os.replace(tmp, path)
    return path


def write_rig_diagram(path: Path, side: str = "left", seed: int = 0, size: int = 360) -> Path:
    """Top and side views of the five camera mounts on the body, their view rays and the hand."""
    from PIL import Image, ImageDraw

    import handmodel as hm

    theta = grip_theta(1, side, seed=seed)
    joints = hm.forward_kinematics(theta, side=side)[0]
    rig = cams.sample_rig(np.random.default_rng(seed), 1, side, hand_points=joints[None, hm.ROOT])
    img = Image.new("RGB", (2 * size, size + 24), (255, 255, 255))
    d = ImageDraw.Draw(img)
    colours = [(200, 30, 30), (230, 130, 0), (30, 140, 30), (30, 90, 220), (140, 40, 180)]
    views = [("top view (x right, y forward)", 0, 1, -1.0), ("side view (y forward, z up)", 1, 2, -1.0)]
    for v, (title, a, b, _) in enumerate(views):
        ox = v * size

        def to_px(p, a=a, b=b, ox=ox, v=v):
            # a metre spans 0.9 * size pixels; the body sits left/bottom of the hand
            return (
                ox + size * 0.5 + p[a] * size * 0.9 - (0 if v == 0 else size * 0.3),
                size * 0.6 - p[b] * size * 0.9,
            )

        d.text((ox + 6, size + 6), title, fill=(0, 0, 0))
        for s in (-1, 1):  # shoulders and head outline
            d.ellipse(
                [*(np.array(to_px([0.18 * s, 0, 0])) - 5), *(np.array(to_px([0.18 * s, 0, 0])) + 5)],
                outline=(90, 90, 90),
            )
        hc = np.array(to_px([0, 0.0, 0.24]))
        d.ellipse([*(hc - 0.09 * size * 0.9), *(hc + 0.09 * size * 0.9)], outline=(90, 90, 90))
        for k in range(1, 21):  # the hand's bones
            d.line([to_px(joints[hm.PARENTS[k]]), to_px(joints[k])], fill=(200, 120, 90), width=2)
        for (name, E), col in zip(rig.items(), colours):
            R, t = E[0, :3, :3], E[0, :3, 3]
            centre = -R.T @ t
            ray = centre + R[2] * 0.25
            d.line([to_px(centre), to_px(ray)], fill=col, width=2)
            c = np.array(to_px(centre))
            d.ellipse([*(c - 4), *(c + 4)], fill=col)
            if v == 0:
                d.text((ox + 8, 8 + 14 * list(rig).index(name)), name, fill=col)
    tmp = path.with_name(f".{path.name}.tmp")
    img.save(tmp, format="PNG")
    os.replace(tmp, path)
    return path
