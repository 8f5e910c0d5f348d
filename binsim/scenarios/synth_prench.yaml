# synth-prench, scaled: the three PRENCH-like scenarios with their image counts divided by
# 20 (IC-BIN 116 -> 6, IC-MI 300 -> 15, XYZ-IBD 750 -> 38 images; one image per settled pile),
# XYZ-IBD-like at 720 x 540 instead of 1440 x 1080. The paper's methods and ablations.
# synth_prench_full.yaml is the full-size variant (116 / 300 / 750 images, native sizes).
name: synth-prench
base: icbin_like.yaml
seed: 0
mode: zip
axes:
  - key: base
    values: [icbin_like.yaml, icmi_like.yaml, xyzibd_like.yaml]
  - key: scenes
    values: [6, 15, 38]
  - key: camera.resolution
    values: [[640, 480], [640, 480], [720, 540]]
methods: [prose, prose-coarse, prose-appearance, prose-geometry, fpfh-ransac]
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
