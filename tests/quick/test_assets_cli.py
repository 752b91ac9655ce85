"""`synthhands assets` CLI: exit codes and messages."""

import yaml

from generator.assets.cli import main
from generator.assets.manifest import DEFAULT_MANIFEST


def _small_manifest(tmp_path, mutate=None):
    data = yaml.safe_load(DEFAULT_MANIFEST.read_text())
    data["assets"] = [a for a in data["assets"] if a["id"].startswith("texture/noise-00")][:2]
    data.pop("background_bank", None)
    if mutate:
        mutate(data)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_build_verify_list(tmp_path, capsys):
    m, cache = _small_manifest(tmp_path), str(tmp_path / "cache")
    # not built is a state (a build fetches what it draws), an error only with --complete
    assert main(["--cache", cache, "--manifest", m, "verify"]) == 0
    assert "not built: 2 (texture)" in capsys.readouterr().out
    assert main(["--cache", cache, "--manifest", m, "verify", "--complete"]) == 1
    assert "texture/noise-000: not built" in capsys.readouterr().err
    assert main(["--cache", cache, "--manifest", m, "build", "-q", "--id", "texture/noise-000"]) == 0
    assert main(["--cache", cache, "--manifest", m, "verify"]) == 0
    assert "verified 1/1 built" in capsys.readouterr().out
    assert main(["--cache", cache, "--manifest", m, "build", "-q"]) == 0
    assert "built 1 assets" in capsys.readouterr().out
    assert main(["--cache", cache, "--manifest", m, "verify", "--complete"]) == 0
    # a built asset whose bytes changed fails verify whatever else is built
    next(p for p in (tmp_path / "cache").rglob("*.png")).write_bytes(b"tampered")
    assert main(["--cache", cache, "--manifest", m, "verify"]) == 1
    assert "mismatch" in capsys.readouterr().err
    assert main(["--cache", cache, "--manifest", m, "build", "-q"]) == 0
    assert main(["--cache", cache, "--manifest", m, "verify"]) == 0
    assert main(["--cache", cache, "--manifest", m, "list"]) == 0
    out = capsys.readouterr().out
    assert "texture/noise-000" in out and "built" in out


def test_bad_manifest_exits_nonzero_naming_entry(tmp_path, capsys):
    m = _small_manifest(tmp_path, lambda d: d["assets"][1].update(kind="planet"))
    assert main(["--cache", str(tmp_path / "c"), "--manifest", m, "list"]) == 1
    err = capsys.readouterr().err
    assert "assets[1]" in err and "texture/noise-001" in err and "planet" in err


def test_pin_mismatch_exits_nonzero(tmp_path, capsys):
    m = _small_manifest(tmp_path, lambda d: d["assets"][0].update(sha256="0" * 64))
    assert main(["--cache", str(tmp_path / "c"), "--manifest", m, "build", "-q"]) == 1
    err = capsys.readouterr().err
    assert "texture/noise-000" in err and "0" * 64 in err
    assert not list((tmp_path / "c").rglob("*.png"))


def test_update_hashes_writes_pins(tmp_path):
    m = _small_manifest(tmp_path, lambda d: [a.pop("sha256") for a in d["assets"]])
    assert main(["--cache", str(tmp_path / "c"), "--manifest", m, "build", "-q", "--update-hashes"]) == 0
    pins = {a["id"]: a["sha256"] for a in yaml.safe_load(open(m))["assets"]}
    ref = {a["id"]: a["sha256"] for a in yaml.safe_load(DEFAULT_MANIFEST.read_text())["assets"]}
    assert pins == {k: ref[k] for k in pins}
