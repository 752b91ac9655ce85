"""Evaluation of trained networks on a data set, the paper's way (Sec. 6.1 and its figures).

HALNet: 2D root error in pixels at the network frame size (320x240), root = argmax of the
bicubically upsampled root heatmap.
JORNet: 3D joint error (mm, Euclidean, no alignment) over all predicted joints and the fingertips,
and 2D joint error (px, heatmap maxima mapped back to the frame), in two conditions as the paper:
  GT: crops from the ground-truth root (no noise);
  HL: crops from HALNet's root and the 5x5 mean depth around it (needs a HALNet checkpoint);
global 3D = predicted root-relative joints + the back-projected crop root.
The single-CNN ablation (data.full_frame) is evaluated on the full frame (its own condition).

Results: a printed table, metrics.json, metrics.csv and PCK curve PNGs in the output folder.
"""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from generator.dataset.calibration import Intrinsics, backproject
from handmodel import FINGERTIPS, ROOT
from training import crop as C
from training.data.datasets import FrameDataset
from training.engine import make_loader, pick_device, to_device
from training.export import model_from_checkpoint
from training.models import JOINT_SETS
from training.plots import pck_figure

PX_THRESHOLDS = np.linspace(0, 30, 61)
MM_THRESHOLDS = np.linspace(0, 100, 101)


