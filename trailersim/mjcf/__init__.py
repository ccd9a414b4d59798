"""MJCF generation with dm_control's PyMJCF (never XML by string formatting).

- :mod:`~trailersim.mjcf.params`: what the generator needs (built from a scenario).
- :mod:`~trailersim.mjcf.vehicle`: the robot and its trailers, actuators, sensors.
- :mod:`~trailersim.mjcf.scene`: floor, patches, light, world camera; a run's whole model.
- :mod:`~trailersim.mjcf.pose`: setting a configuration into a compiled model.
- :mod:`~trailersim.mjcf.links`: the vehicle's frames as links and joints, named as in the MJCF (no
  MuJoCo), and :mod:`~trailersim.mjcf.urdf`: the URDF made of them (``xml.etree``: a URDF is no MJCF).
"""
