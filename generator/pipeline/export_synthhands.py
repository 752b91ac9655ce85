"""`synthhands export-synthhands DIR OUT [--chunk-frames 500]`: a data set in the SynthHands layout.

    OUT/{female,male}_{object,noobject}/seqNN/camNN/NN/%08d_color.png, _color_on_depth.png,
        _depth.png (uint16 mm), _joint_pos.txt (63 comma-separated floats, mm, depth camera)
    OUT/synthhands_export.json   how keys map to paths, the intrinsics, the source data set

Numbering (our choice; the published layout fixes only the pattern):
  * group: the annotation's "sex" and whether "object_id" is set;
  * seqNN: the scenes of one group in sorted order of their names, from seq01;
  * camNN: the cameras in the toolkit's order (head_centre, head_side, shoulder_same,
    shoulder_other, chest -> cam01..cam05), other names after them in sorted order;
  * NN: SynthHands splits long sequences into numbered folders; frame f of a scene goes to chunk
    f // chunk_frames + 1 (01, 02, ...) and keeps its number f in the file name.
The PNG entries are copied byte for byte (they already are 8-bit RGB / 16-bit mm PNGs). The
export is written to `OUT.partial` and renamed to OUT when complete.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.readers import synthhands as layout
from generator.scene.cameras import CAMERA_NAMES

CAMERA_ORDER = CAMERA_NAMES
"""camNN numbering: the toolkit's camera order."""
DEFAULT_CHUNK_FRAMES = 500


class ExportError(ValueError):
    pass


def _scan(root: Path) -> dict[str, dict]:
    """Per scene: sex, with_object, cameras (annotations only; no image decoding)."""
    scenes: dict[str, dict] = {}
    for raw in sh.iter_samples(root, decode=False):
        key = raw["__key__"]
        parts = key.split("/")
        if len(parts) != 3 or not parts[2].isdigit():
            raise ExportError(f"{raw['__shard__']} [{key}]: key is not {{scene}}/{{camera}}/{{frame:08d}}")
        ann = codec.decode_annotation(raw["json"], key)
        info = (ann.get("sex"), ann.get("object_id") is not None)
        if info[0] not in ("female", "male"):
            raise ExportError(f"{raw['__shard__']} [{key}]: sex {info[0]!r} is not 'female' or 'male'")
        scene = scenes.setdefault(parts[0], {"sex": info[0], "with_object": info[1], "cameras": set()})
        if (scene["sex"], scene["with_object"]) != info:
            raise ExportError(f"{raw['__shard__']} [{key}]: sex/object differ from the scene's other samples")
        scene["cameras"].add(parts[1])
    return scenes


def numbering(scenes: dict[str, dict]) -> tuple[dict[str, tuple[str, int]], dict[str, int]]:
    """scene -> (group, seq number); camera -> cam number."""
    seq_of, per_group = {}, {}
    for name in sorted(scenes):
        s = scenes[name]
        group = f"{s['sex']}_{'object' if s['with_object'] else 'noobject'}"
        per_group[group] = per_group.get(group, 0) + 1
        seq_of[name] = (group, per_group[group])
    cams = set().union(*(s["cameras"] for s in scenes.values())) if scenes else set()
    # a camera keeps its number whichever cameras a data set has (head_centre is always cam01)
    cam_of = {c: CAMERA_ORDER.index(c) + 1 for c in CAMERA_ORDER if c in cams}
    cam_of.update({c: len(CAMERA_ORDER) + 1 + i for i, c in enumerate(sorted(cams - set(CAMERA_ORDER)))})
    return seq_of, cam_of


def export(root: str | Path, out: str | Path, chunk_frames: int = DEFAULT_CHUNK_FRAMES) -> dict:
    """Export data set `root` to the SynthHands layout at `out` (which must not exist yet)."""
    root, out = Path(root), Path(out)
    if chunk_frames < 1:
        raise ExportError(f"chunk_frames must be >= 1, got {chunk_frames}")
    if out.exists():
        raise ExportError(f"{out}: already exists (choose a new output folder)")
    manifest = sh.read_manifest(root)
    scenes = _scan(root)
    seq_of, cam_of = numbering(scenes)
    tmp = out.with_name(out.name + ".partial")
    if tmp.exists():
        shutil.rmtree(tmp)
    index, intrinsics = {}, {}
    try:
        for raw in sh.iter_samples(root, decode=False):
            key = raw["__key__"]
            scene, camera, frame = key.split("/")
            ann = codec.decode_annotation(raw["json"], key)
            group, seq = seq_of[scene]
            f = int(frame)
            stem = layout.frame_stem(tmp, scenes[scene]["sex"], scenes[scene]["with_object"], seq,
                                     cam_of[camera], f // chunk_frames + 1, f)  # fmt: skip
            png = {name: raw[f"{name}.png"] for name in layout.ENTRIES if f"{name}.png" in raw}
            if "depth" not in png or "color_on_depth" not in png:
                raise ExportError(f"{raw['__shard__']} [{key}]: needs depth.png and color_on_depth.png")
            layout.write_frame(stem, joints_m=ann["joints_3d"], png=png)
            index[key] = stem.relative_to(tmp).as_posix()
            intrinsics.setdefault(camera, {"depth": ann["intrinsics"], "color": ann.get("color_intrinsics")})
        info = {
            "source": str(root.resolve()),
            "source_seed": manifest.get("seed"),
            "source_version": manifest.get("version"),
            "chunk_frames": chunk_frames,
            "cameras": {c: f"cam{n:02d}" for c, n in sorted(cam_of.items(), key=lambda x: x[1])},
            "scenes": {s: f"{g}/seq{n:02d}" for s, (g, n) in seq_of.items()},
            "intrinsics": intrinsics,
            "frames": index,
        }
        (tmp / "synthhands_export.json").write_text(json.dumps(info, indent=1, sort_keys=True) + "\n")
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return info


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="synthhands export-synthhands", description=__doc__.split("\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n", 2)[2],
    )  # fmt: skip
    ap.add_argument("dir", help="data set folder")
    ap.add_argument("out", help="output folder (must not exist)")
    ap.add_argument("--chunk-frames", type=int, default=DEFAULT_CHUNK_FRAMES,
                    help=f"frames per numbered NN folder (default {DEFAULT_CHUNK_FRAMES})")  # fmt: skip
    args = ap.parse_args(argv)
    try:
        info = export(args.dir, args.out, args.chunk_frames)
    except (ExportError, sh.ShardError, codec.SampleError, layout.SynthHandsError, KeyError, OSError) as err:
        print(f"synthhands export-synthhands: {err}", file=sys.stderr)
        return 1
    sizes = {f"{v['depth']['width']}x{v['depth']['height']}" for v in info["intrinsics"].values()}
    print(f"exported {len(info['frames'])} frames of {len(info['scenes'])} scenes to {args.out}")
    if sizes != {"640x480"}:
        print(f"note: depth images are {', '.join(sorted(sizes))}; loaders that assume the 640x480 SR300 "
              "intrinsics must scale them (see synthhands_export.json)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
