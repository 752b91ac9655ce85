"""The compiled compositor kernels (`generator.compositing._kernel`) give the numpy reference path's
bytes: every output array, the draws and the labels read off the pixels, on the synthetic
ray-cast layers (rendered and captured backgrounds, the colour view rendered, warped and off,
chroma export); on a real Blender render in tests/blender/test_depth_view.py."""

import cv2
import numpy as np
import pytest

import handmodel
from generator.compositing import _kernel
from generator.compositing.bank import AugmentationBank
from generator.compositing.compositor import CompositeConfig, chroma_export, composite
from generator.compositing.labels import hand_visible_share, joint_occlusion
from generator.compositing.synthetic import hand_object_layers, hand_pose, write_bank
from generator.dataset.calibration import Rig, project
from generator.dataset.layers import validate_layers

W, H = 160, 120
ARRAYS = ("color", "color_on_depth", "color_depth_view", "depth", "depth_m", "depth_true", "mask", "part")


def run(kernel: str, monkeypatch, fn, *args, **kw):
    """`fn(*args, **kw)` with the compositor path `kernel` ('numba' or 'numpy')."""
    monkeypatch.setenv(_kernel.ENV, kernel)
    return fn(*args, **kw)


def labels(out: dict, joints: np.ndarray, intr) -> tuple:
    """(occlusion codes (21,), visible share): the labels a build reads off a composite."""
    px = project(joints, intr)
    codes = joint_occlusion(joints, px, out["part"], out["mask"], out["depth_true"], intr)
    return codes, hand_visible_share(out["part"], out["mask"] == 1)


def assert_same(a: dict, b: dict, keys=ARRAYS) -> None:
    for k in keys:
        if a[k] is None:
            assert b[k] is None, k
            continue
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), f"{k} differs"
    if "params" in a:
        assert a["params"] == b["params"]


@pytest.fixture(scope="module")
def banks(tmp_path_factory):
    root = tmp_path_factory.mktemp("bank")
    return {
        kind: AugmentationBank.from_folders(**write_bank(root / kind, seed=3, captured=kind == "captured"))
        for kind in ("rendered", "captured")
    }


@pytest.mark.parametrize("kind", ["rendered", "captured"])
@pytest.mark.parametrize("view", ["rendered", "warped", "off"])
def test_kernels_match_numpy_byte_for_byte(banks, kind, view, monkeypatch):
    rig = Rig.sr300(W, H)
    layers = validate_layers(hand_object_layers(W, H))
    color_layers = validate_layers(hand_object_layers(W, H, intr=rig.color)) if view == "rendered" else None
    config = CompositeConfig()
    config.color.color_view = view != "off"
    joints = handmodel.forward_kinematics(hand_pose(), side="left")
    for seed in range(6):
        kw = dict(seed=seed, bank=banks[kind], config=config, rig=rig, color_layers=color_layers)
        ref = run("numpy", monkeypatch, composite, layers, **kw)
        got = run("numba", monkeypatch, composite, layers, **kw)
        assert_same(ref, got)
        codes_ref, share_ref = labels(ref, joints, rig.depth)
        codes, share = labels(got, joints, rig.depth)
        assert np.array_equal(codes_ref, codes) and share_ref == share


@pytest.mark.parametrize("colour", [False, True])
def test_chroma_export_matches(monkeypatch, colour):
    layers = validate_layers(hand_object_layers(W, H))
    kw = dict(seed=4)
    if colour:  # colours from the colour camera's render
        kw["color_layers"] = validate_layers(hand_object_layers(W, H, intr=Rig.sr300(W, H).color))
    ref = run("numpy", monkeypatch, chroma_export, layers, **kw)
    got = run("numba", monkeypatch, chroma_export, layers, **kw)
    assert_same(ref, got, ("color", "color_on_depth", "depth", "depth_m", "mask"))


