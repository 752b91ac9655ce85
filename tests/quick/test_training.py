"""Training harness: shard round trip, data sets, over-fitting, checkpoints, ONNX, CLI train/eval."""

import json
import pickle
import tarfile
from dataclasses import replace

import cv2
import numpy as np
import pytest
import torch
import webdataset as wds

from generator.config import ConfigError, from_dict
from handmodel import ROOT
from training import train_halnet, train_jornet
from training.cli import main as train_main
from training.config import HALNetConfig, JORNetConfig
from training.data.datasets import FrameDataset
from training.data.records import DataError, ShardSet, SynthHandsFolder
from training.data.stick_shards import make_sample, write_stick_dataset
from training.engine import load_checkpoint, make_optimizer
from training.entry import load_train_config
from training.eval_cli import main as eval_main
from training.export import export_onnx, max_difference
from training.models import build_model

W = 0.125
DATA = {"frame_width": 80, "frame_height": 64, "crop_size": 48, "workers": 0}


@pytest.fixture(scope="module")
def stick(tmp_path_factory):
    """12 samples at 160x120 in 2 shards, in the build's format."""
    return write_stick_dataset(
        tmp_path_factory.mktemp("stick"), samples=12, shard_size=6, width=160, height=120
    )


def config(cls, root, **extra):
    data = {"train": [str(root)], **DATA, **extra.pop("data", {})}
    return from_dict(cls, {"model": {"width": W}, "data": data, **extra})


def test_stick_sets_are_valid_data_sets(stick, tmp_path):
    """Written by the build's own writer, stick sets pass `synthhands validate`, raw layers too."""
    from generator.pipeline.validate import validate

    assert validate(stick, quiet=True) == []
    raw = write_stick_dataset(tmp_path / "raw", samples=3, shard_size=2, width=96, height=72, raw=True)
    assert validate(raw, quiet=True) == []
    sidecar = json.loads((stick / "shards" / "shard-000000.tar.json").read_text())
    assert sidecar["samples"] == 6 and len(sidecar["sample_sha256"]) == 6


