# Texture: the same juice-carton geometry with a plain label (0: the carton then declares its
# box symmetries), a sparse one (0.25: gradient, band, brand name), a medium one (0.5: text,
# logos, a photograph, the barcode) and a busy one (1), 8 instances in the IC-BIN-like bin.
# The achieved effect on appearance matching (PROSE's default ViT, two renders 20 / 45 deg
# apart): .venv/bin/python benchmarks/bench_appearance.py --sweep scenarios/sweep_texture.yaml
name: texture
base: icbin_like.yaml
seed: 0
scenes: 3
overrides:
  objects: [{family: juice_carton, params: {height: 0.14, width: 0.08, depth: 0.055}}]
  targets_per_scene: 1
  instances: 8
axes:
  - key: label_richness
    values: [0.0, 0.25, 0.5, 1.0]
methods: [prose-coarse, prose]
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