def test_the_switch_is_read_once_per_composite(monkeypatch):
    """A composite reads the switch on entry and keeps it (`_switch.pinned`), also for the helpers
    that ask again; outside one, each call reads the variable, so a process switches between
    composites. Checked by what runs: the sensor model's compiled depth edges or not."""
    from generator.dataset import _switch
    from generator.sensor import sr300

    layers = validate_layers(hand_object_layers(W, H))
    calls = []
    real = sr300._edges_compiled
    monkeypatch.setattr(sr300, "_edges_compiled", lambda *a, **k: calls.append(1) or real(*a, **k))
    for kernel, expected in (("numpy", 0), ("numba", 1), ("numpy", 1)):
        run(kernel, monkeypatch, composite, layers, seed=1, bank=AugmentationBank())
        assert len(calls) == expected, kernel
    monkeypatch.setenv(_kernel.ENV, "numba")
    with _switch.pinned():
        monkeypatch.setenv(_kernel.ENV, "numpy")
        assert _kernel.enabled()  # the value on entry
        with _switch.pinned():  # nested: the outer value
            assert _kernel.enabled()
    assert not _kernel.enabled()  # read again after the block


def test_kernel_switch_rejects_unknown_values(monkeypatch):
    monkeypatch.setenv(_kernel.ENV, "cuda")
    with pytest.raises(ValueError, match=_kernel.ENV):
        _kernel.enabled()


# ---------------------------------------------------------------- the kernels one by one
# Each compiled path against the numpy reference on inputs that reach its corner cases (holes,
# saturation, half-pixel map coordinates, the image border), not only on whole composites.


def both(monkeypatch, fn, *args, **kw):
    """(numpy result, numba result) of `fn(*args, **kw)`."""
    return run("numpy", monkeypatch, fn, *args, **kw), run("numba", monkeypatch, fn, *args, **kw)


def assert_arrays_equal(a, b) -> None:
    if isinstance(a, tuple | list):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_arrays_equal(x, y)
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


def scene_depth(seed: int) -> np.ndarray:
    """(H, W) float32: the synthetic render's depth with holes and a near patch (depth edges,
    disocclusions, projector shadow)."""
    rng = np.random.default_rng(seed)
    d = validate_layers(hand_object_layers(W, H))["depth"].copy()
    d[d == 0] = np.float32(1.2)
    d[rng.random(d.shape) < 0.02] = 0
    d[40:60, 10:40] = np.float32(0.25)
    return d


@pytest.mark.parametrize("sigma", [0.6, 3.0, 40.0])
def test_add_noise_kernel(monkeypatch, sigma):
    from generator.sensor.color import add_noise

    img = np.random.default_rng(1).integers(0, 256, (H, W, 3), dtype=np.uint8)
    img[:10] = 0
    img[10:20] = 255  # saturation both ways
    ref, got = both(monkeypatch, lambda: add_noise(img, sigma, np.random.default_rng(5)))
    assert_arrays_equal(ref, got)


@pytest.mark.parametrize("seed", range(3))
def test_colour_registration_kernels(monkeypatch, seed):
    from generator.sensor.color import color_camera_view, color_view_depth, register_to_depth

    rig = Rig.sr300(W, H)
    depth = scene_depth(seed)
    assert_arrays_equal(*both(monkeypatch, color_view_depth, depth, rig))
    strided = np.pad(depth, 3)[3:-3, 3:-3]  # a background's slice of its padded image
    assert_arrays_equal(*both(monkeypatch, color_view_depth, strided, rig))
    color = np.random.default_rng(seed).integers(0, 256, (H, W, 3), dtype=np.uint8)
    bg = (color, depth)
    ref, got = both(monkeypatch, color_camera_view, depth, rig, bg)  # holes, edges, the splat
    assert_arrays_equal(ref, got)
    view, zc = ref
    for shift in ((0.0, 0.0), (0.5, -1.5), (3.25, 2.0)):  # half-pixel lookups of the z-test
        for occlusion in (True, False):
            kw = dict(shift_px=shift, occlusion_test=occlusion)
            assert_arrays_equal(*both(monkeypatch, register_to_depth, view, zc, depth, rig, **kw))


