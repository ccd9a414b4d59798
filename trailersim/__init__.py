"""trailersim: backward motion control of a robot with n passive trailers, kinematic and MuJoCo.

Importing the package selects the off-screen OpenGL back end (``MUJOCO_GL``,
default ``egl``) before anything can import mujoco or dm_control: without it
dm_control tries GLFW and warns that there is no display. It also drops
compiled kernels cached from older sources (:mod:`trailersim.jit_cache`).
"""

import os
from pathlib import Path

from trailersim.jit_cache import refresh

os.environ.setdefault("MUJOCO_GL", "egl")
refresh(Path(__file__).parent)

__version__ = "0.3.0"