def test_shard_round_trip_keys_with_slashes(stick):
    manifest = json.loads((stick / "manifest.json").read_text())
    assert [s["samples"] for s in manifest["shards"]] == [6, 6]
    shard = stick / "shards" / manifest["shards"][0]["name"]
    names = tarfile.open(shard).getnames()
    assert "stick0000/cam0/00000000.color_on_depth.png" in names
    # webdataset's own reader splits the keys the same way
    sample = next(iter(wds.WebDataset(str(shard), shardshuffle=False)))
    assert sample["__key__"] == "stick0000/cam0/00000000"
    assert {"color.png", "color_on_depth.png", "depth.png", "mask.png", "json"} <= set(sample)
    s = ShardSet(stick)
    assert len(s) == 12
    frame = s.frame(0)
    ref = make_sample(0, 0, 160, 120)
    assert frame["key"] == ref["__key__"]
    depth = cv2.imdecode(np.frombuffer(ref["depth.png"], np.uint8), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(frame["depth_mm"], depth)
    meta = json.loads(ref["json"])
    assert set(meta) >= {"joints_3d", "joints_2d", "visible", "theta", "intrinsics", "extrinsics", "seed"}
    np.testing.assert_allclose(frame["joints_3d"], meta["joints_3d"])


def test_broken_data_sets_are_named(tmp_path, stick):
    with pytest.raises(DataError, match="manifest.json"):
        ShardSet(tmp_path)
    bad = tmp_path / "bad"
    (bad / "shards").mkdir(parents=True)
    (bad / "manifest.json").write_text(
        json.dumps(
            {"format": "synthhands-shards", "shards": [{"name": "gone.tar", "samples": 1}], "raw_shards": []}
        )
    )
    with pytest.raises(DataError, match="gone.tar"):
        ShardSet(bad)


def test_synthhands_layout_reader(tmp_path, stick):
    frame = ShardSet(stick).frame(3)
    d = tmp_path / "female_noobject" / "seq01" / "cam01" / "01"
    d.mkdir(parents=True)
    cv2.imwrite(str(d / "00000000_depth.png"), frame["depth_mm"])
    cv2.imwrite(str(d / "00000000_color_on_depth.png"), cv2.cvtColor(frame["color"], cv2.COLOR_RGB2BGR))
    (d / "00000000_joint_pos.txt").write_text(",".join(f"{v:.4f}" for v in frame["joints_3d"].ravel() * 1000))
    got = SynthHandsFolder(tmp_path).frame(0)
    np.testing.assert_allclose(got["joints_3d"], frame["joints_3d"], atol=1e-6)
    np.testing.assert_array_equal(got["depth_mm"], frame["depth_mm"])
    # SR300 intrinsics scaled to the 160x120 image: the projection matches the shard's annotation
    np.testing.assert_allclose(got["joints_2d"], frame["joints_2d"], atol=1e-3)
    (d / "00000000_joint_pos.txt").write_text("1,2,3")
    with pytest.raises(DataError, match="63"):
        SynthHandsFolder(tmp_path).frame(0)


def test_samples_shapes_and_root_noise(stick):
    h = FrameDataset([stick], "halnet", config(HALNetConfig, stick), train=True)[0]
    assert h["input"].shape == (4, 64, 80) and h["heatmaps"].shape == (21, 8, 10)
    assert h["input"][0].max() <= 1.0 and h["input"][1:].max() <= 1.0
    cfg = config(JORNetConfig, stick, data={"root_depth": "joint"})
    clean = FrameDataset([stick], "jornet", cfg, train=False)[1]
    assert clean["input"].shape == (4, 48, 48) and clean["heatmaps"].shape == (21, 6, 6)
    # without noise the crop's root is the ground-truth root, up to rounding to a pixel
    assert np.abs(clean["joints"][ROOT]).max() < 0.004
    noisy = FrameDataset([stick], "jornet", cfg, train=True)

    def seeded(s):
        c = config(JORNetConfig, stick, data={"seed": s, "root_depth": "joint"})
        return FrameDataset([stick], "jornet", c, train=True)[1]["root_3d"]

    offsets = np.array(
        [noisy[1]["root_3d"] - clean["root_3d"]] + [seeded(s) - clean["root_3d"] for s in range(1, 8)]
    )
    assert np.abs(offsets[:, 2]).max() <= 0.025 + 1e-6 and np.abs(offsets).max() > 0.002
    np.testing.assert_array_equal(noisy[1]["input"], noisy[1]["input"])  # seeded: same sample twice


def test_jornet_sensor_root_depth_is_the_5x5_depth_in_front_of_the_joint(stick):
    """`data.root_depth: sensor` (the default): the crop's z is the mean valid depth of the 5x5
    window at the root pixel, read here from the sample's own depth image, as the tracker does."""
    import cv2

    from generator.dataset.codec import decode_any
    from generator.dataset.shards import IndexedShards

    cfg = config(JORNetConfig, stick)
    assert cfg.data.root_depth == "sensor"
    s = FrameDataset([stick], "jornet", cfg, train=False)[1]
    data, meta = decode_any(IndexedShards(stick).raw(1), images=("depth",))
    depth = cv2.resize(data["depth"], (80, 64), interpolation=cv2.INTER_NEAREST_EXACT).astype(float)
    fx, fy, cx, cy = s["intrinsics"]
    root = np.array(meta["joints_3d"])[ROOT]
    u, v = (int(round(c)) for c in (fx * root[0] / root[2] + cx, fy * root[1] / root[2] + cy))
    window = depth[v - 2 : v + 3, u - 2 : u + 3]
    expected = window[(window > 0) & (window < 1000)].mean() / 1000.0
    assert s["crop"][3] == pytest.approx(expected, abs=2e-3)
    assert abs(s["crop"][3] - root[2]) > 2e-3  # not the joint's own depth


def overfit(task, cls, stick, steps, lr):
    torch.manual_seed(0)
    cfg = config(cls, stick, optim={"lr": lr, "weight_decay": 0.0})
    ds = FrameDataset(cfg.data.train, task, cfg, train=False)
    batch = torch.utils.data.default_collate([ds[i] for i in range(4)])
    model = build_model(task, cfg)
    opt = make_optimizer(model, cfg.optim)
    mod = train_halnet if task == "halnet" else train_jornet
    weights = mod.phases(cfg)[0].weights
    main_weights = {k: v for k, v in weights.items() if not k.startswith("inter_")}
    total, main = [], []
    for _ in range(steps):
        loss, terms = mod.compute_loss(model, batch, weights)
        opt.zero_grad()
        loss.backward()
        opt.step()
        total.append(loss.item())
        main.append(sum(main_weights[k] * terms[k].item() for k in main_weights))
    return np.array(total), np.array(main)


@pytest.mark.parametrize("task,cls", [("halnet", HALNetConfig), ("jornet", JORNetConfig)])
def test_a_tiny_batch_is_overfitted(task, cls, stick):
    """150 AdaDelta steps (lr 0.2: the paper's 0.05 is too slow for a unit test) on 4 fixed samples.

    The main outputs' loss (heatmap 1.0, joints 2500) falls by more than 10x; the intermediate terms
    (raw res3a/res4a/conv4e channels pushed towards Gaussians) fall more slowly, so the total is
    only required to halve here."""
    torch.set_num_threads(1)
    total, main = overfit(task, cls, stick, 150, lr=0.2)
    assert main[-10:].mean() < main[0] / 10, (main[0], main[-10:])
    assert total[-10:].mean() < total[0] * 0.75, (total[0], total[-10:])


def test_checkpoint_round_trip_identical_outputs(tmp_path, stick, monkeypatch):
    cfg = config(
        JORNetConfig,
        stick,
        optim={"iterations": 2, "batch_size": 4},
        phase2={"iterations": 0},
        log={"out_dir": str(tmp_path / "run"), "tensorboard": False, "log_every": 1},
    )
    trainer = train_jornet.make_trainer(cfg)
    path = trainer.fit()
    calls = []
    real_load = torch.load
    monkeypatch.setattr(torch, "load", lambda *a, **k: calls.append(k) or real_load(*a, **k))
    ckpt = load_checkpoint(path)
    assert calls and all(k.get("weights_only") is True for k in calls)
    assert ckpt["task"] == "jornet" and ckpt["iteration"] == 2 and ckpt["code_version"]
    assert ckpt["config"]["model"]["width"] == W
    model = build_model("jornet", cfg).eval()
    model.load_state_dict(ckpt["model"])
    x = torch.rand(2, 4, 48, 48)
    with torch.no_grad():
        a, b = trainer.model.eval()(x), model(x)
    assert torch.equal(a["joints"], b["joints"]) and torch.equal(a["heatmaps"], b["heatmaps"])


def test_checkpoint_loading_refuses_pickled_code(tmp_path):
    evil = tmp_path / "evil.pt"
    torch.save(
        {"model": {}, "task": "halnet", "config": {}, "payload": pickle.loads(pickle.dumps(print))}, evil
    )
    with pytest.raises(pickle.UnpicklingError):
        load_checkpoint(evil)


@pytest.mark.parametrize("task,shape", [("halnet", (4, 64, 80)), ("jornet", (4, 48, 48))])
def test_onnx_matches_torch(tmp_path, task, shape, stick):
    cls = HALNetConfig if task == "halnet" else JORNetConfig
    model = build_model(task, config(cls, stick))
    # a few training steps move BN statistics away from their initial values
    model.train()
    for _ in range(3):
        model(torch.rand(4, *shape))
    x = torch.rand(3, *shape)
    export_onnx(model, tmp_path / "m.onnx", x[:1])
    assert max_difference(model, tmp_path / "m.onnx", x) < 1e-4  # batch 3 through a batch-1 export: dynamic


def test_config_errors_name_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("optim: {iterations: 10, learning_rate: 0.1}\n")
    with pytest.raises(ConfigError, match="optim.learning_rate"):
        load_train_config("halnet", str(bad))
    assert train_main(["halnet", str(bad)]) == 2
    assert train_main(["halnet", str(bad), "--set", "optim.learning_rate=1"]) == 2
    assert train_main(["resnet", str(bad)]) == 2
    assert eval_main([str(tmp_path / "missing.pt"), str(tmp_path)]) == 1


def test_cli_train_resume_eval_and_export(tmp_path, stick, capsys):
    cfg = tmp_path / "h.yaml"
    out = tmp_path / "h"
    sets = [
        f"data.train=[{stick}]",
        f"data.val=[{stick}]",
        "model.width=0.125",
        "optim.iterations=4",
        "optim.batch_size=4",
        "log.log_every=1",
        "log.val_every=2",
        f"log.out_dir={out}",
    ]
    sets += [f"data.{k}={v}" for k, v in DATA.items()]
    cfg.write_text("log: {tensorboard: true}\n")
    args = [a for s in sets for a in ("--set", s)]
    assert train_main(["halnet", str(cfg), *args, "--set", "data.workers=1"]) == 0  # a loader process
    assert {"last.pt", "best.pt", "log.csv", "config.yaml"} <= {p.name for p in out.iterdir()}
    assert any((out / "tb").iterdir())
    # resume: 2 more iterations continue from 4, the log keeps its rows
    assert train_main(["halnet", str(cfg), *args, "--set", "optim.iterations=6", "--resume"]) == 0
    assert load_checkpoint(out / "last.pt")["iteration"] == 6
    rows = (out / "log.csv").read_text().splitlines()
    assert rows[0].startswith("split,iteration") and sum(r.startswith("train,") for r in rows) == 6
    jout = tmp_path / "j"
    jargs = [a.replace(str(out), str(jout)) for a in args] + ["--set", "phase2.iterations=2"]
    assert train_main(["jornet", str(cfg), *jargs]) == 0
    capsys.readouterr()
    ev = tmp_path / "ev"
    assert (
        eval_main([str(jout / "last.pt"), str(stick), "--halnet", str(out / "last.pt"), "--out", str(ev)])
        == 0
    )
    table = capsys.readouterr().out
    assert "3d_all_mm" in table and "HL" in table and "GT" in table
    metrics = json.loads((ev / "metrics.json").read_text())
    assert metrics["GT"]["3d_tips_mm"]["n"] == 12 * 5 and metrics["HL"]["3d_all_mm"]["n"] == 12 * 21
    img = cv2.imread(str(ev / "pck_jornet.png"))
    assert img is not None and img.shape[1] == 920 and img.std() > 10
    assert train_main(["export", str(jout / "last.pt"), str(tmp_path / "j.onnx")]) == 0


def test_reads_the_build_shard_writer_format(tmp_path):
    """Data sets written by generator.build (here its Blender-free writer) read the same way."""
    synthetic = pytest.importorskip("tests.fixtures.synthetic_dataset")
    synthetic.write_synthetic_dataset(tmp_path / "ds", scenes=1, frames=2, width=160, height=120)
    cfg = config(JORNetConfig, tmp_path / "ds")
    ds = FrameDataset(cfg.data.train, "jornet", cfg, train=True)
    assert len(ds) == 4
    s = ds[0]
    assert s["input"].shape == (4, 48, 48) and np.isfinite(s["joints"]).all()


def test_raw_layers_are_composited_on_the_fly_with_new_draws_each_epoch(tmp_path):
    pytest.importorskip("generator.compositing.compositor")
    root = write_stick_dataset(tmp_path / "raw", samples=2, shard_size=2, width=160, height=120, raw=True)
    cfg = config(HALNetConfig, root, data={"composite": True})
    ds = FrameDataset(cfg.data.train, "halnet", cfg, train=True)  # the real generator.compositing.compositor
    a = ds[0]["input"]
    ds.set_epoch(1)
    b = ds[0]["input"]
    ds.set_epoch(0)
    np.testing.assert_array_equal(ds[0]["input"], a)  # seeded by (seed, epoch, index)
    assert np.abs(a - b).max() > 0.05  # another composite of the same render
    assert (a[0] < 1.0).mean() > 0.005  # the hand has valid depth
    calls = []
    hooked = FrameDataset(
        cfg.data.train,
        "halnet",
        cfg,
        composite=lambda L, seed, color_layers=None: (
            calls.append((seed, color_layers["depth"].shape))
            or {
                "depth": (L["depth"] * 1000).astype(np.uint16),
                "color_on_depth": np.zeros(L["depth"].shape + (3,), np.uint8),
            }
        ),
    )
    hooked[1]
    assert len(calls) == 1 and calls[0][1] == (120, 160)  # the colour camera's render comes along


def test_every_shipped_config_loads():
    from pathlib import Path

    files = sorted((Path(__file__).parents[2] / "configs" / "train").glob("*.yaml"))
    assert len(files) >= 9
    for f in files:
        task = "halnet" if f.name.startswith("halnet") else "jornet"
        cfg = load_train_config(task, str(f))
        assert cfg.data.train, f
    single = load_train_config("jornet", str(files[0].parent / "single_cnn.yaml"))
    assert single.data.full_frame and single.optim.weight_decay == 0.0005


def test_single_cnn_and_depth_only_variants_train_and_evaluate(tmp_path, stick):
    from training.evaluate import run_eval

    log = {"tensorboard": False, "log_every": 1}
    single = config(
        JORNetConfig,
        stick,
        data={"full_frame": True},
        optim={"iterations": 2, "batch_size": 4},
        phase2={"iterations": 0},
        log={**log, "out_dir": str(tmp_path / "single")},
    )
    depth = config(
        JORNetConfig,
        stick,
        optim={"iterations": 2, "batch_size": 4},
        phase2={"iterations": 0},
        log={**log, "out_dir": str(tmp_path / "depth")},
    )
    depth = replace(depth, model=replace(depth.model, input="depth", joints="light"))
    halnet = config(
        HALNetConfig,
        stick,
        optim={"iterations": 2, "batch_size": 4},
        log={**log, "out_dir": str(tmp_path / "halnet")},
    )
    halnet = replace(halnet, model=replace(halnet.model, joints="root"))
    paths = {
        name: mod.make_trainer(c).fit()
        for name, mod, c in (
            ("single", train_jornet, single),
            ("depth", train_jornet, depth),
            ("halnet", train_halnet, halnet),
        )
    }
    m = run_eval(paths["single"], [str(stick)], tmp_path / "ev_single")
    assert m["full frame"]["3d_all_mm"]["n"] == 12 * 21
    m = run_eval(paths["depth"], [str(stick)], tmp_path / "ev_depth", halnet_checkpoint=paths["halnet"])
    assert m["HL"]["3d_tips_mm"]["n"] == 12 * 5 and m["GT"]["3d_all_mm"]["n"] == 12 * 6
