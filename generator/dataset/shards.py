"""Shard files of a data set: atomic, byte-deterministic WebDataset tars with sidecars.

Layout of a data set folder (docs/dataset_format.md):

    manifest.json                 every finished shard, the resolved config, the seed
    shards/{name}.tar             composited samples (color, color_on_depth, depth, mask .png + json)
    shards/{name}.tar.json        sidecar: {"name", "samples", "sha256", "keys", "sample_sha256", "size"}
    raw/{name}.tar (+ .tar.json)  optional raw render layers (layers.npz + json)

A shard is written to `.{name}.tar.partial` in the same folder, fsynced, hashed and renamed; the
sidecar is written after the rename (temp + rename too), so "tar and sidecar both there, sizes
agreeing" means finished. Tar headers carry fixed mtime/uid/gid/names and members go in the order
written (within a sample: sorted by extension), so the same samples give the same bytes.

Every file of a data set is written with mode 0644 (`FILE_MODE`): a data set on a shared cluster
file system is readable by the other users. `write_manifest` holds an exclusive lock on
`manifest.json.lock` while it collects the finished shards and replaces the manifest, so `--shard
I/N` jobs that finish at the same time never drop each other's shards.

Reading: `iter_samples` / `iter_tar` stream samples in order; `IndexedShards` indexes the member
offsets once and reads any sample by seeking (the training loaders' random access).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import os
import re
import tarfile
import tempfile
from collections.abc import Iterator
from pathlib import Path

from generator.dataset.annotation import toolkit_version
from generator.dataset.codec import SampleError, check_key, decode_any, split_member

MTIME = 0
"""mtime of every tar member (fixed so that shard bytes depend only on the samples)."""
FILE_MODE = 0o644
"""Mode of every shard, sidecar and manifest file."""

SHARD_NAME = re.compile(r"^[A-Za-z0-9_-]+$")
SHARDS_DIR, RAW_DIR, MANIFEST = "shards", "raw", "manifest.json"
LOCK = "manifest.json.lock"
FORMAT = "synthhands-shards"
FORMAT_VERSION = 1
_MANIFEST_RESERVED = {
    "format",
    "format_version",
    "version",
    "config",
    "seed",
    "shards",
    "raw_shards",
    "samples",
}


class ShardError(ValueError):
    """A shard, sidecar or manifest is missing, broken or inconsistent; the message names the file."""


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):  # not every filesystem lets a folder be opened
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_json_atomic(path: str | Path, data, *, indent: int | None = None) -> None:
    """Write JSON to a unique `.{name}.*.partial`, fsync, rename over `path`; nothing left on error.

    The temp name is unique, so processes writing the same file at once (the manifest of
    `--shard I/N` jobs) never write into one temp file; the last rename wins.
    """
    path = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    tmp = Path(tmp_name)
    try:
        os.fchmod(fd, FILE_MODE)  # mkstemp creates 0600
        with os.fdopen(fd, "w") as f:
            json.dump(data, f, sort_keys=True, indent=indent, allow_nan=False)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except (TypeError, ValueError) as err:  # a numpy value or NaN in the data
        tmp.unlink(missing_ok=True)
        raise ShardError(f"{path}: cannot write as JSON: {err}") from err
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


class _HashingFile:
    """Write-only file wrapper that hashes and counts what passes through (tarfile writes here)."""

    def __init__(self, f):
        self.f, self.sha, self.size = f, hashlib.sha256(), 0

    def write(self, data) -> int:
        self.sha.update(data)
        self.size += len(data)
        return self.f.write(data)

    def tell(self) -> int:
        return self.size

    def flush(self) -> None:
        self.f.flush()


class ShardWriter:
    """Write one shard atomically: `with ShardWriter(dir, name) as w: w.write(sample)`.

    sample: webdataset dict {"__key__": key, ext: bytes, ...} (see `sample_codec.encode_sample`).
    On a clean exit the shard is `dir/{name}.tar` plus its sidecar; on an exception nothing of it
    is left (an older finished shard of the same name is left untouched).
    """

    def __init__(self, directory: str | Path, name: str):
        if not SHARD_NAME.match(name):
            raise ShardError(f"shard name {name!r} is invalid: use [A-Za-z0-9_-] only")
        self.dir = Path(directory)
        self.name = name
        self.path = self.dir / f"{name}.tar"
        self.sidecar_path = self.dir / f"{name}.tar.json"
        self.tmp_path = self.dir / f".{name}.tar.partial"
        self.keys: list[str] = []
        self.sample_sha256: list[str] = []
        self._seen: set[str] = set()
        self._file = self._hashing = self._tar = None
        self.sidecar: dict | None = None

    def __enter__(self) -> ShardWriter:
        self.dir.mkdir(parents=True, exist_ok=True)
        self._file = open(self.tmp_path, "wb")  # noqa: SIM115 - closed in close()/abort()
        os.fchmod(self._file.fileno(), FILE_MODE)
        self._hashing = _HashingFile(self._file)
        self._tar = tarfile.open(fileobj=self._hashing, mode="w", format=tarfile.PAX_FORMAT)
        return self

    def write(self, sample: dict) -> None:
        """Append one sample; its entries go in sorted extension order."""
        if self._tar is None:
            raise ShardError(f"{self.path}: write() outside `with ShardWriter(...)`")
        key = check_key(sample.get("__key__"))
        if key in self._seen:
            raise ShardError(f"{self.path}: sample key {key!r} written twice")
        exts = sorted(e for e in sample if not e.startswith("__"))
        if not exts:
            raise SampleError(f"{key}: sample has no entries")
        digest = hashlib.sha256()
        for ext in exts:
            data = sample[ext]
            if isinstance(data, str):
                data = data.encode()
            if not isinstance(data, bytes | bytearray) or "/" in ext or not ext or ext.startswith("."):
                raise SampleError(f"{key}: entry {ext!r} must have a plain extension and bytes")
            self._add(f"{key}.{ext}", bytes(data))
            digest.update(f"{ext}\0{len(data)}\0".encode())
            digest.update(data)
        self._seen.add(key)
        self.keys.append(key)
        self.sample_sha256.append(digest.hexdigest())

    def _add(self, name: str, data: bytes) -> None:
        info = tarfile.TarInfo(name)
        info.size, info.mtime, info.mode = len(data), MTIME, 0o644
        info.uid = info.gid = 0
        info.uname = info.gname = ""
        self._tar.addfile(info, io.BytesIO(data))

    def close(self) -> dict:
        """Finish: end-of-archive, fsync, rename to `{name}.tar`, write the sidecar. Returns it."""
        self._tar.close()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        sidecar = {
            "name": self.path.name,
            "samples": len(self.keys),
            "sha256": self._hashing.sha.hexdigest(),
            "size": self._hashing.size,
            "keys": self.keys,
            "sample_sha256": self.sample_sha256,
        }
        if os.path.getsize(self.tmp_path) != sidecar["size"]:
            raise ShardError(f"{self.tmp_path}: size on disk differs from the bytes written")
        # a stale sidecar must never describe the new tar, even for an instant
        self.sidecar_path.unlink(missing_ok=True)
        os.replace(self.tmp_path, self.path)
        write_json_atomic(self.sidecar_path, sidecar)
        self._tar = None
        self.sidecar = sidecar
        return sidecar

    def abort(self) -> None:
        """Drop everything written so far (the temp file); a finished older shard stays."""
        for closer in (self._tar, self._file):
            with contextlib.suppress(Exception):
                if closer is not None:
                    closer.close()
        self._tar = None
        self.tmp_path.unlink(missing_ok=True)

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()
            return
        try:
            self.close()
        except BaseException:
            self.abort()  # write_json_atomic removes its own temp file
            raise


# ---------------------------------------------------------------- finished shards


def read_sidecar(path: str | Path) -> dict:
    """Load and check a sidecar `{name}.tar.json`; ShardError naming the file if broken."""
    path = Path(path)
    try:
        side = json.loads(path.read_text())
    except FileNotFoundError as err:
        raise ShardError(f"{path}: sidecar missing") from err
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ShardError(f"{path}: sidecar is not valid JSON: {err}") from err
    need = {"name": str, "samples": int, "sha256": str, "size": int, "keys": list}
    for field, tp in need.items():
        if not isinstance(side, dict) or not isinstance(side.get(field), tp):
            raise ShardError(f"{path}: sidecar field {field!r} missing or not {tp.__name__}")
    if side["name"] != path.name[: -len(".json")]:
        raise ShardError(f"{path}: sidecar names {side['name']!r}, expected {path.name[: -len('.json')]!r}")
    if len(side["keys"]) != side["samples"]:
        raise ShardError(f"{path}: {len(side['keys'])} keys but samples={side['samples']}")
    return side


def completed_shards(directory: str | Path) -> dict[str, dict]:
    """{name: sidecar} of the finished shards in `directory` (tar + valid sidecar, sizes agree)."""
    directory = Path(directory)
    out = {}
    if not directory.is_dir():
        return out
    for side_path in sorted(directory.glob("*.tar.json")):
        if side_path.name.startswith("."):
            continue
        tar = side_path.with_name(side_path.name[: -len(".json")])
        try:
            side = read_sidecar(side_path)
        except ShardError:
            continue
        if tar.is_file() and tar.stat().st_size == side["size"]:
            out[tar.name[: -len(".tar")]] = side
    return out


def _shard_of_file(name: str) -> str | None:
    """The shard a file of a shard folder belongs to: `{s}.tar`, `{s}.tar.json`, `.{s}.tar*.partial`."""
    if name.startswith(".") and name.endswith(".partial"):
        name = name[1:]
    shard, dot, _ = name.partition(".tar")
    return shard if dot and shard else None


def remove_partials(directory: str | Path, names=None) -> list[Path]:
    """Delete what an interrupted writer can leave: `.*.partial` temps, tars without a valid
    sidecar (renamed but not yet recorded; rebuilt on resume) and sidecars without their tar.

    names: only touch the files of these shards. Runs that share a folder (`--shard I/N` jobs of
    one build) must pass their own shards, or one job deletes another's temp file mid-write.
    Returns the removed paths.
    """
    directory = Path(directory)
    if not directory.is_dir():
        return []
    only = None if names is None else set(names)
    done = completed_shards(directory)
    removed = []
    for p in sorted(directory.iterdir()):
        shard = _shard_of_file(p.name)
        if only is not None and shard not in only:
            continue
        partial = p.name.startswith(".") and p.name.endswith(".partial")
        orphan = p.name.endswith(".tar") and not p.name.startswith(".") and p.name[: -len(".tar")] not in done
        stale_sidecar = p.name.endswith(".tar.json") and p.name[: -len(".tar.json")] not in done
        if p.is_file() and (partial or orphan or stale_sidecar):
            p.unlink()
            removed.append(p)
    return removed


# ---------------------------------------------------------------- manifest


def _manifest_entry(side: dict) -> dict:
    return {k: side[k] for k in ("name", "samples", "sha256", "size")}


def write_manifest(root: str | Path, config: dict, seed: int, extra=None) -> dict:
    """Aggregate the finished shards of `root/shards` (and `root/raw`) into `root/manifest.json`.

    config: the resolved build config (plain dict); seed: the build seed; extra: more top-level
    fields (for example versions, timings), which must not shadow the reserved ones: a dict, or a
    function of the finished shards' names that returns one (evaluated under the manifest lock,
    so a field like "complete" describes exactly the shards listed).
    """
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    with _manifest_lock(root):
        done = completed_shards(root / SHARDS_DIR)
        fields = dict((extra(set(done)) if callable(extra) else extra) or {})
        clash = sorted(_MANIFEST_RESERVED & set(fields))
        if clash:
            raise ShardError(f"manifest extra fields {clash} clash with reserved manifest fields")
        shards = [_manifest_entry(s) for s in done.values()]
        manifest = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "version": toolkit_version(),
            "config": config,
            "seed": int(seed),
            "samples": sum(s["samples"] for s in shards),
            "shards": shards,
            "raw_shards": [_manifest_entry(s) for s in completed_shards(root / RAW_DIR).values()],
            **fields,
        }
        write_json_atomic(root / MANIFEST, manifest, indent=1)
    return manifest


@contextlib.contextmanager
def _manifest_lock(root: Path):
    """Exclusive POSIX lock on `root/manifest.json.lock` (works across machines on NFS and Lustre,
    where flock may not); released when the process dies, so a killed job never blocks others."""
    fd = os.open(root / LOCK, os.O_RDWR | os.O_CREAT, FILE_MODE)
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


def read_manifest(root: str | Path) -> dict:
    """Load `root/manifest.json`; ShardError naming the file when missing or malformed."""
    path = Path(root) / MANIFEST
    try:
        manifest = json.loads(path.read_text())
    except FileNotFoundError as err:
        raise ShardError(f"{path}: not found (is {root} a data set folder?)") from err
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ShardError(f"{path}: not valid JSON: {err}") from err
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise ShardError(f"{path}: not a {FORMAT} manifest (field 'format')")
    for field in ("shards", "raw_shards"):
        entries = manifest.get(field)
        if not isinstance(entries, list) or not all(isinstance(e, dict) and "name" in e for e in entries):
            raise ShardError(f"{path}: field {field!r} must be a list of shard entries")
    return manifest


# ---------------------------------------------------------------- reading


def iter_tar(path: str | Path) -> Iterator[dict]:
    """Raw samples of one tar in order: {"__key__", "__shard__", ext: bytes}.

    Consecutive members with the same key form one sample (as webdataset groups them).
    """
    path = Path(path)
    current: dict | None = None
    try:
        with open(path, "rb") as f, tarfile.open(fileobj=f, mode="r:") as tar:
            for member in tar:
                if not member.isfile():
                    raise ShardError(f"{path}: member {member.name!r} is not a regular file")
                key, ext = split_member(member.name)
                if current is not None and current["__key__"] != key:
                    yield current
                    current = None
                if current is None:
                    current = {"__key__": key, "__shard__": str(path)}
                if ext in current:
                    raise ShardError(f"{path}: sample {key!r} has entry {ext!r} twice")
                current[ext] = tar.extractfile(member).read()
            _check_end(f, tar.offset, path, current and current["__key__"])
    except (tarfile.TarError, EOFError, OSError) as err:
        at = f" in sample {current['__key__']!r}" if current else ""
        raise ShardError(f"{path}: unreadable tar{at}: {err}") from err
    except SampleError as err:
        raise ShardError(f"{path}: {err}") from err
    if current is not None:
        yield current


def _check_end(f, offset: int, path: Path, last_key: str | None) -> None:
    """ShardError unless the tar ends whole: tarfile's iteration stops silently at a damaged header
    after the first one, and at the end of a file cut short at (or inside) a member's header, with
    `offset` there. A whole tar has its end-of-archive marker there (two zero blocks) and nothing
    but zeros after it."""
    f.seek(offset)
    tail = 0
    at = f" (last sample read: {last_key!r})" if last_key else ""
    while block := f.read(1 << 20):
        if block.count(0) != len(block):
            raise ShardError(f"{path}: unreadable tar: a damaged member header at byte {offset}{at}")
        tail += len(block)
    if tail < 2 * tarfile.BLOCKSIZE:
        raise ShardError(f"{path}: unreadable tar: cut short at byte {offset}, no end-of-archive marker{at}")


def shard_paths(root: str | Path, kind: str = "shards") -> list[Path]:
    """Tar paths of a data set in manifest order; kind 'shards' (composited) or 'raw'."""
    if kind not in ("shards", "raw"):
        raise ValueError(f"kind must be 'shards' or 'raw', got {kind!r}")
    manifest = read_manifest(root)
    entries = manifest["shards"] if kind == "shards" else manifest["raw_shards"]
    return [Path(root) / (SHARDS_DIR if kind == "shards" else RAW_DIR) / e["name"] for e in entries]


def iter_samples(root_or_tar: str | Path, decode: bool = True, kind: str = "shards") -> Iterator:
    """Every sample of a data set folder (manifest order) or of one tar file.

    decode=False: raw dicts {"__key__", "__shard__", ext: bytes};
    decode=True:  (key, images or layers dict, annotation dict) tuples.
    """
    p = Path(root_or_tar)
    if p.is_file():
        paths, sizes = [p], [None]
    else:
        entries = read_manifest(p)["shards" if kind == "shards" else "raw_shards"]
        paths, sizes = shard_paths(p, kind), [e.get("size") for e in entries]
    for path, size in zip(paths, sizes):
        if not path.is_file():
            raise ShardError(f"{path}: shard listed in the manifest is missing")
        if size is not None and path.stat().st_size != size:
            # a cheap guard: a cut-off shard must not pass for a shorter one (validate re-hashes)
            raise ShardError(f"{path}: {path.stat().st_size} bytes, the manifest says {size} (truncated?)")
        for raw in iter_tar(path):
            if decode:
                images, ann = decode_any(raw)
                yield raw["__key__"], images, ann
            else:
                yield raw


def find_sample(root: str | Path, key: str, kind: str = "shards") -> dict:
    """The raw dict of the sample `key`, looked up through the sidecars' key lists."""
    check_key(key)
    for path in shard_paths(root, kind):
        side = read_sidecar(path.with_name(path.name + ".json"))
        if key in side["keys"]:
            for raw in iter_tar(path):
                if raw["__key__"] == key:
                    return raw
            raise ShardError(f"{path}: sidecar lists {key!r} but the tar does not hold it")
    raise ShardError(f"{root}: no sample with key {key!r} in {kind}/")


