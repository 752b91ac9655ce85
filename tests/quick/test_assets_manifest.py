"""Manifest validation, npm fetch from local tarballs (hash pins, tampering, escaping entries)."""

import hashlib
import io
import tarfile
from pathlib import Path

import pytest
import yaml

from generator.assets import AssetError, AssetStore, ManifestError, load_manifest
from generator.assets.fetch import extract_member
from generator.assets.manifest import DEFAULT_MANIFEST, dump_manifest, parse_manifest

PKG, VER = "@example/hand", "1.0.0"


def _tarball(path: Path, files: dict[str, bytes], links: dict[str, str] | None = None) -> str:
    with tarfile.open(path, "w:gz") as tar:
        for name, data in files.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
        for name, target in (links or {}).items():
            info = tarfile.TarInfo(name)
            info.type = tarfile.SYMTYPE
            info.linkname = target
            tar.addfile(info)
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _entry(asset_id, tar_sha, member, sha):
    return dict(
        id=asset_id,
        kind=asset_id.split("/")[0],
        licence="MIT",
        attribution="test",
        sha256=sha,
        source=dict(type="npm", package=PKG, version=VER, path=member, tarball_sha256=tar_sha),
    )


def _manifest(tmp_path, entries):
    path = tmp_path / "manifest.yaml"
    path.write_text(yaml.safe_dump({"version": 1, "assets": entries}))
    return load_manifest(path)


def test_default_manifest_loads_and_has_every_kind():
    m = load_manifest()
    assert m.path == DEFAULT_MANIFEST
    for kind in ("hand", "motion", "hdri"):
        assert m.ids(kind), kind
    assert m.ids("hand") == ["hand/webxr-generic-left", "hand/webxr-generic-right"]
    for e in m.entries.values():
        assert e.licence and e.attribution


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda a: a[1].update(kind="skin"), ["assets[1]", "hand/b", "id"]),
        (lambda a: a[1]["source"].pop("tarball_sha256"), ["assets[1]", "hand/b", "tarball_sha256"]),
        (lambda a: a[1].update(sha256="xyz"), ["assets[1]", "hand/b", "sha256"]),
        (lambda a: a[1].update(colour="red"), ["assets[1]", "hand/b", "colour", "unknown key"]),
        (lambda a: a[1]["source"].update(type="ftp"), ["assets[1]", "hand/b", "source.type", "ftp"]),
        (lambda a: a[1].pop("sha256"), ["assets[1]", "hand/b", "sha256", "--update-hashes"]),
        (lambda a: a[1].update(id="hand/a"), ["assets[1]", "duplicate"]),
        (lambda a: a[1].pop("licence"), ["assets[1]", "hand/b", "licence"]),
    ],
)
def test_manifest_errors_name_entry_and_field(change, words):
    sha = "0" * 64
    assets = [_entry("hand/a", sha, "package/a.glb", sha), _entry("hand/b", sha, "package/b.glb", sha)]
    change(assets)
    with pytest.raises(ManifestError) as err:
        parse_manifest({"version": 1, "assets": assets}, source="m.yaml")
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_missing_manifest_file(tmp_path):
    with pytest.raises(ManifestError, match="not found"):
        load_manifest(tmp_path / "nope.yaml")


def test_dump_roundtrip(tmp_path):
    data = yaml.safe_load(DEFAULT_MANIFEST.read_text())
    dump_manifest(data, tmp_path / "m.yaml")
    assert load_manifest(tmp_path / "m.yaml").ids() == load_manifest().ids()


