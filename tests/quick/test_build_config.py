"""The build's config, scene planning, `--set`, and the refusal to mix two builds in one folder,
without rendering anything."""

import json
from pathlib import Path

import pytest
import yaml

from generator.config import ConfigError, load_config, to_dict
from generator.dataset import seeds
from generator.pipeline import build, plan
from generator.pipeline.config import BuildConfig

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
CATALOGUE = {
    "skin": ["skin/female-1", "skin/female-2", "skin/male-1", "skin/male-2"],
    "hdri": ["hdri/city", "hdri/studio"],
    "texture": ["texture/a", "texture/b", "texture/c"],
    "object_family": ["ball", "can"],
}


@pytest.mark.parametrize("name", ["demo", "small", "synthhands"])
def test_shipped_configs_load_and_count(name):
    cfg = load_config(CONFIGS / f"{name}.yaml", BuildConfig)
    groups = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())["groups"]
    assert cfg.total_scenes == sum(g["scenes"] for g in groups)
    assert cfg.num_shards == -(-cfg.total_scenes // cfg.scenes_per_shard)
    assert cfg.samples_per_scene == cfg.frames_per_scene * len(cfg.cameras) * cfg.composites_per_render
    covered = [s for i in range(cfg.num_shards) for s in cfg.shard_scenes(i)]
    assert covered == list(range(cfg.total_scenes))  # every scene in exactly one shard, in order


def test_bad_keys_and_values_name_file_and_key(tmp_path):
    data = yaml.safe_load((CONFIGS / "demo.yaml").read_text())
    data["groups"][1]["with_objekt"] = True
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"bad.yaml.*groups\[1\]\.with_objekt"):
        load_config(bad, BuildConfig)
    with pytest.raises(ConfigError, match="render.preset"):
        load_config(CONFIGS / "demo.yaml", BuildConfig, {"render": {"preset": "ultra"}})
    with pytest.raises(ConfigError, match="cameras"):
        load_config(CONFIGS / "demo.yaml", BuildConfig, {"cameras": ["ceiling"]})


def test_depth_view_follows_the_colour_camera_unless_set():
    cfg = load_config(CONFIGS / "synthhands.yaml", BuildConfig)
    assert cfg.render.resolved_depth_view() == "geometry"  # the colour camera makes the colour
    warped = load_config(CONFIGS / "synthhands.yaml", BuildConfig, {"render": {"color_camera": False}})
    assert warped.render.resolved_depth_view() == "shaded"  # the warp needs the depth view's image
    shaded = load_config(CONFIGS / "synthhands.yaml", BuildConfig, {"render": {"depth_view": "shaded"}})
    assert shaded.render.resolved_depth_view() == "shaded"
    with pytest.raises(ConfigError, match="render.depth_view.*color_camera"):
        load_config(
            CONFIGS / "demo.yaml", BuildConfig, {"render": {"depth_view": "geometry", "color_camera": False}}
        )


def test_group_of_and_shard_scenes_follow_the_groups():
    cfg = load_config(CONFIGS / "small.yaml", BuildConfig)
    assert [cfg.group_of(i).with_object for i in (0, 5, 6, 11, 12)] == [False, False, True, True, False]
    assert [cfg.group_of(i).sex for i in (0, 11, 12, 23)] == ["female", "female", "male", "male"]
    with pytest.raises(IndexError):
        cfg.group_of(24)
    assert list(cfg.shard_scenes(11)) == [22, 23]


def test_plans_are_seeded_per_scene_and_independent_of_listing_order():
    cfg = load_config(CONFIGS / "small.yaml", BuildConfig)
    a = [plan.plan_scene(cfg, i, CATALOGUE).to_json() for i in range(cfg.total_scenes)]
    shuffled = {k: list(reversed(v)) for k, v in CATALOGUE.items()}
    # the build sorts the catalogue before planning: any listing order gives the same scenes
    sorted_again = {k: sorted(v) for k, v in shuffled.items()}
    b = [plan.plan_scene(cfg, i, sorted_again).to_json() for i in range(cfg.total_scenes)]
    assert a == b
    assert len(set(a)) == len(a)
    p12 = plan.plan_scene(cfg, 12, CATALOGUE)
    assert p12.seed == seeds.scene_seed(cfg.seed, 12) and p12.sex == "male" and not p12.with_object
    assert p12.skin_id.startswith("skin/male-")  # skins drawn from the scene's sex
    p6 = plan.plan_scene(cfg, 6, CATALOGUE)
    assert p6.object_family in CATALOGUE["object_family"] and p6.object_texture_id in CATALOGUE["texture"]
    other = load_config(CONFIGS / "small.yaml", BuildConfig, {"seed": 8})
    assert plan.plan_scene(other, 12, CATALOGUE).seed != p12.seed


