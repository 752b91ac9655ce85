"""The augmentation bank: object textures, skins and RGB-D backgrounds, decoded once and cached.

`generator.compositing.compositor.composite` draws from it; a DataLoader worker fills its own
cache (the cache is not pickled). Backgrounds are prepared as the render camera sees them
(`AugmentationBank.background`), so a shifted background is a slice, not a copy.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from generator.dataset.calibration import Intrinsics
from generator.dataset.colorspace import luminance, srgb_to_linear
from generator.sensor.color import EDGE_TOLERANCE_M, depth_edges


def _read_rgb(path: Path) -> np.ndarray:
    """PNG/JPEG -> (H, W, 3) uint8 RGB; a clear error naming the file."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: file not found")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ValueError(f"{path}: not a readable image")
    if img.dtype != np.uint8:
        raise ValueError(f"{path}: expected 8-bit colour, got {img.dtype}")
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    elif img.shape[2] == 4:
        img = img[..., :3]
    elif img.shape[2] != 3:
        raise ValueError(f"{path}: expected RGB, got {img.shape[2]} channels")
    return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_BGR2RGB)  # the channels reversed, one pass


_CACHE: OrderedDict = OrderedDict()
"""The process's decoded assets, least recently used first (see `AugmentationBank`)."""
_SIZE = {"fixed": 0}
"""Bytes of the cached values whose size never changes (arrays), kept as they come and go: the
budget check after every new entry then sums only the prepared backgrounds (their derived maps
grow after they are cached), not the whole catalogue."""
_GROWING: dict = {}
"""The cached prepared backgrounds, by cache key."""


def clear_cache() -> None:
    """Empty the process's asset cache (tests, benchmarks of a cold worker)."""
    _CACHE.clear()
    _GROWING.clear()
    _SIZE["fixed"] = 0


def _cache_add(key, value) -> None:
    _CACHE[key] = value
    if isinstance(value, PreparedBackground):
        _GROWING[key] = value
    else:
        _SIZE["fixed"] += _nbytes(value)


def _cache_pop_oldest() -> None:
    key, value = _CACHE.popitem(last=False)
    if _GROWING.pop(key, None) is None:
        _SIZE["fixed"] -= _nbytes(value)


def _cache_total() -> int:
    """Bytes the process's asset cache holds now (what summing `_nbytes` over it gives)."""
    return _SIZE["fixed"] + sum(_nbytes(v) for v in _GROWING.values())


def _nbytes(value) -> int:
    """Bytes of a cached value: an array, or a prepared background with its derived maps."""
    if isinstance(value, np.ndarray):
        return value.nbytes
    if isinstance(value, PreparedBackground):
        arrays = [value.color, value.depth, value.normals, value.lum, *value.cache.values()]
        return sum(a.nbytes for a in arrays if isinstance(a, np.ndarray))
    return 0


def _partial(name: str) -> bool:
    return name.startswith(".") or ".tmp" in name or ".part" in name


@dataclass(frozen=True)
class Background:
    """An RGB-D frame: colour (H, W, 3) uint8 registered to depth (H, W) uint16 mm (0 invalid).

    `ideal`: the depth is exact (a rendered background) and goes through the sensor model like the
    render; False: a real capture, already sensor data. `load` decides: rendered when the folder
    holds the asset bank's `layout.json` or the depth has no invalid pixel at all (a real SR300
    frame always has holes).
    """

    color: np.ndarray
    depth_mm: np.ndarray
    intrinsics: Intrinsics
    ideal: bool = False

    @staticmethod
    def load(folder: str | Path) -> Background:
        """Read `color.png`, `depth.png` (uint16 mm) and `intrinsics.json` from `folder`."""
        folder = Path(folder)
        if not folder.is_dir():
            raise FileNotFoundError(f"{folder}: background folder not found")
        color = _read_rgb(folder / "color.png")
        dpath = folder / "depth.png"
        if not dpath.is_file():
            raise FileNotFoundError(f"{dpath}: file not found")
        depth = cv2.imread(str(dpath), cv2.IMREAD_UNCHANGED)
        if depth is None or depth.dtype != np.uint16 or depth.ndim != 2:
            raise ValueError(f"{dpath}: expected a one-channel uint16 PNG (millimetres)")
        intr = Intrinsics.from_json(folder / "intrinsics.json")
        for name, img in (("color.png", color), ("depth.png", depth)):
            if img.shape[:2] != (intr.height, intr.width):
                raise ValueError(
                    f"{folder / name}: size {img.shape[1]}x{img.shape[0]} differs from intrinsics.json "
                    f"{intr.width}x{intr.height}"
                )
        ideal = (folder / "layout.json").is_file() or not (depth == 0).any()
        return Background(color, depth, intr, ideal)


