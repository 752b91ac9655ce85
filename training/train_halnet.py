"""Train HALNet (hand localization): `synthhands train halnet CONFIG` or
`python -m training.train_halnet CONFIG [--set key=value ...] [--resume]`.

Loss: heatmap L2 (weight loss.heatmap, the paper 1.0) + intermediate heatmaps at res3a, res4a,
conv4e (loss.inter_heatmap each, the paper 0.5), against Gaussian targets of all 21 joints (or the
root only for the root-only ablation). Metric: 2D root error in pixels at the network frame size,
root = argmax of the bicubically upsampled root heatmap (as the tracker finds it).
"""

from __future__ import annotations

import sys

import torch

from handmodel import ROOT
from training.crop import root_from_heatmap
from training.data.datasets import FrameDataset
from training.engine import Phase, Trainer, to_device
from training.entry import train_main
from training.losses import heatmap_losses, weighted_total
from training.models import build_model

TASK = "halnet"


def compute_loss(model, batch: dict, weights: dict) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    terms = heatmap_losses(model(batch["input"]), batch["heatmaps"])
    return weighted_total(terms, weights), terms


@torch.no_grad()
def evaluate(model, loader, device, weights: dict | None = None) -> dict[str, float]:
    """Validation loss (main heatmap term) and mean 2D root error (px)."""
    model.eval()
    weights = weights or {"heatmap": 1.0}
    loss, err, n = 0.0, 0.0, 0
    for batch in loader:
        batch = to_device(batch, device)
        out = model(batch["input"])
        b = len(batch["input"])
        loss += weighted_total(heatmap_losses(out, batch["heatmaps"]), weights).item() * b
        h, w = batch["input"].shape[-2:]
        uv = root_from_heatmap(out["heatmaps"][:, model.root_channel], h, w).float()
        err += (uv - batch["joints_2d"][:, ROOT]).norm(dim=1).sum().item()
        n += b
    return {"loss": loss / n, "root_px": err / n}


def phases(cfg) -> list[Phase]:
    w = {"heatmap": cfg.loss.heatmap, "inter_heatmap": cfg.loss.inter_heatmap}
    return [Phase(cfg.optim.iterations, cfg.optim.lr, cfg.optim.lr_final, w)]


def make_trainer(cfg, resume: bool = False, composite=None) -> Trainer:
    model = build_model(TASK, cfg)
    train = FrameDataset(
        cfg.data.train, TASK, cfg, train=True, composite=composite, max_samples=cfg.data.max_samples
    )
    val = FrameDataset(cfg.data.val, TASK, cfg, train=False, composite=composite) if cfg.data.val else None
    return Trainer(TASK, cfg, model, train, val, phases(cfg), compute_loss, evaluate, resume)


def train_one_epoch(trainer: Trainer) -> None:
    trainer.train_one_epoch()


def main(argv: list[str] | None = None) -> int:
    return train_main(TASK, make_trainer, list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
