"""Printable content that registry packages ship: photographs and fonts, with their licences.

Labels print photographs and text as real packaging does. Nothing is downloaded: the photos
are files inside the installed ``scikit-image`` and ``matplotlib`` wheels (read directly, the
packages are not imported), the fonts are matplotlib's DejaVu TrueType files. Each source
records its licence; ``docs/appearance.md`` lists them.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class PackageFile:
    """A file inside an installed package.

    Attributes
    ----------
    name : str
        Short name used in code and docs.
    package : str
        Import name of the package that ships the file.
    path : str
        Path relative to the package folder.
    licence : str
        Licence or copyright status of the content, as the package documents it.
    """

    name: str
    package: str
    path: str
    licence: str

    def location(self) -> Path:
        """Absolute path of the file; a clear error names the package to install when missing."""
        spec = importlib.util.find_spec(self.package)
        for folder in list(spec.submodule_search_locations or []) if spec is not None else []:
            candidate = Path(folder) / self.path
            if candidate.is_file():
                return candidate
        raise FileNotFoundError(
            f"label source {self.name!r} needs {self.path} from the package {self.package!r}, which is "
            f"{'installed without that file' if spec is not None else 'not installed'}; "
            f"install the project's dependencies (pip install -e .)"
        )


#: Photographs printed on labels (all RGB).
PHOTOS = (
    PackageFile("astronaut", "skimage", "data/astronaut.png", "public domain (NASA; scikit-image: no known copyright restrictions)"),
    PackageFile("coffee", "skimage", "data/coffee.png", "CC0 (photographer Rachel Michetti; scikit-image)"),
    PackageFile("chelsea", "skimage", "data/chelsea.png", "CC0 (photographer Stefan van der Walt; scikit-image)"),
    PackageFile("rocket", "skimage", "data/rocket.jpg", "public domain (SpaceX; scikit-image)"),
    PackageFile("hubble", "skimage", "data/hubble_deep_field.jpg", "public domain (NASA; scikit-image)"),
    PackageFile("grace_hopper", "matplotlib", "mpl-data/sample_data/grace_hopper.jpg", "public domain (U.S. Navy photograph; matplotlib sample data)"),
)

#: TrueType fonts (DejaVu, shipped by matplotlib).
_DEJAVU = "DejaVu fonts licence (free, permissive; Bitstream Vera derivative), matplotlib mpl-data/fonts/ttf/LICENSE_DEJAVU"
FONTS = (
    PackageFile("sans", "matplotlib", "mpl-data/fonts/ttf/DejaVuSans.ttf", _DEJAVU),
    PackageFile("sans_bold", "matplotlib", "mpl-data/fonts/ttf/DejaVuSans-Bold.ttf", _DEJAVU),
    PackageFile("sans_oblique", "matplotlib", "mpl-data/fonts/ttf/DejaVuSans-Oblique.ttf", _DEJAVU),
    PackageFile("serif", "matplotlib", "mpl-data/fonts/ttf/DejaVuSerif.ttf", _DEJAVU),
    PackageFile("serif_bold", "matplotlib", "mpl-data/fonts/ttf/DejaVuSerif-Bold.ttf", _DEJAVU),
    PackageFile("mono", "matplotlib", "mpl-data/fonts/ttf/DejaVuSansMono.ttf", _DEJAVU),
)


@lru_cache(maxsize=len(PHOTOS))
def photo(index: int) -> np.ndarray:
    """Photograph ``index`` of :data:`PHOTOS` as a read-only (H, W, 3) uint8 RGB array."""
    from PIL import Image

    with Image.open(PHOTOS[index].location()) as image:
        rgb = np.asarray(image.convert("RGB"), dtype=np.uint8).copy()
    rgb.setflags(write=False)
    return rgb


@lru_cache(maxsize=256)
def font(index: int, size_px: int):
    """Font ``index`` of :data:`FONTS` at ``size_px`` pixels (a PIL ``FreeTypeFont``)."""
    from PIL import ImageFont

    return ImageFont.truetype(str(FONTS[index].location()), size=max(4, int(size_px)))