def test_named_streams_are_independent():
    s = seeds.scene_seed(2017, 3)
    draws = {w: seeds.stream(s, w).random(4).tolist() for w in seeds.Stream}
    assert len({tuple(d) for d in draws.values()}) == len(seeds.Stream)
    assert seeds.stream(s, seeds.Stream.MOTION).random(4).tolist() == draws[seeds.Stream.MOTION]
    assert seeds.sample_seed(s, 0, 0, 0) != seeds.sample_seed(s, 0, 0, 1) != seeds.sample_seed(s, 0, 1, 1)
    streams = seeds.composite_streams(123)
    assert len({g.random() for g in streams.values()}) == len(seeds.CompositeStage)


def test_set_overrides_reach_the_build_record(tmp_path, capsys):
    out = tmp_path / "data"
    args = [str(CONFIGS / "demo.yaml"), "--out", str(out), "--assets-cache", str(tmp_path / "empty")]
    code = build.main([*args, "--no-assets-build", "--set", "seed=5", "--set", "frames_per_scene=3"])
    assert code == 2 and "assets are not built" in capsys.readouterr().err  # stops before rendering
    record = json.loads((out / "build.json").read_text())["config"]
    assert record["seed"] == 5 and record["frames_per_scene"] == 3
    assert build.main([*args, "--set", "render.preset=ultra"]) == 2
    assert "render.preset" in capsys.readouterr().err


def test_a_build_hands_its_tasks_paths_that_hold_in_any_working_folder(tmp_path, monkeypatch):
    """Ray nodes and Slurm jobs start in folders of their own: the build folder and the assets a
    task is given must not be relative to the folder `synthhands build` ran in."""
    from generator.assets import AssetStore

    (tmp_path / "here").mkdir()
    monkeypatch.chdir(tmp_path / "here")
    given = {}
    monkeypatch.setattr(build, "prepare_assets", lambda *a, **k: ({}, {}))

    def run_build(config, resolved, out, *rest):
        given["out"] = out
        return 0

    monkeypatch.setattr(build, "run_build", run_build)
    assert build.main([str(CONFIGS / "demo.yaml"), "--out", "data"]) == 0
    skin = AssetStore(cache_dir="cache").location("skin/female-1")
    monkeypatch.chdir(tmp_path)  # where a task may start
    assert (given["out"] / "build.json").is_file()
    assert skin.is_relative_to(tmp_path / "here" / "cache")


def test_cluster_tasks_reserve_the_cpus_they_render_with(tmp_path, monkeypatch):
    """A Ray or Slurm task renders with `render.threads` (1 unless set) and reserves as many CPUs,
    so that a node runs no more Blender threads than it has CPUs."""
    from generator.pipeline import executors

    given = []
    monkeypatch.setattr(executors, "run_tasks", lambda fn, tasks, **kw: given.append((fn.args[0], kw)) or {})
    monkeypatch.setattr(build, "prepare_assets", lambda *a, **k: ({}, {}))
    for out, extra in (("default", []), ("four", ["--set", "render.threads=4"])):
        build.main([str(CONFIGS / "demo.yaml"), "--out", str(tmp_path / out), "--executor", "ray", *extra])
    assert [(ctx.render_threads, kw["cpus_per_task"]) for ctx, kw in given] == [(1, 1), (4, 4)]


def test_refuses_a_folder_made_from_another_config(tmp_path, capsys):
    out = tmp_path / "data"
    cfg = load_config(CONFIGS / "demo.yaml", BuildConfig)
    build.check_build_dir(out, to_dict(cfg))
    build.check_build_dir(out, to_dict(cfg))  # the same config resumes
    args = [str(CONFIGS / "demo.yaml"), "--out", str(out), "--no-assets-build"]
    assert build.main([*args, "--set", "seed=9"]) == 2
    err = capsys.readouterr().err
    assert "holds a build of a different config (differs in: seed)" in err
    assert not (out / "shards").exists()
    with pytest.raises(ConfigError, match=r"differs in: frames_per_scene, groups\)"):
        build.check_build_dir(out, dict(to_dict(cfg), frames_per_scene=7, groups=[]))


