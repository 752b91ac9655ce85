"""CPU-s of one OpenImageDenoise pass in Blender's compositor, per quality, as the render job
denoises a light layer (its own Denoise node, `blender_scenes.compositor._denoise`: HDR, the
normal as the only guide, prefilter Fast):

    python benchmarks/denoise_pass.py [W H] [--repeats N]

Run by `bench_denoise.py` (needs the `bpy` module). An empty Cycles scene at W x H renders at one
sample while the compositor denoises a fixed W x H image (OIDN's network costs the same whatever
the pixels hold); each render is timed with the Denoise node muted, at "Fast" and at "Balanced",
interleaved, and a pass costs the render's CPU-s less the muted render's (pairwise, the median over
`--repeats`, after one warm-up each). Prints `PASS quality cpu_s min max` lines.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import bpy
import numpy as np

from blender_scenes.compositor import _denoise

QUALITIES = ("Fast", "Balanced")


def _image(name: str, rgb: np.ndarray):
    """A float Blender image holding (H, W, 3) `rgb`."""
    h, w = rgb.shape[:2]
    img = bpy.data.images.new(name, w, h, alpha=True, float_buffer=True)
    img.pixels.foreach_set(np.concatenate([rgb, np.ones((h, w, 1))], -1).astype(np.float32).ravel())
    return img


def _graph(scene, w: int, h: int, out_dir: str):
    """The compositor graph: a noisy light image and its normals into one Denoise node, written out."""
    rng = np.random.default_rng(0)
    n = rng.normal(size=(h, w, 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    nt = bpy.data.node_groups.new("denoise_pass", "CompositorNodeTree")
    scene.compositing_node_group = nt
    light, normal = nt.nodes.new("CompositorNodeImage"), nt.nodes.new("CompositorNodeImage")
    light.image, normal.image = _image("light", rng.gamma(2.0, 0.3, (h, w, 3))), _image("normal", n)
    settings = {"denoise_prefilter": "Fast", "denoise_quality": QUALITIES[0]}
    denoised = _denoise(nt, light.outputs["Image"], None, normal.outputs["Image"], settings)
    out = nt.nodes.new("CompositorNodeOutputFile")
    out.directory, out.file_name = out_dir, "x"
    out.format.media_type = "MULTI_LAYER_IMAGE"
    out.format.file_format = "OPEN_EXR_MULTILAYER"
    out.file_output_items.clear()
    out.file_output_items.new("RGBA", "light")
    nt.links.new(denoised, out.inputs["light"])
    return denoised.node


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("size", type=int, nargs="*", default=[640, 480])
    p.add_argument("--repeats", type=int, default=10)
    a = p.parse_args()
    w, h = a.size
    scene = bpy.context.scene
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene.render.engine = "CYCLES"
    scene.cycles.samples, scene.cycles.use_denoising = 1, False
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = w, h, 100
    with tempfile.TemporaryDirectory() as tmp:
        dn = _graph(scene, w, h, tmp)

        def render(quality: str | None) -> float:
            dn.mute = quality is None
            if quality:
                dn.inputs["Quality"].default_value = quality
            c0 = time.process_time()
            bpy.ops.render.render(write_still=False)
            return time.process_time() - c0

        variants = (None, *QUALITIES)
        for q in variants:
            render(q)
        cpu: dict = {q: [] for q in variants}
        for r in range(a.repeats):
            for q in variants if r % 2 == 0 else variants[::-1]:
                cpu[q].append(render(q))
    for q in QUALITIES:
        d = [x - y for x, y in zip(cpu[q], cpu[None])]
        print(f"PASS {q} {statistics.median(d):.4f} {min(d):.4f} {max(d):.4f}", flush=True)


if __name__ == "__main__":
    main()
