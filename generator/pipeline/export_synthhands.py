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

Image size: the public SynthHands loaders hard-code the 640x480 SR300 intrinsics, so a data set of
another size would get 2D labels off by its scale factor there. Such a data set is refused unless
`--size 640x480` (every image resampled onto the 640x480 SR300 cameras; the joint positions in mm
stay as they are and stay true, since the camera centre and axes do not move) or `--size native`
(copied as is; synthhands_export.json gives the intrinsics) is given.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import cv2
import numpy as np

from generator.dataset import codec
from generator.dataset import shards as sh
from generator.dataset.calibration import NATIVE_HEIGHT, NATIVE_WIDTH, SR300_COLOR, SR300_DEPTH, Intrinsics
from generator.dataset.readers import synthhands as layout
from generator.scene.cameras import CAMERA_NAMES

CAMERA_ORDER = CAMERA_NAMES
"""camNN numbering: the toolkit's camera order."""
DEFAULT_CHUNK_FRAMES = 500
SIZES = ("native", f"{NATIVE_WIDTH}x{NATIVE_HEIGHT}")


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


def resample(image: np.ndarray, src: Intrinsics, dst: Intrinsics, *, nearest: bool) -> np.ndarray:
    """(H, W[, 3]) image of camera `src` -> (dst.height, dst.width[, 3]) as camera `dst` sees it.

    Both share the centre and axes, so the pixel map is exactly affine per axis (pixel centres at
    integer coordinates, the toolkit's convention and OpenCV's). Depth takes the nearest pixel, so
    no depth is invented across an edge; what `dst` sees beyond `src`'s field of view is 0.
    """
    ax, ay = dst.fx / src.fx, dst.fy / src.fy
    dst_from_src = np.array([[ax, 0, dst.cx - ax * src.cx], [0, ay, dst.cy - ay * src.cy]], np.float64)
    flags = cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR
    return cv2.warpAffine(image, dst_from_src, (dst.width, dst.height), flags=flags,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0)  # fmt: skip


def _to_native(png: dict[str, bytes], ann: dict, where: str) -> dict[str, bytes]:
    """The frame's PNG entries resampled onto the 640x480 SR300 depth and colour cameras."""
    depth_in = Intrinsics.from_dict(ann["intrinsics"], f"{where} intrinsics")
    color_in = ann.get("color_intrinsics")
    cams = {"depth": (depth_in, SR300_DEPTH), "color_on_depth": (depth_in, SR300_DEPTH)}
    if color_in is not None:
        cams["color"] = (Intrinsics.from_dict(color_in, f"{where} color_intrinsics"), SR300_COLOR)
    out = {}
    for name, data in png.items():
        if name not in cams:
            raise ExportError(f"{where}: {name}.png has no intrinsics in the annotation; cannot resample it")
        img = codec.decode_png(data, f"{where} {name}.png")
        src, dst = cams[name]
        if img.shape[:2] != (src.height, src.width):
            raise ExportError(f"{where}: {name}.png is {img.shape[1]}x{img.shape[0]}, its intrinsics say "
                              f"{src.width}x{src.height}")  # fmt: skip
        out[name] = codec.encode_png(resample(img, src, dst, nearest=name == "depth"), f"{where} {name}.png")
    return out


def _check_size(root: Path, size: str | None) -> bool:
    """True when images must be resampled to 640x480; refuses another size without a choice."""
    if size is not None and size not in SIZES:
        raise ExportError(f"--size {size!r}: choose one of {', '.join(SIZES)}")
    first = next(iter(sh.iter_samples(root, decode=False)), None)
    if first is None:
        raise ExportError(f"{root}: the data set holds no samples")
    intr = codec.decode_annotation(first["json"], first["__key__"])["intrinsics"]
    native = (intr["width"], intr["height"]) == (NATIVE_WIDTH, NATIVE_HEIGHT)
    if size is None and not native:
        raise ExportError(
            f"{root}: images are {intr['width']}x{intr['height']}; the public SynthHands loaders assume "
            f"the {SIZES[1]} SR300 intrinsics and would get 2D labels wrong. Pass --size {SIZES[1]} "
            "(resample, labels stay true) or --size native (as is; synthhands_export.json has the intrinsics)"
        )
    return size == SIZES[1] and not native


def export(
    root: str | Path, out: str | Path, chunk_frames: int = DEFAULT_CHUNK_FRAMES, size: str | None = None
) -> dict:
    """Export data set `root` to the SynthHands layout at `out` (which must not exist yet).

    `size`: None (only 640x480 data sets), "native" or "640x480" (module docstring).
    """
    root, out = Path(root), Path(out)
    if chunk_frames < 1:
        raise ExportError(f"chunk_frames must be >= 1, got {chunk_frames}")
    if out.exists():
        raise ExportError(f"{out}: already exists (choose a new output folder)")
    manifest = sh.read_manifest(root)
    scenes = _scan(root)
    to_native = _check_size(root, size)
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
            cams = {"depth": ann["intrinsics"], "color": ann.get("color_intrinsics")}
            if to_native:
                png = _to_native(png, ann, f"{raw['__shard__']} [{key}]")
                cams = {"depth": SR300_DEPTH.to_dict(), "color": cams["color"] and SR300_COLOR.to_dict()}
            layout.write_frame(stem, joints_m=ann["joints_3d"], png=png)
            index[key] = stem.relative_to(tmp).as_posix()
            intrinsics.setdefault(camera, cams)
        info = {
            "source": str(root.resolve()),
            "source_seed": manifest.get("seed"),
            "source_version": manifest.get("version"),
            "chunk_frames": chunk_frames,
            "resampled_to": SIZES[1] if to_native else None,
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
    ap.add_argument("--size", choices=SIZES, default=None,
                    help=f"for a data set of another size: resample to {SIZES[1]} or keep it")  # fmt: skip
    args = ap.parse_args(argv)
    try:
        info = export(args.dir, args.out, args.chunk_frames, args.size)
    except (ExportError, sh.ShardError, codec.SampleError, layout.SynthHandsError, KeyError, OSError) as err:
        print(f"synthhands export-synthhands: {err}", file=sys.stderr)
        return 1
    sizes = {f"{v['depth']['width']}x{v['depth']['height']}" for v in info["intrinsics"].values()}
    print(f"exported {len(info['frames'])} frames of {len(info['scenes'])} scenes to {args.out}")
    if sizes != {SIZES[1]}:
        print(f"note: depth images are {', '.join(sorted(sizes))}; loaders that assume the {SIZES[1]} SR300 "
              "intrinsics must scale them (see synthhands_export.json)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
