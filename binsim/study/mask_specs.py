"""The masks a sweep point's methods see: the GT, the segmenter, or the GT through the noise model.

A sweep's ``masks`` key (at the top level, or as an axis) takes ``gt``, ``segmenter`` or a
mapping of noise parameters (:class:`binsim.masks.noise.MaskNoise`), optionally with a ``name``
that labels the point::

    axes:
      - key: masks
        values: [gt, {name: low, jitter_px: 1, merge_prob: 0.1}, segmenter]
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from binsim.masks.dataset_run import MaskSource, noise_source, segmenter_source
from binsim.masks.noise import MaskNoise, noise_from_mapping
from binsim.masks.segmenter import SegmenterSettings
from binsim.io.messages import shorten
from binsim.study.key_paths import SweepError

MASK_KINDS = ("gt", "segmenter")


@dataclass(frozen=True)
class MaskSpec:
    """One mask source of a sweep.

    Attributes
    ----------
    kind : {"gt", "segmenter", "noise"}
    noise : MaskNoise or None
        The noise parameters (kind "noise" only).
    """

    kind: str = "gt"
    noise: MaskNoise | None = None

    @property
    def settings(self) -> dict[str, Any]:
        """What the mask folder records (the segmenter's thresholds or the noise parameters)."""
        return self.noise.as_dict() if self.noise is not None else SegmenterSettings().as_dict()

    @property
    def tag(self) -> str:
        """Folder name: ``gt``, ``segmenter`` or ``noise-<digest of the parameters>``."""
        if self.kind != "noise":
            return self.kind
        return "noise-" + hashlib.sha256(json.dumps(self.settings, sort_keys=True).encode()).hexdigest()[:10]

    def source(self) -> MaskSource:
        """The mask source that writes the point's mask folder (not for "gt")."""
        return noise_source(self.noise) if self.noise is not None else segmenter_source(SegmenterSettings())

    def folder(self, run_dir: Path, fingerprint: str) -> Path:
        """Where the masks of a dataset (scenario ``fingerprint``) live in a sweep run."""
        return Path(run_dir) / "masks" / fingerprint / self.tag


def mask_spec(value: Any, where: str) -> MaskSpec:
    """The :class:`MaskSpec` of a sweep's ``masks`` value; errors name ``where``."""
    if value in MASK_KINDS:
        return MaskSpec(value)
    if isinstance(value, Mapping):
        params = {k: v for k, v in value.items() if k != "name"}
        return MaskSpec("noise", noise_from_mapping(params, where))
    raise SweepError(f"{where} must be one of {list(MASK_KINDS)} or a mapping of noise parameters; got {shorten(value)}")
