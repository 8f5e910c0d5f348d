# IC-BIN-like (PRENCH: 2 objects, 116 images, 9.8 / 17 instances per image avg / max; see
# ../shared/reference/FACTS.md section 2): coffee cups and juice cartons dropped into a bin,
# seen by a PrimeSense Carmine (Kinect-1-type structured light, 640 x 480, its K) from
# 0.75-0.95 m (IC-BIN test depth range: 0.45-1.08 m). 5-17 instances of one or both objects.
# The cartons are kept at 14 cm (diameter ~0.18 m); up to 2 x 17 instances settle in the
# 0.65 x 0.5 m bin with 0.2 m walls.
name: icbin_like
seed: 0
label_richness: 1.0    # printed packaging as in the real dataset (0 plain .. 1 busy)
objects:
  - family: coffee_cup
  - family: juice_carton
    params: {height: 0.14, width: 0.08}
targets_per_scene: [1, 2]
instances: [5, 17]
placement:
  mode: bin
  inner_size_m: [0.65, 0.5]
  wall_height_m: 0.2
sensor: primesense_carmine
camera:
  distance_m: [0.75, 0.95]
  elevation_deg: [60, 90]
physics: {max_time_s: 10.0}
