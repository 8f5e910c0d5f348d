# Sensor: the IC-BIN-like coffee-cup scenes seen through the ideal sensor and the five PRENCH
# presets (binsim sensors list). The resolution is fixed at 640 x 480 for every preset; K is
# each preset's K scaled to it (same field of view), so only the noise, artifacts and modality
# (gray for phoxi_m, xyz_alm, ensenso_n20) change with the pile.
name: sensor
base: icbin_like.yaml
seed: 0
scenes: 3
overrides:
  objects: [{family: coffee_cup}]
  targets_per_scene: 1
  instances: 8
  camera.resolution: [640, 480]
axes:
  - key: sensor
    values: [ideal, realsense_d415, phoxi_m, xyz_alm, primesense_carmine, ensenso_n20]
methods: [prose-coarse, prose]
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
