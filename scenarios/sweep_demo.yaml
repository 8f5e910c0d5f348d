# The README's main job: a short sweep (a few minutes on 2 cores) — textured juice cartons of
# scenarios/quick.yaml at 3 and 5 instances, two scenes each, PROSE with the paper's settings
# against its coarse-only variant (no synchronisation). Prints the results table and writes
# report.html with the plots and qualitative figures.
name: demo
base: quick.yaml
seed: 0
scenes: 2
axes:
  - key: instances
    values: [3, 5]
methods:
  - name: prose-coarse
  - name: prose
qualitative: {pairs: 3}
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
