"""binsim: multi-instance bin scenes, BOP datasets and evaluation of relative-pose methods.

MuJoCo chooses its OpenGL platform when it is first imported, from ``MUJOCO_GL``. binsim
renders headless, so it defaults that variable to ``egl`` (and ``PYOPENGL_PLATFORM`` to match)
unless the user has set it, e.g. to ``osmesa`` or ``glfw``.
"""

import os as _os
from importlib import metadata as _metadata

_os.environ.setdefault("MUJOCO_GL", "egl")
_os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])

#: The installed distribution's version (pyproject.toml is its one source; the CLI's --version,
#: the dataset manifests and the run fingerprints read the same).
__version__ = _metadata.version("binsim-prose")
