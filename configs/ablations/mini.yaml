# `make ablations SCALE=mini`: sized to finish on 2 CPU cores within 2 hours and to give the
# orderings a chance to show: 1,920 training samples (the tracker demo's set) at 160x120, a
# held-out test set of 160 samples and two 150-frame test sequences (split: test), quarter-width
# networks, two training seeds per variant.
scale: mini
seeds: [0, 1]
timing_repeats: 10
builds:
  train:
    config: tracker_demo/train.yaml
    set: {name: abl_mini_train, split: train}
  val:
    config: tracker_demo/val.yaml
    set: {name: abl_mini_val, split: train}
  test:
    config: tracker_demo/train.yaml
    set: {name: abl_mini_test, split: test, seed: 31, frames_per_scene: 4, composites_per_render: 1,
          groups: [{sex: female, with_object: false, scenes: 2}, {sex: female, with_object: true, scenes: 2},
                   {sex: male, with_object: false, scenes: 2}, {sex: male, with_object: true, scenes: 2}]}
  sequences:
    config: tracker_demo/test.yaml
    set: {name: abl_mini_sequences, split: test, seed: 32,
          groups: [{sex: female, with_object: true, scenes: 1}, {sex: male, with_object: false, scenes: 1}]}
halnet:
  config: train/halnet_tracker_demo.yaml
jornet:
  config: train/jornet_tracker_demo.yaml