def test_fetch_from_local_tarball_verifies_and_rejects_tampering(tmp_path):
    glb = b"glTF fake payload"
    tar = tmp_path / "pkg.tgz"
    tar_sha = _tarball(tar, {"package/dist/left.glb": glb, "package/README.md": b"x"})
    good = _entry("hand/left", tar_sha, "package/dist/left.glb", hashlib.sha256(glb).hexdigest())
    cache = tmp_path / "cache"
    store = AssetStore(cache, _manifest(tmp_path, [good]), npm_tarballs={(PKG, VER): tar})
    assert store.missing() == ["hand/left"]
    store.build()
    assert store.path("hand/left").read_bytes() == glb
    assert store.verify() == []
    assert sorted(p.name for p in (cache / "hand").iterdir()) == ["left.glb"]  # nothing else extracted

    # a tampered cache file is caught by verify and by path()
    store.location("hand/left").write_bytes(b"tampered")
    assert "mismatch" in store.verify()[0]
    with pytest.raises(AssetError, match="hand/left"):
        store.path("hand/left")
    # build notices the stale file and fetches it again
    assert store.stale() == ["hand/left"]
    assert store.build() == {"hand/left": hashlib.sha256(glb).hexdigest()}
    assert store.verify() == [] and store.build() == {}

    # a tampered tarball is refused before extraction; no file is left
    tampered = tmp_path / "tampered.tgz"
    _tarball(tampered, {"package/dist/left.glb": b"evil"})
    cache2 = tmp_path / "cache2"
    store2 = AssetStore(cache2, _manifest(tmp_path, [good]), npm_tarballs={(PKG, VER): tampered})
    with pytest.raises(AssetError) as err:
        store2.build()
    assert tar_sha in str(err.value) and "expected" in str(err.value)
    assert not [p for p in cache2.rglob("*") if p.is_file()]


def test_file_hash_mismatch_names_asset_and_both_hashes(tmp_path):
    glb = b"payload"
    tar = tmp_path / "pkg.tgz"
    tar_sha = _tarball(tar, {"package/left.glb": glb})
    wrong = "1" * 64
    store = AssetStore(
        tmp_path / "c",
        _manifest(tmp_path, [_entry("hand/left", tar_sha, "package/left.glb", wrong)]),
        npm_tarballs={(PKG, VER): tar},
    )
    with pytest.raises(AssetError) as err:
        store.build()
    msg = str(err.value)
    assert "hand/left" in msg and wrong in msg and hashlib.sha256(glb).hexdigest() in msg
    assert not [p for p in (tmp_path / "c").rglob("*") if p.is_file()]


@pytest.mark.parametrize("bad", ["../evil.glb", "/etc/evil.glb", "package/../../evil.glb"])
def test_escaping_archive_entry_is_refused(tmp_path, bad):
    tar = tmp_path / "evil.tgz"
    _tarball(tar, {bad: b"x", "package/left.glb": b"ok"})
    with pytest.raises(AssetError, match="leave the target"):
        extract_member(tar, "package/left.glb", tmp_path / "out" / "left.glb", None, "hand/left")
    assert not (tmp_path / "out" / "left.glb").exists()
    assert not (tmp_path.parent / "evil.glb").exists()


def test_escaping_symlink_is_refused(tmp_path):
    tar = tmp_path / "link.tgz"
    _tarball(tar, {"package/left.glb": b"ok"}, links={"package/a": "../../../etc/passwd"})
    with pytest.raises(AssetError, match="leaves the target"):
        extract_member(tar, "package/left.glb", tmp_path / "out.glb", None, "hand/left")


def test_unknown_asset_and_kind(tmp_path):
    store = AssetStore(tmp_path, load_manifest())
    with pytest.raises(KeyError, match="nope"):
        store.entry("hand/nope")
    with pytest.raises(ValueError, match="kind"):
        store.ids("planet")
    with pytest.raises(AssetError, match="not built"):
        store.path("hand/webxr-generic-left")


def test_demo_scene_builds_the_assets_it_renders_on_first_use(tmp_path, monkeypatch):
    # a fresh machine's cache is empty: `synthhands render --demo` and the benchmarks' real render
    # take the hand (npm registry, seconds), skin and HDRI through these lookups
    from generator.render.demo import hand_glb

    monkeypatch.setenv("SYNTHHANDS_CACHE", str(tmp_path / "cache"))
    path = Path(hand_glb("right"))
    assert path.is_file() and tmp_path / "cache" in path.parents
    assert AssetStore().ensure(["hand/webxr-generic-right"]) == []  # there now: nothing built again
