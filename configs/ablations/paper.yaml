# `make ablations SCALE=paper`: the paper's data size and schedules, for a GPU machine or a
# cluster (`--executor slurm --workers N` for the builds). Training: 220,000 samples at 640x480
# (configs/synthhands.yaml, split train), the paper's networks and iterations (HALNet 45k, JORNet
# 45k + 15k, batch 16); test: 5,120 held-out frames (128 scenes x 8 frames x 5 cameras, split
# test); eight 300-frame test sequences. Cost: docs/ablations.md.
scale: paper
seeds: [0]
timing_repeats: 50
builds:
  train:
    config: synthhands.yaml
    set: {name: abl_paper_train, split: train}
  val:
    config: synthhands.yaml
    set: {name: abl_paper_val, split: train, seed: 2018, frames_per_scene: 8, raw_layers: false,
          groups: [{sex: female, with_object: false, scenes: 8}, {sex: female, with_object: true, scenes: 8},
                   {sex: male, with_object: false, scenes: 8}, {sex: male, with_object: true, scenes: 8}]}
  test:
    config: synthhands.yaml
    set: {name: abl_paper_test, split: test, seed: 2019, frames_per_scene: 8, raw_layers: false, backgrounds: full,
          groups: [{sex: female, with_object: false, scenes: 32}, {sex: female, with_object: true, scenes: 32},
                   {sex: male, with_object: false, scenes: 32}, {sex: male, with_object: true, scenes: 32}]}
  sequences:
    config: tracker_demo/test.yaml
    set: {name: abl_paper_sequences, split: test, seed: 2020, frames_per_scene: 300, backgrounds: full,
          render: {resolution: [640, 480], preset: standard, color_camera: false},
          groups: [{sex: female, with_object: false, scenes: 2}, {sex: female, with_object: true, scenes: 2},
                   {sex: male, with_object: false, scenes: 2}, {sex: male, with_object: true, scenes: 2}]}
halnet:
  config: train/halnet.yaml
jornet:
  config: train/jornet.yaml
