"""A tiny z-buffered triangle rasteriser in numpy (texture baking in UV space and preview thumbnails).

Not a renderer for the data set (that is Blender's job): it bakes per-texel surface attributes
into a hand's UV space and draws shaded previews of meshes without starting Blender.
"""

from __future__ import annotations

import numpy as np

from generator.scene.cameras import look_at


def rasterize(xy: np.ndarray, z: np.ndarray, attrs: np.ndarray, height: int, width: int):
    """Interpolate per-corner attributes over triangles, nearest z wins.

    xy: (F, 3, 2) pixel coordinates (x = column, y = row; pixel centres at +0.5)
    z: (F, 3) depth (smaller is nearer)
    attrs: (F, 3, K) per-corner attributes
    returns depth (H, W) (inf where empty), image (H, W, K), face index (H, W) (-1 where empty)
    """
    xy = np.asarray(xy, np.float64)
    depth = np.full((height, width), np.inf)
    image = np.zeros((height, width, attrs.shape[-1]))
    face = np.full((height, width), -1, np.int64)
    for f in range(len(xy)):
        (x0, y0), (x1, y1), (x2, y2) = xy[f]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        if abs(area) < 1e-12:
            continue
        c0 = max(int(np.floor(min(x0, x1, x2))), 0)
        c1 = min(int(np.ceil(max(x0, x1, x2))), width - 1)
        r0 = max(int(np.floor(min(y0, y1, y2))), 0)
        r1 = min(int(np.ceil(max(y0, y1, y2))), height - 1)
        if c0 > c1 or r0 > r1:
            continue
        px, py = np.meshgrid(np.arange(c0, c1 + 1) + 0.5, np.arange(r0, r1 + 1) + 0.5)
        w0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / area
        w1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / area
        w2 = 1.0 - w0 - w1
        inside = (w0 >= -1e-9) & (w1 >= -1e-9) & (w2 >= -1e-9)
        if not inside.any():
            continue
        zz = w0 * z[f, 0] + w1 * z[f, 1] + w2 * z[f, 2]
        win = depth[r0 : r1 + 1, c0 : c1 + 1]
        take = inside & (zz < win)
        if not take.any():
            continue
        win[take] = zz[take]
        vals = w0[..., None] * attrs[f, 0] + w1[..., None] * attrs[f, 1] + w2[..., None] * attrs[f, 2]
        image[r0 : r1 + 1, c0 : c1 + 1][take] = vals[take]
        face[r0 : r1 + 1, c0 : c1 + 1][take] = f
    return depth, image, face


def fill_empty(image: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Copy each empty pixel from its nearest valid one (texture gutters, so filtering never sees black)."""
    from scipy import ndimage

    if valid.all() or not valid.any():
        return image
    _, (rows, cols) = ndimage.distance_transform_edt(~valid, return_indices=True)
    return image[rows, cols]


def shade_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    size: int = 128,
    *,
    uv: np.ndarray | None = None,
    texture: np.ndarray | None = None,
    colour=(0.8, 0.8, 0.8),
    direction=(1.0, -1.2, 0.8),
    up=(0.0, 0.0, 1.0),
    background=(1.0, 1.0, 1.0),
) -> np.ndarray:
    """(size, size, 3) uint8 Lambert-shaded perspective view of a mesh, textured through `uv` if given.

    vertices: (N, 3) metres; the camera looks at the bounding-box centre from `direction`.
    """
    v = np.asarray(vertices, np.float64)
    centre = (v.min(0) + v.max(0)) / 2
    radius = np.linalg.norm(v - centre, axis=1).max()
    d = np.asarray(direction, np.float64)
    eye = centre + d / np.linalg.norm(d) * radius * 3.5
    w2c = look_at(eye, centre, up=np.asarray(up, float))
    pc = v @ w2c[:3, :3].T + w2c[:3, 3]
    f = size / (2 * np.tan(np.arctan(1.15 / 3.5)))
    xy = pc[:, :2] / pc[:, 2:3] * f + size / 2
    tri = np.asarray(faces)
    fn = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-12)
    view = eye - v[tri].mean(axis=1)
    view /= np.linalg.norm(view, axis=1, keepdims=True)
    light = np.abs((fn * view).sum(1))  # headlight, two-sided: inside-out faces still show
    attrs = [np.repeat(light[:, None, None], 3, axis=1)]
    if uv is not None and texture is not None:
        attrs.append(np.asarray(uv, np.float64)[tri])
    depth, img, _ = rasterize(xy[tri], pc[tri, 2], np.concatenate(attrs, axis=2), size, size)
    mask = np.isfinite(depth)
    shade = 0.25 + 0.75 * img[..., 0]
    if uv is not None and texture is not None:
        th, tw = texture.shape[:2]
        cols = np.clip((img[..., 1] % 1.0) * tw, 0, tw - 1).astype(int)
        rows = np.clip((1.0 - img[..., 2] % 1.0) * th, 0, th - 1).astype(int)  # glTF/OBJ v points up
        base = texture[rows, cols].astype(np.float64) / 255.0
    else:
        base = np.broadcast_to(np.asarray(colour, np.float64), (size, size, 3))
    out = np.where(mask[..., None], base * shade[..., None], np.asarray(background, np.float64))
    return np.clip(out * 255 + 0.5, 0, 255).astype(np.uint8)
