# A small scene set (the base of the README's main job, sweep_demo.yaml): 4-5 juice cartons
# printed as real ones are (label_richness 1: brand name, photographs, text, barcode, each face
# different) in a tote, seen from above at 480 x 360 with an ideal sensor. About a minute per
# image for PROSE (synchronisation dominates), a second for generation, on 2 cores.
name: quick
seed: 0
objects:
  - family: juice_carton
    params: {height: 0.14, width: 0.08}
label_richness: 1.0    # 0 = plain colour (the carton's geometric symmetries hold), 1 = busy print
instances: [4, 5]
placement:
  mode: bin
  inner_size_m: [0.32, 0.24]
  wall_height_m: 0.1
camera:
  resolution: [480, 360]
  fx: 420
  fy: 420
  distance_m: [0.55, 0.65]
  elevation_deg: [70, 90]
