"""The RGB-D background bank: procedural cluttered scenes rendered by Blender, and user captures.

A background is a folder with `color.png` (640x480 RGB uint8), `depth.png` (640x480 uint16 mm,
0 = invalid) and `intrinsics.json` (the SR300 depth camera). The colour is rendered from the depth
camera's viewpoint, so colour and depth are registered pixel for pixel (the compositor applies the
sensor's own colour/depth misregistration later). User captures made at other intrinsics are
re-imaged into the same SR300 depth camera when they are built (`reproject_rgbd`).

Scene layouts are pure data made here (seeded, in the world/body frame: Z up, +Y forward, origin
between the shoulders) and rendered by `blender_scenes/backgrounds.py` in a subprocess; the EXR it
writes is converted here (linear -> sRGB 8 bit, metres -> millimetres, no hit -> 0).

Renders are not guaranteed byte-identical across machines (Cycles and OpenImageDenoise threads), so
background entries are `pin: build`: the hash is recorded in the cache when built and `verify`
checks against that record. The layout of every scene is deterministic (`layout_sha256`).
"""

from __future__ import annotations

import colorsys
import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from generator.assets.fetch import AssetError
from generator.assets.images import write_png
from generator.dataset.calibration import NATIVE_HEIGHT, NATIVE_WIDTH, SR300_DEPTH, Intrinsics
from generator.dataset.colorspace import decode_srgb, encode_srgb8
from generator.render.launcher import BlenderJobError, run_blender_job
from generator.scene.cameras import look_at

WIDTH, HEIGHT = NATIVE_WIDTH, NATIVE_HEIGHT
HDRI_IDS = ("city", "courtyard", "forest", "interior", "night", "studio", "sunrise", "sunset")
MAX_MM = 65535


# ---- layouts -----------------------------------------------------------------------------------


def _colour(rng, sat=(0.1, 0.7), val=(0.2, 0.9), hue=None):
    h = rng.uniform() if hue is None else hue
    rgb = colorsys.hsv_to_rgb(h % 1.0, rng.uniform(*sat), rng.uniform(*val))
    return [round(float(x), 5) for x in decode_srgb(rgb)]


def _mat(rng, **kw):
    m = {"color": _colour(rng, **kw), "roughness": round(float(rng.uniform(0.3, 0.9)), 4)}
    if rng.uniform() < 0.5:
        m["noise_scale"] = round(float(rng.uniform(2.0, 30.0)), 3)
        m["noise_mix"] = round(float(rng.uniform(0.1, 0.5)), 3)
    return m


def _box(size, loc, mat, rot=(0.0, 0.0, 0.0), shape="box"):
    r = lambda v: [round(float(x), 5) for x in v]  # noqa: E731
    return {"shape": shape, "size": r(size), "location": r(loc), "rotation": r(rot), "material": mat}


def _room(rng, floor_z, extent, prims, *, walls=("back", "left", "right"), far=None):
    """Floor and walls around the workspace (no ceiling: the HDRI lights the room from above)."""
    x0, x1, y1 = extent
    far = far if far is not None else y1
    floor_m = _mat(rng, sat=(0.05, 0.5), val=(0.15, 0.7))
    floor_m["noise_scale"], floor_m["noise_mix"] = round(float(rng.uniform(3, 12)), 3), 0.35
    prims.append(_box([x1 - x0 + 2, far + 3, 0.02], [(x0 + x1) / 2, far / 2, floor_z - 0.01], floor_m))
    wall_m = _mat(rng, sat=(0.0, 0.25), val=(0.55, 0.95))
    h = 3.0
    if "back" in walls:
        prims.append(_box([x1 - x0 + 2, 0.05, h], [(x0 + x1) / 2, far, floor_z + h / 2], wall_m))
    if "left" in walls:
        prims.append(_box([0.05, far + 3, h], [x0, far / 2, floor_z + h / 2], wall_m))
    if "right" in walls:
        prims.append(_box([0.05, far + 3, h], [x1, far / 2, floor_z + h / 2], wall_m))


