"""Seven parametric object families made with trimesh, plus loading of user meshes.

Every procedural object is one watertight triangle mesh (so grasping can use its signed distance),
in metres, with per-vertex UVs in `mesh.visual.uv` (range [0, 1]).

Object frame (all families): the origin is the centre of mass (uniform density); +z is the object's
natural "up" (a bottle, can, mug or cup stands on its base at z = -height/2 + offset); the longest
horizontal extent lies along +x (the knife's blade points to +x, the mug's handle is on +x).

UVs are a continuous function of the vertex position: u = |azimuth| / pi around the z axis (mirrored,
so a closed surface needs no seam and stays watertight), v = height normalised to [0, 1]. A tileable
texture shows one mirror line on the -x side; that is the price of keeping one closed vertex set.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from generator.assets.manifest import UNITS

OBJECT_FAMILIES = ("bottle", "mug", "ball", "box", "knife", "sponge", "can")

# family -> parameter -> (low, high), metres unless noted; sampled uniformly per scene
PARAM_RANGES: dict[str, dict[str, tuple[float, float]]] = {
    "bottle": {
        "radius": (0.028, 0.045),
        "height": (0.16, 0.26),
        "neck_radius": (0.011, 0.016),
        "neck_frac": (0.2, 0.32),
    },
    "mug": {
        "radius": (0.035, 0.047),
        "height": (0.08, 0.11),
        "wall": (0.004, 0.007),
        "handle_radius": (0.025, 0.035),
    },
    "ball": {"radius": (0.03, 0.06)},
    "box": {"size_x": (0.08, 0.2), "size_y": (0.05, 0.15), "size_z": (0.02, 0.1)},
    "knife": {"blade_length": (0.09, 0.16), "blade_width": (0.018, 0.032), "handle_length": (0.09, 0.12)},
    "sponge": {
        "size_x": (0.08, 0.12),
        "size_y": (0.05, 0.08),
        "size_z": (0.02, 0.04),
        "roundness": (0.15, 0.35),
    },
    "can": {"radius": (0.026, 0.034), "height": (0.09, 0.16)},
}


def sample_params(family: str, rng: np.random.Generator) -> dict:
    """Shape and size parameters of one object of `family`, drawn from `PARAM_RANGES`."""
    ranges = _ranges(family)
    return {name: float(rng.uniform(lo, hi)) for name, (lo, hi) in ranges.items()}


def make_object(family: str, params: dict | None = None, seed: int = 0) -> trimesh.Trimesh:
    """A watertight mesh of `family` (metres, origin at the centre of mass, UVs in mesh.visual.uv).

    params: values from `sample_params` (missing ones are sampled from `seed`); unknown names or
    values outside `PARAM_RANGES` raise ValueError naming the parameter.
    """
    ranges = _ranges(family)
    full = sample_params(family, np.random.default_rng(seed))
    for name, value in (params or {}).items():
        if name not in ranges:
            raise ValueError(f"object {family}: unknown parameter {name!r} (allowed: {', '.join(ranges)})")
        lo, hi = ranges[name]
        if not (np.isfinite(value) and lo <= value <= hi):
            raise ValueError(f"object {family}: {name}={value!r} outside [{lo}, {hi}]")
        full[name] = float(value)
    mesh = _BUILDERS[family](**full)
    return _finish(mesh, family, full.get("radius"))


def _ranges(family: str) -> dict[str, tuple[float, float]]:
    if family not in PARAM_RANGES:
        raise ValueError(f"unknown object family {family!r} (allowed: {', '.join(OBJECT_FAMILIES)})")
    return PARAM_RANGES[family]


# ---- builders (each returns a watertight mesh; centring and UVs happen in _finish) -------------


def _revolve(profile: list[tuple[float, float]], sections: int = 48) -> trimesh.Trimesh:
    """Solid of revolution about z from a (radius, z) polyline that starts and ends on the axis."""
    return trimesh.creation.revolve(np.asarray(profile, dtype=np.float64), sections=sections)


def _bottle(radius, height, neck_radius, neck_frac):
    neck_h = height * neck_frac
    body_h = height - neck_h
    shoulder = min(radius * 1.2, body_h * 0.3)
    profile = [(0.0, 0.0), (radius * 0.92, 0.0), (radius, radius * 0.08), (radius, body_h - shoulder)]
    for t in np.linspace(0.2, 1.0, 5):  # rounded shoulder
        r = neck_radius + (radius - neck_radius) * np.cos(t * np.pi / 2)
        profile.append((r, body_h - shoulder + shoulder * np.sin(t * np.pi / 2)))
    cap_r = neck_radius * 1.15
    profile += [(neck_radius, height - 0.02), (cap_r, height - 0.02), (cap_r, height), (0.0, height)]
    return _revolve(profile)


def _mug(radius, height, wall, handle_radius):
    bottom = wall * 1.5
    body = _revolve(
        [
            (0.0, 0.0),
            (radius, 0.0),
            (radius, height),
            (radius - wall, height),
            (radius - wall, bottom),
            (0.0, bottom),
        ]
    )
    tube = min(0.006, handle_radius * 0.25)
    ring = trimesh.creation.torus(
        major_radius=handle_radius, minor_radius=tube, major_sections=40, minor_sections=12
    )
    ring.apply_transform(
        trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])
    )  # ring in the x-z plane
    ring.apply_translation([radius + handle_radius * 0.35, 0.0, height * 0.5])
    # keep the outer part of the ring only, so nothing pokes into the cup
    keep = trimesh.creation.box(extents=[4 * handle_radius, 4 * handle_radius, 4 * handle_radius])
    keep.apply_translation([radius - wall * 0.5 + 2 * handle_radius, 0.0, height * 0.5])
    handle = trimesh.boolean.intersection([ring, keep], engine="manifold")
    return trimesh.boolean.union([body, handle], engine="manifold")


def _ball(radius):
    return trimesh.creation.icosphere(subdivisions=3, radius=radius)


def _superellipsoid(extents, exponent: float, subdivisions: int = 4) -> trimesh.Trimesh:
    """Rounded box: the unit sphere's directions pushed onto |x|^p + |y|^p + |z|^p = 1 (p = 2/exponent)."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    d = sphere.vertices
    p = 2.0 / exponent
    norm = (np.abs(d) ** p).sum(axis=1) ** (1.0 / p)
    v = d / norm[:, None] * (np.asarray(extents) / 2.0)
    return trimesh.Trimesh(v, sphere.faces, process=True)


