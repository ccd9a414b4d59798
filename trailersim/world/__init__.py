"""The world around the train: walls, boxes, ramps, door sills and a height field, and the bodies' footprints.

- :mod:`~trailersim.world.records`: the declarative records a scenario's ``[world]`` becomes (a type, a
  pose, sizes), and the footprints of ``[vehicle.robot]`` / ``[vehicle.trailer]``.
- :mod:`~trailersim.world.geometry`: the flat geometry both engines share: the footprints' rectangles,
  their overlap with the walls and boxes, clearances, the swept band and the off-tracking.
- :mod:`~trailersim.world.terrain`: height fields, generated from an ISO 8608 roughness class or read from
  a file.

The physics engine turns the same records into MuJoCo geometry (:mod:`trailersim.mjcf.world`); the
kinematic engine is flat and checks only the walls and boxes.
"""
