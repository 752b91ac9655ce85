"""SR300 depth model and colour registration: noise statistics, projector shadow geometry, range
gate and units, dropout, determinism, config validation."""

import numpy as np
import pytest

from generator.config import ConfigError, from_dict
from generator.dataset.calibration import SR300_DEPTH, Rig
from generator.dataset.colorspace import linear_to_srgb, srgb_to_linear
from generator.sensor import (
    SR300Config,
    axial_sigma,
    native_to_mm,
    projector_shadow,
    projector_shadow_zbuffer,
    quantize_native,
    register_to_depth,
    simulate_depth,
)
from generator.sensor.color import add_noise, camera_lut, color_camera_view, color_view_depth

W, H = 320, 240
INTR = SR300_DEPTH.scaled(W, H)


def quiet(**kw) -> SR300Config:
    """Only what a test looks at: no dropout, no edge artefacts."""
    base = dict(random_dropout_prob=0.0, edge_invalid_prob=0.0, edge_flying_prob=0.0, dark_dropout_max=0.0)
    base.update(kw)
    return SR300Config(**base)


@pytest.mark.parametrize("z", [0.3, 0.6, 1.0, 1.4])
def test_plane_noise_matches_disparity_model(z):
    cfg = quiet()
    plane = np.full((H, W), z, np.float32)
    k, _ = simulate_depth(plane, intr=INTR, rng=np.random.default_rng(7), config=cfg)
    d = k * cfg.depth_unit_m
    assert (k > 0).all()
    sigma = axial_sigma(z, cfg, INTR)
    assert sigma == pytest.approx(z**2 * 0.08 / (475.62 * 0.045))
    assert d.std() == pytest.approx(sigma, rel=0.10)
    assert abs(d.mean() - z) < 0.05 * sigma + cfg.depth_unit_m


def box_scene(z_box=0.5, z_wall=1.0, cols=(100, 160), rows=(60, 180)):
    depth = np.full((H, W), z_wall, np.float32)
    depth[rows[0] : rows[1], cols[0] : cols[1]] = z_box
    return depth


@pytest.mark.parametrize("offset", [-0.045, 0.045, -0.03])
def test_box_casts_projector_shadow_of_the_geometric_width(offset):
    depth = box_scene()
    shadow = projector_shadow(depth, INTR, offset)
    width = INTR.fx * abs(offset) * (1 / 0.5 - 1 / 1.0)  # px on the wall, at this resolution
    row = shadow[120]
    left, right = row[:100].sum(), row[160:].sum()
    # one contiguous run that starts at the box's edge (pixel centres sample the continuous
    # shadow [edge, edge + width), so the count is within a pixel of the width)
    if offset < 0:  # projector on -x: the shadow falls on the +x side of the box
        assert left == 0 and abs(right - width) <= 2
        assert row[160 : 160 + right].all()
    else:
        assert right == 0 and abs(left - width) <= 2
        assert row[100 - left : 100].all()
    assert not shadow[:60].any() and not shadow[180:].any()  # rows without the box: nothing
    assert not shadow[60:180, 100:160].any()  # the box itself is lit
    ref = projector_shadow_zbuffer(depth, INTR, (offset, 0.0, 0.0))
    assert abs(int(ref[120].sum()) - int(row.sum())) <= 2


def test_shadow_pixels_are_invalid_in_simulated_depth():
    depth = box_scene()
    cfg = quiet(disparity_sigma_px=0.0)
    k, stats = simulate_depth(depth, intr=INTR, rng=np.random.default_rng(0), config=cfg)
    shadow = projector_shadow(depth, INTR, cfg.projector_offset_x_m)
    assert stats["shadow_px"] == shadow.sum() > 0
    assert (k[shadow] == 0).all()
    assert (k[~shadow] > 0).all()


def test_range_gate_and_quantisation_are_exact():
    cfg = SR300Config(enabled=False)
    rng = np.random.default_rng(3)
    z = rng.uniform(0.0, 2.0, 20000).astype(np.float32)
    z[:8] = [0.0, 0.19993, 0.2, 0.19994, 1.5, 1.50006, 1.50007, 0.75]
    k = quantize_native(z, cfg)
    expect = np.rint(z.astype(np.float64) * 8000).astype(np.int64)
    expect[(expect < 1600) | (expect > 12000)] = 0
    assert np.array_equal(k, expect)
    assert list(k[:8]) == [0, 0, 1600, 1600, 12000, 12000, 0, 6000]
    mm = native_to_mm(k, cfg)
    assert mm.dtype == np.uint16
    assert np.array_equal(mm, np.floor(expect / 8 + 0.5).astype(np.uint16))
    # the disabled model is exactly the quantised, gated render depth
    k2, _ = simulate_depth(z.reshape(100, 200), intr=SR300_DEPTH.scaled(200, 100), rng=None, config=cfg)
    assert np.array_equal(k2.ravel(), expect)


