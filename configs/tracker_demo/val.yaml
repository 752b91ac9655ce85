# `make tracker-demo`, step 1b: a small validation set (other scenes) that picks best.pt.
name: tracker_demo_val
seed: 8
groups:
  - {sex: female, with_object: true, scenes: 1}
  - {sex: male, with_object: false, scenes: 1}
frames_per_scene: 4
frame_step: 6
render:
  resolution: [160, 120]
  preset: draft
  color_camera: false
composites_per_render: 1
scenes_per_shard: 1