def _clutter(rng, n, area, top_z, prims, max_h=0.3):
    """n small objects standing on the plane z = top_z inside area (x0, x1, y0, y1)."""
    x0, x1, y0, y1 = area
    for _ in range(n):
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        kind = rng.choice(["book", "box", "cylinder", "sphere", "cylinder", "box"])
        mat = _mat(rng, sat=(0.2, 0.9), val=(0.2, 0.95))
        yaw = rng.uniform(-np.pi, np.pi)
        if kind == "book":
            s = [rng.uniform(0.14, 0.3), rng.uniform(0.1, 0.22), rng.uniform(0.01, 0.05)]
            for k in range(int(rng.integers(1, 4))):
                prims.append(
                    _box(s, [x, y, top_z + s[2] * (k + 0.5)], _mat(rng, sat=(0.3, 0.9)), (0, 0, yaw))
                )
        elif kind == "box":
            s = [rng.uniform(0.04, 0.25), rng.uniform(0.04, 0.2), rng.uniform(0.03, max_h)]
            prims.append(_box(s, [x, y, top_z + s[2] / 2], mat, (0, 0, yaw)))
        elif kind == "cylinder":
            d, h = rng.uniform(0.04, 0.12), rng.uniform(0.05, max_h)
            prims.append(_box([d, d, h], [x, y, top_z + h / 2], mat, shape="cylinder"))
        else:
            d = rng.uniform(0.04, 0.12)
            prims.append(_box([d, d, d], [x, y, top_z + d / 2], mat, shape="sphere"))


def _table(rng, top_z, x0, x1, y0, y1, prims, thick=0.03, legs=True):
    floor_z = top_z - 0.74
    mat = _mat(rng, sat=(0.05, 0.5), val=(0.2, 0.85))
    prims.append(_box([x1 - x0, y1 - y0, thick], [(x0 + x1) / 2, (y0 + y1) / 2, top_z - thick / 2], mat))
    if legs:
        for lx in (x0 + 0.04, x1 - 0.04):
            for ly in (y0 + 0.04, y1 - 0.04):
                prims.append(_box([0.04, 0.04, top_z - floor_z], [lx, ly, (top_z + floor_z) / 2], mat))


def _desk(rng, prims):
    top = -rng.uniform(0.3, 0.42)  # sitting: desk top about 0.35 m below the shoulders
    y0, depth = rng.uniform(0.12, 0.3), rng.uniform(0.6, 0.85)
    x0, x1 = -rng.uniform(0.5, 1.0), rng.uniform(0.5, 1.0)
    _table(rng, top, x0, x1, y0, y0 + depth, prims)
    _room(
        rng,
        top - 0.74,
        (x0 - rng.uniform(0.2, 1.5), x1 + rng.uniform(0.2, 1.5), y0 + depth + rng.uniform(0.05, 0.8)),
        prims,
    )
    _clutter(rng, int(rng.integers(5, 14)), (x0 + 0.1, x1 - 0.1, y0 + 0.1, y0 + depth - 0.1), top, prims)
    return {"pitch": (35, 65), "eye_z": (0.12, 0.22)}


def _kitchen(rng, prims):
    top = -rng.uniform(0.5, 0.62)  # standing at a 0.9 m counter
    y0, depth = rng.uniform(0.15, 0.3), 0.62
    x0, x1 = -rng.uniform(0.8, 1.6), rng.uniform(0.8, 1.6)
    floor = top - 0.9
    mat = _mat(rng, sat=(0.0, 0.4), val=(0.3, 0.95))
    prims.append(_box([x1 - x0, depth, 0.04], [(x0 + x1) / 2, y0 + depth / 2, top - 0.02], mat))
    prims.append(
        _box([x1 - x0, depth - 0.05, 0.86], [(x0 + x1) / 2, y0 + depth / 2 + 0.025, floor + 0.43], _mat(rng))
    )
    back = y0 + depth
    _room(rng, floor, (x0 - 0.3, x1 + 0.3, back + 0.02), prims)
    cab = _mat(rng, sat=(0.0, 0.5), val=(0.3, 0.95))
    for cx in np.arange(x0, x1, 0.6):  # upper cabinets
        prims.append(_box([0.58, 0.35, 0.7], [cx + 0.3, back - 0.17, top + 0.55 + 0.35], cab))
    for _ in range(int(rng.integers(1, 3))):  # cutting boards, trays
        w = rng.uniform(0.2, 0.4)
        prims.append(
            _box(
                [w, w * 0.7, 0.02],
                [rng.uniform(x0 + 0.2, x1 - 0.2), rng.uniform(y0 + 0.15, back - 0.2), top + 0.01],
                _mat(rng),
            )
        )
    _clutter(
        rng, int(rng.integers(5, 12)), (x0 + 0.1, x1 - 0.1, y0 + 0.08, back - 0.08), top, prims, max_h=0.32
    )
    return {"pitch": (35, 70), "eye_z": (0.15, 0.25)}


