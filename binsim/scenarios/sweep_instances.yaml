# Sync gain vs instance count (the paper's Fig. 5): 2-59 hex nuts (one object) in the
# XYZ-IBD-like tote, gray AL-M sensor at 720 x 540 (K scaled from the preset), PROSE at the
# paper's settings. At 59 instances the default (sparse) synchroniser needs about 1.7 GB and
# 4-7 minutes per image on 2 cores (docs/sync.md); benchmarks/study_sweeps.py runs a reduced setting.
name: instances
base: xyzibd_like.yaml
seed: 0
scenes: 3
overrides:
  objects: [{family: hex_nut, params: {across_flats: 0.03}}]
  camera.resolution: [720, 540]
axes:
  - key: instances
    values: [2, 3, 5, 8, 12, 20, 30, 45, 59]
methods: [prose-coarse, prose]
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