def test_grazing_dark_and_random_dropout_rates():
    rng = np.random.default_rng(1)
    plane = np.full((H, W), 0.5, np.float32)
    normals = np.zeros((H, W, 3), np.float32)
    normals[..., 2] = -1.0  # facing the camera
    normals[:, : W // 2] = (1.0, 0.0, 0.0)  # left half edge-on to the rays: grazing
    cfg = SR300Config(edge_invalid_prob=0, edge_flying_prob=0, dark_dropout_max=0.5, random_dropout_prob=0.01)
    lum = np.full((H, W), 0.5, np.float32)
    lum[: H // 2] = 0.0  # top half black
    k, _ = simulate_depth(plane, intr=INTR, rng=rng, config=cfg, normals=normals, albedo_lum=lum)
    # edge-on normals: cos(incidence) = |x / r| is small near the image centre column only, so
    # look at a column band where the incidence exceeds grazing_end (87 deg)
    xn = (np.arange(W) - INTR.cx) / INTR.fx
    edge_on = np.abs(xn) / np.sqrt(1 + xn**2) < np.cos(np.radians(87))
    band = np.zeros((H, W), bool)
    band[:, : W // 2] = edge_on[None, : W // 2]
    assert band.sum() > 100 and (k[band] == 0).all()
    facing = np.zeros((H, W), bool)
    facing[:, W // 2 :] = True
    dark_rate = (k[: H // 2][facing[: H // 2]] == 0).mean()
    bright_rate = (k[H // 2 :][facing[H // 2 :]] == 0).mean()
    assert dark_rate == pytest.approx(1 - (1 - 0.5) * (1 - 0.01), abs=0.02)
    assert bright_rate == pytest.approx(0.01, abs=0.004)


def test_edges_get_invalid_and_flying_pixels():
    depth = box_scene()
    cfg = SR300Config(
        shadow=False, disparity_sigma_px=0.0, lateral_jitter_px=0.0, random_dropout_prob=0.0,
        edge_invalid_prob=0.5, edge_flying_prob=0.5,
    )  # fmt: skip
    k, stats = simulate_depth(depth, intr=INTR, rng=np.random.default_rng(4), config=cfg)
    d = k * cfg.depth_unit_m
    edge = np.zeros((H, W), bool)
    edge[59:181, 99:161] = True
    edge[61:179, 101:159] = False  # the one-pixel ring on each side of the box outline
    assert stats["edge_px"] == edge.sum()
    vals = d[edge]
    invalid = (vals == 0).mean()
    flying = ((vals > 0.5) & (vals < 1.0)).mean()
    assert invalid == pytest.approx(0.5, abs=0.08)
    assert flying == pytest.approx(0.5, abs=0.08)
    assert np.array_equal(d[~edge], depth[~edge].astype(np.float64))


def test_same_seed_same_depth_bytes():
    depth = box_scene()
    cfg = SR300Config()
    a, _ = simulate_depth(depth, intr=INTR, rng=np.random.default_rng(11), config=cfg)
    b, _ = simulate_depth(depth, intr=INTR, rng=np.random.default_rng(11), config=cfg)
    c, _ = simulate_depth(depth, intr=INTR, rng=np.random.default_rng(12), config=cfg)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != c.tobytes()


def test_noise_only_on_rendered_pixels_and_shadow_on_background():
    depth = box_scene()
    rendered = depth < 0.9  # the box is rendered, the wall is "captured"
    cfg = SR300Config(random_dropout_prob=0.0)
    k, _ = simulate_depth(depth, intr=INTR, rng=np.random.default_rng(2), config=cfg, noise_mask=rendered)
    wall = ~rendered & ~projector_shadow(depth, INTR, cfg.projector_offset_x_m)
    wall[55:185, 95:165] = False  # edge ring: edge artefacts touch the box
    assert np.array_equal(k[wall], np.full(wall.sum(), 8000))
    assert k[rendered].std() > 0
    assert (k[120, 160:168] == 0).all()  # the box's shadow on the captured wall


def test_color_view_depth_of_a_plane_and_round_trip_registration():
    rig = Rig.sr300(W, H)
    z = 0.6
    plane = np.full((H, W), z, np.float32)
    zc = color_view_depth(plane, rig)
    inner = zc[10:-10, 10:-10]
    assert np.isfinite(inner).all() and np.allclose(inner, z + 0.00372045, atol=1e-6)
    # a smooth image survives depth view -> colour view -> colormap, and hand-computed pixels agree
    yy, xx = np.mgrid[0:H, 0:W]
    img = np.stack([xx * 255 // W, yy * 255 // H, (xx + yy) * 255 // (W + H)], -1).astype(np.uint8)
    color, zc = color_camera_view(plane, rig, (img, plane))
    back = register_to_depth(color, zc, plane, rig)
    seen = back.any(-1)
    assert seen[H // 2, W // 2] and 0.5 < seen.mean() < 0.8  # the colour camera sees less (f 617 vs 476)
    inner = seen.copy()
    inner[1:-1, 1:-1] &= (
        seen[:-2, 1:-1] & seen[2:, 1:-1] & seen[1:-1, :-2] & seen[1:-1, 2:]
    )  # off the FOV rim
    assert np.abs(back[inner].astype(int) - img[inner]).max() <= 3
    u, v = 200, 100
    X, Y = (u - rig.depth.cx) / rig.depth.fx * z, (v - rig.depth.cy) / rig.depth.fy * z
    uc = rig.color.fx * (X + 0.0247) / (z + 0.00372045) + rig.color.cx
    vc = rig.color.fy * (Y - 0.0000471401) / (z + 0.00372045) + rig.color.cy
    assert np.abs(color[round(vc), round(uc)].astype(int) - img[v, u]).max() <= 2


def test_colormap_blacks_out_pixels_hidden_in_the_colour_view():
    rig = Rig.sr300(W, H)
    depth = box_scene(z_box=0.3, z_wall=1.0)
    img = np.full((H, W, 3), 200, np.uint8)
    color, zc = color_camera_view(depth, rig, (img, depth))
    on = register_to_depth(color, zc, depth, rig, occlusion_test=True)
    off = register_to_depth(color, zc, depth, rig, occlusion_test=False)
    hidden = (on.sum(-1) == 0) & (off.sum(-1) > 0)
    # the colour camera sits 24.7 mm to the -x side: the box hides the wall just right of it
    cols = np.flatnonzero(hidden[120, 60:260]) + 60  # inside the colour FOV
    width = rig.depth.fx * 0.0247 * (1 / 0.3 - 1 / 1.0)  # depth-view pixels
    assert cols.min() == 160 and abs(cols.size - width) <= 2
    assert np.array_equal(cols, np.arange(160, 160 + cols.size))


def test_camera_lut_and_noise():
    params = dict(exposure_stops=1.0, wb_gains=[1.0, 1.0, 1.0], blur_sigma_px=0.0)
    lut = camera_lut(params)[:, 0, 0]
    lin = srgb_to_linear(np.arange(256, dtype=np.uint8))
    assert np.array_equal(lut, linear_to_srgb(np.minimum(lin * 2, 1.0)))
    img = np.full((200, 200, 3), 128, np.uint8)
    noisy = add_noise(img, 3.0, np.random.default_rng(0))
    assert noisy.astype(float).std() == pytest.approx(3.0, rel=0.05)
    assert abs(noisy.astype(float).mean() - 128) < 0.05


def test_config_is_validated():
    with pytest.raises(ConfigError, match="bogus"):
        from_dict(SR300Config, {"bogus": 1})
    with pytest.raises(ConfigError, match="max_depth_m"):
        from_dict(SR300Config, {"max_depth_m": 50.0})
    with pytest.raises(ConfigError, match="min_depth_m"):
        from_dict(SR300Config, {"min_depth_m": 1.0, "max_depth_m": 0.5})
    with pytest.raises(ConfigError, match="baseline"):
        from_dict(SR300Config, {"projector_offset_x_m": 0.0})


def _panel_scene(w=320, h=240):
    """A near panel (0.45 m, blue) with an anti-aliased left edge in front of a white wall (1.2 m):
    the photograph's edge column mixes the two, as a rendered or captured RGB-D image does."""
    depth = np.full((h, w), 1.2, np.float32)
    color = np.full((h, w, 3), 235, np.uint8)
    panel = np.array([40, 80, 150], np.uint8)
    depth[:, 160:250] = 0.45
    color[:, 160:250] = panel
    color[:, 160] = (0.5 * panel + 0.5 * 235).astype(np.uint8)  # the edge pixel: half wall
    color[:, 249] = (0.5 * panel + 0.5 * 235).astype(np.uint8)
    return depth, color, panel


def test_edge_clean_color_keeps_each_surface_its_own_colour():
    from generator.compositing.bank import edge_clean_color

    depth, color, panel = _panel_scene()
    clean = edge_clean_color(color, depth)
    near = depth < 1.0
    assert (clean[near] == panel).all()
    assert (clean[~near] == 235).all()
    assert (clean[:, 170:240] == color[:, 170:240]).all()  # away from edges: untouched


def test_colour_view_of_a_depth_edge_draws_no_line():
    """Every colour pixel that sees the panel shows the panel's colour: neither the photograph's
    mixed edge pixel nor bilinear sampling across the depth edge puts wall colour on it."""
    from generator.compositing.bank import edge_clean_color

    depth, color, panel = _panel_scene()
    rig = Rig.sr300(320, 240)
    out, zc = color_camera_view(depth, rig, (edge_clean_color(color, depth), depth))
    on_panel = np.isfinite(zc) & (zc < 0.8)
    assert on_panel.sum() > 5000
    err = np.abs(out[on_panel].astype(int) - panel.astype(int)).max(axis=-1)
    assert err.max() <= 2, np.unique(err, return_counts=True)