class IndexedShards:
    """Random access to the samples of a data set: member offsets indexed once, samples read by
    seeking, so a DataLoader worker reads only the samples it is given.

    kind "shards" (composited samples) or "raw" (raw render layers). `raw(i)` -> the webdataset
    dict {"__key__", ext: bytes} of sample i; decode it with `generator.dataset.codec.decode_any`.
    File handles are per process (fork-safe); the object pickles without them.
    """

    def __init__(self, root: str | Path, kind: str = "shards"):
        self.root = Path(root)
        self.kind = kind
        manifest = read_manifest(self.root)
        entries = manifest["shards" if kind == "shards" else "raw_shards"]
        if not entries:
            raise ShardError(f"{self.root / MANIFEST}: lists no {kind} (is it a raw-layer build?)")
        self.manifest = manifest
        self.samples: list[tuple[Path, str, dict[str, tuple[int, int]]]] = []
        for path, entry in zip(shard_paths(self.root, kind), entries):
            found = self._index(path)
            if "samples" in entry and len(found) != entry["samples"]:
                raise ShardError(f"{path}: {len(found)} samples, the manifest says {entry['samples']}")
            self.samples += found
        self._files: dict[Path, object] = {}
        self._pid = None

    @staticmethod
    def _index(path: Path) -> list[tuple[Path, str, dict[str, tuple[int, int]]]]:
        if not path.is_file():
            raise ShardError(f"{path}: shard listed in the manifest is missing")
        entries: dict[str, dict[str, tuple[int, int]]] = {}
        key = None
        try:
            with open(path, "rb") as f, tarfile.open(fileobj=f, mode="r:") as tar:
                for m in tar:
                    if not m.isfile():
                        raise ShardError(f"{path}: member {m.name!r} is not a regular file")
                    key, ext = split_member(m.name)
                    entries.setdefault(key, {})[ext] = (m.offset_data, m.size)
                _check_end(f, tar.offset, path, key)
        except (tarfile.TarError, OSError) as err:
            raise ShardError(f"{path}: not a readable tar: {err}") from err
        except SampleError as err:
            raise ShardError(f"{path}: {err}") from err
        return [(path, key, exts) for key, exts in entries.items()]

    def __len__(self) -> int:
        return len(self.samples)

    def where(self, i: int) -> str:
        """`{tar}:{key}` of sample i, for error messages."""
        path, key, _ = self.samples[i]
        return f"{path}:{key}"

    def raw(self, i: int) -> dict:
        """Sample i as {"__key__": key, "__shard__": tar path, ext: bytes}."""
        if self._pid != os.getpid():
            self._files, self._pid = {}, os.getpid()
        path, key, exts = self.samples[i]
        f = self._files.get(path)
        if f is None:
            f = self._files[path] = open(path, "rb")  # noqa: SIM115 - kept open for the worker's life
        out: dict = {"__key__": key, "__shard__": str(path)}
        for ext, (offset, size) in exts.items():
            f.seek(offset)
            data = f.read(size)
            if len(data) != size:
                raise ShardError(f"{path}: sample {key!r} entry {ext!r} is cut off (truncated tar?)")
            out[ext] = data
        return out

    def __getstate__(self):  # open files do not cross process boundaries
        state = dict(self.__dict__)
        state["_files"], state["_pid"] = {}, None
        return state
