# The test suite's sweep (tests/stress): two points, one scene each, three hex nuts at
# 160 x 120, PROSE with small settings (64 samples, 16 sync eigenvectors). About 20 s on 2 cores.
name: tiny
base:
  name: tiny-nuts
  objects:
    - family: hex_nut
  instances: 3
  placement: {mode: bin, inner_size_m: [0.2, 0.16], wall_height_m: 0.05}
  camera: {resolution: [160, 120], fx: 160, fy: 160, distance_m: [0.4, 0.45], elevation_deg: [75, 90]}
seed: 0
scenes: 1
axes:
  - key: camera.elevation_deg
    values: [[80, 90], [60, 70]]
methods:
  - name: prose-coarse
    options: &small {n_samples: 64, crop_size: 112, ransac_iterations: 4000}
  - name: prose
    options: {<<: *small, sync_rank: 16}
bootstrap: {samples: 200, confidence: 0.9}
qualitative: {pairs: 2}
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
