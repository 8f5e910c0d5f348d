# XYZ-IBD-like (PRENCH: 15 textureless metal industrial parts, 750 images, 26.5 / 59 instances
# avg / max): 15-59 instances of one part heaped in a tote, XYZ Robotics AL-M (gray, 1440 x
# 1080, its K) 0.6-0.75 m above, as XYZ-IBD's own generator places its camera. The tote is the
# generator's, 0.355 x 0.265 x 0.15 m (../shared/reference/FACTS.md section 9); the parts are
# released in batches from a drop zone over its centre (60 % of its length and width), so
# they heap up in a few layers. The 15 objects are the 7 metal families at different
# parameters, each at most ~80 mm across (59 of the bulkiest, the tees, fill the tote to the
# rim). Instance counts (the paper gives only avg 26.5 and max 59; assumed): per part, by how
# many fit a tote - the small parts (nuts, bolts, the 18- and 30-tooth gears) 15-32 with full
# totes of 59 (15 %), the tees 15-24, the others 15-32; 26.0 expected per image. Objects
# `balanced`: every 15 scenes take each part once.
# Calibration towards the paper's XYZ-IBD difficulty mix (39.6 / 44.1 / 15.9 %), symmetric
# overlap, seeds 1000-1005 (docs/prench.md, "Calibration of xyzibd_like"): drop zone 0.4 -> 0.6,
# the counts per part, the balanced draw; the `prench:` block chooses each scene among 4
# candidate piles (4x physics and rendering). Verification on seeds not calibrated on, 30
# images each: seed 2004 (721 pairs) avg 25.0 / max 59, 42.2 / 44.1 / 13.7 % - met; seed 2006
# (625 pairs) 38.1 / 44.0 / 17.9 % met, but avg 21.8 / max 32 (no full tote drawn, p = 0.16);
# both pooled (1346 pairs) 23.4 / 59, 40.3 / 44.1 / 15.7 % - met.
# Sensor variants: set `sensor:` to phoxi_m, ensenso_n20,
# realsense_d415 or primesense_carmine (the camera then follows that preset's resolution and K)
# or sweep them with sweep_sensor.yaml.
name: xyzibd_like
seed: 0
objects:
  - {family: spur_gear, params: {teeth: 18, module: 0.002},
     instances: &small_part_counts {values: [15, 20, 24, 28, 32, 59], weights: [0.10, 0.18, 0.2, 0.2, 0.17, 0.15]}}
  - {family: spur_gear, params: {teeth: 30, module: 0.0015},
     instances: *small_part_counts}
  - {family: spur_gear, params: {teeth: 12, module: 0.003}}
  - {family: l_bracket, params: {leg_length: 0.06, width: 0.03}}
  - {family: l_bracket, params: {leg_length: 0.045, width: 0.03}}
  - {family: spoked_wheel, params: {diameter: 0.08}}
  - {family: spoked_wheel, params: {diameter: 0.07, spokes: 3}}
  - {family: hex_nut, params: {across_flats: 0.03},
     instances: *small_part_counts}
  - {family: hex_nut, params: {across_flats: 0.045},
     instances: *small_part_counts}
  - {family: pipe_tee, params: {pipe_diameter: 0.025, run_length_ratio: 2.2},
     instances: &bulky_part_counts {values: [15, 18, 20, 24], weights: [1, 1, 1, 1]}}
  - {family: pipe_tee, params: {pipe_diameter: 0.025, flanged: 1, run_length_ratio: 2.4},
     instances: *bulky_part_counts}
  - {family: hex_bolt, params: {diameter: 0.01},
     instances: *small_part_counts}
  - {family: hex_bolt, params: {diameter: 0.012, length_ratio: 3.0},
     instances: *small_part_counts}
  - {family: keyed_shaft, params: {diameter: 0.014, length_ratio: 5.0}}
  - {family: keyed_shaft, params: {diameter: 0.012, length_ratio: 4.0, layout: 1}}
targets_per_scene: [1, 1]
object_draw: balanced     # every 15 scenes take each part once, as XYZ-IBD has scenes per part
instances: {values: [15, 20, 24, 28, 32], weights: [0.12, 0.2, 0.24, 0.24, 0.2]}
placement:
  mode: bin
  inner_size_m: [0.355, 0.265]
  wall_height_m: 0.15
  release: heap
  drop_zone_fraction: 0.6
sensor: xyz_alm
camera:
  distance_m: [0.6, 0.75]
  elevation_deg: [70, 90]
physics: {max_time_s: 30.0, settle_linear_mps: 0.02, settle_angular_radps: 0.2}
# PRENCH metadata (docs/prench.md): the overlap defaults to the symmetric one; each scene is
# chosen among 4 candidates for the paper's XYZ-IBD mix (remove this block for the natural mix,
# 4x faster).
prench:
  mix: {easy: 0.396, medium: 0.441, hard: 0.159}
  candidates: 4
