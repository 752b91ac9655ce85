"""The held-out split: which assets and seeds a `train` or `test` build may draw.

A test set must never share a background, an object texture, an object instance or a motion with
the training sets it judges (the paper held out 5,120 frames). Two rules guarantee it:

- assets: a background or object texture belongs to `test` when the first byte of the sha256 of
  its asset id, modulo 5, is 0 (about a fifth of them), else to `train`. The rule depends on the
  id alone, so it holds whatever the catalogue holds, and an asset never changes sides when others
  are added;
- seeds: a `train` or `test` build derives its scene seeds from a stream tagged with the split
  (`seeds.scene_seed`), so a scene seed (and with it the motion, the camera rig, the object's
  procedural instance) of one split is never that of the other, whatever build seeds the two builds
  use. `all` keeps the plain stream (builds without a split are unchanged).

Skins (12) and HDRIs (8) are shared: too few to split; the skin swap and the lights vary per sample.
"""

from __future__ import annotations

import hashlib

SPLITS = ("all", "train", "test")
SPLIT_KINDS = ("background", "texture")
"""Asset kinds divided between the splits."""
TEST_SHARE = 5
"""One asset in TEST_SHARE (by id hash) belongs to the test split."""


def asset_split(asset_id: str) -> str:
    """ "test" or "train" for a background / texture id."""
    return "test" if hashlib.sha256(asset_id.encode()).digest()[0] % TEST_SHARE == 0 else "train"


def restrict(catalogue: dict[str, list[str]], split: str) -> dict[str, list[str]]:
    """The catalogue a `split` build may draw from (a copy; `all` is everything)."""
    if split not in SPLITS:
        raise ValueError(f"split must be one of {', '.join(SPLITS)}, got {split!r}")
    out = {k: list(v) for k, v in catalogue.items()}
    if split == "all":
        return out
    for kind in SPLIT_KINDS:
        if kind in out:
            out[kind] = [a for a in out[kind] if asset_split(a) == split]
    return out
