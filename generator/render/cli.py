"""`synthhands render`: run the headless Blender render job on a scene spec, in a subprocess.

    synthhands render SPEC.json [--frames N] [--cameras a,b] [--timeout S]
    synthhands render --demo OUT [--resolution W H] [--preset draft] [--frames N] [--no-render]
    synthhands render --skin-sheet OUT.jpg [--preset standard]     (generator.compositing.skin_sheet)

The spec is validated here first (clear errors without starting Blender); the job itself runs as
`python -m blender_scenes.render_job SPEC.json` in a separate process (`generator.render.launcher`;
DESIGN.md 2: nothing imports blender_scenes). `--demo` writes the spec of `generator.render.demo`
(a posed left hand holding a textured can, five egocentric cameras), renders it and writes a
contact sheet of its layers.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from generator.config import ConfigError
from generator.render.demo import demo_spec, write_contact_sheet, write_rig_diagram
from generator.render.launcher import BlenderJobError, run_render_job
from generator.scene.spec import load_spec, save_spec


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="synthhands render", description=__doc__.split("\n\n")[0])
    p.add_argument("spec", nargs="?", help="scene spec JSON")
    p.add_argument("--demo", metavar="OUT", help="write and render the demo scene into OUT")
    p.add_argument("--resolution", type=int, nargs=2, default=(320, 240), metavar=("W", "H"))
    p.add_argument(
        "--preset", choices=("draft", "standard", "high"),
        help="quality preset (default: draft; standard for --skin-sheet)",
    )  # fmt: skip
    p.add_argument("--frames", type=int, default=0, help="render only the first N frames (demo: frame count)")
    p.add_argument("--cameras", default="", help="comma-separated camera names (default: all)")
    p.add_argument("--no-render", action="store_true", help="with --demo: only write the spec")
    p.add_argument("--timeout", type=float, default=None, help="seconds before the job is killed")
    p.add_argument(
        "--rig-diagram", metavar="PNG", help="only draw the five camera mounts (top and side view)"
    )
    p.add_argument(
        "--skin-sheet", metavar="JPG",
        help="render the demo hand under four lights and show every skin tone swapped in (640x480)",
    )  # fmt: skip
    args = p.parse_args(argv)
    if args.rig_diagram:
        print(f"wrote {write_rig_diagram(Path(args.rig_diagram))}")
        return 0
    if args.skin_sheet:
        import tempfile

        from generator.compositing.skin_sheet import skin_sheet

        with tempfile.TemporaryDirectory(prefix="skin_sheet_") as work:
            check = skin_sheet(args.skin_sheet, work, preset=args.preset or "standard")
        print(f"wrote {args.skin_sheet}")
        for skin, c in check.items():
            print(f"  {skin} swapped onto the lightest tone vs rendered: mean |sRGB| diff "
                  f"{c['mean_diff']:.1f}, colour speckle {c['speckle_swapped']:.2f} "
                  f"(rendered {c['speckle_direct']:.2f})")  # fmt: skip
        return 0
    if bool(args.spec) == bool(args.demo):
        p.error("give either SPEC.json or --demo OUT")
    try:
        if args.demo:
            spec = demo_spec(
                args.demo,
                frames=args.frames or 2,
                resolution=tuple(args.resolution),
                preset=args.preset or "draft",
            )
            spec_path = save_spec(spec, Path(args.demo) / "spec.json")
            print(f"wrote {spec_path}")
            if args.no_render:
                return 0
        else:
            spec_path = Path(args.spec)
            spec = load_spec(spec_path)
    except (ConfigError, OSError, ValueError) as err:
        print(f"synthhands render: {err}", file=sys.stderr)
        return 2
    extra = []
    if args.frames and not args.demo:
        extra += ["--frames", str(args.frames)]
    if args.cameras:
        extra += ["--cameras", args.cameras]
    try:
        output = run_render_job(spec_path, extra, timeout=args.timeout)
    except BlenderJobError as err:
        print(f"synthhands render: {err}", file=sys.stderr)
        return 1
    print(output.strip().splitlines()[-1])
    if args.demo:
        names = [c for c in args.cameras.split(",") if c] or None
        sheet = write_contact_sheet(spec, Path(args.demo) / "contact_sheet.png", cameras=names)
        print(f"wrote {sheet}")
    return 0
