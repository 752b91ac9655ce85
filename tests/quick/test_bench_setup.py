"""The benchmarks set themselves up on a fresh machine: the assets their real renders and banks
need are built into the user's asset cache instead of the figure being skipped."""

import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _real_render():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import real_render
    finally:
        sys.path.remove(str(BENCHMARKS))
    return real_render


def test_benchmark_setup_builds_missing_assets_into_the_users_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SYNTHHANDS_CACHE", str(tmp_path / "cache"))
    real_render = _real_render()
    store = real_render.built_store(("motion",))  # the iwer poses: seconds from the npm registry
    ids = store.ids("motion")
    assert ids and store.missing(ids) == []
    assert all((tmp_path / "cache") in store.location(i).parents for i in ids)
    assert f"building {len(ids)} missing assets" in capsys.readouterr().out
    real_render.built_store(("motion",))  # all there: nothing is built again
    assert "building" not in capsys.readouterr().out


def test_a_revision_exported_for_against_carries_the_asset_manifest(tmp_path):
    """`--against REV` workers run REV's code from a partial export; its asset store reads the
    manifest at the tree's root, so the export must carry it (without: "the worker for REV
    failed" on every run)."""
    sys.path.insert(0, str(BENCHMARKS))
    try:
        from revisions import export
    finally:
        sys.path.remove(str(BENCHMARKS))
    tree = export("HEAD", tmp_path / "rev", ("generator", "handmodel"))
    assert (tree / "assets_manifest.yaml").is_file() and (tree / "generator" / "assets").is_dir()
    assert not (tree / "training").exists()  # still only what was asked for, and the manifest
