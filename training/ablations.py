"""The paper's ablations in one command, on one held-out test set:

    synthhands ablations SCALE --out DIR [--egodexter PATH] [--executor local|ray|slurm] [--workers N]
    make ablations SCALE=tiny|mini|paper

SCALE is `tiny`, `mini`, `paper` (configs/ablations/SCALE.yaml) or a YAML file of the same form
(`AblationConfig`). The run builds (or reuses) the training, validation and test sets and the test
sequences (the test ones with `split: test`, so they share no background, texture, object or motion
with the training sets: generator/dataset/splits.py), trains every variant for every seed, evaluates
all of them on the same test set, tracks the test sequences, and writes DIR/report/: results.md
(experiment, our figure with its spread over seeds, the paper's, whether the paper's ordering
holds), results.csv, the PCK plots, and DIR/stages.json (wall time of every stage). Every step's
resolved config is written to DIR/configs/ before it runs. It resumes: a finished build, training
run or evaluation is reused, a killed one continues (builds and training resume themselves).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from generator.config import ConfigError, load_config, merge

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
HALNET_VARIANTS = {
    "halnet": {},
    "halnet_root": {"model": {"joints": "root"}},
    "halnet_resnet50": {"model": {"trunk": "resnet50"}},
    "halnet_depth": {"model": {"input": "depth"}},
}
JORNET_VARIANTS = {
    "jornet": {},
    "jornet_light": {"model": {"joints": "light"}},
    "jornet_depth": {"model": {"input": "depth"}},
    "single_cnn": {"data": {"full_frame": True}},
}


@dataclass
class Step:
    config: str
    """A config file (relative to configs/ or absolute)."""
    set: dict[str, Any] = field(default_factory=dict)
    """Nested overrides merged into it."""


@dataclass
class Builds:
    train: Step
    val: Step
    test: Step
    sequences: Step
    """Test sequences for the tracking row (frame_step 1, `sequence_augmentation`)."""


@dataclass
class AblationConfig:
    scale: str
    builds: Builds
    halnet: Step
    jornet: Step
    seeds: list[int] = field(default_factory=lambda: [0])
    """Training seeds of every variant (the spread in the report is over these)."""
    timing_repeats: int = field(default=10, metadata=dict(min=1, max=1000))
    """Forward passes per network for the speed row (trimmed vs ResNet-50)."""
    meaningless: bool = False
    """Label every figure as meaningless (the tiny scale: the pipeline, not the result)."""


def _config_path(name: str) -> Path:
    p = Path(name)
    return p if p.is_absolute() or p.exists() else CONFIGS / p


def resolved(step: Step, extra: dict | None = None) -> dict:
    """The step's config file merged with its overrides (and `extra`)."""
    path = _config_path(step.config)
    try:
        base = yaml.safe_load(path.read_text()) or {}
    except OSError as err:
        raise ConfigError(f"{path}: cannot read: {err}") from None
    return merge(merge(base, step.set), extra or {})


