"""The sensor calibration of the data contract: the published SR300 cameras, pinhole maths.

The numbers are the ones SynthHands and EgoDexter ship for their SR300 at 640x480 (DESIGN.md 3);
this is the only place they are written. Everything that needs a camera at another size calls
`Intrinsics.scaled`, the one convention of the toolkit:

    pixel centres sit at integer coordinates (OpenCV), so an image of the same field of view at
    scale s = width / self.width has f' = f s and c' = (c + 0.5) s - 0.5; pixels stay square,
    and a height other than self.height * s crops (or extends) the view symmetrically about the
    principal point row.

That is what a camera with the same lens and a coarser sensor sees, what the render job renders
(`blender_scenes.convention.blender_lens` puts the principal point at c + 0.5 from the image
corner), and what area averaging (`cv2.INTER_AREA`, a 2x2 block mean at scale 1/2) gives when an
image is resampled.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

NATIVE_WIDTH, NATIVE_HEIGHT = 640, 480
"""The size the published calibration is given at; pixel lengths of configs are at this size."""


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels for an image of `width` x `height` (pixel centres at integers)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def scaled(self, width: int, height: int) -> Intrinsics:
        """The same camera at another resolution (module docstring: the toolkit's one convention)."""
        s = width / self.width
        extra_rows = (height - self.height * s) / 2.0
        return Intrinsics(
            self.fx * s, self.fy * s, (self.cx + 0.5) * s - 0.5, (self.cy + 0.5) * s - 0.5 + extra_rows,
            int(width), int(height),
        )  # fmt: skip

    @property
    def K(self) -> np.ndarray:
        """(3, 3) float64 camera matrix."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]], dtype=np.float64)

    @property
    def params(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy), the form of `generator.scene.spec.CameraSpec.intrinsics`."""
        return (self.fx, self.fy, self.cx, self.cy)

    def to_dict(self) -> dict:
        return dict(fx=self.fx, fy=self.fy, cx=self.cx, cy=self.cy, width=self.width, height=self.height)

    @staticmethod
    def from_dict(data, where: str = "intrinsics") -> Intrinsics:
        """`{"fx","fy","cx","cy","width","height"}` -> Intrinsics; ValueError naming `where` and the key."""
        keys = ("fx", "fy", "cx", "cy", "width", "height")
        if not isinstance(data, dict):
            raise ValueError(f"{where}: expected a dict with {', '.join(keys)}, got {type(data).__name__}")
        missing = [k for k in keys if k not in data]
        if missing:
            raise ValueError(f"{where}: intrinsics lack {', '.join(missing)}")
        for k in keys:
            v = data[k]
            if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
                raise ValueError(f"{where}: intrinsics {k}={v!r} is not a valid number")
            if k in ("fx", "fy", "width", "height") and v <= 0:
                raise ValueError(f"{where}: intrinsics {k}={v!r} must be positive")
        return Intrinsics(
            float(data["fx"]), float(data["fy"]), float(data["cx"]), float(data["cy"]),
            int(data["width"]), int(data["height"]),
        )  # fmt: skip

    @staticmethod
    def from_json(path: str | Path) -> Intrinsics:
        """Read an `intrinsics.json`; errors name the file and the key."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise ValueError(f"{path}: cannot read intrinsics: {err}") from err
        return Intrinsics.from_dict(data, str(path))


SR300_DEPTH = Intrinsics(475.62, 475.62, 311.125, 245.965, NATIVE_WIDTH, NATIVE_HEIGHT)
"""Depth (IR) camera of the SynthHands/EgoDexter SR300, 640x480."""
SR300_COLOR = Intrinsics(617.173, 617.173, 315.453, 242.259, NATIVE_WIDTH, NATIVE_HEIGHT)
"""Colour camera of the same unit, 640x480 (no distortion)."""
COLOR_FROM_DEPTH_R = np.eye(3)
COLOR_FROM_DEPTH_T = np.array([24.7, -0.0471401, 3.72045]) / 1000.0
"""Colour-from-depth extrinsic: X_color = R X_depth + t (metres)."""
SR300_DEPTH_RANGE_M = (0.2, 1.5)
"""Range of valid SR300 depth (m); outside it the sensor reports 0."""


@dataclass(frozen=True)
class Rig:
    """Depth camera, colour camera and the colour-from-depth extrinsic at one image size."""

    depth: Intrinsics
    color: Intrinsics
    R: tuple = tuple(map(tuple, COLOR_FROM_DEPTH_R))
    t: tuple = tuple(COLOR_FROM_DEPTH_T)

    @staticmethod
    def sr300(width: int, height: int, depth: Intrinsics | None = None) -> Rig:
        """The published SR300 rig at `width` x `height` (other depth intrinsics may be given)."""
        d = depth if depth is not None else SR300_DEPTH
        if (d.width, d.height) != (width, height):
            d = d.scaled(width, height)
        return Rig(depth=d, color=SR300_COLOR.scaled(width, height))

    @property
    def color_from_depth(self) -> np.ndarray:
        """(4, 4) float64: X_color = T X_depth (metres)."""
        T = np.eye(4)
        T[:3, :3] = np.asarray(self.R)
        T[:3, 3] = np.asarray(self.t)
        return T

    def transform(self, X, Y, Z, inverse: bool = False):
        """Points in the depth frame -> colour frame (inverse: colour -> depth). Arrays in metres."""
        R = np.asarray(self.R, np.float32)
        t = np.asarray(self.t, np.float32)
        identity = self.rotation_is_identity
        if inverse:
            X, Y, Z = X - t[0], Y - t[1], Z - t[2]
            if identity:
                return X, Y, Z
            R = R.T
            return (R[0, 0] * X + R[0, 1] * Y + R[0, 2] * Z, R[1, 0] * X + R[1, 1] * Y + R[1, 2] * Z,
                    R[2, 0] * X + R[2, 1] * Y + R[2, 2] * Z)  # fmt: skip
        if not identity:
            X, Y, Z = (R[0, 0] * X + R[0, 1] * Y + R[0, 2] * Z, R[1, 0] * X + R[1, 1] * Y + R[1, 2] * Z,
                       R[2, 0] * X + R[2, 1] * Y + R[2, 2] * Z)  # fmt: skip
        return X + t[0], Y + t[1], Z + t[2]

    @property
    def rotation_is_identity(self) -> bool:
        return _identity(self.R)


@lru_cache(maxsize=64)
def _identity(R: tuple) -> bool:
    return bool(np.allclose(np.asarray(R), np.eye(3)))


def project(points: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Camera-frame points `(..., 3)` metres -> pixels `(..., 2)` float64 (pixel centres at integers).

    Points at z = 0 are projected as if at z = 1e-12 (finite, far outside the image)."""
    p = np.asarray(points, dtype=np.float64)
    z = p[..., 2:3]
    uv = p[..., :2] / np.where(np.abs(z) < 1e-12, 1e-12, z)
    return uv * np.array([intr.fx, intr.fy]) + np.array([intr.cx, intr.cy])


def backproject(uv: np.ndarray, z: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Pixels `(..., 2)` and z-depth `(...)` metres -> camera-frame points `(..., 3)` float64."""
    uv = np.asarray(uv, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    x = (uv[..., 0] - intr.cx) / intr.fx * z
    y = (uv[..., 1] - intr.cy) / intr.fy * z
    return np.stack([x, y, z], -1)


@lru_cache(maxsize=16)
def pixel_rays(intr: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Normalised image coordinates of every pixel centre: ((H, W) x/z, (H, W) y/z), float32.

    Cached per intrinsics: the sensor model and the registration reuse them for every sample.
    """
    u = (np.arange(intr.width, dtype=np.float64) - intr.cx) / intr.fx
    v = (np.arange(intr.height, dtype=np.float64) - intr.cy) / intr.fy
    xn = np.broadcast_to(u[None, :], (intr.height, intr.width)).astype(np.float32, order="C")
    yn = np.broadcast_to(v[:, None], (intr.height, intr.width)).astype(np.float32, order="C")
    xn.flags.writeable = False
    yn.flags.writeable = False
    return xn, yn
