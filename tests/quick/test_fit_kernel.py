"""The compiled one-frame fit (handmodel/fit_kernel.py) against the numpy solver it replaces:
the same energy, normal equations and steps, so the same fit, frame after frame."""

import numpy as np
import pytest

import handmodel as hm
from handmodel import fit_kernel as K
from handmodel import fitting
from handmodel.fitting import OnlineFit
from tests.fixtures.oracle import NET, motion, noisy_observations


def problem(units="si", with_2d=True, temporal=True, side="left", coupling=False):
    gt = motion(3)
    obs, uv = noisy_observations(gt, outliers=0)
    w = hm.FitWeights(units=units)
    p = fitting._Problem(obs[2:3], np.full((1, 21), 0.8), fitting.rest_geometry(), side, w, coupling)
    if with_2d:
        p.K, p.targets_2d, p.conf2d = fitting._camera_matrix(NET.params), uv[2:3], np.full((1, 21), 0.6)
    if temporal:
        th = fitting.initial_theta(obs[:2], fitting.rest_geometry(), side)
        p.anchors, p.anchor_coef = fitting._temporal_anchors(
            np.concatenate([th, th[-1:]]), [2], one_sided=True
        )
    return p, obs


CASES = [
    ("si", True, True, "left", False),
    ("mm", True, True, "left", False),
    ("si", False, False, "right", False),
    ("si", True, True, "left", True),
]


@pytest.mark.parametrize("units,with_2d,temporal,side,coupling", CASES)
def test_kernel_normal_equations_equal_numpys(units, with_2d, temporal, side, coupling):
    p, obs = problem(units, with_2d, temporal, side, coupling)
    theta = fitting.initial_theta(obs[2:3], p.rest, side)
    theta[0, 6:] += 0.3  # some angles beyond their limits
    r, H, g = p.residuals(theta, True)
    params, flags = fitting.kernel_arrays(p)
    Hk, gk = np.empty((26, 26)), np.empty(26)
    e = K.normal_equations(theta[0], params, flags, True, Hk, gk)
    assert e == pytest.approx((r**2).sum(), rel=1e-10)
    np.testing.assert_allclose(Hk, H[0], rtol=1e-9, atol=1e-12 * np.abs(H).max())
    np.testing.assert_allclose(gk, g[0], rtol=1e-9, atol=1e-12 * np.abs(g).max())


@pytest.mark.parametrize("method", ["gd", "lm"])
def test_compiled_online_fit_follows_the_numpy_one(method):
    gt = motion(25)
    obs, uv = noisy_observations(gt)
    fits = [OnlineFit(weights=hm.FitWeights(units="si"), camera=NET.params, method=method, compiled=c)
            for c in (True, False)]  # fmt: skip
    for t in range(len(gt)):
        a, b = (f.step(obs[t], joints_2d=uv[t])[1] for f in fits)
        assert np.abs(a - b).max() < 1e-6, (t, np.abs(a - b).max())
