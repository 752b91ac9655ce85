"""The asset manifest: every asset with its id, kind, source, sha256, licence and attribution.

`assets_manifest.yaml` (repo root) is read with the project's one config system
(`generator.config.from_dict`, strict keys, choices). Errors are `ManifestError` and name the entry
(index and id) and the field. Besides explicit entries the manifest holds *banks*, which expand into
many entries: the procedural background bank (its size is a build setting: `default` or `full`)
and user folders (captured backgrounds, texture images).

Layout of the cache: an asset `kind/name` lives at `<cache>/kind/name<ext>`, where the extension is
fixed per kind (`FILE_EXT`); a background is a folder holding `color.png`, `depth.png` and
`intrinsics.json`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from generator.config import ConfigError, from_dict, to_dict

KINDS = ("hand", "skin", "object", "texture", "background", "hdri", "motion")
SOURCE_TYPES = ("npm", "procedural", "bpy", "skimage", "user")
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
# kind -> file extension in the cache ("" = a folder); a user object keeps its own extension
FILE_EXT = {
    "hand": ".glb",
    "skin": ".png",
    "object": ".obj",
    "texture": ".png",
    "background": "",
    "hdri": ".exr",
    "motion": ".js",
}
_ID_RE = re.compile(r"^[a-z]+/[a-z0-9][a-z0-9_.-]*$")
_SHA_RE = re.compile(r"^[0-9a-f]{64}$")
DEFAULT_MANIFEST = Path(__file__).resolve().parents[2] / "assets_manifest.yaml"


class ManifestError(ValueError):
    """The manifest is wrong; the message names the file, the entry and the field."""


@dataclass
class Source:
    """Where an asset comes from. Which fields are needed depends on `type`."""

    type: str = field(metadata=dict(choices=SOURCE_TYPES))
    """npm (registry tarball), procedural (seeded generator), bpy (bpy wheel datafiles),
    skimage (scikit-image wheel data), user (a local file or folder)."""
    package: str | None = None
    """npm: package name, e.g. @webxr-input-profiles/assets."""
    version: str | None = None
    """npm: exact package version."""
    path: str | None = None
    """npm: path inside the tarball; bpy: path under DATAFILES; skimage: file name; user: a path
    (relative paths are relative to the manifest file)."""
    tarball_sha256: str | None = None
    """npm: sha256 of the package tarball (checked before anything is extracted)."""
    generator: str | None = None
    """procedural: generator name (texture, skin, object, background)."""
    params: dict[str, Any] = field(default_factory=dict)
    """procedural: generator parameters."""
    seed: int | None = None
    """procedural: the seed."""
    units: str | None = field(default=None, metadata=dict(choices=tuple(UNITS)))
    """user objects: length unit of the file (m, cm, mm, in); the store converts to metres."""

    _needs = {
        "npm": ("package", "version", "path", "tarball_sha256"),
        "procedural": ("generator", "seed"),
        "bpy": ("path",),
        "skimage": ("path",),
        "user": ("path",),
    }

    def __post_init__(self):
        for name in self._needs[self.type]:
            if getattr(self, name) is None:
                raise ConfigError(f"source.{name}: required for a source of type {self.type!r}")
        if self.tarball_sha256 is not None and not _SHA_RE.match(self.tarball_sha256):
            raise ConfigError("source.tarball_sha256: expected 64 lowercase hex digits")


@dataclass
class Entry:
    """One asset."""

    id: str
    """kind/name, lowercase, e.g. texture/wood-003."""
    kind: str = field(metadata=dict(choices=KINDS))
    source: Source
    licence: str
    attribution: str
    sha256: str | None = None
    """sha256 of the file (a folder: of its sorted `name sha256` lines). null only with pin: build."""
    pin: str = field(default="manifest", metadata=dict(choices=("manifest", "build")))
    """manifest: the sha256 above is checked on build and verify. build: not byte-deterministic
    across machines (Blender renders); the hash is recorded in the cache when built and verify
    checks against that record."""

    def __post_init__(self):
        if not _ID_RE.match(self.id):
            raise ConfigError(f"id: {self.id!r} is not kind/name (lowercase letters, digits, _ . -)")
        if self.id.split("/", 1)[0] != self.kind:
            raise ConfigError(f"id: {self.id!r} does not start with its kind {self.kind!r}")
        if self.sha256 is not None and not _SHA_RE.match(self.sha256):
            raise ConfigError("sha256: expected 64 lowercase hex digits")

    @property
    def name(self) -> str:
        return self.id.split("/", 1)[1]

    @property
    def relpath(self) -> str:
        """Path of the asset inside the cache."""
        ext = FILE_EXT[self.kind]
        if self.kind == "object" and self.source.type == "user":
            ext = Path(self.source.path).suffix.lower()
        return self.id + ext


@dataclass
class BackgroundBank:
    """Procedural RGB-D backgrounds rendered by Blender (blender_scenes/backgrounds.py)."""

    scenes: list[str]
    """Scene families, cycled over the bank: desk, kitchen, shelf, office, corridor."""
    seed: int
    default_count: int = field(default=20, metadata=dict(min=1, max=100000))
    """Bank size of `assets build` (keep it small: each is one Cycles render)."""
    full_count: int = field(default=10000, metadata=dict(min=1, max=1000000))
    """Bank size of `assets build --backgrounds full` (the paper used 10,000 real backgrounds)."""
    samples: int = field(default=4, metadata=dict(min=1, max=4096))
    """Cycles samples per pixel (denoised with OpenImageDenoise)."""
    licence: str = "CC0-1.0"
    attribution: str = ""

    def __post_init__(self):
        bad = sorted(set(self.scenes) - set(SCENE_FAMILIES))
        if bad or not self.scenes:
            raise ConfigError(f"scenes: {bad or 'empty'} (allowed: {', '.join(SCENE_FAMILIES)})")


SCENE_FAMILIES = ("desk", "kitchen", "shelf", "office", "corridor")


@dataclass
class UserFolder:
    """A folder of user assets that expands into entries (hashes recorded at build time)."""

    kind: str = field(metadata=dict(choices=("texture", "background")))
    path: str
    """texture: a folder of images (png, jpg); background: a folder of `*_color.png` +
    `*_depth.png` (uint16 mm) pairs and one `intrinsics.json` (`synthhands assets import-bag`
    writes one from a RealSense `.bag`)."""
    prefix: str = "user"
    """Name prefix of the expanded ids, e.g. texture/user-<stem>."""
    licence: str = "user-supplied"
    attribution: str = ""


@dataclass
class ManifestData:
    version: int = field(metadata=dict(min=1, max=1))
    assets: list[dict[str, Any]]
    background_bank: BackgroundBank | None = None
    user_folders: list[UserFolder] = field(default_factory=list)


@dataclass
class Manifest:
    """A validated manifest: explicit entries plus the background bank and user folders."""

    path: Path
    entries: dict[str, Entry]
    background_bank: BackgroundBank | None
    user_folders: list[UserFolder]

    def entry(self, asset_id: str) -> Entry:
        try:
            return self.entries[asset_id]
        except KeyError:
            raise KeyError(f"asset {asset_id!r} is not in the manifest {self.path}") from None

    def ids(self, kind: str | None = None) -> list[str]:
        if kind is not None and kind not in KINDS:
            raise ValueError(f"kind {kind!r} is not one of {', '.join(KINDS)}")
        return sorted(i for i, e in self.entries.items() if kind is None or e.kind == kind)

    def resolve(self, path: str) -> Path:
        """A user path from the manifest; relative paths are relative to the manifest's folder."""
        p = Path(path).expanduser()
        return p if p.is_absolute() else (self.path.parent / p)


