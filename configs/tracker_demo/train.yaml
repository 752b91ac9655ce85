# `make tracker-demo`, step 1: the training set of the small demo networks. 16 scenes (female and
# male, with and without objects), 8 frames each from all five cameras, three composites per
# render, at the networks' 160x120 frame. The colour camera is not rendered: the networks read the
# colour registered to depth (`color_on_depth`), which the compositor makes from the depth view.
name: tracker_demo_train
seed: 7
groups:
  - {sex: female, with_object: false, scenes: 4}
  - {sex: female, with_object: true, scenes: 4}
  - {sex: male, with_object: false, scenes: 4}
  - {sex: male, with_object: true, scenes: 4}
frames_per_scene: 8
frame_step: 4
render:
  resolution: [160, 120]
  preset: draft
  color_camera: false
composites_per_render: 3
scenes_per_shard: 1
