# Captured motion in a build (docs/motion.md, "Captured motion in builds"): copy this file and list
# your own captures under `captured:`, each a form `synthhands motion retarget` reads:
#   - a SynthHands folder of *_joint_pos.txt (mm, one frame per file), e.g. data/synthhands/female_noobject/seq01
#   - a .csv (63 numbers a line, optional header and frame-index column), a .npz (`joints` (T, 21, 3)), a .bvh
#   - iwer: the three iwer@2.5.0 poses of the asset store as one small clip (relaxed, pinch, point)
# Relative paths are relative to the folder you run `synthhands build` from. Captures are read and
# checked before anything renders, retargeted once into OUT/motion/ and their content hashes locked
# into OUT/build.json: a changed capture is refused on resume.
#   synthhands build configs/captured_demo.yaml --out data/captured_demo
name: captured_demo
seed: 2017
groups:
  # every scene a window of a captured clip (mirrored where the scene renders a right hand)
  - sex: female
    with_object: false
    scenes: 1
    motion: {source: captured, captured: [iwer]}
  # an object held only where the captured pose is a grasp (here: iwer's pinch, a precision grasp)
  - sex: male
    with_object: true
    scenes: 1
    motion: {source: captured, captured: [iwer]}
  # half the scenes captured, half procedural
  - sex: male
    with_object: false
    scenes: 2
    motion: {source: mix, captured: [iwer], captured_share: 0.5, units: auto, fps: 30, side: left}
frames_per_scene: 2
frame_step: 5
cameras: [head_centre, shoulder_same]
sampling:
  sides: [left, right]
render:
  resolution: [320, 240]
  preset: draft
composites_per_render: 1
scenes_per_shard: 1
