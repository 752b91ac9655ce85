"""The skin swap against the renderer: the darkest bank tone swapped onto a render of the lightest
must look like the darkest tone rendered directly (same pose, light and camera), without the light
render's denoising residual turning into colour speckle."""

import pytest

from generator.compositing.skin_sheet import render_hand, swap_check

pytestmark = pytest.mark.blender


@pytest.fixture(scope="module")
def tones(tmp_path_factory, blender_assets):
    work = tmp_path_factory.mktemp("skin_swap")
    light, dark = sorted(blender_assets.ids("skin"))[0], "skin/female-5"
    render = lambda s: render_hand(work, "studio", s, (320, 240), "standard")  # noqa: E731
    return render(light), render(dark), blender_assets.path(dark)


def test_dark_skin_swapped_onto_a_light_render_matches_its_direct_render(tones):
    light, direct, dark_path = tones
    c = swap_check(light, direct, dark_path)
    assert c["pixels"] > 1500, c
    assert c["mean_diff"] < 8.0, c
    assert c["speckle_swapped"] < 1.5 * c["speckle_direct"] + 0.3, c
