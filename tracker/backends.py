"""HALNet and JORNet behind one call, eager PyTorch or ONNX Runtime.

`load_network(checkpoint, task, backend)` -> Network; `net(x)` takes (B, C, H, W) float32 numpy
and returns {"heatmaps": (B, J, h, w)[, "joints": (B, J, 3)]} as numpy. The ONNX graph is exported
from the checkpoint (`training.export`) and checked against eager on a random input before use.
"""

from __future__ import annotations

import pickle
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from training.export import export_onnx, input_shape, max_difference, model_from_checkpoint
from training.models import JOINT_SETS

ONNX_TOLERANCE = 1e-3
"""Largest |ONNX - eager| accepted when an exported graph is loaded (outputs of order 1)."""


class NetworkError(ValueError):
    """A checkpoint that cannot serve as the network asked for; the message names the file."""


@dataclass
class Network:
    task: str
    config: object
    """The training config (frame size, crop size, input kind, joints)."""
    joints: tuple[int, ...]
    """SynthHands joint of every output channel."""
    run: object
    backend: str
    path: Path

    def __call__(self, x: np.ndarray) -> dict[str, np.ndarray]:
        return self.run(np.ascontiguousarray(x, dtype=np.float32))

    @property
    def channels(self) -> int:
        return 4 if self.config.model.input == "rgbd" else 1


def _torch_runner(model: torch.nn.Module, threads: int):
    names = ["heatmaps", "joints"] if hasattr(model, "regressor") else ["heatmaps"]

    @torch.no_grad()
    def run(x: np.ndarray) -> dict[str, np.ndarray]:
        if threads:
            torch.set_num_threads(threads)
        out = model(torch.from_numpy(x))
        return {n: out[n].numpy() for n in names}

    return run


def _onnx_runner(model: torch.nn.Module, info: dict, path: Path, threads: int, cache_dir: Path | None):
    import onnxruntime as ort

    folder = Path(cache_dir) if cache_dir else Path(tempfile.mkdtemp(prefix="synthhands_onnx_"))
    folder.mkdir(parents=True, exist_ok=True)
    onnx_path = folder / f"{path.stem}.{info['task']}.onnx"
    x = torch.rand(2, *input_shape(info["task"], info["config"]), generator=torch.Generator().manual_seed(0))
    names = export_onnx(model, onnx_path, x[:1])
    diff = max_difference(model, onnx_path, x)
    if diff > ONNX_TOLERANCE:
        raise NetworkError(f"{path}: the ONNX export differs from eager by {diff:.3g} (> {ONNX_TOLERANCE})")
    opts = ort.SessionOptions()
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    if threads:
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
    sess = ort.InferenceSession(str(onnx_path), opts, providers=["CPUExecutionProvider"])

    def run(x: np.ndarray) -> dict[str, np.ndarray]:
        return dict(zip(names, sess.run(None, {"input": x})))

    return run


def load_network(
    path: str | Path, task: str, backend: str = "torch", threads: int = 0, cache_dir: str | Path | None = None
) -> Network:
    """The network of checkpoint `path`, which must be a `task` ("halnet" / "jornet") checkpoint."""
    path = Path(path)
    if not path.is_file():
        raise NetworkError(f"{path}: checkpoint not found")
    try:
        model, info = model_from_checkpoint(path)
    except (KeyError, RuntimeError, ValueError, TypeError, EOFError, OSError, pickle.UnpicklingError) as err:
        raise NetworkError(f"{path}: not a loadable {task} checkpoint of this toolkit: {err}") from None
    if info["task"] != task:
        raise NetworkError(f"{path}: a {info['task']} checkpoint where a {task} checkpoint is needed")
    cfg = info["config"]
    if task == "jornet" and cfg.data.full_frame:
        raise NetworkError(
            f"{path}: a single-CNN (data.full_frame) checkpoint; the tracker needs JORNet crops"
        )
    if backend == "torch":
        run = _torch_runner(model, threads)
    elif backend == "onnx":
        run = _onnx_runner(model, info, path, threads, cache_dir)
    else:
        raise NetworkError(f"backend must be 'torch' or 'onnx', got {backend!r}")
    return Network(task, cfg, JOINT_SETS[cfg.model.joints], run, backend, path)
