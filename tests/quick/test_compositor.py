"""Compositor: re-texturing reproduces the render, background offset and z-compositing on a
constructed case, chroma export, determinism, bank loading and layer errors."""

import json
import math
import pickle

import cv2
import numpy as np
import pytest

from generator.compositing.bank import AugmentationBank, Background
from generator.compositing.compositor import CompositeConfig, chroma_export, composite
from generator.compositing.synthetic import hand_object_layers, write_bank
from generator.config import ConfigError, from_dict
from generator.dataset.calibration import SR300_DEPTH
from generator.dataset.colorspace import linear_to_srgb, srgb_to_linear
from generator.dataset.layers import CHROMA_RGB, SHADING_LAYERS, LayerError, validate_layers

W, H = 160, 120


def clean_config(**sections) -> CompositeConfig:
    """Every random appearance change off: what is left is the stage under test."""
    data = {
        "object_texture": {"scale": [1.0, 1.0], "rotation_deg": 0.0, "hue_deg": 0.0, "random_offset": False},
        "sensor": {"enabled": False},
        "color": {
            "exposure_stops": [0.0, 0.0], "white_balance_jitter": 0.0, "blur_prob": 0.0,
            "noise_sigma": [0.0, 0.0], "misregistration_prob": 0.0, "auto_white_balance": 0.0,
            "auto_exposure": [0.0, 0.0],
        },
    }  # fmt: skip
    for k, v in sections.items():
        data[k] = {**data.get(k, {}), **v}
    return from_dict(CompositeConfig, data)


def pattern(u, v):
    """A smooth tileable albedo in linear RGB (the 'texture the render used')."""
    t = 2 * math.pi
    return np.stack(
        [0.45 + 0.35 * np.sin(t * u), 0.4 + 0.3 * np.cos(t * 2 * v), 0.35 + 0.25 * np.sin(t * (u + v))], -1
    )


def pattern_png(size=256):
    """The pattern as an sRGB uint8 texture image: pixel (row j, col i) holds UV ((i+.5)/n, 1-(j+.5)/n)."""
    c = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(c, 1 - c)
    return linear_to_srgb(pattern(u, v).astype(np.float32))


@pytest.fixture(scope="module")
def layers():
    return hand_object_layers(W, H, object_albedo=pattern)


@pytest.fixture(scope="module")
def bank(tmp_path_factory):
    folders = write_bank(tmp_path_factory.mktemp("bank"), seed=5, textures=3, skins=2, backgrounds=2)
    return AugmentationBank.from_folders(**folders)


def test_synthetic_layers_obey_the_recombination(layers):
    L = layers
    rec = L["albedo"] * L["diffuse_light"] + L["glossy_color"] * L["glossy_light"] + L["emission"]
    assert np.abs(rec - L["combined"]).max() < 1e-6
    assert L["mask_hand"].sum() > 200 and L["mask_object"].sum() > 100 and L["mask_forearm"].sum() > 100


def test_retexturing_with_the_render_texture_reproduces_the_render(layers):
    cfg = clean_config(skin={"enabled": False}, background={"enabled": False})
    same = AugmentationBank(textures=[pattern_png()])
    out = composite(layers, seed=3, bank=same, config=cfg)
    obj = layers["mask_object"]
    want = linear_to_srgb(layers["combined"])[obj].astype(int)
    got = out["color_depth_view"][obj].astype(int)
    assert np.abs(got - want).max() <= 3 and np.abs(got - want).mean() < 0.7
    other = np.roll(pattern_png(), 64, axis=1)  # another texture: clearly different
    out2 = composite(layers, seed=3, bank=AugmentationBank(textures=[other]), config=cfg)
    assert np.abs(out2["color_depth_view"][obj].astype(int) - want).mean() > 10
    # everything that is not the object is untouched
    assert np.array_equal(out["color_depth_view"][~obj], linear_to_srgb(layers["combined"])[~obj])