class Run:
    """One ablation run's folder: configs, data, runs, evals, report and the stage clock."""

    def __init__(self, cfg: AblationConfig, out: Path, python: str = sys.executable, build_args=()):
        self.cfg, self.out, self.python, self.build_args = cfg, Path(out), python, list(build_args)
        for sub in ("configs", "data", "runs", "eval", "report"):
            (self.out / sub).mkdir(parents=True, exist_ok=True)
        self.stages_path = self.out / "stages.json"
        self.stages = json.loads(self.stages_path.read_text()) if self.stages_path.exists() else {}

    def _run(self, name: str, cmd: list[str]) -> None:
        """Run a subcommand, log to DIR/logs/NAME.log, record its wall time; raise on failure."""
        (self.out / "logs").mkdir(exist_ok=True)
        log = self.out / "logs" / f"{name}.log"
        start = time.perf_counter()
        with open(log, "a") as f:
            f.write(f"$ {' '.join(cmd)}\n")
            f.flush()
            proc = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
        if proc.returncode != 0:
            raise RuntimeError(f"{name}: `{' '.join(cmd)}` failed with status {proc.returncode} (log: {log})")
        self.stages[name] = self.stages.get(name, 0.0) + time.perf_counter() - start
        self.stages_path.write_text(json.dumps(self.stages, indent=1))

    def _write(self, name: str, data: dict) -> Path:
        path = self.out / "configs" / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        return path

    def data(self, name: str) -> Path:
        return self.out / "data" / name

    def build(self, name: str) -> Path:
        """Build (or finish) data set `name` of the config's builds."""
        out = self.data(name)
        manifest = out / "manifest.json"
        if manifest.exists() and json.loads(manifest.read_text()).get("complete"):
            return out
        path = self._write(f"build_{name}", resolved(getattr(self.cfg.builds, name)))
        self._run(
            f"build_{name}",
            [self.python, "-m", "synthhands", "build", str(path), "--out", str(out), *self.build_args],
        )
        return out

    def train(self, task: str, variant: str, change: dict, seed: int) -> Path:
        """Train (or finish) one variant for one seed; -> its best checkpoint."""
        name = f"{variant}_s{seed}"
        folder = self.out / "runs" / name
        done = folder / "DONE"
        if done.exists():
            return folder / "best.pt"
        step = self.cfg.halnet if task == "halnet" else self.cfg.jornet
        extra = merge(
            change,
            {
                "data": {"train": [str(self.data("train"))], "val": [str(self.data("val"))], "seed": seed},
                "log": {"out_dir": str(folder)},
            },
        )
        path = self._write(name, resolved(step, extra))
        self._run(f"train_{name}", [self.python, "-m", "synthhands", "train", task, str(path), "--resume"])
        done.write_text("finished\n")
        return folder / "best.pt"

    def evaluate(self, name: str, checkpoint: Path, halnet: Path | None = None) -> dict:
        """`synthhands eval` on the test set (-> its metrics.json), reused when present."""
        out = self.out / "eval" / name
        metrics = out / "metrics.json"
        if not metrics.exists():
            cmd = [
                self.python,
                "-m",
                "synthhands",
                "eval",
                str(checkpoint),
                str(self.data("test")),
                "--out",
                str(out),
            ]
            if halnet is not None:
                cmd += ["--halnet", str(halnet)]
            self._run(f"eval_{name}", cmd)
        return json.loads(metrics.read_text())

    def track(self, name: str, halnet: Path, jornet: Path, data: Path) -> dict:
        """`synthhands eval-tracker --ablation` on `data` (-> metrics.json), reused when present."""
        out = self.out / "eval" / name
        metrics = out / "metrics.json"
        if not metrics.exists():
            self._run(
                f"track_{name}",
                [
                    self.python,
                    "-m",
                    "synthhands",
                    "eval-tracker",
                    str(data),
                    "--halnet",
                    str(halnet),
                    "--jornet",
                    str(jornet),
                    "--out",
                    str(out),
                    "--ablation",
                ],
            )
        return json.loads(metrics.read_text())


def forward_times(cfg: AblationConfig, repeats: int) -> dict:
    """Median forward ms of the trimmed and the full ResNet-50 trunk at the paper's input sizes, on
    this machine (GPU when there is one): {"halnet": (trimmed, resnet50), "jornet": (...)}."""
    import statistics

    import torch

    from training.models import HALNet, JORNet

    dev = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    out = {}
    for name, make, shape in (
        ("halnet", lambda t: HALNet(4, 21, t), (1, 4, 240, 320)),
        ("jornet", lambda t: JORNet(4, 21, t), (1, 4, 128, 128)),
    ):
        times = []
        for trunk in ("trimmed", "resnet50"):
            m = make(trunk).eval().to(dev)
            x = torch.rand(*shape, device=dev)
            with torch.no_grad():
                for _ in range(3):
                    m(x)
                samples = []
                for _ in range(repeats):
                    if dev.type == "cuda":
                        torch.cuda.synchronize()
                    t = time.perf_counter()
                    m(x)
                    if dev.type == "cuda":
                        torch.cuda.synchronize()
                    samples.append((time.perf_counter() - t) * 1000)
            times.append(statistics.median(samples))
        out[name] = tuple(times)
    out["device"] = str(dev)
    return out


