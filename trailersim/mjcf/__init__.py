"""MJCF generation with dm_control's PyMJCF (never XML by string formatting).

- :mod:`~trailersim.mjcf.params`: what the generator needs (built from a scenario).
- :mod:`~trailersim.mjcf.vehicle`: the robot and its trailers, actuators, sensors.
- :mod:`~trailersim.mjcf.scene`: floor, patches, light, world camera; a run's whole model.
- :mod:`~trailersim.mjcf.pose`: setting a configuration into a compiled model.
"""