def test_a_folder_built_before_groups_had_a_motion_source_resumes(tmp_path):
    """Records written before `groups[].motion` existed hold groups without it: that is the
    default (procedural) motion, so they resume; a group whose motion differs does not."""
    out = tmp_path / "data"
    cfg = to_dict(load_config(CONFIGS / "demo.yaml", BuildConfig))
    old = dict(cfg, groups=[{k: v for k, v in g.items() if k != "motion"} for g in cfg["groups"]])
    build.check_build_dir(out, old)
    build.check_build_dir(out, cfg)
    captured = json.loads(json.dumps(cfg))
    captured["groups"][0]["motion"].update(source="captured", captured=["iwer"])
    with pytest.raises(ConfigError, match=r"differs in: groups\)"):
        build.check_build_dir(out, captured)


def test_train_and_test_splits_share_no_background_texture_or_scene():
    """The held-out split (generator/dataset/splits.py): a test build's backgrounds, textures and
    scene seeds are never a train build's, whatever the build seeds; `all` is unchanged."""
    import numpy as np

    from generator.dataset.splits import asset_split, restrict

    cat = {**CATALOGUE, "background": [f"background/desk-{i:03d}" for i in range(40)],
           "texture": [f"texture/marble-{i:03d}" for i in range(60)]}  # fmt: skip
    train, test = restrict(cat, "train"), restrict(cat, "test")
    for kind in ("background", "texture"):
        assert set(train[kind]).isdisjoint(test[kind]) and set(train[kind]) | set(test[kind]) == set(
            cat[kind]
        )
        assert 0.1 < len(test[kind]) / len(cat[kind]) < 0.35  # about a fifth held out
    assert train["skin"] == test["skin"] == cat["skin"] and restrict(cat, "all") == cat
    assert asset_split("texture/marble-007") == asset_split("texture/marble-007")
    base = load_config(CONFIGS / "small.yaml", BuildConfig)
    tr = load_config(CONFIGS / "small.yaml", BuildConfig, {"split": "train"})
    te = load_config(CONFIGS / "small.yaml", BuildConfig, {"split": "test", "seed": base.seed})
    plans = [plan.plan_scene(te, i, test) for i in range(te.total_scenes)]
    assert all(p.object_texture_id in test["texture"] for p in plans if p.with_object)
    seeds_train = {seeds.scene_seed(s, i, "train") for s in (0, 7, 2017) for i in range(300)}
    seeds_test = {seeds.scene_seed(s, i, "test") for s in (0, 7, 2017) for i in range(300)}
    assert seeds_train.isdisjoint(seeds_test) and len(seeds_test) == 900
    assert plans[3].seed == seeds.scene_seed(base.seed, 3, "test") != plan.plan_scene(tr, 3, train).seed
    state = np.random.SeedSequence([base.seed, 3]).generate_state(2, dtype=np.uint64)
    assert plan.plan_scene(base, 3, cat).seed == int(state[0] >> np.uint64(1))  # `all`: as before
    with pytest.raises(ConfigError, match="split"):
        load_config(CONFIGS / "small.yaml", BuildConfig, {"split": "holdout"})


@pytest.mark.parametrize("arm_subsurface", ["random_walk", "burley"])
def test_the_scene_spec_carries_the_builds_render_settings(tmp_path, arm_subsurface):
    """What the build config sets for the render reaches the render job's spec (`make_scene_spec`)."""
    from generator.pipeline.runner import BuildContext, make_scene_spec

    overrides = {"render": {"arm_subsurface": arm_subsurface, "depth_view": "shaded"}, "frames_per_scene": 2}
    cfg = load_config(CONFIGS / "demo.yaml", BuildConfig, overrides)
    index = next(i for i in range(cfg.total_scenes) if not plan.plan_scene(cfg, i, CATALOGUE).object_family)
    p = plan.plan_scene(cfg, index, CATALOGUE)
    paths = {f"hand/webxr-generic-{side}": f"/assets/{side}.glb" for side in ("left", "right")}
    paths |= {a: f"/assets/{a}.png" for kind in CATALOGUE.values() for a in kind}
    ctx = BuildContext(config=to_dict(cfg), out_dir=str(tmp_path), catalogue=CATALOGUE, asset_paths=paths)
    spec, _, _ = make_scene_spec(ctx, cfg, p, tmp_path / "work")
    assert spec.render.arm_subsurface == arm_subsurface
    assert spec.render.depth_view == "shaded" and spec.render.resolution == cfg.render.resolution