def _box(size_x, size_y, size_z):
    # a barely rounded box keeps enough vertices for a smooth UV map and a usable SDF near edges
    return _superellipsoid([size_x, size_y, size_z], exponent=0.08)


def _sponge(size_x, size_y, size_z, roundness):
    return _superellipsoid([size_x, size_y, size_z], exponent=roundness)


def _knife(blade_length, blade_width, handle_length):
    thick = 0.0025
    # blade outline in x-z (x along the blade, z across), a straight back and a curved edge to the tip
    xs = np.linspace(0.0, blade_length, 12)
    edge = -blade_width * np.sqrt(np.clip(1.0 - (xs / blade_length) ** 2, 0.0, 1.0))
    pts = [(x, 0.0) for x in xs] + [(x, z) for x, z in zip(xs, edge)]
    blade = trimesh.convex.convex_hull([(x, y, z) for x, z in pts for y in (-thick / 2, thick / 2)])
    blade.apply_translation([0.0, 0.0, blade_width * 0.45])
    handle = _superellipsoid([handle_length, 0.018, 0.026], exponent=0.5, subdivisions=3)
    handle.apply_translation([-handle_length / 2 + 0.004, 0.0, 0.0])
    return trimesh.boolean.union([blade, handle], engine="manifold")


def _can(radius, height):
    rim = 0.003
    profile = [
        (0.0, 0.0),
        (radius - rim, 0.0),
        (radius, rim),
        (radius, height - rim),
        (radius - rim, height),
        (0.0, height),
    ]
    return _revolve(profile)


_BUILDERS = {
    "bottle": _bottle,
    "mug": _mug,
    "ball": _ball,
    "box": _box,
    "knife": _knife,
    "sponge": _sponge,
    "can": _can,
}


def _finish(mesh: trimesh.Trimesh, family: str, radius: float | None = None) -> trimesh.Trimesh:
    mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
    mesh.merge_vertices()
    mesh.fix_normals()
    if not mesh.is_watertight:
        raise RuntimeError(f"object {family}: the built mesh is not watertight")
    mesh.apply_translation(-mesh.center_mass)
    mesh.visual = trimesh.visual.TextureVisuals(uv=uv_map(mesh.vertices))
    mesh.metadata["family"] = family
    mesh.metadata["corner_uv"] = corner_uv(mesh, family, radius)
    return mesh


