# `make ablations SCALE=tiny`: every row of the report in a few minutes (the slow test tier runs
# it). A few renders at 160x120 and networks trained for ten iterations at 80x60 and 1/16 width:
# the figures are meaningless, and the report says so.
scale: tiny
meaningless: true
seeds: [0]
timing_repeats: 2
builds:
  train:
    config: demo.yaml
    set: {name: abl_tiny_train, split: train, seed: 1, frames_per_scene: 2, cameras: [head_centre, chest],
          groups: [{sex: female, with_object: false, scenes: 1}, {sex: male, with_object: true, scenes: 1}],
          render: {resolution: [160, 120], color_camera: false}, composites_per_render: 1, backgrounds: "2"}
  val:
    config: demo.yaml
    set: {name: abl_tiny_val, split: train, seed: 2, frames_per_scene: 1, cameras: [head_centre],
          groups: [{sex: female, with_object: true, scenes: 1}],
          render: {resolution: [160, 120], color_camera: false}, composites_per_render: 1, backgrounds: "2"}
  test:
    config: demo.yaml
    set: {name: abl_tiny_test, split: test, seed: 3, frames_per_scene: 2, cameras: [head_centre, chest],
          groups: [{sex: male, with_object: true, scenes: 1}],
          render: {resolution: [160, 120], color_camera: false}, composites_per_render: 1, backgrounds: "2"}
  sequences:
    config: tracker_demo/test.yaml
    set: {name: abl_tiny_sequences, split: test, seed: 4, frames_per_scene: 12, backgrounds: "2"}
halnet:
  config: train/halnet_cpu_small.yaml
  set: {model: {width: 0.0625}, data: {frame_width: 80, frame_height: 60, workers: 0},
        optim: {iterations: 10, batch_size: 4},
        log: {log_every: 5, val_every: 10, checkpoint_every: 10, tensorboard: false, threads: 2}}
jornet:
  config: train/jornet_cpu_small.yaml
  set: {model: {width: 0.0625}, data: {frame_width: 80, frame_height: 60, crop_size: 32, workers: 0},
        optim: {iterations: 8, batch_size: 4}, phase2: {iterations: 2},
        log: {log_every: 5, val_every: 10, checkpoint_every: 10, tensorboard: false, threads: 2}}