class AugmentationBank:
    """Textures, skins and backgrounds, loaded lazily from paths (or given as arrays) and cached.

    textures: tileable object textures, skins: textures in the hand mesh's UV space (PNG paths or
    (h, w, 3) uint8 RGB arrays); backgrounds: folders (see `Background.load`) or `Background`s.
    The cache holds decoded linear textures and backgrounds resampled to the render camera; it is
    per process (a DataLoader worker fills its own; not pickled), shared by the banks of a process
    for assets given as files (keyed by path and modification time), least recently used first
    out, and bounded by `cache_mb` megabytes (and by `cache_size` entries when given). The default
    budget, 1 GiB, holds the whole asset catalogue for both render sizes: 155 textures of 256x256
    (122 MB as linear float32), 12 skins of 512x512 (38 MB), 20 backgrounds prepared with their
    derived maps (about 3 MB each at 320x240, 13 MB at 640x480): 223 MB at 320x240, 436 MB at
    640x480 (`benchmarks/bench_composite.py`). A build's worker composites once per render and
    draws a new asset almost every time: it then decodes each asset once per process, not once
    per composite (a 64-entry cache missed on most draws).
    """

    def __init__(
        self, textures=(), skins=(), backgrounds=(), cache_size: int | None = None, cache_mb: float = 1024.0
    ):
        self.textures = list(textures)
        self.skins = list(skins)
        self.backgrounds = list(backgrounds)
        self.cache_size = None if cache_size is None else int(cache_size)
        self.cache_mb = float(cache_mb)
        self._token = object()  # names this bank's array assets in the process's cache

    @classmethod
    def from_folders(
        cls,
        textures=None,
        skins=None,
        backgrounds=None,
        cache_size: int | None = None,
        cache_mb: float = 1024.0,
    ) -> AugmentationBank:
        """Every `*.png`/`*.jpg` in `textures` and `skins`, every sub-folder of `backgrounds`
        (names starting with '.' or holding '.tmp' / '.part' are files still being written)."""

        def images(d):
            if d is None:
                return []
            d = Path(d)
            if not d.is_dir():
                raise FileNotFoundError(f"{d}: folder not found")
            return sorted(
                p
                for p in d.iterdir()
                if p.suffix.lower() in (".png", ".jpg", ".jpeg") and not _partial(p.name)
            )

        bgs = []
        if backgrounds is not None:
            b = Path(backgrounds)
            if not b.is_dir():
                raise FileNotFoundError(f"{b}: folder not found")
            bgs = sorted(p for p in b.iterdir() if p.is_dir() and not _partial(p.name))
        return cls(images(textures), images(skins), bgs, cache_size, cache_mb)

    def __getstate__(self):  # workers start with an empty cache, not a copy of the parent's
        state = dict(self.__dict__)
        state.pop("_token", None)
        return state

    def __setstate__(self, state):  # banks pickled before the byte budget existed
        state.setdefault("cache_mb", 1024.0)
        state.pop("_cache", None)
        self.__dict__.update(state)
        self._token = object()

    def cache_bytes(self) -> int:
        """Bytes the process's asset cache holds now (shared by every bank of this process)."""
        return _cache_total()

    def _key(self, key: tuple) -> tuple:
        """The cache key of (kind, index, ...): by file path when the asset is a file, so that
        every bank of a process (a build makes one per shard) shares what is decoded; else by
        this bank (its arrays)."""
        lists = {"texture": self.textures, "skin": self.skins, "skin_mean": self.skins}
        items = lists.get(key[0], self.backgrounds)
        item = items[key[1]]
        if isinstance(item, str | Path):
            try:  # a file (or folder) replaced under the same name is read again
                stamp = os.stat(item).st_mtime_ns
            except OSError:
                stamp = None  # the loader raises, naming the file
            return (key[0], str(item), stamp, *key[2:])
        return (key[0], self._token, *key[1:])

    def _cached(self, key, make):
        key = self._key(key)
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key]
        value = make()
        _cache_add(key, value)
        budget = self.cache_mb * 2**20
        # sizes are checked only when something new comes in (rare once a worker is warm)
        while len(_CACHE) > 1 and (
            (self.cache_size is not None and len(_CACHE) > self.cache_size) or self.cache_bytes() > budget
        ):
            _cache_pop_oldest()
        return value

    def skin_mean(self, i: int) -> np.ndarray:
        """(3,) float32 mean linear colour of skin i (cached: a pass over the whole atlas)."""
        return self._cached(("skin_mean", i), lambda: self.skin(i).reshape(-1, 3).mean(axis=0))

    def _linear_image(self, kind: str, items: list, i: int) -> np.ndarray:
        def make():
            item = items[i]
            img = _read_rgb(Path(item)) if isinstance(item, str | Path) else np.asarray(item)
            if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
                raise ValueError(f"{kind} {i}: expected (h, w, 3) uint8 RGB, got {img.dtype} {img.shape}")
            lin = srgb_to_linear(img)
            lin.flags.writeable = False
            return lin

        return self._cached((kind, i), make)

    def texture(self, i: int) -> np.ndarray:
        """Object texture i, (h, w, 3) float32 linear."""
        return self._linear_image("texture", self.textures, i)

    def skin(self, i: int) -> np.ndarray:
        """Skin texture i, (h, w, 3) float32 linear."""
        return self._linear_image("skin", self.skins, i)

    def background(self, i: int, intr: Intrinsics, pad: int) -> PreparedBackground:
        """Background i seen by the render camera `intr`, padded by `pad` px on every side.

        The bank image is resampled as seen by a camera at the same centre with the render
        intrinsics (nearest for depth, bilinear for colour); beyond its border it is mirrored. A
        shifted background is then a slice (no copy). For an ideal (rendered) background the
        normals (from depth differences) and the albedo luminance the sensor model needs are
        prepared too.
        """

        def make():
            item = self.backgrounds[i]
            bg = item if isinstance(item, Background) else Background.load(item)
            bi = bg.intrinsics
            u = (np.arange(-pad, intr.width + pad, dtype=np.float32) - intr.cx) / intr.fx
            v = (np.arange(-pad, intr.height + pad, dtype=np.float32) - intr.cy) / intr.fy
            mx = np.broadcast_to(u[None, :] * bi.fx + bi.cx, (v.size, u.size)).astype(np.float32, order="C")
            my = np.broadcast_to(v[:, None] * bi.fy + bi.cy, (v.size, u.size)).astype(np.float32, order="C")
            col = cv2.remap(bg.color, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)
            dep = cv2.remap(bg.depth_mm, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REFLECT_101)
            dm = dep.astype(np.float32) * np.float32(0.001)
            normals = lum = None
            if bg.ideal:
                normals = _normals_from_depth(dm, u, v)
                lum = luminance(srgb_to_linear(col))
            out = PreparedBackground(col, dm, normals, lum, bg.ideal, pad)
            for a in (col, dm, normals, lum):
                if a is not None:
                    a.flags.writeable = False
            return out

        return self._cached(("background", i, intr, pad), make)


