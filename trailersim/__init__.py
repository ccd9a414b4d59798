"""trailersim: backward motion control of a robot with n passive trailers, kinematic and MuJoCo.

Importing the package selects the off-screen OpenGL back end (``MUJOCO_GL``,
default ``egl``) before anything can import mujoco or dm_control: without it
dm_control tries GLFW and warns that there is no display.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
