"""The command line of one training task: config from YAML + overrides, fit, clear errors.

`synthhands train TASK CONFIG` (training/cli.py) and `python -m training.train_TASK CONFIG` both
end here, with the task's own `make_trainer`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from generator.config import ConfigError, load_config, merge, parse_override
from training.config import CONFIGS


def load_train_config(task: str, path: str, overrides: list[str] | None = None):
    """The task's config from YAML `path` with `--set key=value` overrides (ConfigError names both)."""
    extra: dict = {}
    for text in overrides or []:
        extra = merge(extra, parse_override(text))
    return load_config(path, CONFIGS[task], extra)


def train_main(task: str, make_trainer: Callable, argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog=f"synthhands train {task}", description=f"Train {task.upper()}.")
    p.add_argument("config", help="YAML config (see configs/train/)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    p.add_argument("--resume", action="store_true", help="continue from log.out_dir/last.pt if present")
    a = p.parse_args(argv)
    try:
        cfg = load_train_config(task, a.config, a.set)
    except ConfigError as err:
        print(f"synthhands train: {err}", file=sys.stderr)
        return 2
    if not cfg.data.train:
        print(f"synthhands train: {a.config}: data.train: give at least one data set folder", file=sys.stderr)
        return 2
    from training.data.records import DataError

    try:
        trainer = make_trainer(cfg, resume=a.resume)
        path = trainer.fit()
    except (DataError, FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"synthhands train: {err}", file=sys.stderr)
        return 1
    print(f"wrote {path} (log: {trainer.logger.path})")
    return 0