@dataclass(frozen=True)
class PreparedBackground:
    """A background in the render camera, padded by `pad` px: colour (h, w, 3) uint8 sRGB, depth
    (h, w) f32 m, and for ideal ones normals (h, w, 3) and albedo luminance (h, w) for the sensor
    model. `cache` keeps what is derived from it per config (the dropout map)."""

    color: np.ndarray
    depth: np.ndarray
    normals: np.ndarray | None
    lum: np.ndarray | None
    ideal: bool
    pad: int = 0
    cache: dict = field(default_factory=dict, compare=False, repr=False)

    def slice(self, rows: slice, cols: slice, depth_scale: float = 1.0) -> BackgroundView:
        return BackgroundView(self, rows, cols, depth_scale)

    @property
    def edge_clean_color(self) -> np.ndarray:
        """`color` with the pixels along depth edges taken from their own surface (cached)."""
        if "edge_clean_color" not in self.cache:
            self.cache["edge_clean_color"] = edge_clean_color(self.color, self.depth)
        return self.cache["edge_clean_color"]

    @property
    def edges(self) -> np.ndarray:
        """`depth_edges(depth, grow=1)` (cached): where colour sampling must respect the depth."""
        if "edges" not in self.cache:
            self.cache["edges"] = depth_edges(self.depth, grow=1)
        return self.cache["edges"]


