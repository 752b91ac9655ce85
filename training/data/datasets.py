"""torch data sets over the records, seeded per (seed, epoch, sample), and the DataLoader.

Every sample's randomness (root noise, on-the-fly compositing) comes from
`np.random.default_rng([seed, epoch, index])`: the same config gives the same batches whatever the
number of workers, and a new epoch composites new variations of the same renders.
"""

from __future__ import annotations

import importlib
import importlib.util
from functools import partial

import numpy as np
from torch.utils.data import Dataset

from training.data.records import Composite, open_source
from training.data.transforms import SAMPLERS


def default_compositor(data_cfg) -> Composite:
    """`generator.compositing.compositor.composite` with a bank from data.textures / skins /
    backgrounds: the hook for raw-layer shards."""
    if importlib.util.find_spec("generator.compositing.compositor") is None:
        raise RuntimeError("data.composite: generator.compositing.compositor is not installed")
    module = importlib.import_module("generator.compositing.compositor")
    bank = module.AugmentationBank.from_folders(data_cfg.textures, data_cfg.skins, data_cfg.backgrounds)

    def hook(layers: dict, seed: int, color_layers: dict | None = None) -> dict:
        return module.composite(layers, seed=seed, bank=bank, color_layers=color_layers)

    return hook


class FrameDataset(Dataset):
    """Samples of one task over one or more data set folders.

    __getitem__(i) -> dict of numpy arrays (training/data/transforms.py). `train=True` draws the
    JORNet root noise; `set_epoch` changes the per-sample seeds (call it before each epoch).
    """

    def __init__(
        self,
        folders,
        task: str,
        cfg,
        train: bool = True,
        composite: Composite | None = None,
        max_samples: int = 0,
    ):
        if not folders:
            raise ValueError(f"{task}: no data set folders given")
        raw = cfg.data.composite
        self.sources = [open_source(f, raw=raw) for f in folders]
        self.index = [(s, i) for s in self.sources for i in range(len(s))]
        if max_samples:
            self.index = self.index[:max_samples]
        if not self.index:
            raise ValueError(f"{', '.join(map(str, folders))}: no samples")
        self.sample = partial(SAMPLERS[task], cfg=cfg)
        self.train = train
        self.seed = cfg.data.seed
        if composite is None and raw:
            composite = default_compositor(cfg.data)
        self.composite = composite
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i: int) -> dict:
        source, j = self.index[i]
        rng = np.random.default_rng([self.seed, self.epoch, i])
        frame = source.frame(j, self.composite, int(rng.integers(2**31)))
        out = self.sample(frame, rng=rng if self.train else None)
        out["index"] = i
        return out