@pytest.mark.parametrize("t", [(0.0, 0.0, 0.0), (0.0247, 0.0, -0.25)])
def test_colour_view_of_rigs_whose_cameras_share_a_plane(monkeypatch, t):
    """A rig without the depth offset (t_z = 0, as a user's calibration may be) puts the pixels
    without depth at Z = 0, where 1 / Z is inf or NaN; one with t_z < 0 puts near surfaces behind
    the colour camera (Z < 0). Neither lands in the colour view (the compiled splat once read
    outside its z-buffer there), and both paths agree."""
    from generator.sensor.color import color_camera_view, color_view_depth

    sr300 = Rig.sr300(W, H)
    rig = Rig(depth=sr300.depth, color=sr300.color, t=t)
    depth = scene_depth(0)
    zc = color_view_depth(depth, rig)
    assert_arrays_equal(*both(monkeypatch, color_view_depth, depth, rig))
    assert (zc[np.isfinite(zc)] > 0).all() and np.isfinite(zc).mean() > 0.3
    bg = (np.random.default_rng(0).integers(0, 256, (H, W, 3), dtype=np.uint8), depth)
    assert_arrays_equal(*both(monkeypatch, color_camera_view, depth, rig, bg))


@pytest.mark.parametrize("offset", [-0.045, -0.02, 0.045])
def test_projector_shadow_kernel(monkeypatch, offset):
    from generator.sensor.sr300 import projector_shadow

    depth = scene_depth(4)
    assert_arrays_equal(*both(monkeypatch, projector_shadow, depth, Rig.sr300(W, H).depth, offset))


@pytest.mark.parametrize("captured", [False, True])
@pytest.mark.parametrize("sigma", [0.0, 0.08])
def test_sensor_kernels(monkeypatch, captured, sigma):
    from generator.sensor.sr300 import SR300Config, dropout_probability, simulate_depth

    intr = Rig.sr300(W, H).depth
    cfg = SR300Config(disparity_sigma_px=sigma, random_dropout_prob=0.05)
    depth = scene_depth(5)
    rng = np.random.default_rng(2)
    kw = dict(intr=intr, config=cfg)
    if captured:
        mask = np.zeros(depth.shape, bool)
        mask[20:100, 30:140] = rng.random((80, 110)) < 0.7
        kw.update(noise_mask=mask, albedo_lum=rng.random(depth.shape, dtype=np.float32) * np.float32(0.05))
    else:
        kw.update(
            dropout_p=dropout_probability(
                intr, cfg, None, rng.random(depth.shape, dtype=np.float32), chance=False
            )
        )
    ref, got = both(monkeypatch, lambda: simulate_depth(depth, rng=np.random.default_rng(9), **kw))
    assert_arrays_equal(ref[0], got[0])
    assert ref[1] == got[1]


@pytest.mark.parametrize("tile", [True, False])
def test_texture_lookup_kernel(monkeypatch, tile):
    from generator.compositing.compositor import _lookup

    rng = np.random.default_rng(3)
    L = {
        "uv": rng.uniform(-2, 3, (H, W, 2)).astype(np.float32),
        "alpha": rng.random((H, W), dtype=np.float32),
    }
    L["alpha"][::3] = 1.0
    L["alpha"][::7] = 0.0
    texture = rng.random((64, 48, 3), dtype=np.float32)
    region = (slice(20, 110), slice(5, 150))
    ref, got = both(monkeypatch, _lookup, L, region, texture, 1.7, -33.0, (0.25, 0.8), tile=tile)
    assert_arrays_equal(ref, got)


def test_relight_kernel_with_and_without_luminance(monkeypatch):
    """`_apply_region` in both paths: the same colour and luminance; without a luminance (the
    colour camera's view) the same colour."""
    from generator.compositing.compositor import _apply_region

    rng = np.random.default_rng(8)
    names = ("diffuse_light", "glossy_color", "glossy_light", "emission", "albedo")
    L = {k: rng.random((H, W, 3), dtype=np.float32) for k in names}
    L["diffuse_light"][::5] = 0.0  # near-black pixels: the additive change
    mask, rendered = rng.random((2, H, W)) < 0.6
    region = (slice(7, 90), slice(12, 140))
    albedo = rng.random((83, 128, 3), dtype=np.float32)
    color0 = rng.random((H, W, 3), dtype=np.float32)

    def relit(with_lum: bool):
        color, lum = color0.copy(), np.full((H, W), -1.0, np.float32)
        _apply_region(color, lum if with_lum else None, mask, region, albedo, L, rendered)
        return color, lum

    (c_ref, l_ref), (c_got, l_got) = both(monkeypatch, relit, True)
    assert_arrays_equal((c_ref, l_ref), (c_got, l_got))
    assert not np.array_equal(c_ref, color0) and (l_ref >= 0).any()
    for kernel in ("numpy", "numba"):
        color, lum = run(kernel, monkeypatch, relit, False)
        assert_arrays_equal(color, c_ref)
        assert (lum == -1.0).all()