def pck(errors: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """Fraction of `errors` (any shape, NaN = missing) at or below each threshold."""
    e = np.asarray(errors, np.float64).ravel()
    e = e[np.isfinite(e)]
    return np.array([(e <= t).mean() if e.size else 0.0 for t in thresholds])


def summary(errors: np.ndarray) -> dict[str, float]:
    e = np.asarray(errors, np.float64).ravel()
    e = e[np.isfinite(e)]
    return {"mean": float(e.mean()), "std": float(e.std()), "median": float(np.median(e)), "n": int(e.size)}


def _loader(folders, task, cfg, batch_size, workers, max_samples):
    ds = FrameDataset(folders, task, cfg, train=False, max_samples=max_samples)
    return make_loader(ds, batch_size, workers, cfg.data.seed, 0, shuffle=False)


@torch.no_grad()
def halnet_root_errors(model, loader, device, channels: int) -> np.ndarray:
    """(N,) root pixel errors."""
    errs = []
    for batch in loader:
        batch = to_device(batch, device)
        x = batch["input"][:, :channels]
        uv = C.root_from_heatmap(model(x)["heatmaps"][:, model.root_channel], *x.shape[-2:]).float()
        errs.append((uv - batch["joints_2d"][:, ROOT]).norm(dim=1).cpu().numpy())
    return np.concatenate(errs)


def _to_frame_2d(peaks: np.ndarray, crops: list[C.Crop] | None) -> np.ndarray:
    if crops is None:
        return peaks
    return np.stack([c.to_frame(p) for c, p in zip(crops, peaks)])


def _errors(out, root_3d, joints_3d, joints_2d, crops, joints, size) -> tuple[np.ndarray, np.ndarray]:
    """(B, J) 3D errors mm and (B, J) 2D errors px."""
    pred3d = out["joints"].cpu().numpy() + root_3d[:, None]
    e3 = np.linalg.norm(pred3d - joints_3d[:, joints], axis=-1) * 1000.0
    peaks = C.heatmap_peaks(out["heatmaps"], *size).cpu().numpy().astype(np.float64)
    e2 = np.linalg.norm(_to_frame_2d(peaks, crops) - joints_2d[:, joints], axis=-1)
    return e3, e2


@torch.no_grad()
def jornet_gt_errors(model, cfg, loader, device) -> dict[str, np.ndarray]:
    joints = list(JOINT_SETS[cfg.model.joints])
    e3s, e2s = [], []
    for batch in loader:
        out = model(batch["input"].to(device))
        if cfg.data.full_frame:
            crops, size = None, tuple(batch["input"].shape[-2:])
        else:
            crops = [
                C.Crop(int(x0), int(y0), int(s), cfg.data.crop_size, float(z))
                for x0, y0, s, z in batch["crop"].numpy()
            ]
            size = (cfg.data.crop_size, cfg.data.crop_size)
        e3, e2 = _errors(
            out,
            batch["root_3d"].numpy(),
            batch["joints_3d"].numpy(),
            batch["joints_2d"].numpy(),
            crops,
            joints,
            size,
        )
        e3s.append(e3)
        e2s.append(e2)
    return {"err3d": np.concatenate(e3s), "err2d": np.concatenate(e2s)}


@torch.no_grad()
def jornet_hl_errors(jornet, jcfg, halnet, hcfg, loader, device) -> dict[str, np.ndarray]:
    """HALNet -> root pixel and 5x5 depth -> crop -> JORNet, on frames with RGB-D channels."""
    joints = list(JOINT_SETS[jcfg.model.joints])
    h_ch = 4 if hcfg.model.input == "rgbd" else 1
    rgbd = jcfg.model.input == "rgbd"
    n = jcfg.data.crop_size
    out_e3, out_e2, out_root = [], [], []
    for batch in loader:
        x = batch["input"]
        hm = halnet(x[:, :h_ch].to(device))["heatmaps"][:, halnet.root_channel]
        roots = C.root_from_heatmap(hm, *x.shape[-2:]).cpu().numpy()
        out_root.append(np.linalg.norm(roots - batch["joints_2d"][:, ROOT].numpy(), axis=1))
        crops, inputs, root_3d = [], [], []
        for b, (u, v) in enumerate(roots):
            depth = x[b, 0].numpy()
            z = C.root_depth(depth, int(u), int(v))
            if not np.isfinite(z):  # no valid depth at the root: the frame's median valid depth
                valid = depth[depth < C.FAR]
                z = float(np.median(valid)) if valid.size else 0.5
            crop = C.make_crop(int(u), int(v), z, x.shape[-1], n)
            color = x[b, 1:4].permute(1, 2, 0).numpy() if rgbd else None
            inputs.append(C.stack_channels(*C.crop_inputs(depth, color, crop)))
            crops.append(crop)
            fx, fy, cx, cy = (float(p) for p in batch["intrinsics"][b].numpy())
            intr = Intrinsics(fx, fy, cx, cy, x.shape[-1], x.shape[-2])
            root_3d.append(backproject(np.array([u, v]), z, intr))
        out = jornet(torch.from_numpy(np.stack(inputs)).to(device))
        e3, e2 = _errors(
            out,
            np.stack(root_3d),
            batch["joints_3d"].numpy(),
            batch["joints_2d"].numpy(),
            crops,
            joints,
            (n, n),
        )
        out_e3.append(e3)
        out_e2.append(e2)
    return {
        "err3d": np.concatenate(out_e3),
        "err2d": np.concatenate(out_e2),
        "root_px": np.concatenate(out_root),
    }


def _tips(joints: tuple[int, ...]) -> list[int]:
    return [k for k, j in enumerate(joints) if j in FINGERTIPS]


def run_eval(
    checkpoint,
    data: list[str],
    out_dir,
    halnet_checkpoint=None,
    max_samples: int = 0,
    batch_size: int = 16,
    workers: int = 0,
    device: str = "auto",
) -> dict:
    """Evaluate; write metrics.json, metrics.csv and PCK PNGs to out_dir. -> metrics (nested dict)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    dev = pick_device(device)
    model, info = model_from_checkpoint(checkpoint)
    model.to(dev)
    task, cfg = info["task"], info["config"]
    frame = f"{cfg.data.frame_width}x{cfg.data.frame_height}"
    metrics: dict = {"checkpoint": str(checkpoint), "task": task, "data": [str(d) for d in data]}
    figures = []
    if task == "halnet":
        ch = 4 if cfg.model.input == "rgbd" else 1
        errs = halnet_root_errors(model, _loader(data, task, cfg, batch_size, workers, max_samples), dev, ch)
        metrics["root_px"] = summary(errs)
        curves = [("HALNet root", PX_THRESHOLDS, pck(errs, PX_THRESHOLDS))]
        figures.append(
            pck_figure(
                out_dir / "pck_root_2d.png",
                [
                    {
                        "title": "HALNet 2D root error",
                        "xlabel": f"error (px, {frame})",
                        "x_max": 30,
                        "curves": curves,
                    }
                ],
            )
        )
    else:
        joints = JOINT_SETS[cfg.model.joints]
        tips = _tips(joints)
        conds = {}
        name = "full frame" if cfg.data.full_frame else "GT"
        conds[name] = jornet_gt_errors(
            model, cfg, _loader(data, task, cfg, batch_size, workers, max_samples), dev
        )
        if halnet_checkpoint is not None:
            if cfg.data.full_frame:
                raise ValueError("--halnet: the single-CNN (full-frame) model takes no hand localization")
            halnet, hinfo = model_from_checkpoint(halnet_checkpoint)
            hcfg = hinfo["config"]
            if hinfo["task"] != "halnet":
                raise ValueError(f"--halnet {halnet_checkpoint}: a {hinfo['task']} checkpoint")
            if (hcfg.data.frame_width, hcfg.data.frame_height) != (
                cfg.data.frame_width,
                cfg.data.frame_height,
            ):
                raise ValueError("--halnet: HALNet and JORNet were trained at different frame sizes")
            frame_cfg = replace(hcfg, model=replace(hcfg.model, input="rgbd", joints="all"))
            loader = _loader(data, "halnet", frame_cfg, batch_size, workers, max_samples)
            conds["HL"] = jornet_hl_errors(model, cfg, halnet.to(dev), hcfg, loader, dev)
            metrics["HL_root_px"] = summary(conds["HL"]["root_px"])
        for cname, e in conds.items():
            metrics[cname] = {
                "3d_all_mm": summary(e["err3d"]),
                "3d_tips_mm": summary(e["err3d"][:, tips]),
                "2d_all_px": summary(e["err2d"]),
                "2d_tips_px": summary(e["err2d"][:, tips]),
            }
        c2 = [
            (f"{c} {s}", PX_THRESHOLDS, pck(e["err2d"][:, sel], PX_THRESHOLDS))
            for c, e in conds.items()
            for s, sel in (("all joints", slice(None)), ("fingertips", tips))
        ]
        c3 = [
            (f"{c} {s}", MM_THRESHOLDS, pck(e["err3d"][:, sel], MM_THRESHOLDS))
            for c, e in conds.items()
            for s, sel in (("all joints", slice(None)), ("fingertips", tips))
        ]
        figures.append(
            pck_figure(
                out_dir / "pck_jornet.png",
                [
                    {
                        "title": "JORNet 2D joint error",
                        "xlabel": f"error (px, {frame})",
                        "x_max": 30,
                        "curves": c2,
                    },
                    {"title": "JORNet 3D joint error", "xlabel": "error (mm)", "x_max": 100, "curves": c3},
                ],
            )
        )
    metrics["figures"] = [str(f) for f in figures]
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=1))
    rows = table_rows(metrics)
    with open(out_dir / "metrics.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["condition", "metric", "mean", "std", "median", "n"])
        w.writerows(rows)
    return metrics


def table_rows(metrics: dict) -> list[list]:
    rows = []
    for cond, val in metrics.items():
        if not isinstance(val, dict):
            continue
        items = {"": val}.items() if "mean" in val else val.items()
        for metric, s in items:
            label = metric or cond
            rows.append(
                [
                    cond if metric else "",
                    label,
                    f"{s['mean']:.2f}",
                    f"{s['std']:.2f}",
                    f"{s['median']:.2f}",
                    s["n"],
                ]
            )
    return rows


def format_table(metrics: dict) -> str:
    rows = [["condition", "metric", "mean", "std", "median", "n"], *table_rows(metrics)]
    widths = [max(len(str(r[i])) for r in rows) for i in range(6)]
    return "\n".join("  ".join(str(v).ljust(w) for v, w in zip(r, widths)) for r in rows)
