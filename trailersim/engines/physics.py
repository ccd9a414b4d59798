"""The physics engine: the generated MuJoCo model as a plant of the shared closed loop.

Each control period the loop reads the sensors, the controller answers with
``(v0, ω0)``, and :meth:`PhysicsPlant.advance` turns it into wheel speed
commands and advances MuJoCo by the whole period in one ``mj_step(nstep)``.

Measurements come from MuJoCo sensors (hitch ``jointpos``, robot
``framepos``/``framequat``). MuJoCo evaluates sensors at the start of a step,
so after ``mj_step`` they describe the state one physics timestep earlier: the
potentiometers and pose sensor have a latency of one ``timestep_s`` (2 ms by
default), which is physical and far below the control period. The *true*
values logged beside them are read from the state itself.

A divergence is a result, not a crash: autoreset is disabled in the model,
and after every period any new MuJoCo warning or non-finite state ends the run
as ``diverged`` with the warning's name. MuJoCo's warning text goes to the
``trailersim.mujoco`` logger (not to stdout and ``MUJOCO_LOG.TXT``, MuJoCo's
default).
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Sequence

import mujoco
import numpy as np
from dm_control import mjcf

from trailersim.engines.loop import PlantError
from trailersim.kinematics.drive import wheel_speeds
from trailersim.mjcf.params import ModelParams
from trailersim.mjcf.pose import HITCH_SIGN, Poser
from trailersim.mjcf.scene import build_model

SETTLE_S = 0.5  # [s] at rest on the floor before t = 0, so the contacts have settled

MUJOCO_LOG = logging.getLogger("trailersim.mujoco")


def _log_mujoco_warning(text: str) -> None:
    """MuJoCo's warning text, its time turned into scenario time (MuJoCo's clock includes the settling)."""

    def scenario_time(match: re.Match) -> str:
        return f"t = {float(match.group(1)) - SETTLE_S:.3f} s"

    try:  # never raise: this is called from MuJoCo's C code
        text = re.sub(r"Time = (-?\d+(?:\.\d+)?)", scenario_time, text)
    except Exception:  # pragma: no cover - keep MuJoCo's own text
        pass
    MUJOCO_LOG.warning("MuJoCo: %s", text)


mujoco.set_mju_user_warning(_log_mujoco_warning)


def _yaw(w: float, x: float, y: float, z: float) -> float:
    """Heading [rad] of a unit quaternion ``(w, x, y, z)``."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class PhysicsPlant:
    """MuJoCo plant of a generated model, placed at ``q0 = (x0, y0, θ0..θn)``.

    Args:
        params: the generator's parameters (vehicle, payloads, casters, floor, timestep).
        q0: initial configuration, shape ``(n + 3,)``.
        period_s: control period [s], a whole number of timesteps.

    Attributes:
        model, data: MuJoCo's ``MjModel`` and ``MjData``.
        nstep: physics steps per control period.
        actuators: actuator ids of the driven wheels (left, right).

    Extra trace columns: ``lat_vel_0..n`` (sideways speed of each axle
    midpoint [m/s], the violated non-holonomic constraint) and
    ``wheel_slip_left``/``_right`` (rim speed minus ground speed of the driven
    wheels [m/s]).
    """

    def __init__(self, params: ModelParams, q0: Sequence[float], period_s: float) -> None:
        self.params = params
        try:
            vm = build_model(params)
            self.physics = mjcf.Physics.from_mjcf_model(vm.root)
        except Exception as err:  # MuJoCo or PyMJCF refused the model: a result, not a crash
            raise PlantError(f"MuJoCo could not build the model: {type(err).__name__}: {err}") from None
        self.model, self.data = self.physics.model.ptr, self.physics.data.ptr
        self.nstep = round(period_s / params.timestep_s)
        n = params.vehicle.trailers
        self.extra_columns = (
            *(f"lat_vel_{i}" for i in range(n + 1)),
            "wheel_slip_left",
            "wheel_slip_right",
        )
        bind = self.physics.bind
        self._poser = Poser(self.physics, vm, params.hitch_height_m)
        self._root_qpos = self._poser.root_qpos
        self._hitch_qpos = self._poser.hitch_qpos
        self._pot_adr = [int(bind(s).adr) for s in vm.hitch_sensors]
        self._pos_adr = int(bind(vm.pose_pos).adr)
        self._quat_adr = int(bind(vm.pose_quat).adr)
        self._encoder_adr = [int(bind(s).adr) for s in vm.wheel_encoders]
        self.actuators = tuple(int(bind(a).element_id) for a in vm.wheel_actuators)
        lat = [int(bind(s).adr) + 1 for s in vm.axle_sensors]  # velocimeter y: sideways
        wheel = [int(bind(s).adr) for s in vm.wheel_sensors]
        centre = [int(bind(s).adr) for s in vm.wheel_centre_sensors]  # velocimeter x: forward
        self._extra_idx = np.array(lat + wheel + centre)
        self._n_lat = len(lat)
        self._theta0 = q0[2]
        thetas = q0[2:]
        phi = [thetas[i - 1] - thetas[i] for i in range(1, len(thetas))]
        self._poser.set(self.data.qpos, q0[0], q0[1], q0[2], phi)
        mujoco.mj_forward(self.model, self.data)
        self._warnings = self.data.warning.number  # a live view of MuJoCo's warning counters
        settle = round(SETTLE_S / params.timestep_s)
        why = self.advance(0.0, 0.0, SETTLE_S, steps=settle)
        if why is not None:
            raise PlantError(f"the model diverged while settling at rest: {why}")

    def wheel_speeds(self, v0: float, w0: float) -> tuple[float, float]:
        """Driven wheel speed commands ``(left, right)`` [rad/s] for ``(v0 [m/s], ω0 [rad/s])``."""
        robot = self.params.robot
        return wheel_speeds(v0, w0, robot.wheel_radius_m, robot.track_m)

    def pose(self) -> tuple[float, float, float]:
        """True pose from the free joint (the robot frame is its axle midpoint)."""
        q = self.data.qpos
        a = self._root_qpos
        # keep θ0 continuous across ±π, like the kinematic engine's
        self._theta0 = self._continued(_yaw(q[a + 3], q[a + 4], q[a + 5], q[a + 6]))
        return float(q[a]), float(q[a + 1]), self._theta0

    def hitch(self) -> list[float]:
        q = self.data.qpos
        return [HITCH_SIGN * float(q[a]) for a in self._hitch_qpos]

    def sensed_hitch(self) -> list[float]:
        """The potentiometers' ``jointpos`` readings as ``φ_1..φ_n`` [rad]."""
        sd = self.data.sensordata
        return [HITCH_SIGN * float(sd[a]) for a in self._pot_adr]

    def sensed_pose(self) -> tuple[float, float, float]:
        """The pose sensors' reading ``(x0, y0, θ0)`` (θ0 continued from the true heading)."""
        sd = self.data.sensordata
        p, q = self._pos_adr, self._quat_adr
        return float(sd[p]), float(sd[p + 1]), self._continued(_yaw(sd[q], sd[q + 1], sd[q + 2], sd[q + 3]))

    def wheel_angles(self) -> tuple[float, float]:
        """The driven wheels' ``jointpos`` sensors (left, right) [rad]: what the encoders count."""
        sd = self.data.sensordata
        return float(sd[self._encoder_adr[0]]), float(sd[self._encoder_adr[1]])

    def _continued(self, yaw: float) -> float:
        """``yaw`` shifted by whole turns to lie within π of the last true heading."""
        return self._theta0 + math.remainder(yaw - self._theta0, 2.0 * math.pi)

    def advance(self, v0: float, w0: float, dt: float, steps: int | None = None) -> str | None:
        """Drive the wheels at the speeds of ``(v0, ω0)`` for one control period."""
        ctrl = self.data.ctrl
        ctrl[self.actuators[0]], ctrl[self.actuators[1]] = self.wheel_speeds(v0, w0)
        mujoco.mj_step(self.model, self.data, nstep=steps or self.nstep)
        # Every warning is fatal: the first one ends the run. MuJoCo checks qpos, qvel and qacc
        # for NaN and huge values at each step, so a non-finite state shows up here too (and the
        # loop also checks the state it reads).
        if self._warnings.any():
            names = [mujoco.mjtWarning(i).name for i, c in enumerate(self._warnings) if c]
            return "MuJoCo warning " + ", ".join(names)
        return None

    def extra(self) -> list[float]:
        vals = self.data.sensordata[self._extra_idx]
        k = self._n_lat
        r = self.params.robot.wheel_radius_m
        return [*vals[:k].tolist(), r * vals[k] - vals[k + 2], r * vals[k + 1] - vals[k + 3]]
