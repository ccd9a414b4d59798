"""The world around the train: walls, boxes, cylinders, ramps, sills and a height field, and the footprints.

- :mod:`~trailersim.world.elements`: one module per element type (its record, footprint, MJCF geometry
  and drawing), and ``ELEMENT_TYPES``, the one order of them.
- :mod:`~trailersim.world.records`: the :class:`~trailersim.world.records.World` a scenario's ``[world]``
  becomes, and the footprints of ``[vehicle.robot]`` / ``[vehicle.trailer]``.
- :mod:`~trailersim.world.geometry`: the flat geometry both engines share: the footprints' rectangles,
  their overlap with the obstacles, clearances, the swept band and the off-tracking.
- :mod:`~trailersim.world.terrain`: height fields, generated from an ISO 8608 roughness class or read from
  a file.

The physics engine turns the same records into MuJoCo geometry (:mod:`trailersim.mjcf.world`); the
kinematic engine is flat and checks only the obstacles (walls, boxes, cylinders).
"""
