"""Small shard data sets in the build's exact format, drawn without Blender: "stick-figure" hands.

For tests and quick CPU runs before (or besides) real builds. Each sample is a random left (or
right) hand pose from handmodel's forward kinematics, drawn as spheres swept along the bones and
over the palm (z-buffered, per-pixel sphere depth), in front of a textured background plane,
seen by the SR300 depth camera (colour registered to depth) and by the colour camera offset by the
published extrinsic. Samples, shards, sidecars and manifest are written by `generator.dataset`
(the build's own writer), so the sets pass `synthhands validate` and everything that reads them
reads real builds too. It is NOT a substitute for the Blender renders: no skin, no objects, no
sensor noise beyond sprinkled holes.

    python -m training.data.stick_shards OUT --samples 64 --shard-size 32 --seed 0
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

from generator.compositing.labels import joint_occlusion
from generator.dataset.annotation import VISIBLE, Annotation, toolkit_version
from generator.dataset.calibration import SR300_DEPTH, SR300_DEPTH_RANGE_M, Rig, project
from generator.dataset.codec import encode_raw_sample, encode_sample
from generator.dataset.layers import bone_part
from generator.dataset.shards import RAW_DIR, SHARDS_DIR, ShardWriter, write_manifest
from handmodel import DEFAULT_BONE_LENGTHS, PARENTS, ROOT, forward_kinematics, sample_in_limits

SKIN = np.array([[224, 172, 140], [198, 134, 99], [141, 85, 54], [92, 56, 36]], np.float64)


def _rotation(axis_angle: np.ndarray) -> np.ndarray:
    return cv2.Rodrigues(np.asarray(axis_angle, np.float64).reshape(3, 1))[0]


def sample_pose(rng: np.random.Generator, side: str = "left") -> tuple[np.ndarray, np.ndarray]:
    """A random egocentric pose: (theta (26,), joints (21, 3) m in the depth camera frame)."""
    # hand +y (fingers) up in the image, palm away from the camera: 180 deg about the optical axis,
    # then a random tilt so the fingers also point away and the hand turns a little
    base = np.diag([-1.0, -1.0, 1.0])
    tilt = _rotation([rng.uniform(-1.0, -0.3), rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.6)])
    R = tilt @ base
    angles = sample_in_limits(rng, 1, margin=0.1)[0] * rng.uniform(0.2, 0.9)
    theta = np.concatenate([np.zeros(3), cv2.Rodrigues(R)[0].ravel(), angles])
    j0 = forward_kinematics(theta, DEFAULT_BONE_LENGTHS, side=side)
    z = rng.uniform(0.3, 0.6)
    uv = np.array([rng.uniform(0.3, 0.7) * SR300_DEPTH.width, rng.uniform(0.35, 0.75) * SR300_DEPTH.height])
    target = np.array(
        [(uv[0] - SR300_DEPTH.cx) / SR300_DEPTH.fx * z, (uv[1] - SR300_DEPTH.cy) / SR300_DEPTH.fy * z, z]
    )
    theta[:3] = target - j0[ROOT]
    return theta, j0 + theta[:3]


def hand_spheres(joints: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spheres (centres (N, 3), radii (N,), part ids (N,)) along every bone and over the palm."""
    centres, radii, parts = [], [], []

    def segment(a, b, ra, rb, part):
        n = max(2, int(np.linalg.norm(b - a) / 0.003))
        t = np.linspace(0, 1, n)[:, None]
        centres.append(a + t * (b - a))
        radii.append(ra + t[:, 0] * (rb - ra))
        parts.append(np.full(n, part, np.uint8))

    for j in range(1, 21):
        p = PARENTS[j]
        k = (j - 1) % 4  # 0 = the finger's first bone
        segment(joints[p], joints[j], 0.011 - 0.0012 * k, 0.0095 - 0.0012 * k, bone_part(p, j))
    knuckles = [5, 9, 13, 17]
    for s in np.linspace(0, 3, 10):
        i = min(int(s), 2)
        q = joints[knuckles[i]] + (s - i) * (joints[knuckles[i + 1]] - joints[knuckles[i]])
        segment(joints[0], q, 0.013, 0.011, bone_part(0, knuckles[int(round(s))]))
    return np.concatenate(centres), np.concatenate(radii), np.concatenate(parts)


