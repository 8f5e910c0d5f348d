# Masks: PROSE behind a segmenter. Two scenarios (the quick carton scenes with the ideal sensor,
# and IC-MI-like tables of 2-3 objects among distractors under the Carmine preset), each with
# the methods seeing the GT visible masks, the GT through the mask-noise model at two levels,
# and the weight-free segmenter (binsim segment; docs/masks.md). Results: AR against the masks' mean IoU and AP50 (the mask
# quality table, plots/ar_vs_mask_iou.png, the report). VSD off to keep it short: AR is
# (MSSD + MSPD) / 2.
name: masks
base: quick.yaml
seed: 0
scenes: 6
axes:
  - key: base
    values: [quick.yaml, icmi_like.yaml]
  - key: masks
    values:
      - gt
      - {name: noise-low, jitter_px: 1, merge_prob: 0.1, split_prob: 0.05, miss_visib: 0.2, false_positives: 0.2}
      - {name: noise-high, jitter_px: 3, dilation_px: 2, merge_prob: 0.3, split_prob: 0.2, miss_visib: 0.4,
         false_positives: 1}
      - segmenter
methods: [prose, prose-paper]
vsd: false
qualitative: {pairs: 2, method: prose}
