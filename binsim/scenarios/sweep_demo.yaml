# The README's main job: a short sweep (a few minutes on 2 cores) — busy-label juice cartons of
# scenarios/quick.yaml at 3 and 5 instances, two scenes each: PROSE with its measured defaults,
# its coarse-only variant (no synchronisation) and the paper-faithful configuration side by side
# (docs/prose_accuracy.md). Prints the results table and writes report.html with the plots and
# qualitative figures.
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
  - name: prose-paper
qualitative: {pairs: 3}
gain: {before: prose-coarse, after: prose}   # sync gain: AR(prose) - AR(prose-coarse) per pair