def edge_clean_color(color: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(h, w, 3) uint8: `color` where every pixel on a depth edge (`depth_edges`) takes the mean
    colour of its 8-neighbours on its own surface that are not on an edge.

    An anti-aliased photograph's edge pixel mixes the near and the far surface. Seen from the
    depth camera that is right; moved into the colour camera 24.7 mm away, the far surface beside
    it is no longer there (the colour camera sees the near surface's side, or more of the far
    one), and the mixed pixel draws a light or dark line along the edge."""
    d = depth.astype(np.float32)
    h, w = d.shape
    pad = np.pad(d, 1, mode="edge")
    cpad = np.pad(color.astype(np.float32), ((1, 1), (1, 1), (0, 0)), mode="edge")
    slack = np.float32(EDGE_TOLERANCE_M) + np.float32(0.02) * d

    def near(dy, dx):
        n = pad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
        return (n > 0) & (d > 0) & (np.abs(n - d) <= slack)

    edge = depth_edges(d)
    if not edge.any():
        return color
    epad = np.pad(edge, 1, mode="edge")
    acc = np.zeros((h, w, 3), np.float32)
    cnt = np.zeros((h, w), np.float32)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dy == dx == 0:
                continue
            ok = near(dy, dx) & ~epad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] & edge
            acc += cpad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] * ok[..., None]
            cnt += ok
    out = color.copy()
    m = cnt > 0
    out[m] = np.rint(acc[m] / cnt[m][:, None]).astype(np.uint8)
    return out


@dataclass(frozen=True)
class BackgroundView:
    """The part of a PreparedBackground that a sample sees (its offset applied): views, no copies."""

    parent: PreparedBackground
    rows: slice
    cols: slice
    depth_scale: float = 1.0
    """The background pushed back: every depth times this (the image stays the same; the scene
    seen by the same camera, scaled about it)."""

    @property
    def color(self) -> np.ndarray:
        return self.parent.color[self.rows, self.cols]

    @property
    def depth(self) -> np.ndarray:
        d = self.parent.depth[self.rows, self.cols]
        return d if self.depth_scale == 1.0 else d * np.float32(self.depth_scale)

    @property
    def ideal(self) -> bool:
        return self.parent.ideal

    @property
    def edge_clean_color(self) -> np.ndarray:
        return self.parent.edge_clean_color[self.rows, self.cols]

    @property
    def edges(self) -> np.ndarray:
        return self.parent.edges[self.rows, self.cols]

    @property
    def cache(self) -> dict:
        return self.parent.cache


def _normals_from_depth(z: np.ndarray, xn: np.ndarray, yn: np.ndarray) -> np.ndarray:
    """Camera-frame unit normals of a depth map from central differences, (h, w, 3) float32;
    0 where the depth or a neighbour is invalid. xn: (w,), yn: (h,) normalised pixel coordinates."""
    P = np.stack([xn[None, :] * z, yn[:, None] * z, z], axis=-1)
    du = np.zeros_like(P)
    dv = np.zeros_like(P)
    du[:, 1:-1] = P[:, 2:] - P[:, :-2]
    dv[1:-1] = P[2:] - P[:-2]
    n = np.cross(du, dv)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    ok = (norm[..., 0] > 0) & (cv2.erode((z > 0).view(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    n = np.where(ok[..., None], n / np.maximum(norm, 1e-12), 0.0)
    n *= -np.sign((n * P).sum(-1, keepdims=True) + 1e-12)  # face the camera
    return n.astype(np.float32)
