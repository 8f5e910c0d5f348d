# IC-MI-like (PRENCH: 6 everyday objects, 300 images, 2.7 / 3 instances avg / max): 2 or 3
# instances (30 % / 70 %: 2.7 on average) of one of six textured everyday objects standing on
# a cluttered table among 3-6 single distractors, PrimeSense Carmine. One target object per
# scene and one image per scene, so one PRENCH anchor entry per image as the paper counts.
# Every object is set down on its base (as a person sets things down), turned about the
# vertical within +-75 deg of a common heading (copies show similar sides: an assumption from
# the paper's mostly medium overlaps, not a measured fact of IC-MI), on footprints apart and crowded towards the middle of a 0.9 x 0.7 m area,
# then settles. The distractors are other everyday products (the textured families drawn at
# other sizes and prints: other obj_ids, not targets) and a few metal parts.
# Calibration (seeds 1000-1006, docs/prench_stats.md "Calibration against PRENCH"): the
# standing placement alone gives about a third each of easy / medium / hard pairs with a
# 150 deg spread (seed 2002's first candidates: 32.5 / 43.2 / 24.3 %; 120 deg: mostly easy,
# 180 deg: more hard; any heading and 80 % upright: 20 / 31 / 49), never the paper's mostly
# medium; scene rejection among 3 candidates (acceptance 1/3) aims at its 28.0 / 63.6 / 8.4.
# Verified on seed 2002 (190 scenes, 317 pairs): 2.7 / 3 instances avg / max, 30.6 / 63.7 / 5.7 %.
name: icmi_like
seed: 0
label_richness: 1.0    # printed packaging as in the real dataset (0 plain .. 1 busy)
objects:
  - family: coffee_cup
  - family: juice_carton
    params: {height: 0.14}
  - family: shampoo_bottle
  - family: milk_carton
  - family: soda_can
  - family: cereal_box
targets_per_scene: [1, 1]
instances: {values: [2, 3], weights: [0.3, 0.7]}
placement:
  mode: table
  inner_size_m: [0.9, 0.7]
  table_pose: standing
  yaw_spread_deg: 150
  upright_fraction: 1.0
  distractors: [3, 6]
  distractor_families: [cereal_box, milk_carton, shampoo_bottle, soda_can, juice_carton, coffee_cup,
                        spur_gear, pipe_tee]
sensor: primesense_carmine
camera:
  distance_m: [0.8, 1.0]
  elevation_deg: [45, 80]
physics: {max_time_s: 10.0}
prench: {overlap: symmetric, mix: {easy: 0.28, medium: 0.636, hard: 0.084}, candidates: 3}
