"""Predicted instance masks: what a segmenter would give PROSE instead of the GT visible masks.

- :mod:`binsim.masks.noise`: a seeded noise model that degrades the GT visible masks
  (boundary jitter, erosion / dilation, merges, splits, misses, false positives);
- :mod:`binsim.masks.segmenter`: a class-agnostic segmenter without learned weights (depth
  discontinuities, normal angles and colour edges), with the support planes removed by
  RANSAC (:mod:`binsim.masks.planes`);
- :mod:`binsim.masks.onnx_segmenter`: a user's segmentation model by path (ONNX);
- :mod:`binsim.masks.quality`: predicted masks against the GT (mean IoU, AP50, merge / split /
  miss / false-positive counts) and the IoU pairing of predicted to GT instances;
- :mod:`binsim.masks.files`: the folder of one mask source (BOP scene layout, ``mask_pred/``
  PNGs and ``mask_pred.json`` per scene), written atomically, read back with checks;
- :mod:`binsim.masks.dataset_run`: a mask source over a whole dataset (``binsim segment``).
"""
