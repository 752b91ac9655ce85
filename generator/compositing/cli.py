"""`synthhands composite`: composite one set of render layers N ways through the SR300 model.

    synthhands composite LAYERS.exr --out DIR [--n 8] [--seed 0] [--sheet SHEET.png]
        [--color-layers auto|none|COLOR.exr] [--textures DIR] [--skins DIR] [--backgrounds DIR]
        [--config composite.yaml] [--set k=v] [--chroma]

LAYERS is a render job's EXR (read with `generator.render.exr.read_layers`), an `.npz` holding the
layer arrays by name, or `synthetic:WxH` (the numpy capsule hand of
`generator.compositing.synthetic`). The colour camera's render of the same frame (the render
job's `{frame}_color.exr` beside `{frame}.exr`, taken by default where it exists) then makes every
colour; a geometry depth view (`render.depth_view: geometry`) has no colour image of its own and
needs it. Writes per sample `NNN_color.png`, `NNN_color_on_depth.png`,
`NNN_depth.png` (uint16 mm), `NNN_mask.png` and `NNN_params.json`; `--chroma` adds the raw
SynthHands-style export `chroma_*.png`. Every file is written to a temporary name and renamed.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import cv2
import numpy as np

from generator.compositing.bank import AugmentationBank
from generator.compositing.compositor import CompositeConfig, chroma_export, composite
from generator.compositing.sheet import contact_sheet, sample_tile
from generator.config import ConfigError, from_dict, load_config, merge, parse_override
from generator.scene.spec import COLOR_VIEW_SUFFIX


def load_layers(spec: str) -> dict:
    """EXR path, .npz path or `synthetic:WxH` -> layer dict."""
    m = re.fullmatch(r"synthetic:(\d+)x(\d+)", spec)
    if m:
        from generator.compositing.synthetic import hand_object_layers

        return hand_object_layers(int(m.group(1)), int(m.group(2)))
    path = Path(spec)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: layer file not found")
    if path.suffix.lower() == ".npz":
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    if path.suffix.lower() == ".exr":
        from generator.render.exr import read_layers

        return read_layers(path)
    raise ValueError(f"{path}: expected an .exr or .npz layer file, or synthetic:WxH")


def _write_png(path: Path, img: np.ndarray) -> None:
    tmp = path.with_name(f".{path.stem}.tmp.png")
    arr = img[..., ::-1] if img.ndim == 3 else img
    if not cv2.imwrite(str(tmp), np.ascontiguousarray(arr)):
        raise OSError(f"{path}: cannot write")
    tmp.replace(path)


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="synthhands composite", description=__doc__.split("\n\n")[0])
    p.add_argument("layers", help="render layers: .exr, .npz or synthetic:WxH")
    p.add_argument("--out", type=Path, required=True, help="output folder (created)")
    p.add_argument("--n", type=int, default=8, help="composites to make (default 8)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first composite; sample i uses seed + i")
    p.add_argument("--sheet", type=Path, help="also write a contact sheet PNG (colormap beside depth)")
    p.add_argument("--textures", type=Path, help="folder of object texture images")
    p.add_argument("--skins", type=Path, help="folder of skin texture images (hand UV space)")
    p.add_argument(
        "--backgrounds", type=Path, help="folder of background folders (color.png, depth.png, ...)"
    )
    p.add_argument(
        "--synthetic-bank",
        type=Path,
        metavar="DIR",
        help="write procedural assets to DIR, use them where not given",
    )
    p.add_argument("--sheet-scale", type=float, default=1.0, help="resize factor of the contact sheet")
    p.add_argument("--config", type=Path, help="YAML file of CompositeConfig")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override")
    p.add_argument(
        "--chroma",
        action="store_true",
        help="also write the raw chroma export (colours as for the composites)",
    )
    p.add_argument(
        "--color-layers",
        default="auto",
        metavar="auto|none|PATH",
        help="the colour camera's render of the frame, which then makes every colour (auto: LAYERS' "
        "`_color.exr` sibling if there; a geometry depth view needs it)",
    )
    return p


def color_layers_path(layers: str, choice: str) -> Path | None:
    """The colour camera's EXR to composite with: `choice` as a path, none, or (auto) the render
    job's `{stem}_color.exr` beside an EXR `layers` where it exists."""
    if choice == "none":
        return None
    if choice != "auto":
        return Path(choice)
    path = Path(layers)
    sibling = path.with_name(f"{path.stem}{COLOR_VIEW_SUFFIX}.exr")
    return sibling if path.suffix.lower() == ".exr" and sibling.is_file() else None


def _config(args) -> CompositeConfig:
    extra: dict = {}
    for text in args.set:
        extra = merge(extra, parse_override(text))
    if args.config:
        return load_config(args.config, CompositeConfig, overrides=extra)
    return from_dict(CompositeConfig, extra, source="--set")


def run(args) -> int:
    if args.n < 1:
        raise ValueError("--n must be at least 1")
    if not 0.05 <= args.sheet_scale <= 4:
        raise ValueError("--sheet-scale must be in [0.05, 4]")
    config = _config(args)
    layers = load_layers(args.layers)
    color_path = color_layers_path(args.layers, args.color_layers)
    color_layers = None if color_path is None else load_layers(str(color_path))
    folders = dict(textures=args.textures, skins=args.skins, backgrounds=args.backgrounds)
    if args.synthetic_bank:
        from generator.compositing.synthetic import write_bank

        made = write_bank(args.synthetic_bank, seed=args.seed)
        folders = {k: v if v is not None else made[k] for k, v in folders.items()}
    bank = AugmentationBank.from_folders(**folders)
    tiles = []
    for i in range(args.n):
        seed = args.seed + i
        s = composite(layers, seed=seed, bank=bank, config=config, color_layers=color_layers)
        args.out.mkdir(parents=True, exist_ok=True)  # after the first composite: no empty folder on errors
        for key in ("color", "color_on_depth", "depth", "mask"):
            if s[key] is not None:  # no colour view with color.color_view=false
                _write_png(args.out / f"{i:03d}_{key}.png", s[key])
        _write_text(args.out / f"{i:03d}_params.json", json.dumps(s["params"], indent=1, sort_keys=True))
        tiles.append(sample_tile(s, f"seed {seed}"))
    if args.chroma:
        c = chroma_export(layers, seed=args.seed, config=config, color_layers=color_layers)
        for key in ("color", "color_on_depth", "depth", "mask"):
            _write_png(args.out / f"chroma_{key}.png", c[key])
    if args.sheet:
        args.sheet.parent.mkdir(parents=True, exist_ok=True)
        sheet = contact_sheet(tiles, cols=2)
        if args.sheet_scale != 1.0:
            sheet = cv2.resize(
                sheet, None, fx=args.sheet_scale, fy=args.sheet_scale, interpolation=cv2.INTER_AREA
            )
        _write_png(args.sheet, sheet)
    colour = f" (colour from {color_path})" if color_path is not None else ""
    print(
        f"wrote {args.n} composites to {args.out}{colour}" + (f", sheet {args.sheet}" if args.sheet else "")
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except (ConfigError, ValueError, FileNotFoundError, OSError) as err:
        print(f"synthhands composite: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
