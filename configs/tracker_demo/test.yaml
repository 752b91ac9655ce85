# `make tracker-demo`, step 3: the held-out sequence the demo tracks. Another seed (other hands,
# motions, objects and backgrounds than the training set), one scene of 150 frames at 30 Hz
# (frame_step 1) from the head-mounted camera, one composite per render, and one augmentation
# draw for the whole sequence (a video keeps its background).
name: tracker_demo_test
seed: 99
groups:
  - {sex: female, with_object: true, scenes: 1}
frames_per_scene: 150
frame_step: 1
cameras: [head_centre]
render:
  resolution: [160, 120]
  preset: draft
  color_camera: false
composites_per_render: 1
sequence_augmentation: true   # one background, skin and texture for the whole video
scenes_per_shard: 1
