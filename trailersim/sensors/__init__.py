"""Sensor models shared by both engines: what the controller sees of the true state.

The engines hand over true values (the physics engine reads them from MuJoCo
sensors, which apply no noise themselves); these models add the error. All
randomness comes from a ``numpy.random.Generator`` passed in, derived from the
scenario seed.

- :mod:`~trailersim.sensors.params`: the error settings (the scenario's ``[sensors]``).
- :mod:`~trailersim.sensors.potentiometers`: hitch-angle potentiometers.
- :mod:`~trailersim.sensors.localisation`: the robot's pose fixes.
"""
