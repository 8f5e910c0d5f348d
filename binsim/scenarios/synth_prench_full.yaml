# synth-prench at full size: PRENCH's image counts (116 / 300 / 750) and native sensor
# resolutions. For a machine with many cores (XYZ-IBD-like piles of up to 59 instances: minutes
# per image for the default sparse synchroniser, about 1.7 GB; the dense one holds (400 N)^2 matrices).
name: synth-prench-full
base: icbin_like.yaml
seed: 0
mode: zip
axes:
  - key: base
    values: [icbin_like.yaml, icmi_like.yaml, xyzibd_like.yaml]
  - key: scenes
    values: [116, 300, 750]
methods: [prose, prose-coarse, prose-appearance, prose-geometry, fpfh-ransac]
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
