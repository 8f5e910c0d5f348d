# Occlusion: three knobs that change how much of each instance is visible — the fill level
# (instances in the bin), single distractors on top (small parts and cans) and the camera
# elevation (90 = straight down; low angles hide instances behind the wall and each other).
# The results report the achieved visible fraction of the targets per point (visib_fract of
# scene_gt_info.json), and AR per visible-fraction bin, not only the knob.
name: occlusion
base: icbin_like.yaml
seed: 0
scenes: 2
overrides:
  objects: [{family: coffee_cup}]
  targets_per_scene: 1
  placement.distractor_families: [soda_can, spur_gear, hex_bolt]
axes:
  - key: instances
    values: [4, 10, 16]
  - key: placement.distractors
    values: [0, 6]
  - key: camera.elevation_deg
    values: [[80, 90], [40, 50]]
mode: grid
methods: [prose-coarse, prose]
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