def uv_map(vertices: np.ndarray) -> np.ndarray:
    """(N, 3) metres -> (N, 2) UVs in [0, 1]: mirrored azimuth around z, normalised height."""
    v = np.asarray(vertices, dtype=np.float64)
    u = np.abs(np.arctan2(v[:, 1], v[:, 0])) / np.pi
    z = v[:, 2]
    span = max(float(z.max() - z.min()), 1e-9)
    return np.stack([u, (z - z.min()) / span], axis=1)


REVOLVED = ("bottle", "mug", "ball", "can")


def corner_uv(mesh: trimesh.Trimesh, family: str, radius: float | None = None) -> np.ndarray:
    """(F, 3, 2) per-face-corner UVs for rendering (OBJ `vt`), free of the vertex map's mirror line.

    Revolved families: cylindrical (u = azimuth / 2 pi, wrapped per face so no face spans the seam;
    v = height / circumference, so texels stay square); caps (|n_z| > 0.8) and parts outside the
    body `radius` (the mug's handle) use the box projection of the other families: each face is
    projected along its dominant normal axis. Coordinates are scaled by the object's largest
    extent (revolved: circumference), so one texture tile wraps the object about once.
    """
    v = np.asarray(mesh.vertices, np.float64)
    tri = v[mesh.faces]  # (F, 3, 3)
    n = np.asarray(mesh.face_normals)
    r_axis = np.linalg.norm(v[:, :2], axis=1).max() if radius is None else radius
    # one scale for every face: the largest extent, or a revolved body's circumference (so the
    # planar caps and the handle get the texel density of the cylindrical body)
    size = 2 * np.pi * r_axis if family in REVOLVED else float(np.ptp(v, axis=0).max())
    axis = np.abs(n).argmax(1)  # 0: x faces use (y, z), 1: y faces (x, z), 2: z faces (x, y)
    others = np.array([[1, 2], [0, 2], [0, 1]])[axis]
    uv = np.take_along_axis((tri - v.min(0)) / size, others[:, None, :].repeat(3, axis=1), axis=2)
    if family not in REVOLVED:
        return uv
    u = (np.arctan2(tri[..., 1], tri[..., 0]) / (2 * np.pi)) % 1.0
    wrap = (u.max(1) - u.min(1)) > 0.5
    u[wrap] = np.where(u[wrap] < 0.5, u[wrap] + 1.0, u[wrap])
    h = (tri[..., 2] - v[:, 2].min()) / (2 * np.pi * r_axis)
    body = (np.abs(n[:, 2]) <= 0.8) & (np.linalg.norm(tri.mean(1)[:, :2], axis=1) <= r_axis * 1.01)
    uv[body] = np.stack([u, h], axis=-1)[body]
    return uv


# ---- files ------------------------------------------------------------------------------------


def _fixed(values, digits: int) -> str:
    """Numbers at `digits` decimals, with no "-0.000": a value that rounds to zero has a sign that
    the last bit of the arithmetic decides, and that differs between CPUs (SIMD code paths), which
    would change the bytes that the manifest pins."""
    return " ".join(f"{round(float(v), digits) + 0.0:.{digits}f}" for v in values)


def write_obj(mesh: trimesh.Trimesh, path: str | Path) -> None:
    """Deterministic OBJ (v, vt, vn, f v/vt/vn) with fixed float formatting.

    Texture coordinates are the per-corner `mesh.metadata["corner_uv"]` where present (procedural
    objects: seams only where the texture needs them), else the per-vertex `mesh.visual.uv`.
    Positions stay shared, so the OBJ is as watertight as the mesh.
    """
    corner = mesh.metadata.get("corner_uv")
    lines = ["# SynthHands toolkit procedural object, metres, origin at the centre of mass"]
    lines += ["v " + _fixed(p, 6) for p in mesh.vertices]
    lines += ["vn " + _fixed(n, 5) for n in mesh.vertex_normals]
    if corner is not None and np.shape(corner) == (len(mesh.faces), 3, 2):
        lines += ["vt " + _fixed(t, 6) for t in np.asarray(corner).reshape(-1, 2)]
        lines += [
            "f " + " ".join(f"{i + 1}/{3 * k + c + 1}/{i + 1}" for c, i in enumerate(f))
            for k, f in enumerate(mesh.faces)
        ]
    else:
        lines += ["vt " + _fixed(t, 6) for t in np.asarray(mesh.visual.uv)]
        lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in f) for f in mesh.faces]
    Path(path).write_text("\n".join(lines) + "\n")


