"""Posing a generated model from a configuration, without simulating it.

The physics engine places the train at its initial configuration this way,
and the renderer draws every engine's trace frame by frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from dm_control import mjcf

from trailersim.mjcf.vehicle import VehicleModel

HITCH_SIGN = -1.0  # φ_i = HITCH_SIGN · (MuJoCo hinge angle of hitch i): MuJoCo's is child minus parent


def yaw_quat(theta: float) -> list[float]:
    """Unit quaternion ``(w, x, y, z)`` of a rotation by ``theta`` [rad] about z."""
    return [math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)]


class Poser:
    """Writes a configuration into ``qpos`` of a compiled vehicle model.

    Args:
        physics: the compiled model (``mjcf.Physics``).
        vm: the generated model's handles.
        hitch_height_m: height of the body frames above the floor [m].
    """

    def __init__(self, physics: mjcf.Physics, vm: VehicleModel, hitch_height_m: float) -> None:
        self.root_qpos = int(physics.bind(vm.root_joint).qposadr)
        self.hitch_qpos = [int(physics.bind(j).qposadr) for j in vm.hitch_joints]
        self.height_m = hitch_height_m

    def set(self, qpos: np.ndarray, x0: float, y0: float, theta0: float, phi: Sequence[float]) -> None:
        """Robot at ``(x0, y0)`` [m] with heading ``theta0`` [rad], hitches at ``φ_1..φ_n`` [rad]."""
        a = self.root_qpos
        qpos[a : a + 3] = [x0, y0, self.height_m]
        qpos[a + 3 : a + 7] = yaw_quat(theta0)
        for adr, p in zip(self.hitch_qpos, phi, strict=True):
            qpos[adr] = HITCH_SIGN * p