def _shelf(rng, prims):
    y = rng.uniform(0.5, 0.9)
    width = rng.uniform(0.8, 1.6)
    floor = -rng.uniform(1.35, 1.5)
    mat = _mat(rng, sat=(0.05, 0.5), val=(0.2, 0.9))
    depth = rng.uniform(0.3, 0.4)
    height = rng.uniform(1.8, 2.2)
    for sx in (-width / 2, width / 2):
        prims.append(_box([0.03, depth, height], [sx, y + depth / 2, floor + height / 2], mat))
    prims.append(_box([width, 0.02, height], [0.0, y + depth, floor + height / 2], mat))
    boards = np.linspace(floor + 0.1, floor + height - 0.05, int(rng.integers(5, 8)))
    for bz in boards:
        prims.append(_box([width, depth, 0.025], [0.0, y + depth / 2, bz], mat))
    for b0, b1 in zip(boards[:-1], boards[1:]):
        gap = b1 - b0 - 0.04
        _clutter(
            rng,
            int(rng.integers(2, 6)),
            (-width / 2 + 0.1, width / 2 - 0.1, y + 0.05, y + depth - 0.08),
            b0 + 0.0125,
            prims,
            max_h=gap,
        )
    _room(
        rng,
        floor,
        (-width / 2 - rng.uniform(0.5, 2.0), width / 2 + rng.uniform(0.5, 2.0), y + depth + 0.05),
        prims,
    )
    return {"pitch": (0, 35), "eye_z": (0.15, 0.25)}


def _office(rng, prims):
    top = -rng.uniform(0.3, 0.42)
    y0 = rng.uniform(0.15, 0.3)
    depth = rng.uniform(0.7, 0.9)
    x0, x1 = -rng.uniform(0.6, 0.9), rng.uniform(0.6, 0.9)
    _table(rng, top, x0, x1, y0, y0 + depth, prims)
    dark = {"color": _colour(rng, sat=(0, 0.1), val=(0.03, 0.15)), "roughness": 0.4}
    mw = rng.uniform(0.45, 0.7)
    mx = rng.uniform(-0.2, 0.2)
    prims.append(_box([mw, 0.03, mw * 0.58], [mx, y0 + depth - 0.2, top + 0.12 + mw * 0.29], dark))  # monitor
    prims.append(_box([0.06, 0.04, 0.12], [mx, y0 + depth - 0.18, top + 0.06], dark))
    prims.append(
        _box(
            [0.42, 0.14, 0.02],
            [mx + rng.uniform(-0.05, 0.05), y0 + 0.25, top + 0.01],
            _mat(rng, val=(0.1, 0.9)),
        )
    )  # keyboard
    _clutter(
        rng, int(rng.integers(3, 9)), (x0 + 0.1, x1 - 0.1, y0 + 0.1, y0 + depth - 0.3), top, prims, max_h=0.25
    )
    far = y0 + depth + rng.uniform(1.0, 3.0)
    _room(rng, top - 0.74, (x0 - rng.uniform(1.0, 2.5), x1 + rng.uniform(1.0, 2.5), far), prims)
    for _ in range(int(rng.integers(1, 4))):  # more furniture further away
        w, d, h = rng.uniform(0.4, 1.4), rng.uniform(0.3, 0.8), rng.uniform(0.4, 1.9)
        prims.append(
            _box(
                [w, d, h],
                [
                    rng.uniform(x0 - 0.8, x1 + 0.8),
                    rng.uniform(y0 + depth + 0.4, far - 0.3),
                    top - 0.74 + h / 2,
                ],
                _mat(rng),
            )
        )
    return {"pitch": (15, 45), "eye_z": (0.12, 0.22)}