def render_spheres(centres: np.ndarray, radii: np.ndarray, parts: np.ndarray, intr):
    """Z-buffered spheres -> (depth (H, W) m, 0 where empty; shading (H, W) = normal . view;
    part ids (H, W) uint8 of the nearest sphere, 0 where empty)."""
    h, w = intr.height, intr.width
    depth = np.full((h, w), np.inf)
    shade = np.zeros((h, w))
    part = np.zeros((h, w), np.uint8)
    uv = project(centres, intr)
    for (u, v), c, r, k in zip(uv, centres, radii, parts):
        pr = intr.fx * r / c[2]
        x0, x1 = int(max(0, np.floor(u - pr))), int(min(w, np.ceil(u + pr) + 1))
        y0, y1 = int(max(0, np.floor(v - pr))), int(min(h, np.ceil(v + pr) + 1))
        if x0 >= x1 or y0 >= y1:
            continue
        xs, ys = np.meshgrid(np.arange(x0, x1), np.arange(y0, y1))
        d2 = (((xs - u) / intr.fx) ** 2 + ((ys - v) / intr.fy) ** 2) * c[2] ** 2
        inside = d2 < r * r
        dz = np.sqrt(np.maximum(r * r - d2, 0))
        z = c[2] - dz
        win_d, win_s, win_p = depth[y0:y1, x0:x1], shade[y0:y1, x0:x1], part[y0:y1, x0:x1]
        closer = inside & (z < win_d)
        win_d[closer] = z[closer]
        win_s[closer] = dz[closer] / r
        win_p[closer] = k
    depth[~np.isfinite(depth)] = 0.0
    return depth, shade, part