def run_all(cfg: AblationConfig, out: Path, egodexter: str | None = None, build_args=()) -> Path:
    """Every step, then the report; -> the path of results.md."""
    from training.ablation_report import write_report

    run = Run(cfg, out, build_args=build_args)
    for name in ("train", "val", "test", "sequences"):
        run.build(name)
    evals: dict[str, list[dict]] = {}
    ckpts: dict[tuple[str, int], Path] = {}
    for seed in cfg.seeds:
        for variant, change in HALNET_VARIANTS.items():
            ckpts[variant, seed] = run.train("halnet", variant, change, seed)
            evals.setdefault(variant, []).append(run.evaluate(f"{variant}_s{seed}", ckpts[variant, seed]))
        for variant, change in JORNET_VARIANTS.items():
            ckpts[variant, seed] = run.train("jornet", variant, change, seed)
            hal = (
                None
                if variant == "single_cnn"
                else ckpts["halnet_depth" if variant == "jornet_depth" else "halnet", seed]
            )
            evals.setdefault(variant, []).append(
                run.evaluate(f"{variant}_s{seed}", ckpts[variant, seed], hal)
            )
        evals.setdefault("tracking", []).append(
            run.track(
                f"tracking_s{seed}", ckpts["halnet", seed], ckpts["jornet", seed], run.data("sequences")
            )
        )
        if egodexter:
            evals.setdefault("tracking_egodexter", []).append(
                run.track(f"egodexter_s{seed}", ckpts["halnet", seed], ckpts["jornet", seed], Path(egodexter))
            )
    timing_file = out / "eval" / "forward_times.json"
    if not timing_file.exists():
        start = time.perf_counter()
        timing_file.write_text(json.dumps(forward_times(cfg, cfg.timing_repeats)))
        run.stages["timing"] = time.perf_counter() - start
        run.stages_path.write_text(json.dumps(run.stages, indent=1))
    for step in ("train", "val", "test", "sequences"):
        src = out / "configs" / f"build_{step}.yaml"
        if src.exists():
            shutil.copy(src, out / "report" / src.name)
    return write_report(cfg, out, evals, json.loads(timing_file.read_text()), run.stages)


def load(scale: str) -> AblationConfig:
    path = Path(scale) if scale.endswith((".yaml", ".yml")) else CONFIGS / "ablations" / f"{scale}.yaml"
    if not path.is_file():
        raise ConfigError(f"{scale}: no such scale (tiny, mini, paper) or config file")
    return load_config(path, AblationConfig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="synthhands ablations", description=__doc__.split("\n\n")[0])
    p.add_argument("scale", help="tiny, mini, paper, or an ablation YAML (configs/ablations/)")
    p.add_argument("--out", required=True, help="run folder (reused: a rerun resumes)")
    p.add_argument("--egodexter", help="EgoDexter folder: also run the tracking rows on it")
    p.add_argument(
        "--executor", choices=("local", "ray", "slurm"), help="builds: synthhands build --executor"
    )
    p.add_argument("--workers", type=int, help="builds: synthhands build --workers")
    args = p.parse_args(argv)
    try:
        cfg = load(args.scale)
    except ConfigError as err:
        print(f"synthhands ablations: {err}", file=sys.stderr)
        return 2
    build_args = (["--executor", args.executor] if args.executor else []) + (
        ["--workers", str(args.workers)] if args.workers else []
    )
    try:
        report = run_all(cfg, Path(args.out), args.egodexter, build_args)
    except (RuntimeError, ConfigError) as err:
        print(f"synthhands ablations: {err}", file=sys.stderr)
        return 1
    print(f"wrote {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
