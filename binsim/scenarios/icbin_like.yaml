# IC-BIN-like (PRENCH: 2 objects, 116 images, 9.8 / 17 instances per image avg / max; see
# ../shared/reference/FACTS.md section 2): coffee cups or juice cartons dropped into a bin,
# seen by a PrimeSense Carmine (Kinect-1-type structured light, 640 x 480, its K) from
# 0.65-0.85 m (IC-BIN test depth range: 0.45-1.08 m). 3-17 instances (uniform: 10 on average)
# of one of the two objects per scene, one image per scene, so one PRENCH anchor entry per
# image as the paper counts. Heaped: released in batches from a drop zone over the bin's
# centre (45 % of its length and width), so they lie on and against each other as in the real
# bin. Bin size: no published figure was found; 0.5 x 0.38 x 0.24 m is assumed from the real
# images (about four cups across the short side), the smallest tested that held 17 cups and
# 17 cartons together (heaped above the rim). The cartons are kept at 14 cm (diameter ~0.18 m).
# Calibration (seeds 1000-1008, docs/prench_stats.md "Calibration against PRENCH"): the heap
# alone gives too many easy pairs (mostly cartons lying on the same face; seed 2001's first
# candidates: 8.8 / 25.3 / 66.0 % easy / medium / hard); scene rejection among 3 candidates
# (acceptance 1/3) aims at the paper's 1.5 / 22.6 / 74.4. Lower camera elevations or a tighter
# bin overshoot to 78-80 % hard with it. Verified on seed 2001 (38 scenes, 376 pairs): 10.9 / 17
# instances avg / max, 4.5 / 21.8 / 73.7 %.
name: icbin_like
seed: 0
label_richness: 1.0    # printed packaging as in the real dataset (0 plain .. 1 busy)
objects:
  - family: coffee_cup
  - family: juice_carton
    params: {height: 0.14, width: 0.08}
targets_per_scene: [1, 1]
instances: [3, 17]
placement:
  mode: bin
  inner_size_m: [0.5, 0.38]
  wall_height_m: 0.24
  release: heap
  drop_zone_fraction: 0.45
sensor: primesense_carmine
camera:
  distance_m: [0.65, 0.85]
  elevation_deg: [60, 90]
physics: {max_time_s: 10.0}
# The paper's 15 / 230 / 757 of 1018 pairs leave 16 unbinned; the target puts them among the hard.
prench: {overlap: symmetric, mix: {easy: 0.015, medium: 0.226, hard: 0.759}, candidates: 3}
