"""Every seed of a build, by name (DESIGN.md 5).

One build seed; each scene's seed derives from it and the scene index (`scene_seed`), and is
recorded in the scene's plan, spec and every annotation. From a scene seed, independent streams
are spawned per stage (`Stream`), so changing how one stage draws never shifts another's draws.
A composite draws per stage again (`CompositeStage`) from its sample seed.

The numbers of the enums are part of the data contract: they decide the bytes of every build.
Never renumber a member; a new stream takes a new number.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from generator.dataset import _switch


class Stream(IntEnum):
    """The per-scene random streams."""

    SCENE = 0
    """The scene's parameters (side, shape, skin, HDRI, object)."""
    MOTION = 1
    """Motion synthesis and grasp planning."""
    CAMERAS = 2
    """Camera mounts, targets, roll and head sway."""
    # 3 was reserved for "composite" and never drawn from; sample seeds have used 4 from the start
    SAMPLE = 4
    """The seed of each composite (`sample_seed`)."""
    SEQUENCE = 5
    """The appearance seed of each (camera, variant) sequence (`sequence_seed`)."""


class CompositeStage(IntEnum):
    """The streams of one composite, spawned from its sample seed in this order."""

    OBJECT = 0
    SKIN = 1
    BACKGROUND = 2
    SENSOR = 3
    COLOR = 4


def _seed63(sequence: np.random.SeedSequence) -> int:
    return int(sequence.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


SPLIT_TAGS = {"all": (), "train": (1, 0x5A17), "test": (2, 0x5A17)}
"""Extra entropy of the scene seeds of a held-out split (`generator.dataset.splits`)."""


def scene_seed(build_seed: int, index: int, split: str = "all") -> int:
    """The recorded seed of scene `index` (63-bit). `train` and `test` builds draw from streams
    tagged with their split, so their scene seeds never meet (but by a 2^-63 chance), whatever the
    build seeds; `all` is the plain stream."""
    key = [int(build_seed), int(index), *SPLIT_TAGS[split]]
    state = np.random.SeedSequence(key).generate_state(2, dtype=np.uint64)
    return int(state[0] >> np.uint64(1))


def stream(seed: int, which: Stream) -> np.random.Generator:
    """An independent generator for one stage of a scene."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(Stream(which))]))


def stream_seed(seed: int, which: Stream) -> int:
    """An integer seed (63-bit) for a stage that takes a seed rather than a generator."""
    state = np.random.SeedSequence([int(seed), int(Stream(which))]).generate_state(2, dtype=np.uint64)
    return int(state[0] >> np.uint64(1))


def sample_seed(seed: int, frame: int, camera_index: int, variant: int) -> int:
    """Seed of one composite: scene seed, rendered frame, camera index and augmentation variant."""
    return _seed63(
        np.random.SeedSequence([int(seed), int(Stream.SAMPLE), int(frame), int(camera_index), int(variant)])
    )


def sequence_seed(seed: int, camera_index: int, variant: int) -> int:
    """Appearance seed shared by every frame of one (scene, camera, variant) sequence
    (`composite(..., appearance_seed=)`)."""
    return _seed63(np.random.SeedSequence([int(seed), int(Stream.SEQUENCE), int(camera_index), int(variant)]))


def composite_streams(seed: int) -> dict[CompositeStage, np.random.Generator]:
    """The per-stage generators of the composite with seed `seed`: `default_rng` of each child of
    `SeedSequence(seed).spawn`, in stage order (with the compiled kernels on, the same generators
    from a compiled spawn: `generator.dataset._spawn`)."""
    n = len(CompositeStage)
    rngs = None
    if _switch.enabled():
        from generator.dataset._spawn import spawned_generators  # late: it imports numba

        rngs = spawned_generators(int(seed), n)
    if rngs is None:
        rngs = [np.random.default_rng(c) for c in np.random.SeedSequence(int(seed)).spawn(n)]
    return {stage: rngs[stage] for stage in CompositeStage}


def object_mesh_seed(seed: int) -> int:
    """Seed of a scene's procedural object mesh (32-bit, as `generator.assets.objects` takes it)."""
    return int(seed) % (2**32)


def render_seed(seed: int, frame: int, camera_index: int) -> int:
    """Cycles' sampling seed of one (frame, camera) render (31-bit, as Blender takes it)."""
    return (int(seed) * 1_000_003 + int(frame) * 31 + int(camera_index)) % (2**31)
