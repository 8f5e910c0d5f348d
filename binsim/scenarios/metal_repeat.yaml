# Repetitive metal: the spur gears and hex nuts of xyzibd_like only (XYZ AL-M, the tote, camera
# and spread release xyzibd_like had before its heaps), 10-40 copies of one part. Its parts
# repeat locally (teeth, flats), and a gear drawn with a keyway has no symmetry but its
# half-turn, so only the keyway tells one tooth turn from the next: the case where matching
# and verification must see a few pixels of detail.
# docs/prose_accuracy.md (stop 22) tuned on --seed 11 and 13 and held out --seed 12.
name: metal_repeat
seed: 0
objects:
  - {family: spur_gear, params: {teeth: 18, module: 0.002}}
  - {family: spur_gear, params: {teeth: 30, module: 0.0015}}
  - {family: spur_gear, params: {teeth: 12, module: 0.003}}
  - {family: hex_nut, params: {across_flats: 0.03}}
  - {family: hex_nut, params: {across_flats: 0.045}}
targets_per_scene: [1, 1]
instances: [10, 40]
placement:
  mode: bin
  inner_size_m: [0.5, 0.38]
  wall_height_m: 0.12
sensor: xyz_alm
camera:
  distance_m: [0.65, 0.8]
  elevation_deg: [70, 90]
physics: {max_time_s: 30.0, settle_linear_mps: 0.02, settle_angular_radps: 0.2}