def parse_manifest(data: Any, source: str = "<manifest>", *, require_pins: bool = True) -> Manifest:
    """Validate plain data (as read from YAML) into a `Manifest`.

    require_pins=False accepts entries without sha256 (while `--update-hashes` fills them in).
    """
    try:
        top = from_dict(ManifestData, data, source=source)
    except ConfigError as err:
        raise ManifestError(str(err)) from err
    entries: dict[str, Entry] = {}
    for i, raw in enumerate(top.assets):
        label = f"assets[{i}]"
        if isinstance(raw, dict) and isinstance(raw.get("id"), str):
            label += f" ({raw['id']})"
        try:
            entry = from_dict(Entry, raw, source=f"{source}: {label}")
        except ConfigError as err:
            raise ManifestError(_with_label(str(err), source, label)) from err
        if require_pins and entry.pin == "manifest" and entry.sha256 is None and entry.source.type != "user":
            raise ManifestError(
                f"{source}: {label}: sha256: missing (run `synthhands assets build --update-hashes`)"
            )
        if entry.id in entries:
            raise ManifestError(f"{source}: {label}: id: duplicate id {entry.id!r}")
        entries[entry.id] = entry
    return Manifest(Path(source), entries, top.background_bank, list(top.user_folders))


def _with_label(message: str, source: str, label: str) -> str:
    """Errors raised inside __post_init__ lack the entry label; add it where missing."""
    return message if label in message else f"{source}: {label}: {message}"


def load_manifest(path: str | Path | None = None, *, require_pins: bool = True) -> Manifest:
    """Read and validate a manifest (default: assets_manifest.yaml at the repo root)."""
    path = Path(path) if path is not None else DEFAULT_MANIFEST
    if not path.is_file():
        raise ManifestError(f"{path}: manifest file not found")
    try:
        # the C build of the *safe* loader (same semantics as yaml.safe_load, about 10x faster)
        data = yaml.load(path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as err:
        raise ManifestError(f"{path}: not valid YAML: {err}") from err
    manifest = parse_manifest(data, source=str(path), require_pins=require_pins)
    manifest.path = path.resolve()
    return manifest


HEADER = """\
# SynthHands toolkit asset manifest: every asset with id, kind, source, sha256, licence and attribution.
# Built into the cache by `synthhands assets build`, re-hashed by `synthhands assets verify`.
# Procedural entries are deterministic: regenerate their pins with `synthhands assets build --update-hashes`.
# Documentation: docs/assets.md
"""


def dump_manifest(data: dict, path: str | Path) -> None:
    """Write manifest data (plain dicts) to `path` atomically, validating it first."""
    parse_manifest(data, source=str(path), require_pins=False)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    text = HEADER + yaml.dump(data, Dumper=dumper, sort_keys=False, width=200, allow_unicode=True)
    tmp.write_text(text)
    tmp.replace(path)


def entry_to_dict(entry: Entry) -> dict:
    """An entry as compact plain data (None / empty fields left out)."""
    out = {}
    for key, value in to_dict(entry).items():
        if key == "source":
            value = {k: v for k, v in value.items() if v not in (None, {})}
        if value is None or (key == "pin" and value == "manifest"):
            continue
        out[key] = value
    return out
