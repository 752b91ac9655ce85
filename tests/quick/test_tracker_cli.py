"""The tracker's commands on real files: checkpoints of this toolkit (untrained, small), a stick
data set in the build's format, an EgoDexter-layout folder; the ONNX backend against eager at the
paper's full width."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import torch
from test_tracker import write_egodexter

from generator.config import from_dict, to_dict
from tracker.backends import NetworkError, load_network
from tracker.cli import main as track_main
from tracker.eval_cli import main as eval_main
from training.config import HALNetConfig, JORNetConfig
from training.data.stick_shards import write_stick_dataset
from training.engine import save_checkpoint
from training.models import build_model


def checkpoint(path, task: str, width: float = 0.125, frame=(80, 64), crop: int = 48, seed: int = 0, **model):
    torch.manual_seed(seed)
    cls = HALNetConfig if task == "halnet" else JORNetConfig
    cfg = from_dict(
        cls,
        {
            "model": {"width": width, **model},
            "data": {"frame_width": frame[0], "frame_height": frame[1], "crop_size": crop},
        },
    )
    net = build_model(task, cfg).eval()
    save_checkpoint(path, model=net.state_dict(), task=task, config=to_dict(cfg), iteration=0)
    return path


def cli(nets, data, out, *extra) -> list[str]:
    """The command line of `track` / `eval-tracker` on `data` with the checkpoints `nets`; every
    frame tracked (untrained networks have weak maxima)."""
    h, j = nets
    return [str(data), "--halnet", str(h), "--jornet", str(j), "--out", str(out), "--set", "root.lost_peak=0",
            *extra]  # fmt: skip


@pytest.fixture(scope="module")
def nets(tmp_path_factory):
    d = tmp_path_factory.mktemp("nets")
    return checkpoint(d / "h.pt", "halnet"), checkpoint(d / "j.pt", "jornet")


@pytest.fixture(scope="module")
def stick(tmp_path_factory):
    return write_stick_dataset(
        tmp_path_factory.mktemp("stick") / "s", samples=6, shard_size=3, width=160, height=120
    )


def test_track_writes_arrays_lines_video_and_sheet(nets, stick, tmp_path):
    out = tmp_path / "track"
    assert track_main(cli(nets, stick, out)) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary) >= 1
    folder = next(p for p in out.iterdir() if p.is_dir() and (p / "track.npz").exists())
    z = np.load(folder / "track.npz")
    T = len(z["lost"])
    assert z["joints_3d"].shape == (T, 21, 3) and z["theta"].shape == (T, 26) and T >= 1
    assert z["timings_ms"].shape == (T, 7)
    lines = (folder / "frames.jsonl").read_text().splitlines()
    assert len(lines) == T and "joints_3d" in json.loads(lines[0])
    cap = cv2.VideoCapture(str(folder / "overlay.mp4"))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == T
    assert cv2.imread(str(folder / "sheet.jpg")) is not None
    m = json.loads((folder / "metrics.json").read_text())
    assert {"joints_3d_mm", "tips_3d_mm", "joints_2d_px", "lost_share"} <= set(m)


def test_eval_tracker_on_egodexter_layout(nets, tmp_path):
    write_egodexter(tmp_path / "ego", frames=3)
    out = tmp_path / "eval"
    assert eval_main(cli(nets, tmp_path / "ego", out, "--ablation")) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert set(m) == {
        "no fit (raw)",
        "3D fit (si)",
        "2D fit (si)",
        "2D+3D fit (si)",
        "3D fit (mm)",
        "2D+3D fit (mm)",
    }
    desk = m["2D+3D fit (si)"]["sequences"]["Desk"]
    assert desk["tips_frame"] == "color" and desk["annotated_tips"] == 14  # 3 x 5 less one
    assert (out / "pck.png").is_file() and "tips 3D mm" in (out / "table.txt").read_text()


def test_bad_inputs_exit_2_naming_them(nets, stick, tmp_path, capsys):
    h, j = nets
    args = ["--out", str(tmp_path / "o")]
    assert track_main([str(tmp_path / "nothing"), "--halnet", str(h), "--jornet", str(j), *args]) == 2
    assert "nothing" in capsys.readouterr().err
    assert track_main([str(stick), "--halnet", str(j), "--jornet", str(j), *args]) == 2  # wrong task
    assert "a jornet checkpoint where a halnet checkpoint is needed" in capsys.readouterr().err
    assert (
        track_main([str(stick), "--halnet", str(h), "--jornet", str(j), *args, "--set", "fit.mode=4d"]) == 2
    )
    assert "fit.mode" in capsys.readouterr().err
    other = checkpoint(tmp_path / "h160.pt", "halnet", frame=(160, 120))
    assert track_main([str(stick), "--halnet", str(other), "--jornet", str(j), *args]) == 2
    assert "different frame sizes" in capsys.readouterr().err


def test_broken_frames_are_lost_and_the_rest_tracked(nets, stick, tmp_path):
    """A truncated PNG inside a SynthHands-layout sequence (the first frame, the worst case: its
    size is unknown): that frame is marked lost, naming the file; the frames after it are tracked."""
    from generator.dataset import shards
    from generator.dataset.readers.synthhands import frame_stem, write_frame

    sh = tmp_path / "sh"
    for i, (_, images, ann) in enumerate(shards.iter_samples(stick)):
        png = {
            k: cv2.imencode(".png", images[k] if k == "depth" else images[k][..., ::-1])[1].tobytes()
            for k in ("depth", "color_on_depth")
        }
        write_frame(frame_stem(sh, "female", False, 1, 1, 0, i), joints_m=np.array(ann["joints_3d"]), png=png)
    depth = sorted(p for p in sh.rglob("*_depth.png") if not p.name.endswith("_on_depth.png"))
    depth[0].write_bytes(depth[0].read_bytes()[:40])
    out = tmp_path / "t"
    assert track_main(cli(nets, sh, out)) == 0
    lines = [json.loads(x) for f in sorted(out.rglob("frames.jsonl")) for x in f.read_text().splitlines()]
    broken = [x for x in lines if depth[0].name in x["message"]]
    assert len(broken) == 1 and broken[0]["lost"]
    assert sum(not x["lost"] for x in lines) == len(lines) - 1


def test_onnx_backend_matches_eager_at_full_width(tmp_path):
    """The paper's JORNet (width 1.0, 128x128 crops): ONNX Runtime against eager PyTorch within
    1e-4 on outputs of order 1e-1, while a single changed layer (one batch-norm's mean shifted by
    a tenth of its spread) moves the outputs by orders of magnitude more."""
    path = checkpoint(tmp_path / "jfull.pt", "jornet", width=1.0, frame=(320, 240), crop=128)
    x = np.random.default_rng(0).random((1, 4, 128, 128), dtype=np.float32)
    eager = load_network(path, "jornet", "torch")(x)
    onnx = load_network(path, "jornet", "onnx", cache_dir=tmp_path / "onnx")(x)
    scale = max(float(np.abs(eager[k]).max()) for k in eager)
    diff = max(float(np.abs(onnx[k] - eager[k]).max()) for k in eager)
    assert diff < 1e-4 and scale > 1e-3, (diff, scale)
    ckpt = torch.load(path, weights_only=True)
    key = "trunk.stem.0.1.running_mean"  # the first batch norm (branch ends start at zero)
    ckpt["model"][key] = (
        ckpt["model"][key] + 0.1 * ckpt["model"][key.replace("running_mean", "running_var")].sqrt()
    )
    torch.save(ckpt, tmp_path / "wrong.pt")
    wrong = load_network(tmp_path / "wrong.pt", "jornet", "torch")(x)
    assert max(float(np.abs(wrong[k] - eager[k]).max()) for k in eager) > 100 * max(diff, 1e-7)
    with pytest.raises(NetworkError, match="jfull.pt"):
        load_network(path, "halnet")


def test_eval_tracker_oracle_ablation_on_a_synthhands_sequence(tmp_path):
    """A coherent 40-frame sequence in the SynthHands layout, oracle networks with 10 mm noise:
    the paper's 2D+3D fit (SI units) cuts the fingertips' jitter and their 2D error against the
    unfitted joints; the kinematic ablation's six settings are all reported."""
    from test_tracker import render_frame

    from generator.dataset.calibration import SR300_DEPTH
    from generator.dataset.readers.synthhands import frame_stem, write_frame
    from tests.fixtures.oracle import motion

    intr = SR300_DEPTH.scaled(160, 120)
    for i, joints in enumerate(motion(40)):
        f = render_frame(joints, intr)
        png = {"depth": cv2.imencode(".png", f.depth_mm)[1].tobytes(),
               "color_on_depth": cv2.imencode(".png", f.color[..., ::-1])[1].tobytes()}  # fmt: skip
        write_frame(frame_stem(tmp_path / "sh", "male", False, 2, 1, 0, i), joints_m=joints, png=png)
    out = tmp_path / "eval"
    assert eval_main([str(tmp_path / "sh"), "--oracle", "10", "--out", str(out), "--ablation"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    raw, full = m["no fit (raw)"]["overall"], m["2D+3D fit (si)"]["overall"]
    assert full["tips_jitter_mm"] < 0.5 * raw["tips_jitter_mm"], (raw, full)
    assert full["tips_2d_px"] < raw["tips_2d_px"] and full["joints_3d_mm"] < raw["joints_3d_mm"]
    assert len(m) == 6
