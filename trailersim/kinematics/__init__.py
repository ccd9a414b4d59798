"""The mathematics of the robot-trailer chain, free of any engine.

- :mod:`~trailersim.kinematics.chain`: link geometry, the corrected chain
  kinematics, the input map, the steady state on a circle.
- :mod:`~trailersim.kinematics.drive`: the differential drive of the robot
  (wheel speeds, the exact unicycle step).
- :mod:`~trailersim.kinematics.limits`: the robot's input limits.
- :mod:`~trailersim.kinematics.paths`: reference paths, arc-length parametrised.
- :mod:`~trailersim.kinematics.reference`: the reference point's speed profile
  under the limits, and the moving reference.
"""