def _corridor(rng, prims):
    floor = -rng.uniform(1.35, 1.5)
    half = rng.uniform(0.7, 1.4)
    length = rng.uniform(6.0, 15.0)
    _room(rng, floor, (-half, half, length), prims)
    ceil = floor + rng.uniform(2.4, 2.9)
    prims.append(
        _box([2 * half, length + 3, 0.05], [0.0, length / 2, ceil], _mat(rng, sat=(0, 0.1), val=(0.7, 0.95)))
    )
    door = _mat(rng, sat=(0.1, 0.6), val=(0.15, 0.7))
    for yd in np.arange(rng.uniform(0.5, 2.0), length - 0.5, rng.uniform(1.8, 3.5)):
        side = rng.choice([-1.0, 1.0])
        prims.append(_box([0.06, 0.9, 2.05], [side * (half - 0.02), yd, floor + 1.025], door))
    for _ in range(int(rng.integers(0, 4))):  # a bin, a bench, boxes along the walls
        w = rng.uniform(0.3, 0.9)
        side = rng.choice([-1.0, 1.0])
        prims.append(
            _box(
                [w * 0.6, w, rng.uniform(0.3, 1.0)],
                [side * (half - w * 0.35), rng.uniform(0.8, length - 1), floor + 0.25],
                _mat(rng),
            )
        )
    return {
        "pitch": (5, 30),
        "eye_z": (0.15, 0.25),
        "lights": [(0.0, y, ceil - 0.05) for y in np.arange(1.0, length, 2.5)],
    }


_SCENES = {"desk": _desk, "kitchen": _kitchen, "shelf": _shelf, "office": _office, "corridor": _corridor}


def scene_layout(scene: str, index: int, seed: int) -> dict:
    """The pure-data layout of background `index` of family `scene` (deterministic in seed, index).

    Camera: an egocentric depth camera at head height (eye 0.12-0.25 m above the shoulders), looking
    forward and down by a per-family pitch range, small yaw and roll; SR300 depth intrinsics.
    """
    if scene not in _SCENES:
        raise ValueError(f"unknown background scene {scene!r} (allowed: {', '.join(_SCENES)})")
    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    prims: list[dict] = []
    cam = _SCENES[scene](rng, prims)
    pitch = np.radians(rng.uniform(*cam["pitch"]))
    yaw = np.radians(rng.uniform(-15, 15))
    roll = np.radians(rng.uniform(-5, 5))
    eye = np.array([rng.uniform(-0.05, 0.05), rng.uniform(0.0, 0.1), rng.uniform(*cam["eye_z"])])
    forward = np.array([np.sin(yaw) * np.cos(pitch), np.cos(yaw) * np.cos(pitch), -np.sin(pitch)])
    up = np.array([np.sin(roll), 0.0, np.cos(roll)])
    extrinsic = look_at(eye, eye + forward, up=np.asarray(up, float))
    lights = []
    for pos in cam.get("lights", [(rng.uniform(-1, 1), rng.uniform(0.3, 1.5), rng.uniform(1.0, 1.4))]):
        lights.append(
            {
                "type": "AREA",
                "position": [round(float(v), 5) for v in pos],
                "power": round(float(rng.uniform(60, 250)), 3),
                "size": round(float(rng.uniform(0.4, 1.2)), 4),
                "color": [
                    1.0,
                    round(float(rng.uniform(0.85, 1.0)), 4),
                    round(float(rng.uniform(0.7, 1.0)), 4),
                ],
            }
        )
    return {
        "scene": scene,
        "index": index,
        "seed": int(rng.integers(0, 2**31 - 1)),
        "extrinsic": [[round(float(v), 7) for v in row] for row in extrinsic],
        "hdri": str(rng.choice(HDRI_IDS)),
        "hdri_rotation": round(float(rng.uniform(0, 2 * np.pi)), 5),
        "hdri_strength": round(float(rng.uniform(0.4, 1.2)), 4),
        "lights": lights,
        "primitives": prims,
        # the colour is exposed so its median luminance lands here (linear), like a camera's auto exposure
        "target_luminance": round(float(rng.uniform(0.1, 0.3)), 4),
    }