def _background(rng: np.random.Generator, h: int, w: int):
    z = rng.uniform(0.65, 1.4)
    gy = np.linspace(-1, 1, h)[:, None]
    depth = np.broadcast_to(z + rng.uniform(-0.15, 0.15) * gy, (h, w)).copy()
    base = rng.uniform(30, 220, 3)
    noise = cv2.resize(
        rng.uniform(-40, 40, (h // 16 + 1, w // 16 + 1, 3)), (w, h), interpolation=cv2.INTER_LINEAR
    )
    return depth, np.clip(base + noise, 0, 255)


def draw_view(joints: np.ndarray, intr, rng_bg: np.random.Generator, skin: np.ndarray):
    """-> (depth mm uint16, colour uint8 RGB, mask uint8) of one camera."""
    hd, shade, _ = render_spheres(*hand_spheres(joints), intr)
    bg_d, bg_c = _background(rng_bg, intr.height, intr.width)
    hand = (hd > 0) & (hd < bg_d)
    depth = np.where(hand, hd, bg_d)
    color = np.where(hand[..., None], skin * (0.35 + 0.65 * shade[..., None]), bg_c)
    mm = np.rint(depth * 1000.0)
    lo, hi = SR300_DEPTH_RANGE_M
    mm[(depth > hi) | (depth < lo)] = 0
    return mm.astype(np.uint16), color.astype(np.uint8), hand.astype(np.uint8)


def raw_layers(joints: np.ndarray, intr, skin: np.ndarray) -> dict[str, np.ndarray]:
    """The render layers (`generator.dataset.layers`) of the
    hand alone (no background: the compositor adds one): linear albedo x diffuse light."""
    hd, shade, part = render_spheres(*hand_spheres(joints), intr)
    hand = hd > 0
    h, w = hd.shape
    albedo = np.where(hand[..., None], (skin / 255.0) ** 2.2, 0.0).astype(np.float32)
    light = np.repeat((0.35 + 0.65 * shade)[..., None] * hand[..., None], 3, -1).astype(np.float32)
    zeros3 = np.zeros((h, w, 3), np.float32)
    normal = np.zeros((h, w, 3), np.float32)
    normal[..., 2] = -hand.astype(np.float32)  # facing the camera (camera looks along +z)
    return {
        "combined": albedo * light,
        "albedo": albedo,
        "diffuse_light": light,
        "glossy_color": zeros3,
        "glossy_light": zeros3,
        "emission": zeros3,
        "depth": hd.astype(np.float32),
        "normal": normal,
        "uv": np.zeros((h, w, 2), np.float32),
        "mask_hand": hand,
        "mask_forearm": np.zeros((h, w), bool),
        "mask_object": np.zeros((h, w), bool),
        "part": part,
        "alpha": hand.astype(np.float32),
    }


def make_sample(
    index: int, seed: int, width: int = 640, height: int = 480, side: str = "left", raw: bool = False
) -> dict:
    """One webdataset sample dict (key, color.png, color_on_depth.png, depth.png, mask.png, json);
    raw=True: the raw-layer sample instead (key, layers.npz, color_layers.npz, json)."""
    ss = np.random.SeedSequence([seed, index])
    rng = np.random.default_rng(ss)
    theta, joints = sample_pose(rng, side)
    rig = Rig.sr300(width, height)
    skin_id = int(rng.integers(len(SKIN)))
    skin = SKIN[skin_id] * rng.uniform(0.9, 1.1)
    bg_seed = int(rng.integers(2**31))
    depth, color_on_depth, mask = draw_view(joints, rig.depth, np.random.default_rng(bg_seed), skin)
    holes = rng.random(depth.shape) < 0.01
    depth[holes] = 0
    in_color = joints @ np.asarray(rig.R).T + np.asarray(rig.t)
    _, color, _ = draw_view(in_color, rig.color, np.random.default_rng(bg_seed), skin)
    uv = project(joints, rig.depth)
    hand_depth, _, part = render_spheres(*hand_spheres(joints), rig.depth)
    codes = joint_occlusion(joints, uv, part, (part > 0).astype(np.uint8), hand_depth, rig.depth)
    scene, frame = f"stick{index // 8:04d}", index % 8
    key = f"{scene}/cam0/{frame:08d}"
    ann = Annotation(
        key=key,
        joints_3d=joints,
        joints_2d=uv,
        visible=codes == VISIBLE,
        occlusion=codes,
        theta=theta,
        theta_world=theta,  # the world is the camera frame here
        bone_lengths=DEFAULT_BONE_LENGTHS,
        shape_scale=np.ones(3),
        side=side,
        sex=("female", "male")[index % 2],
        skin_id=f"stick/skin-{skin_id}",
        object_id=None,
        object_pose=None,
        camera="cam0",
        intrinsics=rig.depth,
        color_intrinsics=rig.color,
        color_from_depth=rig.color_from_depth,
        extrinsics=np.eye(4),
        seed=int(ss.generate_state(1)[0]),
        version=toolkit_version(),
        augmentation=None if raw else {"generator": "stick", "background_seed": bg_seed},
        scene=scene,
        frame=frame,
    )
    if raw:  # with the colour camera's render, as a build with `render.color_camera` keeps it
        color_layers = raw_layers(in_color, rig.color, skin)
        return encode_raw_sample(key, raw_layers(joints, rig.depth, skin), ann, color_layers)
    images = {"color": color, "color_on_depth": color_on_depth, "depth": depth, "mask": mask}
    return encode_sample(key, images, ann)


def write_stick_dataset(
    root: str | Path,
    samples: int = 32,
    shard_size: int = 16,
    seed: int = 0,
    width: int = 640,
    height: int = 480,
    side: str = "left",
    raw: bool = False,
) -> Path:
    """Write `samples` stick-hand samples as a shard data set at `root` (manifest.json + shards/,
    and raw/ with the same samples as render layers when `raw`)."""
    root = Path(root)
    for folder in (SHARDS_DIR, RAW_DIR) if raw else (SHARDS_DIR,):
        for s0 in range(0, samples, shard_size):
            with ShardWriter(root / folder, f"shard-{s0 // shard_size:06d}") as writer:
                for i in range(s0, min(samples, s0 + shard_size)):
                    writer.write(make_sample(i, seed, width, height, side, raw=folder == RAW_DIR))
    config = {
        "generator": "training.data.stick_shards",
        "samples": samples,
        "width": width,
        "height": height,
        "side": side,
    }
    write_manifest(root, config, seed, {"complete": True})
    return root


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m training.data.stick_shards", description=__doc__.split("\n")[0]
    )
    p.add_argument("out", help="output data set folder")
    p.add_argument("--samples", type=int, default=64)
    p.add_argument("--shard-size", type=int, default=32)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--side", choices=("left", "right"), default="left")
    p.add_argument("--raw", action="store_true", help="also write raw render-layer shards (raw/)")
    a = p.parse_args(argv)
    if a.samples < 1 or a.shard_size < 1 or a.width < 16 or a.height < 16:
        print("stick_shards: --samples, --shard-size must be >= 1 and the size >= 16 px", file=sys.stderr)
        return 2
    write_stick_dataset(a.out, a.samples, a.shard_size, a.seed, a.width, a.height, a.side, a.raw)
    print(f"wrote {a.samples} samples to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
