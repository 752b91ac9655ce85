# `make tracker-demo`: HALNet for the demo tracker, trained in minutes on 2 CPU cores.
# 160x120 frames, quarter-width network, batch 8; AdaDelta lr 0.5 (the paper's 0.05 needs its
# 45k iterations). Losses, weights and inputs are the paper's.
model:
  width: 0.25
data:
  train: [runs/tracker_demo/train]
  val: [runs/tracker_demo/val]
  frame_width: 160
  frame_height: 120
  workers: 1
optim:
  iterations: 1000
  batch_size: 8
  lr: 0.5
  lr_final: 0.02
log:
  out_dir: runs/tracker_demo/halnet
  log_every: 50
  val_every: 250
  checkpoint_every: 250
  tensorboard: false
  threads: 2