def test_skin_swap_changes_hand_pixels_only(layers):
    cfg = clean_config(object_texture={"enabled": False}, background={"enabled": False})
    skin = np.zeros((64, 64, 3), np.uint8)
    skin[:] = (60, 40, 30)  # a dark tone
    out = composite(layers, seed=1, bank=AugmentationBank(skins=[skin]), config=cfg)
    base = linear_to_srgb(layers["combined"])
    hand, arm = layers["mask_hand"], layers["mask_forearm"]
    expect = linear_to_srgb(srgb_to_linear(skin[:1, :1])[0, 0] * layers["diffuse_light"][hand]
                            + layers["glossy_color"][hand] * layers["glossy_light"][hand])  # fmt: skip
    assert np.abs(out["color_depth_view"][hand].astype(int) - expect).max() <= 1
    assert out["color_depth_view"][arm].mean() < base[arm].mean() - 20  # forearm follows the tone
    rest = ~(hand | arm)
    assert np.array_equal(out["color_depth_view"][rest], base[rest])
    assert out["params"]["skin"] == {"skin": 0}


def constructed_case():
    """A plane object (0.6 m) on the left half; nothing rendered on the right half."""
    z = np.zeros((H, W), np.float32)
    z[:, : W // 2] = 0.6
    m = z > 0
    f3 = np.zeros((H, W, 3), np.float32)
    albedo = f3.copy()
    albedo[m] = (0.2, 0.5, 0.8)
    light = np.where(m[..., None], np.float32(1.0), np.float32(0.0)) * np.ones(3, np.float32)
    normal = f3.copy()
    normal[..., 2] = -1
    layers = dict(
        combined=albedo * light, albedo=albedo, diffuse_light=light, glossy_color=f3, glossy_light=f3,
        emission=f3, depth=z, normal=normal, uv=np.zeros((H, W, 2), np.float32), mask_hand=np.zeros_like(m),
        mask_forearm=np.zeros_like(m), mask_object=m, part=np.zeros((H, W), np.uint8),
        alpha=m.astype(np.float32),
    )  # fmt: skip
    # background: colour encodes its own pixel coordinates; depth 0.4 m (in front of the plane)
    # in the top half, 1.0 m elsewhere
    yy, xx = np.mgrid[0:H, 0:W]
    color = np.stack([xx, yy, np.full_like(xx, 77)], -1).astype(np.uint8)
    depth_mm = np.where(yy < H // 2, 400, 1000).astype(np.uint16)
    bg = Background(color, depth_mm, SR300_DEPTH.scaled(W, H))
    return layers, bg


def test_background_offset_and_z_compositing():
    layers, bg = constructed_case()
    cfg = clean_config(background={"offset_px": 40})
    bank = AugmentationBank(backgrounds=[bg])
    seen = set()
    for seed in range(6):
        out = composite(layers, seed=seed, bank=bank, config=cfg)
        du, dv = out["params"]["background"]["offset_px"]
        assert -40 <= du <= 40 and -40 <= dv <= 40
        seen.add((du, dv))
        su, sv = round(du * W / 640), round(dv * W / 640)  # render pixels at 160x120
        view, depth, mask = out["color_depth_view"], out["depth"], out["mask"]
        yy, xx = np.mgrid[0:H, 0:W]
        src_u, src_v = xx - su, yy - sv
        inside = (src_u >= 0) & (src_u < W) & (src_v >= 0) & (src_v < H)
        bg_near = inside & (src_v < H // 2)
        # the background moved by the offset: its colour encodes where each pixel came from
        right = inside & (xx >= W // 2)
        assert np.array_equal(view[right][:, 0], src_u[right]) and np.array_equal(
            view[right][:, 1], src_v[right]
        )
        # nearer wins: the 0.4 m background hides the 0.6 m plane; the plane hides the 1.0 m one
        left = xx < W // 2
        assert (mask[left & bg_near] == 0).all() and (depth[left & bg_near] == 400).all()
        far = left & inside & ~bg_near
        assert (mask[far] == 3).all() and (depth[far] == 600).all()
        assert np.array_equal(view[far][0], linear_to_srgb(np.float32([0.2, 0.5, 0.8])))
        assert (depth[right & ~bg_near] == 1000).all()
    assert len(seen) == 6


def test_same_seed_same_bytes_and_params_are_plain_data(layers, bank, tmp_path):
    a = composite(layers, seed=42, bank=bank)
    b = composite(layers, seed=42, bank=pickle.loads(pickle.dumps(bank)))  # as a DataLoader worker
    c = composite(layers, seed=43, bank=bank)
    for key in ("color", "color_on_depth", "depth", "depth_m", "mask"):
        assert a[key].tobytes() == b[key].tobytes(), key
    assert a["depth"].tobytes() != c["depth"].tobytes()
    assert a["color"].tobytes() != c["color"].tobytes()
    assert json.loads(json.dumps(a["params"])) == a["params"]
    assert a["params"]["seed"] == 42
    for key, shape, dtype in [
        ("color", (H, W, 3), np.uint8), ("color_on_depth", (H, W, 3), np.uint8), ("depth", (H, W), np.uint16),
        ("depth_m", (H, W), np.float32), ("mask", (H, W), np.uint8),
    ]:  # fmt: skip
        assert a[key].shape == shape and a[key].dtype == dtype, key
    assert set(np.unique(a["mask"])) <= {0, 1, 2, 3}
    valid = a["depth"] > 0
    native = np.rint(a["depth_m"][valid].astype(np.float64) * 8000).astype(np.int64)  # 1/8 mm units
    assert np.array_equal((native + 4) // 8, a["depth"][valid])
    assert (a["color_on_depth"][~valid] == 0).all()  # the colormap is black where depth is missing


def test_disabling_one_stage_keeps_the_others_draws(layers, bank):
    full = composite(layers, seed=9, bank=bank)
    cfg = CompositeConfig()
    cfg.skin.enabled = False
    part = composite(layers, seed=9, bank=bank, config=cfg)
    assert part["params"]["skin"] is None
    for k in ("object_texture", "background", "color"):
        assert part["params"][k] == full["params"][k]


def test_chroma_export_has_exact_synthhands_background(layers):
    out = chroma_export(layers, seed=0)
    fg = out["mask"] > 0
    assert fg.sum() > 500
    assert (out["color_on_depth"][~fg] == CHROMA_RGB).all()
    assert np.array_equal(out["color_on_depth"][fg], linear_to_srgb(layers["combined"])[fg])
    assert (out["depth"][~fg] == 0).all() and (out["depth"][fg] > 0).mean() > 0.8
    col = out["color"]
    assert (col[0, 0] == CHROMA_RGB).all() and (col.reshape(-1, 3) == CHROMA_RGB).all(-1).mean() > 0.8
    assert (out["mask"][layers["mask_object"]] == 3).all()


def test_chroma_export_drops_unlabelled_geometry(layers):
    """A surface in the render that no mask labels (a wall behind the hand) is neither exported
    as depth nor drawn: those pixels are chroma green with depth 0, the hand's pixels unchanged."""
    fg = layers["mask_hand"] | layers["mask_object"] | layers["mask_forearm"]
    walled = dict(layers)
    walled["depth"] = np.where(fg, layers["depth"], np.float32(1.5))
    walled["alpha"] = np.ones_like(layers["alpha"])
    walled["combined"] = np.where(fg[..., None], layers["combined"], np.float32(0.4))
    assert (walled["depth"][~fg] > 0).all()
    out = chroma_export(walled, seed=0)
    assert (out["depth"][~fg] == 0).all() and (out["mask"][~fg] == 0).all()
    assert (out["color_on_depth"][~fg] == CHROMA_RGB).all()
    plain = chroma_export(layers, seed=0)
    assert np.array_equal(out["depth"][fg], plain["depth"][fg])


def test_chroma_export_takes_every_colour_from_the_colour_cameras_render(layers):
    """With the colour camera's render (a build's geometry depth view: its own colours are one
    noisy sample) the export's colour comes from that render alone: `color` is it over chroma, to
    the byte, and `color_on_depth` its colour registered into the depth view, which matches the
    depth view's own render of the scene inside the foreground; depth and mask stay the depth
    view's. (The synthetic layers are seen from the depth camera's centre: a rig without the
    baseline makes the colour camera's render of them consistent.)"""
    from generator.dataset.calibration import Rig

    sr300 = Rig.sr300(W, H)
    rig = Rig(depth=sr300.depth, color=sr300.color, t=(0.0, 0.0, 0.0))
    colour = validate_layers(hand_object_layers(W, H, object_albedo=pattern, intr=rig.color))
    noisy = dict(layers, combined=np.full_like(layers["combined"], 0.9) * np.float32([1, 0, 1]))
    out = chroma_export(noisy, seed=0, rig=rig, color_layers=colour)
    plain = chroma_export(layers, seed=0, rig=rig)
    for k in ("depth", "mask"):
        assert np.array_equal(out[k], plain[k]), k
    fg_c = (colour["mask_hand"] | colour["mask_object"] | colour["mask_forearm"]) & (colour["alpha"] >= 1)
    assert fg_c.sum() > 500
    assert np.array_equal(out["color"][fg_c], linear_to_srgb(colour["combined"])[fg_c])
    fg = out["mask"] > 0
    assert (out["color"].reshape(-1, 3) == CHROMA_RGB).all(-1).mean() > 0.8
    assert (out["color_on_depth"][~fg] == CHROMA_RGB).all()
    magenta = (out["color_on_depth"][..., 1] < 40) & (out["color_on_depth"][..., 0] > 150)
    assert not magenta.any()  # nothing of the depth view's own colour
    inner = cv2.erode(fg.view(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    seen = inner & (out["color_on_depth"].max(-1) > 0)  # black: not seen by the colour camera
    assert seen.sum() > 0.8 * inner.sum()  # the colour camera's narrower view cuts the arm
    diff = np.abs(out["color_on_depth"].astype(int) - plain["color_on_depth"].astype(int))[seen]
    assert diff.mean() < 4 and np.percentile(diff, 99) < 40


def test_layer_errors_name_the_layer(layers):
    bad = dict(layers)
    del bad["uv"]
    with pytest.raises(LayerError, match="uv"):
        validate_layers(bad)
    bad = dict(layers, normal=layers["normal"][:, :-1])
    with pytest.raises(LayerError, match="normal.*shape"):
        validate_layers(bad)
    depth = layers["depth"].copy()
    depth[5, 5] = np.nan
    with pytest.raises(LayerError, match="depth.*NaN"):
        composite(dict(layers, depth=depth), seed=0, bank=AugmentationBank())
    with pytest.raises(LayerError, match="negative"):
        validate_layers(dict(layers, depth=-layers["depth"]))
    with pytest.raises(LayerError, match="mask_hand"):
        validate_layers(dict(layers, mask_hand=layers["mask_hand"].astype(np.float32)))


def test_bank_errors_name_the_file(tmp_path, layers):
    d = tmp_path / "bg" / "000"
    d.mkdir(parents=True)
    cv2.imwrite(str(d / "color.png"), np.zeros((48, 64, 3), np.uint8))
    cv2.imwrite(str(d / "depth.png"), np.zeros((48, 64), np.uint16))
    with pytest.raises(ValueError, match="intrinsics.json"):
        Background.load(d)
    (d / "intrinsics.json").write_text(json.dumps(dict(fx=50, fy=50, cx=32, cy=24, width=640, height=480)))
    with pytest.raises(ValueError, match="color.png.*differs"):
        Background.load(d)
    cv2.imwrite(str(d / "depth.png"), np.zeros((48, 64), np.uint8))
    with pytest.raises(ValueError, match="depth.png"):
        Background.load(d)
    bank = AugmentationBank(textures=[tmp_path / "missing.png"])
    with pytest.raises(FileNotFoundError, match="missing.png"):
        composite(layers, seed=0, bank=bank)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        AugmentationBank.from_folders(textures=tmp_path / "nowhere")


def test_composite_config_is_validated():
    with pytest.raises(ConfigError, match="background.offset_pix"):
        from_dict(CompositeConfig, {"background": {"offset_pix": 3}})
    with pytest.raises(ConfigError, match="color.noise_sigma"):
        from_dict(CompositeConfig, {"color": {"noise_sigma": [1.0, 99.0]}})
    with pytest.raises(ConfigError, match="scale"):
        from_dict(CompositeConfig, {"object_texture": {"scale": [2.0, 1.0]}})


def test_colormap_without_colour_view_matches_the_full_one(layers, bank):
    fast = CompositeConfig()
    fast.color.color_view = False
    a = composite(layers, seed=21, bank=bank)
    b = composite(layers, seed=21, bank=bank, config=fast)
    c = composite(layers, seed=21, bank=bank, config=fast)
    assert b["color"] is None and b["color_on_depth"].tobytes() == c["color_on_depth"].tobytes()
    assert np.array_equal(a["depth"], b["depth"]) and a["params"] == b["params"]
    ka, kb = a["color_on_depth"].any(-1), b["color_on_depth"].any(-1)
    assert (ka == kb).mean() > 0.95  # same black-out rules (depth, occlusion, field of view)
    both = ka & kb
    assert np.abs(a["color_on_depth"][both].astype(int) - b["color_on_depth"][both]).mean() < 6


def test_rendered_backgrounds_go_through_the_sensor_and_captures_do_not(tmp_path):
    layers, _ = constructed_case()
    color = np.full((H, W, 3), 128, np.uint8)
    depth_mm = np.full((H, W), 900, np.uint16)
    captured = depth_mm.copy()
    captured[0, 0] = 0  # a real capture has holes
    for folder, depth, ideal in (("rendered", depth_mm, True), ("captured", captured, False)):
        d = tmp_path / folder
        d.mkdir()
        cv2.imwrite(str(d / "color.png"), color)
        cv2.imwrite(str(d / "depth.png"), depth)
        (d / "intrinsics.json").write_text(json.dumps(SR300_DEPTH.scaled(W, H).to_dict()))
        bg = Background.load(d)
        assert bg.ideal is ideal
        out = composite(layers, seed=2, bank=AugmentationBank(backgrounds=[d]), config=CompositeConfig())
        assert out["params"]["background"]["simulated"] is ideal
        right = out["depth"][10:-10, W // 2 + 20 : -10]  # background only, away from the plane's edge
        vals = right[right > 0]
        if ideal:  # axial noise (about 3 mm at 0.9 m) and dropout
            assert vals.std() > 1.0 and (right == 0).any()
        else:  # the captured depth as it was
            assert (vals == 900).all()


def test_appearance_seed_keeps_the_look_and_redraws_the_noise(layers, bank):
    """Frames of one video (`appearance_seed`): the same background, offset, skin, texture and
    camera settings; the sensor and colour noise differ from frame to frame."""
    a = composite(layers, seed=1, bank=bank, appearance_seed=77)
    b = composite(layers, seed=2, bank=bank, appearance_seed=77)
    for k in ("background", "skin", "object_texture", "color"):
        assert a["params"][k] == b["params"][k], k
    assert not np.array_equal(a["depth"], b["depth"]) and not np.array_equal(a["color"], b["color"])
    c = composite(layers, seed=1, bank=bank)
    d = composite(layers, seed=2, bank=bank)
    assert (
        c["params"]["background"] != d["params"]["background"] or c["params"]["skin"] != d["params"]["skin"]
    )


def test_bank_cache_is_shared_by_path_and_bounded_in_bytes(tmp_path):
    from generator.compositing.bank import clear_cache

    folders = write_bank(tmp_path, seed=0, textures=3, skins=1, backgrounds=1)
    clear_cache()
    a, b = AugmentationBank.from_folders(**folders), AugmentationBank.from_folders(**folders)
    assert a.texture(0) is b.texture(0)  # a build's banks (one per shard) share the decoded asset
    assert np.array_equal(a.skin_mean(0), a.skin(0).reshape(-1, 3).mean(axis=0))
    small = AugmentationBank.from_folders(**folders, cache_mb=a.texture(0).nbytes * 1.5 / 2**20)
    clear_cache()
    for i in range(3):
        small.texture(i)
    assert small.cache_bytes() <= small.cache_mb * 2**20  # least recently used out
    assert pickle.loads(pickle.dumps(small)).texture(2) is small.texture(2)  # same process: shared


@pytest.mark.parametrize("hide", ["some", "all", "none"])
def test_colour_view_render_is_confined_to_the_render_box(layers, hide):
    """`_color_view_render` (the render's z-test against the background in the colour view,
    worked inside the render's foreground box) gives what the whole-frame test gives: the render
    where no nearer background surface hides it, its depth there, the background's elsewhere."""
    from generator.compositing.compositor import _color_view_render, _render_foreground
    from generator.sensor._arrays import mask_box

    L = validate_layers(dict(layers))
    d = L["depth"]
    zbg = np.full(d.shape, np.inf, np.float32)
    if hide != "none":
        zbg[:, : d.shape[1] // 2 if hide == "some" else None] = np.float32(0.05)  # nearer than all
    ref_rendered = _render_foreground(L) & ~(zbg < d)
    ref_zc = np.where(ref_rendered, d, zbg)
    rendered, zc, box = _color_view_render(L, zbg.copy())
    assert np.array_equal(rendered, ref_rendered) and np.array_equal(zc, ref_zc)
    assert box == mask_box(ref_rendered) and (box is None) == (hide == "all")


@pytest.fixture(scope="module")
def color_render():
    from generator.dataset.calibration import Rig

    rig = Rig.sr300(W, H)
    return rig, hand_object_layers(W, H, object_albedo=pattern, intr=rig.color)


def test_with_the_colour_render_the_depth_views_colour_is_never_read(layers, bank, color_render):
    """Every colour (and the exposure metering) comes from the colour camera's render: the depth
    view's light layers replaced by noise change nothing, so that view may be a geometry view."""
    rig, color_layers = color_render
    rng = np.random.default_rng(0)
    covered = layers["alpha"][..., None] > 0
    noisy = dict(layers, **{k: (rng.random(layers[k].shape, np.float32) * 3 * covered).astype(np.float32)
                            for k in SHADING_LAYERS})  # fmt: skip
    for seed in (3, 4):
        a = composite(layers, seed=seed, bank=bank, rig=rig, color_layers=color_layers)
        b = composite(noisy, seed=seed, bank=bank, rig=rig, color_layers=color_layers)
        assert a["color_depth_view"] is None and b["color_depth_view"] is None
        for k in ("color", "color_on_depth", "depth", "mask", "part"):
            assert np.array_equal(a[k], b[k]), k
        assert a["params"] == b["params"]
    without = composite(layers, seed=3, bank=bank, rig=rig, config=clean_config())
    noisy_without = composite(noisy, seed=3, bank=bank, rig=rig, config=clean_config())
    assert not np.array_equal(without["color"], noisy_without["color"])  # the warped view reads them


def test_a_render_without_colour_is_composited_only_with_the_colour_render(layers, bank, color_render):
    """A geometry view leaves its `SHADING_LAYERS` zero: without the colour camera's render the
    composite and the chroma export are refused, naming what to pass; with it, it composites."""
    rig, color_layers = color_render
    geometry = dict(layers, **{k: np.zeros_like(layers[k]) for k in SHADING_LAYERS})
    for export in (lambda: composite(geometry, seed=0, bank=bank), lambda: chroma_export(geometry, seed=0)):
        with pytest.raises(LayerError, match="color_layers"):
            export()
    assert composite(geometry, seed=0, bank=bank, rig=rig, color_layers=color_layers)["color"].any()
    composite(dict(geometry, combined=layers["combined"]), seed=0, bank=bank)  # any colour will do


def test_exposure_is_metered_on_the_colour_render(layers, bank, color_render):
    rig, color_layers = color_render
    cfg = clean_config(color={"auto_exposure": [0.6, 0.6]})  # within the 1/8..8 clip either way
    brighter = dict(color_layers, diffuse_light=color_layers["diffuse_light"] * np.float32(2))
    a = composite(layers, seed=5, bank=bank, rig=rig, config=cfg, color_layers=color_layers)
    b = composite(layers, seed=5, bank=bank, rig=rig, config=cfg, color_layers=brighter)
    ga, gb = (np.array(o["params"]["color"]["foreground_gains"]) for o in (a, b))
    assert np.allclose(gb, ga / 2, rtol=1e-6)  # twice the light on the colour camera's render: half the gain


def test_registered_colour_without_a_colour_view_comes_from_the_colour_render(layers, bank, color_render):
    rig, color_layers = color_render
    only_depth = CompositeConfig()
    only_depth.color.color_view = False
    a = composite(layers, seed=6, bank=bank, rig=rig, color_layers=color_layers)
    b = composite(layers, seed=6, bank=bank, rig=rig, color_layers=color_layers, config=only_depth)
    assert b["color"] is None and np.array_equal(a["color_on_depth"], b["color_on_depth"])


def test_row_medians_are_numpys_medians():
    """The exposure meter's one-call medians against `np.median` down each row: odd and even
    lengths (the mean of the middle two), ties, one value, and rows of different spread."""
    from generator.compositing.compositor import _row_medians

    rng = np.random.default_rng(5)
    for n in (1, 2, 3, 16, 17, 1000, 1001, 40_000):
        rows = rng.random((4, n), np.float32) * np.array([[1.0], [0.1], [3.0], [1e-4]], np.float32)
        rows[2, : n // 3] = 0.5  # ties around the middle
        want = np.median(rows, axis=1)
        got = _row_medians(rows.copy())
        assert got.dtype == np.float32 and got.shape == (4,)
        assert np.array_equal(got, want), n
