"""The skin tones under several lights, as builds make them: `synthhands render --skin-sheet OUT`.

The demo hand (no object, the head_centre camera) is rendered once per HDRI with the real render
job; every bank skin is then swapped in by the compositor exactly as builds do, with the colour
camera's auto white balance and exposure, and the hand is cropped at full resolution. So the
sheet shows what the networks see: skin under each light, no other augmentation. It also checks
the swap against the renderer (`swap_check`): a tone rendered directly, against the same tone
swapped onto the render of the lightest tone.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from generator.compositing.bank import AugmentationBank
from generator.compositing.compositor import CompositeConfig, composite
from generator.config import from_dict
from generator.dataset.layers import validate_layers
from generator.render.demo import demo_spec
from generator.render.exr import read_layers
from generator.render.launcher import run_render_job
from generator.scene.spec import save_spec

TILE = 224
CAMERA = "head_centre"


def catalogue_skins() -> dict[str, str]:
    """The asset catalogue's skins, id -> image path, in id order (built where missing)."""
    from generator.assets import AssetStore

    store = AssetStore()
    skins = sorted(store.ids("skin"))
    store.ensure(skins)
    return {s: str(store.path(s)) for s in skins}


def sheet_config(skin: bool) -> CompositeConfig:
    """Only the skin swap and the camera's white balance / exposure (no jitter, blur or noise)."""
    return from_dict(CompositeConfig, {
        "object_texture": {"enabled": False}, "skin": {"enabled": skin}, "background": {"enabled": False},
        "color": {"exposure_stops": [0.0, 0.0], "white_balance_jitter": 0.0, "blur_prob": 0.0,
                  "noise_sigma": [0.0, 0.0], "misregistration_prob": 0.0, "auto_exposure": [0.6, 0.6]},
    })  # fmt: skip


def render_hand(work: Path, hdri: str, skin_id: str, resolution, preset: str) -> dict:
    """The demo hand's validated layers, rendered under `hdri` with skin `skin_id`."""
    folder = Path(work) / f"{hdri}-{skin_id.replace('/', '-')}"
    spec = demo_spec(folder, frames=1, resolution=resolution, preset=preset, with_object=False,
                     camera_names=(CAMERA,), hdri_name=hdri, skin_id=skin_id)  # fmt: skip
    run_render_job(save_spec(spec, folder / "spec.json"), what=f"skin sheet render ({hdri}, {skin_id})")
    return validate_layers(read_layers(Path(spec.output) / CAMERA / "000000.exr"))


def swapped(layers: dict, skin_path: str | Path | None) -> np.ndarray:
    """(h, w, 3) uint8 colour of the render with the bank skin at `skin_path` swapped in (None:
    the render's own skin), through the sheet's compositor settings."""
    bank = AugmentationBank(skins=[str(skin_path)] if skin_path else [])
    return composite(layers, seed=0, bank=bank, config=sheet_config(skin_path is not None))[
        "color_depth_view"
    ]


def speckle(img: np.ndarray, mask: np.ndarray) -> float:
    """Mean colour speckle on `mask` (bool (h, w)): |pixel - its 5x5 median| with the grey part
    of that difference taken out, in 8-bit units. Shading and edges are mostly grey; chroma
    noise is not."""
    d = img.astype(np.float32) - cv2.medianBlur(img, 5).astype(np.float32)
    d -= d.mean(axis=-1, keepdims=True)
    return float(np.abs(d)[mask].mean())


def swap_check(light: dict, direct: dict, skin_path: str | Path) -> dict:
    """Skin `skin_path` swapped onto the `light` render against `direct` (the same scene rendered
    with it): mean |sRGB| difference and colour speckle of both, on the skin both renders cover
    fully (eroded by 2 px off the edges)."""
    mine, theirs = swapped(light, skin_path), swapped(direct, None)
    skin = lambda L: (L["mask_hand"] | L["mask_forearm"]) & (L["alpha"] >= 1.0)  # noqa: E731
    both = cv2.erode((skin(light) & skin(direct)).view(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    diff = np.abs(mine.astype(np.int16) - theirs.astype(np.int16))
    return dict(
        mean_diff=float(diff[both].mean()), speckle_swapped=speckle(mine, both),
        speckle_direct=speckle(theirs, both), pixels=int(np.count_nonzero(both)),
    )  # fmt: skip


def _crop(img: np.ndarray, hand: np.ndarray) -> np.ndarray:
    vv, uu = np.nonzero(hand)
    cv_, cu = int(vv.mean()), int(uu.mean())
    h, w = hand.shape
    y0 = int(np.clip(cv_ - TILE // 2, 0, max(h - TILE, 0)))
    x0 = int(np.clip(cu - TILE // 2, 0, max(w - TILE, 0)))
    return img[y0 : y0 + TILE, x0 : x0 + TILE]


def skin_sheet(out: str | Path, work: str | Path, hdris=("studio", "courtyard", "sunrise", "night"),
               resolution=(640, 480), preset: str = "standard") -> dict:  # fmt: skip
    """Write the sheet (rows: lights, columns: skins) to `out`; returns {tone: swap_check} for
    the darkest tone of each bank family under the first light."""
    paths = catalogue_skins()
    skins = list(paths)
    darkest = [s for s in skins if s.endswith("-5")]
    rows, checks = [], {}
    for hdri in hdris:
        layers = render_hand(work, hdri, skins[0], resolution, preset)
        tiles = []
        for skin in skins:
            tile = _crop(swapped(layers, paths[skin]), layers["mask_hand"]).copy()
            cv2.putText(
                tile, f"{skin[5:]} / {hdri}", (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1
            )
            tiles.append(tile)
            if hdri == hdris[0] and skin in darkest:
                checks[skin] = swap_check(
                    layers, render_hand(work, hdri, skin, resolution, preset), paths[skin]
                )
        rows.append(np.concatenate(tiles, axis=1))
    sheet = np.concatenate(rows, axis=0)
    out = Path(out)
    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")
    if not cv2.imwrite(str(tmp), sheet[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 90]):
        raise OSError(f"{out}: cannot write the image")
    tmp.replace(out)
    return checks
