"""Test tiers: tests/quick (pure numpy/torch, seconds), tests/blender (tiny real bpy renders).

Files under tests/blender get the `blender` marker automatically; `slow` is set per test.
Golden files are re-accepted with SYNTHHANDS_ACCEPT_GOLDEN=1.
"""

from pathlib import Path

import pytest

BLENDER_DIR = Path(__file__).parent / "blender"


def pytest_collection_modifyitems(config, items):
    for item in items:
        if BLENDER_DIR in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.blender)
            # fixture names are resolved at collection, so a usefixtures mark added here would be
            # ignored: extend the item's fixture list itself
            if "blender_assets" not in item.fixturenames:
                item.fixturenames.append("blender_assets")


def _built(kinds):
    from generator.assets import AssetStore

    store = AssetStore()
    store.ensure([i for kind in kinds for i in store.ids(kind)])
    return store


@pytest.fixture(scope="session")
def blender_assets():
    """The assets that renders need (hand GLBs, skins, HDRIs), built once into the asset cache.

    A fresh machine has an empty cache; building here (about a minute: the hand comes from the
    npm registry, skins are procedural) means no blender test skips for want of an asset.
    """
    return _built(("hand", "skin", "hdri", "motion"))


@pytest.fixture(scope="session")
def motion_assets():
    """The three iwer hand poses (npm registry, seconds), so the quick tier never skips for them."""
    return _built(("motion",))
