# `make tracker-demo`: JORNet for the demo tracker: 64x64 crops of 160x120 frames, quarter width,
# batch 8, 800 + 200 (phase 2) iterations; crop depth from the 5x5 sensor window (data.root_depth).
model:
  width: 0.25
data:
  train: [runs/tracker_demo/train]
  val: [runs/tracker_demo/val]
  frame_width: 160
  frame_height: 120
  crop_size: 64
  workers: 1
optim:
  iterations: 800
  batch_size: 8
  lr: 0.5
  lr_final: 0.05
phase2:
  iterations: 200
  lr: 0.2
log:
  out_dir: runs/tracker_demo/jornet
  log_every: 50
  val_every: 250
  checkpoint_every: 250
  tensorboard: false
  threads: 2
