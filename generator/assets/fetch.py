"""Fetching npm package files with the standard library: registry metadata -> tarball -> files.

The tarball is streamed to a temporary file while hashing; only when its sha256 equals the pin is
anything extracted. Extraction reads only the requested members, refuses any member whose name
would leave the target folder (absolute, `..`, links) and writes each file to a temporary name that
is renamed after its own hash matches.
"""

from __future__ import annotations

import hashlib
import json
import os
import posixpath
import shutil
import tarfile
import tempfile
import urllib.parse
import urllib.request
from pathlib import Path

REGISTRY = "https://registry.npmjs.org"
_CHUNK = 1 << 20


class AssetError(RuntimeError):
    """An asset could not be fetched, generated or verified; the message names the asset."""


def sha256_file(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(_CHUNK), b""):
            h.update(chunk)
    return h.hexdigest()


def tarball_url(package: str, version: str, registry: str = REGISTRY) -> str:
    """Look the tarball URL up in the registry metadata of `package@version`."""
    # scoped names keep their @ and encode the slash: /@scope%2Fname/version
    url = f"{registry}/{urllib.parse.quote(package, safe='@')}/{urllib.parse.quote(version)}"
    try:
        with urllib.request.urlopen(url, timeout=60) as resp:
            meta = json.load(resp)
    except OSError as err:
        raise AssetError(f"npm {package}@{version}: registry metadata {url} unreachable: {err}") from err
    try:
        return meta["dist"]["tarball"]
    except (KeyError, TypeError):
        raise AssetError(f"npm {package}@{version}: no dist.tarball in {url}") from None


def download(url: str, dest: Path, expected_sha256: str, label: str) -> Path:
    """Stream `url` to `dest` (via a temporary name); error naming `label` and both hashes on mismatch."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=dest.name + ".", suffix=".part", dir=dest.parent)
    h = hashlib.sha256()
    try:
        with os.fdopen(fd, "wb") as out:
            if url.startswith(("http://", "https://")):
                with urllib.request.urlopen(url, timeout=120) as resp:
                    for chunk in iter(lambda: resp.read(_CHUNK), b""):
                        h.update(chunk)
                        out.write(chunk)
            else:  # a local tarball (tests, offline mirrors)
                local = url[len("file://") :] if url.startswith("file://") else url
                with open(local, "rb") as src:
                    for chunk in iter(lambda: src.read(_CHUNK), b""):
                        h.update(chunk)
                        out.write(chunk)
        got = h.hexdigest()
        if got != expected_sha256:
            raise AssetError(f"{label}: sha256 mismatch for {url}: expected {expected_sha256}, got {got}")
        os.replace(tmp, dest)
        return dest
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise AssetError(f"{label}: download of {url} failed: {err}") from err
        raise


def safe_member_name(name: str, label: str) -> str:
    """Normalised member name; refuses names that would leave the extraction folder."""
    norm = posixpath.normpath(name.replace("\\", "/"))
    if name.startswith(("/", "\\")) or norm == ".." or norm.startswith("../") or ":" in norm.split("/")[0]:
        raise AssetError(f"{label}: archive entry {name!r} would leave the target folder; refused")
    return norm


def extract_member(tarball: Path, member: str, dest: Path, expected_sha256: str | None, label: str) -> str:
    """Extract one regular-file member of `tarball` to `dest` via a temporary name.

    Every member name in the archive is checked (a tarball holding an escaping entry is refused as
    a whole). Returns the sha256 of the extracted file; raises on mismatch and leaves no file.
    """
    want = safe_member_name(member, label)
    try:
        tar = tarfile.open(tarball, "r:*")
    except (tarfile.TarError, OSError) as err:
        raise AssetError(f"{label}: {tarball} is not a readable tarball: {err}") from err
    with tar:
        found = None
        for info in tar:
            norm = safe_member_name(info.name, label)
            if info.issym() or info.islnk():
                target = posixpath.normpath(posixpath.join(posixpath.dirname(norm), info.linkname))
                if info.linkname.startswith("/") or target.startswith("../") or target == "..":
                    raise AssetError(
                        f"{label}: archive link {info.name!r} -> {info.linkname!r} leaves the target"
                    )
            if norm == want and found is None:
                found = info
        if found is None:
            raise AssetError(f"{label}: {member!r} not found in {tarball.name}")
        if not found.isfile():
            raise AssetError(f"{label}: {member!r} in {tarball.name} is not a regular file")
        src = tar.extractfile(found)
        return _write_checked(src, dest, expected_sha256, label)


def _write_checked(src, dest: Path, expected_sha256: str | None, label: str) -> str:
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=dest.name + ".", suffix=".part", dir=dest.parent)
    try:
        h = hashlib.sha256()
        with os.fdopen(fd, "wb") as out:
            for chunk in iter(lambda: src.read(_CHUNK), b""):
                h.update(chunk)
                out.write(chunk)
        got = h.hexdigest()
        if expected_sha256 is not None and got != expected_sha256:
            raise AssetError(f"{label}: sha256 mismatch: expected {expected_sha256}, got {got}")
        os.replace(tmp, dest)
        return got
    finally:
        Path(tmp).unlink(missing_ok=True)


def copy_checked(src_path: Path, dest: Path, expected_sha256: str | None, label: str) -> str:
    """Copy a local file into the cache with the same temporary-name and hash discipline."""
    if not Path(src_path).is_file():
        raise AssetError(f"{label}: source file {src_path} not found")
    with open(src_path, "rb") as src:
        return _write_checked(src, dest, expected_sha256, label)


def remove_tree(path: Path) -> None:
    if path.is_dir():
        shutil.rmtree(path)
    elif path.exists():
        path.unlink()


def tree_sha256(path: Path) -> str:
    """sha256 of a file, or of a folder's sorted `relative/name sha256` lines."""
    path = Path(path)
    if path.is_file():
        return sha256_file(path)
    lines = [
        f"{p.relative_to(path).as_posix()} {sha256_file(p)}\n" for p in sorted(path.rglob("*")) if p.is_file()
    ]
    return hashlib.sha256("".join(lines).encode()).hexdigest()


def place_folder(folder: Path, dest: Path, sha: str, *, replace: bool = False) -> str:
    """Rename a finished folder asset into place and return the hash of what is there.

    If `dest` already exists (a concurrent build of the same cache finished first) it is kept,
    unless `replace`, so the recorded hash always describes the files on disk.
    """
    if dest.exists() and not replace:
        return tree_sha256(dest)
    if dest.exists():
        remove_tree(dest)
    try:
        os.replace(folder, dest)
    except OSError:
        if not dest.is_dir():
            raise
        return tree_sha256(dest)
    return sha
