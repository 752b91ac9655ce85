"""Train JORNet (3D joint regression on the hand crop): `synthhands train jornet CONFIG` or
`python -m training.train_jornet CONFIG [--set key=value ...] [--resume]`.

Input: the crop around the ground-truth root with uniform noise in [-25, 25] mm on the 3D root
(data.root_noise_mm); targets: heatmaps on the crop's 16x16 grid and 3D joints in metres relative
to the crop's root (the back-projected, noisy root the crop is centred on), so that at test time
global = relative + the back-projected root found by HALNet, as in the paper.

Loss: heatmap 1.0 + joints 2500 + intermediate heatmaps 0.5 and joints 1250 each; then phase 2
(phase2.iterations, the paper 15k): lr from 0.01, intermediate weights 0.1 and 250.
With data.full_frame the same network regresses global 3D from the whole frame (single-CNN ablation).
"""

from __future__ import annotations

import sys

import torch

from handmodel import FINGERTIPS
from training.data.datasets import FrameDataset
from training.engine import Phase, Trainer, to_device
from training.entry import train_main
from training.losses import heatmap_losses, joint_losses, weighted_total
from training.models import JOINT_SETS, build_model

TASK = "jornet"


def compute_loss(model, batch: dict, weights: dict) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    out = model(batch["input"])
    terms = {**heatmap_losses(out, batch["heatmaps"]), **joint_losses(out, batch["joints"])}
    return weighted_total(terms, weights), terms


def joint_errors_mm(pred_rel: torch.Tensor, batch: dict, joints: tuple[int, ...]) -> torch.Tensor:
    """(B, J) Euclidean 3D error in mm of global = relative + root against the ground truth."""
    pred = pred_rel + batch["root_3d"][:, None]
    return (pred - batch["joints_3d"][:, list(joints)]).norm(dim=-1) * 1000.0


@torch.no_grad()
def evaluate(model, loader, device, weights: dict | None = None, joints: tuple[int, ...] | None = None):
    """Validation loss (main terms, paper weights) and mean 3D error (mm): all predicted joints, tips."""
    model.eval()
    weights = weights or {"heatmap": 1.0, "joints": 2500.0}
    joints = joints or (JOINT_SETS["all"] if model.num_joints == 21 else JOINT_SETS["light"])
    tips = [k for k, j in enumerate(joints) if j in FINGERTIPS]
    loss, err, tip, n = 0.0, 0.0, 0.0, 0
    for batch in loader:
        batch = to_device(batch, device)
        out = model(batch["input"])
        b = len(batch["input"])
        terms = {**heatmap_losses(out, batch["heatmaps"]), **joint_losses(out, batch["joints"])}
        loss += weighted_total(terms, weights).item() * b
        e = joint_errors_mm(out["joints"], batch, joints)
        err += e.mean(1).sum().item()
        tip += e[:, tips].mean(1).sum().item()
        n += b
    return {"loss": loss / n, "mpjpe_mm": err / n, "tips_mm": tip / n}


def phases(cfg) -> list[Phase]:
    l, p2 = cfg.loss, cfg.phase2
    w1 = {
        "heatmap": l.heatmap,
        "inter_heatmap": l.inter_heatmap,
        "joints": l.joints,
        "inter_joints": l.inter_joints,
    }
    end1 = p2.lr if p2.iterations else cfg.optim.lr_final
    out = [Phase(cfg.optim.iterations, cfg.optim.lr, end1, w1)]
    if p2.iterations:
        w2 = {**w1, "inter_heatmap": p2.inter_heatmap, "inter_joints": p2.inter_joints}
        out.append(Phase(p2.iterations, p2.lr, cfg.optim.lr_final, w2))
    return out


def make_trainer(cfg, resume: bool = False, composite=None) -> Trainer:
    model = build_model(TASK, cfg)
    train = FrameDataset(
        cfg.data.train, TASK, cfg, train=True, composite=composite, max_samples=cfg.data.max_samples
    )
    val = FrameDataset(cfg.data.val, TASK, cfg, train=False, composite=composite) if cfg.data.val else None
    joints = JOINT_SETS[cfg.model.joints]
    w = {"heatmap": cfg.loss.heatmap, "joints": cfg.loss.joints}
    return Trainer(
        TASK,
        cfg,
        model,
        train,
        val,
        phases(cfg),
        compute_loss,
        lambda m, loader, dev: evaluate(m, loader, dev, w, joints),
        resume,
    )


def train_one_epoch(trainer: Trainer) -> None:
    trainer.train_one_epoch()


def main(argv: list[str] | None = None) -> int:
    return train_main(TASK, make_trainer, list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