def write_object(dest: str | Path, *, seed: int, family: str, **params) -> None:
    """Generator behind `object/<family>` manifest entries: one sampled instance as OBJ."""
    write_obj(make_object(family, params or None, seed=seed), dest)


def load_mesh(path: str | Path, units: str = "m") -> trimesh.Trimesh:
    """A user mesh (OBJ, PLY, GLB/GLTF, USD/USDA/USDC) as one mesh in metres.

    units: the file's length unit (m, cm, mm, in). UVs are kept where the file has them, else made
    with `uv_map`. Raises ValueError naming the file when it cannot be read or is empty.
    """
    path = Path(path)
    if units not in UNITS:
        raise ValueError(f"{path}: units {units!r} is not one of {', '.join(UNITS)}")
    if not path.is_file():
        raise ValueError(f"{path}: mesh file not found")
    ext = path.suffix.lower()
    if ext in (".usd", ".usda", ".usdc", ".usdz"):
        mesh, per_unit = _load_usd(path)
        if abs(per_unit - UNITS[units]) > 1e-9:
            raise ValueError(f"{path}: declared units {units!r} but the stage says metersPerUnit={per_unit}")
    elif ext in (".obj", ".ply", ".glb", ".gltf", ".stl", ".off"):
        try:
            loaded = trimesh.load(path, force="mesh", process=False)
        except Exception as err:  # trimesh raises many types for broken files
            raise ValueError(f"{path}: cannot read mesh: {err}") from err
        mesh = loaded
    else:
        raise ValueError(f"{path}: unsupported mesh format {ext!r} (OBJ, PLY, GLB, GLTF, STL, OFF, USD)")
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"{path}: no triangles in the file")
    if not np.isfinite(mesh.vertices).all():
        raise ValueError(f"{path}: non-finite vertex coordinates")
    mesh.apply_scale(UNITS[units])
    uv = getattr(mesh.visual, "uv", None)
    if uv is None or len(uv) != len(mesh.vertices):
        mesh.visual = trimesh.visual.TextureVisuals(uv=uv_map(mesh.vertices - mesh.vertices.mean(axis=0)))
    return mesh


def _load_usd(path: Path) -> tuple[trimesh.Trimesh, float]:
    """All UsdGeom.Mesh prims of a stage (world transforms applied, polygons fanned) in stage units,
    and the stage's metersPerUnit."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    if stage is None:
        raise ValueError(f"{path}: cannot open USD stage")
    scale = UsdGeom.GetStageMetersPerUnit(stage)
    parts = []
    for prim in stage.Traverse():
        if not prim.IsA(UsdGeom.Mesh):
            continue
        geom = UsdGeom.Mesh(prim)
        pts = np.asarray(geom.GetPointsAttr().Get(), dtype=np.float64)
        counts = np.asarray(geom.GetFaceVertexCountsAttr().Get())
        idx = np.asarray(geom.GetFaceVertexIndicesAttr().Get())
        xf = np.asarray(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default())).T
        pts = pts @ xf[:3, :3].T + xf[:3, 3]
        faces, start = [], 0
        for n in counts:
            faces += [(idx[start], idx[start + k], idx[start + k + 1]) for k in range(1, n - 1)]
            start += n
        parts.append(trimesh.Trimesh(pts, np.asarray(faces), process=False))
    if not parts:
        raise ValueError(f"{path}: no UsdGeom.Mesh in the stage")
    return trimesh.util.concatenate(parts), float(scale)


def load_asset(store, asset_id: str) -> trimesh.Trimesh:
    """An `object/...` asset of a store as a mesh in metres (user meshes scaled by their declared units)."""
    entry = store.entry(asset_id)
    if entry.kind != "object":
        raise ValueError(f"{asset_id}: not an object asset (kind {entry.kind})")
    units = entry.source.units or "m"
    return load_mesh(store.path(asset_id), units=units)
