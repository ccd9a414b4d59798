"""The codes of what a control step found: the one vocabulary of the compiled loop, the plants and the world.

A compiled step, a plant's period and the world's contact check each answer with one of these (integers,
so a kernel can return them); :meth:`trailersim.engines.loop.ClosedLoop.conclude` turns a code into the
run's status and reason. It imports nothing: every layer can use it.
"""

from __future__ import annotations

# These constants are compiled into the kernels (trailersim.jit_cache watches this file).

CONTINUE = 0  # nothing ends the run: hold the command for a period
DONE = 1  # every step applied
JACKKNIFE = 2  # a hitch angle beyond hitch_max_rad, or at its stop
NONFINITE_STATE = 3  # the state (its tracked point) is not finite
LOST_TRACK = 4  # the tracked point is farther than lost_track_m from the reference
NONFINITE_COMMAND = 5  # the controller proposed a non-finite command
PLANT_DIVERGED = 6  # the plant diverged over the period (a MuJoCo warning, a non-finite state)
COLLISION = 7  # a body touched an obstacle
FOLD = 8  # two bodies that are not neighbours in the chain touched
STALLED = 9  # the reference stood still short of the path's end for metrics.stall_s
GOAL = 10  # the reference at the path's end and the tracked point within metrics.stop_at_goal_m of it