def test_small_kernels(monkeypatch):
    from generator.compositing import compositor as C

    rng = np.random.default_rng(6)
    big = rng.integers(0, 256, (H + 20, W + 20, 3), dtype=np.uint8)
    cp = dict(exposure_stops=0.4, wb_gains=[1.05, 1.0, 0.93])
    assert_arrays_equal(*both(monkeypatch, C._camera_lut, big[10:-10, 7:-13], cp))  # a strided view
    native = rng.integers(0, 12001, (H, W)).astype(np.int32)
    assert_arrays_equal(*both(monkeypatch, C._native_outputs, native, CompositeConfig().sensor))
    # the metered pixels: hand or arm, fully covered (alpha exactly 1 counts), with depth
    L = {"diffuse_light": rng.random((H, W, 3), dtype=np.float32)}
    L["mask_hand"], L["mask_forearm"] = rng.random((2, H, W)) < 0.3
    L["alpha"] = rng.choice(np.float32([0.5, 0.999, 1.0, 1.2]), (H, W))
    L["depth"] = rng.choice(np.float32([0.0, -1.0, 0.4]), (H, W))
    box = (slice(5, 100), slice(3, 150))
    ref, got = both(monkeypatch, C._metered_pixels, L, box)
    assert_arrays_equal(ref, got)
    assert 0 < len(got) < 95 * 147 and got.flags.c_contiguous


def test_composite_streams_kernel(monkeypatch):
    """The compiled spawn gives numpy's generators, state for state (`SeedSequence(seed).spawn`,
    `default_rng` of each child), for seeds of one and two 32-bit words, the words' edges and the
    largest sample seeds; a seed of three words falls back to numpy (it cannot be wrong there)."""
    from generator.dataset import _spawn, seeds

    rng = np.random.default_rng(3)
    cases = [0, 1, 2**31, 2**32 - 1, 2**32, 2**32 + 1, 2**63 - 1, 2**64 - 1, 2**64 + 7]
    cases += [int(s) for s in rng.integers(0, 2**63, 300)] + [int(s) for s in rng.integers(0, 2**32, 100)]
    for seed in cases:
        want, got = both(monkeypatch, seeds.composite_streams, seed)
        assert list(want) == list(got) == list(seeds.CompositeStage)
        for stage in want:
            assert want[stage].bit_generator.state == got[stage].bit_generator.state, (seed, stage)
        assert want[seeds.CompositeStage.COLOR].random() == got[seeds.CompositeStage.COLOR].random()
    assert _spawn.spawned_generators(2**64, 5) is None