def layout_sha256(layout: dict) -> str:
    return hashlib.sha256(json.dumps(layout, sort_keys=True).encode()).hexdigest()


# ---- rendering ---------------------------------------------------------------------------------


def render_layouts(
    layouts: list[dict],
    hdri_paths: dict[str, Path],
    exr_paths: list[Path],
    *,
    samples: int,
    width: int = WIDTH,
    height: int = HEIGHT,
    threads: int = 0,
    timeout: float | None = None,
) -> None:
    """Render layouts with one Blender job (`blender_scenes.backgrounds`) at the SR300 depth camera
    scaled to `width` x `height`."""
    job = {
        "width": width,
        "height": height,
        "intrinsics": list(SR300_DEPTH.scaled(width, height).params),
        "samples": samples,
        "threads": threads,
        "scenes": [
            dict(lay, out=str(out), hdri=str(hdri_paths[lay["hdri"]])) for lay, out in zip(layouts, exr_paths)
        ],
    }
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(job, f)
        job_path = f.name
    try:
        run_blender_job("backgrounds", [job_path], what="background render", timeout=timeout)
    except BlenderJobError as err:
        raise AssetError(str(err)) from None
    finally:
        os.unlink(job_path)


def read_exr(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Cycles multilayer EXR -> linear RGB (H, W, 3) float32 and z-depth (H, W) float32 metres."""
    import OpenEXR

    with OpenEXR.File(str(path)) as f:
        channels = {}
        for part in f.parts:
            channels.update(part.channels)
    names = list(channels)

    def find(suffixes):
        for s in suffixes:
            for n in names:
                if n.endswith(s):
                    return np.asarray(channels[n].pixels, np.float32)
        raise AssetError(f"{path}: no channel ending in {suffixes} (have {names})")

    combined = [k for k in names if "Combined" in k]
    if len(combined) == 1 and channels[combined[0]].pixels.ndim == 3:
        rgb = np.asarray(channels[combined[0]].pixels, np.float32)[..., :3]
    else:
        rgb = np.stack([find([f"Combined.{c}"]) for c in "RGB"], axis=-1)
    return rgb, find(["Depth.Z", "Depth.V", "Depth"])


def auto_expose(rgb: np.ndarray, target: float) -> np.ndarray:
    """Scale linear RGB so its median luminance is `target` (gain limited to 1/16..16)."""
    lum = rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722
    med = float(np.median(lum))
    gain = np.clip(target / max(med, 1e-6), 1 / 16, 16)
    return rgb * gain


def depth_to_mm(z: np.ndarray) -> np.ndarray:
    """z-depth metres -> uint16 millimetres; no hit (Cycles writes ~1e10), NaN or beyond 65.535 m -> 0."""
    z = np.asarray(z, np.float64)
    ok = np.isfinite(z) & (z > 0) & (z * 1000.0 < MAX_MM + 0.5)
    mm = np.where(ok, np.round(z * 1000.0), 0)
    return mm.astype(np.uint16)


def write_background(
    folder: Path, color: np.ndarray, depth_mm: np.ndarray, intrinsics: dict, extra: dict | None = None
):
    """Write color.png, depth.png, intrinsics.json (and layout.json when given) into `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    write_png(folder / "color.png", color)
    write_png(folder / "depth.png", depth_mm)
    (folder / "intrinsics.json").write_text(json.dumps(intrinsics, sort_keys=True) + "\n")
    if extra is not None:
        (folder / "layout.json").write_text(json.dumps(extra, sort_keys=True) + "\n")


def reproject_rgbd(
    color: np.ndarray, depth_mm: np.ndarray, src: Intrinsics, dst: Intrinsics = SR300_DEPTH
) -> tuple[np.ndarray, np.ndarray]:
    """An RGB-D frame of camera `src` as camera `dst` at the same centre sees the scene.

    color: (h, w, 3) uint8 registered to depth_mm: (h, w) uint16 mm (0 invalid), both at src's
    size; returns (H, W, 3) uint8 and (H, W) uint16 mm at dst's size.

    As 3D points: the dst pixel (u', v') looks along the ray (x/z, y/z) = ((u' - c'x) / f'x,
    (v' - c'y) / f'y), and the point it sees is the one src sees along the same ray, at src pixel
    (fx x/z + cx, fy y/z + cy). The cameras share the centre and the optical axis (a capture is
    re-imaged, not moved), so that point's z-depth is the same number in both; it is carried
    unchanged. Sampling the src image along dst's rays, rather than splatting src's points into
    dst, leaves no holes where dst is the finer camera. Depth is sampled nearest (a mix of two
    surfaces across an edge is a depth neither has), colour bilinearly; dst pixels outside
    src's view get depth 0 and black.
    """
    import cv2

    u = (np.arange(dst.width, dtype=np.float64) - dst.cx) / dst.fx * src.fx + src.cx
    v = (np.arange(dst.height, dtype=np.float64) - dst.cy) / dst.fy * src.fy + src.cy
    mx = np.broadcast_to(u[None, :], (dst.height, dst.width)).astype(np.float32)
    my = np.broadcast_to(v[:, None], (dst.height, dst.width)).astype(np.float32)
    # nearest rounds to the closest src pixel centre: src pixels sit at integer coordinates
    depth = cv2.remap(depth_mm, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    colour = cv2.remap(color, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    outside = (mx < -0.5) | (mx > src.width - 0.5) | (my < -0.5) | (my > src.height - 0.5)
    depth[outside] = 0
    colour[outside] = 0
    return colour, depth


def build_bank(store, entries, batch: int = 8):
    """Render the missing procedural backgrounds of `entries`; yields (id, sha256) as each lands."""
    from generator.assets.fetch import place_folder, tree_sha256

    hdris = {}
    for name in HDRI_IDS:
        asset = f"hdri/{name}"
        if not store.location(asset).exists():
            store.build([asset])
        hdris[name] = store.path(asset)
    for start in range(0, len(entries), batch):
        chunk = entries[start : start + batch]
        layouts = [
            scene_layout(e.source.params["scene"], e.source.params["index"], e.source.seed) for e in chunk
        ]
        samples = int(chunk[0].source.params.get("samples", 16))
        with tempfile.TemporaryDirectory(dir=store.cache_dir, prefix=".render-") as tmp:
            exrs = [Path(tmp) / f"{i}.exr" for i in range(len(chunk))]
            render_layouts(layouts, hdris, exrs, samples=samples)
            for entry, layout, exr in zip(chunk, layouts, exrs):
                rgb, z = read_exr(exr)
                folder = Path(tmp) / f"{entry.name}.part"
                info = {
                    "layout_sha256": layout_sha256(layout),
                    "scene": layout["scene"],
                    "index": layout["index"],
                    "hdri": layout["hdri"],
                    "extrinsic": layout["extrinsic"],
                    "samples": samples,
                }
                colour = encode_srgb8(auto_expose(rgb, layout["target_luminance"]))
                write_background(folder, colour, depth_to_mm(z), SR300_DEPTH.to_dict(), info)
                dest = store.location(entry.id)
                dest.parent.mkdir(parents=True, exist_ok=True)
                yield entry.id, place_folder(folder, dest, tree_sha256(folder), replace=store._force)


def load_background(folder: str | Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """A background folder -> colour (H, W, 3) uint8, depth (H, W) uint16 mm, intrinsics dict."""
    from generator.assets.images import read_png

    folder = Path(folder)
    for name in ("color.png", "depth.png", "intrinsics.json"):
        if not (folder / name).is_file():
            raise AssetError(f"{folder}: missing {name}")
    color, depth = read_png(folder / "color.png"), read_png(folder / "depth.png")
    if color.ndim != 3 or depth.dtype != np.uint16 or color.shape[:2] != depth.shape:
        raise AssetError(
            f"{folder}: expected RGB colour and uint16 depth of one size, "
            f"got {color.shape} and {depth.dtype} {depth.shape}"
        )
    return color, depth, json.loads((folder / "intrinsics.json").read_text())
