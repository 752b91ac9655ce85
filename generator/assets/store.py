"""The asset cache: build (fetch + generate) what is missing, verify hashes, hand out paths.

Every file enters the cache under a temporary name and is renamed only after its sha256 matches
the manifest (or, for `pin: build` entries such as Blender renders, after it is recorded in
`<cache>/.hashes.json`). A mismatch raises `AssetError` naming the asset and both hashes, and
leaves no file behind.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

from generator.assets import fetch
from generator.assets.fetch import AssetError, place_folder, sha256_file, tree_sha256
from generator.assets.manifest import KINDS, Entry, Manifest, load_manifest

RECORD = ".hashes.json"


def default_cache_dir() -> Path:
    """$SYNTHHANDS_CACHE, else ~/.cache/synthhands/assets (XDG_CACHE_HOME respected)."""
    env = os.environ.get("SYNTHHANDS_CACHE")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "synthhands" / "assets"


class AssetStore:
    """Assets of a manifest in a cache folder.

    `backgrounds` picks the size of the procedural background bank: "default", "full" or a count.
    `npm_tarballs` maps (package, version) to a local tarball used instead of the registry (offline
    mirrors, tests); its sha256 is checked against the pin all the same.
    """

    def __init__(
        self,
        cache_dir: str | Path | None = None,
        manifest: Manifest | None = None,
        *,
        backgrounds="default",
        npm_tarballs: dict[tuple[str, str], str | Path] | None = None,
    ):
        self.npm_tarballs = dict(npm_tarballs or {})
        self._force = False
        # absolute: the paths handed out (`path`) go into scene specs that render jobs, Ray nodes
        # and Slurm jobs read from their own working folders
        self.cache_dir = (Path(cache_dir) if cache_dir is not None else default_cache_dir()).absolute()
        self.manifest = manifest if manifest is not None else load_manifest()
        from generator.assets import expand

        self._entries: dict[str, Entry] = dict(self.manifest.entries)
        for entry in expand.bank_entries(self.manifest, backgrounds):
            self._entries.setdefault(entry.id, entry)

    # ---- lookup ------------------------------------------------------------------------------
    def ids(self, kind: str | None = None) -> list[str]:
        """Sorted ids of one kind (or all)."""
        if kind is not None and kind not in KINDS:
            raise ValueError(f"kind {kind!r} is not one of {', '.join(KINDS)}")
        return sorted(i for i, e in self._entries.items() if kind is None or e.kind == kind)

    def entry(self, asset_id: str) -> Entry:
        try:
            return self._entries[asset_id]
        except KeyError:
            raise KeyError(f"asset {asset_id!r} is not in the manifest {self.manifest.path}") from None

    def location(self, asset_id: str) -> Path:
        """Where the asset lives in the cache (whether built or not)."""
        return self.cache_dir / self.entry(asset_id).relpath

    def path(self, asset_id: str, *, check: bool = True) -> Path:
        """Path of a built asset; error if it is not built or (check=True) its hash does not match."""
        loc = self.location(asset_id)
        if not loc.exists():
            raise AssetError(f"{asset_id}: not built in {self.cache_dir} (run `synthhands assets build`)")
        if check:
            expected = self.expected_sha256(asset_id)
            got = tree_sha256(loc)
            if expected is None:
                raise AssetError(f"{asset_id}: no recorded hash in {self.cache_dir / RECORD}; rebuild it")
            if got != expected:
                raise AssetError(f"{asset_id}: sha256 mismatch in the cache: expected {expected}, got {got}")
        return loc

    def expected_sha256(self, asset_id: str) -> str | None:
        return self.expected_sha256_from(asset_id, self._record())

    # ---- record of build-time hashes -----------------------------------------------------------
    def _record(self) -> dict[str, str]:
        path = self.cache_dir / RECORD
        if not path.is_file():
            return {}
        try:
            return json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise AssetError(f"{path}: broken hash record: {err}") from err

    def _write_record(self, updates: dict[str, str]) -> None:
        """Merge `updates` into the record under an exclusive lock (several builds may share a cache)."""
        import fcntl

        path = self.cache_dir / RECORD
        with open(self.cache_dir / (RECORD + ".lock"), "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            record = self._record()
            record.update(updates)
            fd, tmp = tempfile.mkstemp(prefix=RECORD + ".", dir=self.cache_dir)
            with os.fdopen(fd, "w") as f:
                f.write(json.dumps(dict(sorted(record.items())), indent=1))
            os.replace(tmp, path)

    # ---- build -----------------------------------------------------------------------------------
    def missing(self, ids: Iterable[str] | None = None) -> list[str]:
        ids = self.ids() if ids is None else list(ids)
        return [i for i in ids if not self.location(i).exists()]

    def ensure(self, ids: Iterable[str], log: Callable[[str], None] | None = None) -> list[str]:
        """Build those of `ids` that are missing (not the stale ones: no hashing, so it is cheap
        to call before every use); returns the ids it built. log: told what is built first."""
        missing = self.missing(ids)
        if missing:
            if log is not None:
                log(f"building {len(missing)} missing assets into {self.cache_dir} ...")
            self.build(missing)
        return missing

    def stale(self, ids: Iterable[str] | None = None) -> list[str]:
        """Built assets whose file no longer matches the manifest's pin (e.g. after a manifest update)."""
        ids = self.ids() if ids is None else list(ids)
        out = []
        for i in ids:
            e = self.entry(i)
            if e.pin == "manifest" and e.sha256 is not None and self.location(i).is_file():
                if sha256_file(self.location(i)) != e.sha256:
                    out.append(i)
        return out

    def unrecorded(self, ids: Iterable[str] | None = None) -> list[str]:
        """Present assets that have no hash to check against (e.g. a build killed mid-way)."""
        ids = self.ids() if ids is None else list(ids)
        record = self._record()
        return [i for i in ids if self.location(i).exists() and self.expected_sha256_from(i, record) is None]

    def expected_sha256_from(self, asset_id: str, record: dict[str, str]) -> str | None:
        entry = self.entry(asset_id)
        if entry.sha256 is not None and entry.pin == "manifest":
            return entry.sha256
        return record.get(asset_id)

    def build(
        self,
        ids: Iterable[str] | None = None,
        progress: Callable[[str, int, int], None] | None = None,
        *,
        update_hashes: bool = False,
        force: bool = False,
    ) -> dict[str, str]:
        """Fetch and generate the missing or stale assets (all, or `ids`); returns {id: sha256} built.

        update_hashes=True regenerates procedural/bpy/skimage/npm files without checking the pins and
        returns their hashes (the CLI writes them into the manifest).
        """
        ids = self.ids() if ids is None else [self.entry(i).id for i in ids]
        self._force = force or update_hashes
        if force or update_hashes:
            todo = ids
        else:  # missing ones, and pinned files that no longer match (the manifest moved on)
            stale = set(self.stale(ids)) | set(self.unrecorded(ids))
            todo = [i for i in ids if i in stale or not self.location(i).exists()]
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        built: dict[str, str] = {}
        groups: dict[tuple, list[Entry]] = {}
        for asset_id in todo:
            e = self.entry(asset_id)
            key = (
                ("npm", e.source.package, e.source.version)
                if e.source.type == "npm"
                else (e.kind, e.source.type)
            )
            groups.setdefault(key, []).append(e)
        done = 0
        # the slow Blender renders last, so a render problem never holds up the cheap assets
        order = sorted(groups, key=lambda k: k[0] == "background")
        for key in order:
            entries = groups[key]
            for asset_id, sha in self._build_group(key, entries, update_hashes):
                built[asset_id] = sha
                entry = self.entry(asset_id)
                if entry.pin == "build" or entry.sha256 is None:  # recorded as each lands: an
                    self._write_record({asset_id: sha})  # interrupted build keeps what it finished
                done += 1
                if progress is not None:
                    progress(asset_id, done, len(todo))
        return built

    def _build_group(self, key: tuple, entries: list[Entry], update_hashes: bool):
        if key[0] == "npm":
            yield from self._build_npm(entries, update_hashes)
            return
        if entries[0].kind == "background" and entries[0].source.type == "procedural":
            from generator.assets import backgrounds

            yield from backgrounds.build_bank(self, entries)
            return
        if entries[0].kind == "background" and entries[0].source.type == "user":
            for entry in entries:
                yield entry.id, self._build_user_background(entry)
            return
        for entry in entries:
            yield entry.id, self._build_one(entry, update_hashes)

    def _build_user_background(self, entry: Entry) -> str:
        from generator.assets import user

        dest = self.location(entry.id)
        dest.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=dest.parent, prefix=f".{dest.name}.") as tmp:
            folder = Path(tmp) / "bg"
            user.build_user_background(entry, folder)
            return place_folder(folder, dest, tree_sha256(folder), replace=self._force)

    def _expected(self, entry: Entry, update_hashes: bool) -> str | None:
        return None if update_hashes or entry.pin == "build" else entry.sha256

    def _build_npm(self, entries: list[Entry], update_hashes: bool):
        src = entries[0].source
        label = f"npm {src.package}@{src.version}"
        url = self.npm_tarballs.get((src.package, src.version))
        url = str(url) if url is not None else None
        if url is None:
            url = fetch.tarball_url(src.package, src.version)
        with tempfile.TemporaryDirectory(dir=self.cache_dir, prefix=".download-") as tmp:
            tarball = fetch.download(url, Path(tmp) / "package.tgz", src.tarball_sha256, label)
            for entry in entries:
                dest = self.location(entry.id)
                sha = fetch.extract_member(
                    tarball, entry.source.path, dest, self._expected(entry, update_hashes), entry.id
                )
                yield entry.id, sha

    def _build_one(self, entry: Entry, update_hashes: bool) -> str:
        """Build one file asset into a temporary name, check its hash, rename."""
        dest = self.location(entry.id)
        dest.parent.mkdir(parents=True, exist_ok=True)
        expected = self._expected(entry, update_hashes)
        src = entry.source
        if src.type == "bpy":
            return fetch.copy_checked(_bpy_datafiles() / src.path, dest, expected, entry.id)
        if src.type == "user" and entry.kind != "texture":
            return fetch.copy_checked(self.manifest.resolve(src.path), dest, expected, entry.id)
        fd, tmp_name = tempfile.mkstemp(prefix=dest.name + ".", suffix=".part" + dest.suffix, dir=dest.parent)
        os.close(fd)
        tmp = Path(tmp_name)
        try:
            from generator.assets import expand

            if src.type == "user":  # a user image becomes an RGB PNG like every texture
                from generator.assets import user

                user.build_user_texture(entry, tmp)
            else:
                expand.generate(entry, tmp, self)
            got = sha256_file(tmp)
            if expected is not None and got != expected:
                raise AssetError(f"{entry.id}: sha256 mismatch: expected {expected}, got {got}")
            os.replace(tmp, dest)
            return got
        finally:
            tmp.unlink(missing_ok=True)

    # ---- verify ---------------------------------------------------------------------------------
    def verify(self, ids: Iterable[str] | None = None, *, complete: bool = False) -> list[str]:
        """Re-hash every built asset (all, or `ids`); returns problems (empty = all good), one per line.

        An asset that is not built is a state, not a problem: builds fetch what they draw, and the
        default data set draws no manifest object. `complete=True` makes it one (a full mirror).
        """
        problems = []
        for asset_id in self.ids() if ids is None else ids:
            loc = self.location(asset_id)
            if not loc.exists():
                if complete:
                    problems.append(f"{asset_id}: not built in {self.cache_dir}")
                continue
            expected = self.expected_sha256(asset_id)
            got = tree_sha256(loc)
            if expected is None:
                problems.append(f"{asset_id}: no recorded hash")
            elif got != expected:
                problems.append(f"{asset_id}: sha256 mismatch: expected {expected}, got {got}")
        return problems

    def size_bytes(self) -> int:
        return sum(p.stat().st_size for p in self.cache_dir.rglob("*") if p.is_file())


def _bpy_datafiles() -> Path:
    """The bpy wheel's datafiles folder, found without importing bpy (slow) where possible."""
    import importlib.util

    spec = importlib.util.find_spec("bpy")
    if spec is None or spec.origin is None:
        raise AssetError("the bpy wheel is not installed; bpy assets (HDRIs) cannot be built")
    root = Path(spec.origin).parent
    found = sorted(root.glob("*/datafiles"))
    if not found:
        raise AssetError(f"no datafiles folder under {root}")
    return found[-1]