def test_mask_box_kernel(monkeypatch):
    """`mask_box` with the kernel (whole-word rows and byte rows) gives numpy's boxes: masks of
    widths that are and are not multiples of 8, strided views (copied first), a lone pixel in
    every corner and on a word's last byte, empty masks and margins that reach past the border."""
    from generator.sensor._arrays import mask_box

    rng = np.random.default_rng(11)
    cases = [np.zeros((0, 5), bool), np.zeros((4, 0), bool)]
    for h, w in ((120, 160), (7, 13), (1, 8), (33, 64), (2, 1)):
        cases.append(np.zeros((h, w), bool))
        for y, x in ((0, 0), (h - 1, w - 1), (0, w - 1), (h - 1, 0), (h // 2, min(7, w - 1))):
            m = np.zeros((h, w), bool)
            m[y, x] = True
            cases.append(m)
        cases.append(rng.random((h, w)) < 0.01)
    full = rng.random((130, 180)) < 0.002
    cases += [full[3:-5, 4:164], full[::2, 1:], full[5:40, 8:72]]  # views, one of whole-word rows
    flat = np.zeros(1 + 24 * 64, bool)  # contiguous whole-word rows that start off a word
    odd = flat[1:].reshape(24, 64)
    odd[[2, 20], [9, 58]] = True
    assert not odd.view(np.uint8).view(np.uint64).flags.aligned
    cases.append(odd)
    found = 0
    for m in cases:
        for margin in (0, 2, 500):
            want, got = both(monkeypatch, mask_box, m, margin)
            assert got == want, (m.shape, margin)
            found += want is not None
    assert found > 60


@pytest.mark.parametrize("masked", [False, True])
def test_depth_edge_kernel(masked):
    """The edge map and the near / far maps against `sr300.depth_edges` (cv2's 3x3 dilate and
    erode), on a strided box of a scene with holes, a near patch and edges on the image border."""
    from generator.sensor.sr300 import depth_edges

    full = scene_depth(7)
    full[:, -3:] = np.float32(0.3)  # edges along the right border and the corners
    full[0, 5:9] = 0
    z = full[3:, 2:]  # a strided view, as simulate_depth passes the rendered pixels' box
    nm = np.zeros((0, 0), bool)
    edge_ref, near_ref, far_ref = depth_edges(z, 0.02)
    if masked:
        nm = np.random.default_rng(2).random(z.shape) < 0.05
        edge_ref &= cv2.dilate(nm.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    edge, near, far = np.empty(z.shape, bool), np.empty(z.shape, np.float32), np.empty(z.shape, np.float32)
    _kernel.depth_edges(z, np.float32(0.02), nm, edge, near, far)
    assert edge_ref.any() and edge_ref[-1].any() and edge_ref[:, -4].any()
    assert_arrays_equal((edge, near, far), (edge_ref, near_ref, far_ref))


def test_finiteness_kernel():
    """`_finite.all_finite` (validate_layers' check with the kernels) says what np.isfinite says: inf,
    -inf and NaN at every position of even and odd sizes and of a view 4 bytes into an array;
    the largest finite float32, subnormals and -0 are finite."""
    from generator.dataset._finite import all_finite

    base = np.random.default_rng(4).random(23, dtype=np.float32)
    base[3], base[4], base[5] = np.finfo(np.float32).max, np.float32(1e-45), np.float32(-0.0)
    for arr in (base, base[:22], base[1:], base[1:22]):
        assert all_finite(arr)
        for bad in (np.inf, -np.inf, np.nan):
            for i in range(arr.size):
                keep = arr[i]
                arr[i] = bad  # (arr is base or a view of it: restored below)
                assert not all_finite(arr), (bad, i, arr.size)
                arr[i] = keep


def _splitmix64_python(state: int, n: int) -> list[int]:
    """SplitMix64 as its reference C code (Vigna) writes it, in Python integers."""
    out, m = [], 2**64
    for _ in range(n):
        state = (state + 0x9E3779B97F4A7C15) % m
        z = ((state ^ (state >> 30)) * 0xBF58476D1CE4E5B9) % m
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) % m
        out.append(z ^ (z >> 31))
    return out


@pytest.mark.parametrize("n", [0, 1, 7, 9, 4099])
def test_counter_draws(monkeypatch, n):
    """The sensor's and the colour noise's per-pixel draws: SplitMix64 of the key (the reference
    code's numbers), the same on both paths, a uint16 quantile index and a 24-bit uniform per
    output, its bytes least significant first."""
    from generator.sensor import _random as R

    key = R.draw_key(np.random.default_rng(11))
    ref = np.array(_splitmix64_python(int(key), n), np.uint64)
    assert np.array_equal(R.splitmix64(key, n), ref)
    for fn in (R.counter_draws, R.counter_bytes):
        assert_arrays_equal(*both(monkeypatch, fn, key, n))
    idx, u = R.counter_draws(key, n)
    assert np.array_equal(idx, (ref & np.uint64(0xFFFF)).astype(np.uint16))
    assert np.array_equal(u, (ref >> np.uint64(40)).astype(np.float32) / np.float32(2**24))
    expected = [(int(v) >> (8 * j)) & 0xFF for v in ref for j in range(8)][:n]
    assert R.counter_bytes(key, n).tolist() == expected


def test_counter_draws_are_uniform():
    from generator.sensor import _random as R

    idx, u = R.counter_draws(R.draw_key(np.random.default_rng(3)), 200_000)
    assert 0.0 <= u.min() and u.max() < 1.0 and abs(u.mean() - 0.5) < 0.003 and abs(u.var() - 1 / 12) < 0.001
    counts = np.bincount(R.counter_bytes(R.draw_key(np.random.default_rng(4)), 256_000), minlength=256)
    chi2 = float((((counts - 1000.0) ** 2) / 1000.0).sum())
    assert chi2 < 350  # 255 degrees of freedom: p ~ 1e-4 above 350
    assert abs(float(idx.astype(np.float64).mean()) - 32767.5) < 200


@pytest.mark.parametrize("sigma", [0.4, 1.3, 3.0])
def test_edge_jitter_and_artefact_kernels(sigma):
    """The jitter band's shifted lookup and the dropped / flying edge pixels, each with its
    counter-stream draws, against the numpy path (`sr300._jitter_edges`, `_edges`' artefacts) on
    a strided box, with shifts large enough to move most band pixels (the composites' 0.125 px
    at 160x120 rarely move one)."""
    from generator.sensor import _random as R
    from generator.sensor.sr300 import _jitter_edges, depth_edges

    full = scene_depth(8)
    z = full[2:-1, 3:].copy()
    edge, near, far = depth_edges(z, 0.02)
    key = R.draw_key(np.random.default_rng(int(sigma * 10)))
    ref, got = z.copy(), full[2:-1, 3:]  # the kernels get a strided view
    _jitter_edges(ref, edge, key, sigma)
    n_band = _kernel.jitter_band(got, edge, key, R.jitter_table(sigma))
    assert n_band == np.count_nonzero(cv2.dilate(edge.view(np.uint8), np.ones((3, 3), np.uint8)))
    assert_arrays_equal(ref, got)
    assert np.count_nonzero(ref != z) > n_band // 10  # the shifts did move pixels
    ev, eu = np.nonzero(edge)
    r0, r1 = R.uniform_pairs(key, ev.size)
    drop, fly = r0 < np.float32(0.4), (r0 >= np.float32(0.4)) & (r0 < np.float32(0.7))
    ref[ev[drop], eu[drop]] = 0
    fv, fu = ev[fly], eu[fly]
    ref[fv, fu] = near[fv, fu] + r1[fly] * (far[fv, fu] - near[fv, fu])
    assert _kernel.edge_artefacts(got, edge, near, far, key, np.float32(0.4), np.float32(0.7)) == ev.size
    assert_arrays_equal(ref, got)


def test_finiteness_of_many_layers():
    """`_finite.all_finite_many` (four layers of one length read together, the rest alone) finds
    a NaN or inf in any of them: every array of groups of 1 to 7, odd lengths and offset views."""
    from generator.dataset._finite import all_finite_many

    rng = np.random.default_rng(5)
    for n in range(1, 8):
        arrays = [rng.random((6, 5, 3), dtype=np.float32) for _ in range(n)]
        arrays += [rng.random(9, dtype=np.float32), rng.random(13, dtype=np.float32)[1:]]
        assert all_finite_many(arrays)
        for a in arrays:
            for bad in (np.inf, np.nan):
                keep = a.flat[-1]
                a.flat[-1] = bad
                assert not all_finite_many(arrays)
                a.flat[-1] = keep


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_validation_reports_the_first_bad_layer(monkeypatch, kernel):
    """Both paths name the first layer in `LAYER_SPEC` order that breaks the contract, a NaN
    before a later layer's wrong shape, as a check one layer after another does."""
    from generator.dataset.layers import LayerError

    monkeypatch.setenv(_kernel.ENV, kernel)
    layers = dict(validate_layers(hand_object_layers(W, H)))
    layers["glossy_light"] = layers["glossy_light"].copy()
    layers["glossy_light"][3, 4, 1] = np.inf
    layers["normal"] = layers["normal"].copy()
    layers["normal"][5, 6, 0] = np.nan
    with pytest.raises(LayerError, match="'glossy_light': 1 NaN"):
        validate_layers(layers)
    layers["alpha"] = layers["alpha"][:, :-1]
    with pytest.raises(LayerError, match="'glossy_light': 1 NaN"):
        validate_layers(layers)
    layers["glossy_light"] = np.zeros_like(layers["glossy_light"])
    with pytest.raises(LayerError, match="'normal': 1 NaN"):
        validate_layers(layers)
    layers["normal"] = np.zeros_like(layers["normal"])
    with pytest.raises(LayerError, match="'alpha': shape"):
        validate_layers(layers)
