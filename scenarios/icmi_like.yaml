# IC-MI-like (PRENCH: 6 everyday objects, 300 images, 2.7 / 3 instances avg / max): 2-3
# instances each of one to three of six textured everyday objects dropped onto a table among
# 2-6 single distractors (metal parts: the families that are not targets), PrimeSense Carmine.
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
targets_per_scene: [1, 3]
instances: [2, 3]
placement:
  mode: table
  inner_size_m: [0.7, 0.5]
  distractors: [2, 6]
sensor: primesense_carmine
camera:
  distance_m: [0.8, 1.0]
  elevation_deg: [45, 80]
physics: {max_time_s: 10.0}
