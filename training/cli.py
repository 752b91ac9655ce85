"""`synthhands train`: train HALNet or JORNet from a YAML config, or export a checkpoint to ONNX.

    synthhands train halnet CONFIG [--set key=value ...] [--resume]
    synthhands train jornet CONFIG [--set key=value ...] [--resume]
    synthhands train export CHECKPOINT OUT.onnx

`--set` overrides any config key by its dotted name (value parsed as YAML), for example
`--set optim.iterations=200 --set data.train=[data/build1]`. `--resume` continues from
`log.out_dir/last.pt` when it exists.
"""

from __future__ import annotations

import argparse
import sys

from training.config import CONFIGS


def _train(task: str, argv: list[str]) -> int:
    if task == "halnet":
        from training.train_halnet import main
    else:
        from training.train_jornet import main
    return main(argv)


def _export(argv: list[str]) -> int:
    p = argparse.ArgumentParser(
        prog="synthhands train export",
        description="Export a checkpoint to ONNX and check it against torch with onnxruntime.",
    )
    p.add_argument("checkpoint")
    p.add_argument("out", help="output .onnx file")
    p.add_argument("--tolerance", type=float, default=1e-4, help="max abs difference allowed (default 1e-4)")
    a = p.parse_args(argv)
    from training.export import export_checkpoint

    try:
        diff = export_checkpoint(a.checkpoint, a.out, a.tolerance)
    except (FileNotFoundError, ValueError) as err:
        print(f"synthhands train export: {err}", file=sys.stderr)
        return 1
    print(f"wrote {a.out} (max |onnx - torch| = {diff:.2e})")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    task, rest = argv[0], argv[1:]
    if task == "export":
        return _export(rest)
    if task not in CONFIGS:
        print(f"synthhands train: unknown task {task!r} (halnet, jornet or export)", file=sys.stderr)
        return 2
    return _train(task, rest)


if __name__ == "__main__":
    sys.exit(main())
