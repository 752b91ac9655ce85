"""`synthhands` dispatcher.

Each subcommand lives in the package that owns the feature and exposes ``main(argv) -> int``.
The dispatcher imports it only when that subcommand runs, so ``synthhands --help`` stays fast
(no torch or bpy import). A subcommand is listed only when its module is installed, so the
command never offers something that is not there.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from pathlib import Path

# name -> (module with main(argv), one-line help). Order is the order shown in --help.
COMMANDS: dict[str, tuple[str, str]] = {
    "hand": ("handmodel.cli", "the shared hand model: joint table, limits, fitting joints to the skeleton"),
    "assets": ("generator.assets.cli", "build, verify, list and preview the asset set"),
    "motion": ("generator.motion.cli", "sample natural hand motion, retarget captured motion"),
    "render": ("generator.render.cli", "render a scene spec with headless Blender"),
    "composite": ("generator.compositing.cli", "composite render layers through the SR300 sensor model"),
    "build": ("generator.pipeline.build", "build a data set from a config into shards"),
    "validate": ("generator.pipeline.validate", "re-hash and decode every shard of a data set"),
    "preview": ("generator.pipeline.preview", "contact sheet of a data set"),
    "stats": ("generator.pipeline.stats", "counts and ranges of a data set"),
    "export-synthhands": (
        "generator.pipeline.export_synthhands",
        "export a data set in the SynthHands layout",
    ),
    "export-usd": ("generator.pipeline.export_usd", "export the scene of one sample as USD"),
    "train": ("training.cli", "train HALNet or JORNet"),
    "eval": ("training.eval_cli", "evaluate a checkpoint: errors and PCK curves"),
    "ablations": ("training.ablations", "the paper's ablations on a held-out test set, with a report"),
    "track": ("tracker.cli", "run the reference tracker on recorded RGB-D sequences"),
    "eval-tracker": ("tracker.eval_cli", "track sequences with ground truth: errors, PCK curves, ablation"),
}


def _module_exists(dotted: str) -> bool:
    """Whether module `dotted` is installed, found on disk without importing any package (their
    __init__ files may import torch or trimesh, which would make --help slow)."""
    top, *rest = dotted.split(".")
    spec = importlib.util.find_spec(top)
    if spec is None or not rest:
        return spec is not None
    for base in spec.submodule_search_locations or ():
        path = Path(base).joinpath(*rest)
        if path.with_suffix(".py").is_file() or (path / "__init__.py").is_file():
            return True
    return False


def available_commands() -> dict[str, tuple[str, str]]:
    """The commands whose modules are installed."""
    return {name: entry for name, entry in COMMANDS.items() if _module_exists(entry[0])}


def _usage(commands: dict[str, tuple[str, str]]) -> str:
    width = max((len(n) for n in commands), default=4)
    lines = ["usage: synthhands COMMAND [ARGS...]", "", "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in commands.items()]
    lines += ["", "Run `synthhands COMMAND --help` for the arguments of one command."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; its exit code. A reader that closes the pipe early (`synthhands
    --help | head -1`) ends the command quietly with 141, as a shell tool dies of SIGPIPE: no
    traceback, and nothing more is written."""
    try:
        code = _dispatch(list(sys.argv[1:] if argv is None else argv))
        sys.stdout.flush()  # here, not at the interpreter's exit, where the error could not be caught
        return code
    except BrokenPipeError:
        # the interpreter flushes stdout again at exit: point it at /dev/null so that flush is quiet
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return 141


def _dispatch(argv: list[str]) -> int:
    commands = available_commands()
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage(commands))
        return 0
    if argv[0] == "--version":
        from importlib.metadata import version

        print(version("synthhands"))
        return 0
    name, rest = argv[0], argv[1:]
    if name not in commands:
        print(f"synthhands: unknown command {name!r}\n\n{_usage(commands)}", file=sys.stderr)
        return 2
    module = importlib.import_module(commands[name][0])
    return int(module.main(rest) or 0)
