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

import ctypes
import functools
import itertools
import logging
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np
from dm_control import mjcf
from numba import njit

from trailersim.engines import linked
from trailersim.engines.loop import (
    COLLISION,
    CONTINUE,
    FOLD,
    PLANT_DIVERGED,
    Buffers,
    K,
    Packed,
    PlantError,
    Stop,
    compiled_step,
    entries_for,
    python_driven,
    stepped,
)
from trailersim.engines.trace import PhysicsLayout, physics_layout
from trailersim.kinematics.angles import remainder
from trailersim.kinematics.chain import axle_positions
from trailersim.kinematics.drive import ackermann, bicycle_of, bicycle_steer, wheel_speeds
from trailersim.mjcf.params import ModelParams
from trailersim.mjcf.pose import HITCH_SIGN, Poser, yaw_quat
from trailersim.mjcf.scene import build_model
from trailersim.world.geometry import body_name

SETTLE_S = 0.5  # [s] at rest on the floor before t = 0, so the contacts have settled
REST_STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # what PhysicsPlant.reset restores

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


def mujoco_warnings(method):
    """``method`` with MuJoCo's warnings going to the ``trailersim.mujoco`` log while it runs, and the
    handler found before it put back after: another library's MuJoCo warnings stay its own."""

    @functools.wraps(method)
    def wrapped(*args, **kwargs):
        before = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(_log_mujoco_warning)
        try:
            return method(*args, **kwargs)
        finally:
            mujoco.set_mju_user_warning(before)

    return wrapped


@njit(cache=True)
def _yaw(w, x, y, z):
    """Heading [rad] of a unit quaternion ``(w, x, y, z)``."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class Addresses(NamedTuple):
    """Where :func:`read_kernel` reads in MuJoCo's ``qpos`` and ``sensordata``, built once from the model's
    named elements (:class:`~trailersim.mjcf.vehicle.VehicleModel`).

    Attributes:
        root: the robot's free joint in ``qpos`` (position, then quaternion).
        pose_pos, pose_quat: the pose sensors (``framepos``, ``framequat``).
        encoders: the driven wheels' angle sensors (left, right), shape ``(2,)``.
        hitch_qpos: the hitch joints in ``qpos``, shape ``(n,)``.
        pots: the potentiometers (``jointpos``), shape ``(n,)``.
        lateral: each axle midpoint's sideways velocimeter component, shape ``(n + 1,)``.
        rims: the driven wheels' angular speed sensors, shape ``(2,)``.
        centres: the driven wheels' centre forward velocimeter components, shape ``(2,)``.
        quats: each body's orientation (``framequat`` at its axle), shape ``(n + 1,)``.
        ground: each wheel's contacts with the ground (``contact``, found), shape ``(2 (n + 1),)``.
        obstacles: each obstacle's contacts (found), in :attr:`World.obstacles` order, shape ``(m,)``.
        chassis: each chassis' contacts, with an obstacle or another chassis (found), shape ``(n + 1,)``.
        forward: the robot axle's forward velocimeter component; yaw_rate: its gyro's z component.
        torques: the driven wheels' servo torque sensors (left, right), shape ``(2,)``.
        torque_max_nm: their torque bound [N·m] (the servo's).
        motor: a DC motor's ``(kt / R, V, kt)``: its torque bound at wheel speed ω is
            ``(kt / R)(V ∓ kt ω)`` (zeros: the servo), shape ``(3,)``.
        cols: where each of the plant's own columns goes in ``Buffers.extra``.
        steer_actuators: a car's steering servos (left, right) (empty: the differential drive).
        steer_angles: a car's steering hinge angle sensors (left, right) (empty: the differential drive).
        car: a car's ``(L, track)`` [m] (zeros: the differential drive), shape ``(2,)``.
        steer: a car's last steering command ``δ`` [rad], shape ``(1,)`` (state: held while stopped).
    """

    root: int
    pose_pos: int
    pose_quat: int
    encoders: np.ndarray
    hitch_qpos: np.ndarray
    pots: np.ndarray
    lateral: np.ndarray
    rims: np.ndarray
    centres: np.ndarray
    quats: np.ndarray
    ground: np.ndarray
    obstacles: np.ndarray
    chassis: np.ndarray
    forward: int
    yaw_rate: int
    torques: np.ndarray
    torque_max_nm: float
    motor: np.ndarray
    cols: PhysicsLayout
    steer_actuators: np.ndarray
    steer_angles: np.ndarray
    car: np.ndarray
    steer: np.ndarray


TORQUE_AT_LIMIT = 1.0 - 1e-9  # a servo torque this close to its bound is saturated


@njit(cache=True)
def read_kernel(qpos, sensordata, adr, theta, radius_m, buffers):
    """The true state from ``qpos`` and the sensors from ``sensordata`` (MuJoCo's arrays, read in place).

    ``adr`` is :class:`Addresses`; ``theta`` (shape ``(1,)``) the last true heading, kept continuous
    across ±π.
    """
    true, sensed, wheels, extra = buffers.true, buffers.sensed, buffers.wheels, buffers.extra
    n = true.shape[0] - 3
    a, p, q = adr.root, adr.pose_pos, adr.pose_quat
    theta[0] = theta[0] + remainder(
        _yaw(qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]) - theta[0], 2 * math.pi
    )
    true[0], true[1], true[2] = qpos[a], qpos[a + 1], theta[0]
    sensed[0], sensed[1] = sensordata[p], sensordata[p + 1]
    yaw = _yaw(sensordata[q], sensordata[q + 1], sensordata[q + 2], sensordata[q + 3])
    sensed[2] = theta[0] + remainder(yaw - theta[0], 2 * math.pi)
    wheels[0], wheels[1] = sensordata[adr.encoders[0]], sensordata[adr.encoders[1]]
    for i in range(n):
        true[3 + i] = HITCH_SIGN * qpos[adr.hitch_qpos[i]]
        sensed[3 + i] = HITCH_SIGN * sensordata[adr.pots[i]]
    c = adr.cols
    for i in range(adr.lateral.shape[0]):
        extra[c.lat_vel + i] = sensordata[adr.lateral[i]]
    for side in range(2):
        extra[c.wheel_slip + side] = radius_m * sensordata[adr.rims[side]] - sensordata[adr.centres[side]]
    pitch, roll = 0.0, 0.0
    for b in range(adr.quats.shape[0]):
        a = adr.quats[b]
        w, x, y, z = sensordata[a], sensordata[a + 1], sensordata[a + 2], sensordata[a + 3]
        pitch = max(pitch, abs(math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x))))))
        roll = max(roll, abs(math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))))
    lifted = 0.0
    for g in range(adr.ground.shape[0]):
        if sensordata[adr.ground[g]] == 0.0:
            lifted += 1.0
    extra[c.pitch_max], extra[c.roll_max], extra[c.wheels_off] = pitch, roll, lifted
    extra[c.v0_actual], extra[c.w0_actual] = sensordata[adr.forward], sensordata[adr.yaw_rate + 2]
    left, right = sensordata[adr.torques[0]], sensordata[adr.torques[1]]
    extra[c.torque], extra[c.torque + 1] = left, right
    if adr.motor[0] > 0.0:  # a DC motor: on its speed–torque line
        at_limit = False
        for side in range(2):
            torque, speed = sensordata[adr.torques[side]], sensordata[adr.rims[side]]
            along = speed if torque >= 0.0 else -speed
            bound = adr.motor[0] * (adr.motor[1] - adr.motor[2] * along)
            at_limit = at_limit or abs(torque) >= TORQUE_AT_LIMIT * bound
    else:
        at_limit = max(abs(left), abs(right)) >= TORQUE_AT_LIMIT * adr.torque_max_nm
    extra[c.torque_saturated] = 1.0 if at_limit else 0.0
    if c.steer_actual >= 0:  # a car's steering sensor: the bicycle angle of its two hinges
        wheelbase, track = adr.car[0], adr.car[1]
        left, right = sensordata[adr.steer_angles[0]], sensordata[adr.steer_angles[1]]
        extra[c.steer_actual] = bicycle_of(left, right, wheelbase, track)


@njit(cache=True, inline="always")
def drive_kernel(adr, ctrl, actuators, wheel, v0, w0):
    """The command ``(v0, ω0)`` into MuJoCo's controls: the driven wheels' speeds (a car's rear axle at the
    differential's speeds for the commanded curvature) and a car's steering servos at the Ackermann angles
    of ``δ = atan(L ω0 / v0)`` (held while stopped)."""
    ctrl[actuators[0]], ctrl[actuators[1]] = wheel_speeds(v0, w0, wheel[0], wheel[1])
    if adr.steer_actuators.shape[0]:
        wheelbase, track = adr.car[0], adr.car[1]
        steer = bicycle_steer(v0, w0, wheelbase, adr.steer[0])
        adr.steer[0] = steer
        left, right = ackermann(steer, wheelbase, track)
        ctrl[adr.steer_actuators[0]], ctrl[adr.steer_actuators[1]] = left, right


@njit(cache=True, inline="always")
def touch_kernel(sensordata, adr):
    """After a period: :data:`COLLISION` (a wall or a box is touched), :data:`FOLD` (a chassis touches
    another) or :data:`CONTINUE`."""
    for i in range(adr.obstacles.shape[0]):
        if sensordata[adr.obstacles[i]] > 0.0:
            return COLLISION
    for i in range(adr.chassis.shape[0]):
        if sensordata[adr.chassis[i]] > 0.0:
            return FOLD
    return CONTINUE


@functools.cache
def mj_step_c():
    """MuJoCo's C ``mj_step(m, d)`` as a ctypes function a kernel can call (None if the library is not found).

    The library is the one the ``mujoco`` package loaded (the same code and global state); the pointers
    are passed as ``size_t``, which the C calling convention passes as it passes pointers.
    """
    folder = Path(mujoco.__file__).parent
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(folder.glob(pattern)):
            try:
                fn = ctypes.CDLL(str(path)).mj_step
            except (OSError, AttributeError):
                continue
            fn.argtypes, fn.restype = [ctypes.c_size_t, ctypes.c_size_t], None
            return fn
    return None


@njit(cache=True)
def physics_kernel(
    args,
    entries,
    qpos,
    sensordata,
    ctrl_out,
    adr,
    theta,
    wheel,
    actuators,
    warnings,
    step,
    model,
    data,
    nstep,
    until,
):
    """The physics engine's loop, compiled, from step ``args.lstate[0]`` to at most step ``until``.

    Each period: read MuJoCo's arrays in place (:func:`read_kernel`), the whole compiled step, the wheel
    speeds into ``ctrl_out``, then ``nstep`` calls of MuJoCo's ``step(model, data)``; any MuJoCo warning
    counted in ``warnings`` after the period ends the run (``entries``: the step's parts,
    :func:`~trailersim.engines.loop.entries_for`). Returns as
    :func:`~trailersim.engines.kinematic.kinematic_kernel`.
    """
    lstate = args.lstate
    ref = linked.ref_of(args)
    while lstate[K] < until:
        read_kernel(qpos, sensordata, adr, theta, wheel[0], args.buffers)
        what, v0, w0 = compiled_step(ref, entries)
        if what != CONTINUE:
            return what
        drive_kernel(adr, ctrl_out, actuators, wheel, v0, w0)
        for _ in range(nstep):
            step(model, data)
        for count in warnings:
            if count:
                return PLANT_DIVERGED
        what = touch_kernel(sensordata, adr)
        if what != CONTINUE:
            return what
        stepped(lstate)
    return CONTINUE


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

    Extra trace columns (:data:`~trailersim.engines.trace.PHYSICS_COLUMNS`): ``lat_vel_0..n`` (sideways
    speed of each axle midpoint [m/s], the violated non-holonomic constraint),
    ``wheel_slip_left``/``_right`` (rim speed minus ground speed of the driven
    wheels [m/s]), the largest pitch and roll, the wheels off the ground, the
    robot's achieved ``v0_actual``, ``w0_actual``, and the servo torques.
    """

    @mujoco_warnings
    def __init__(self, params: ModelParams, q0: Sequence[float], period_s: float) -> None:
        self.params = params
        self.world = params.world
        try:
            vm = build_model(params)
            self.physics = mjcf.Physics.from_mjcf_model(vm.root)
        except Exception as err:  # MuJoCo or PyMJCF refused the model: a result, not a crash
            raise PlantError(f"MuJoCo could not build the model: {type(err).__name__}: {err}") from None
        self.model, self.data = self.physics.model.ptr, self.physics.data.ptr
        self.nstep = round(period_s / params.timestep_s)
        n = params.vehicle.trailers
        self.extra_columns, cols = physics_layout(n, params.car is not None)
        bind = self.physics.bind
        self._poser = Poser(self.physics, vm, params.hitch_height_m)
        self.actuators = tuple(int(bind(a).element_id) for a in vm.wheel_actuators)

        # every address read_kernel reads, in its order
        def ints(values) -> np.ndarray:
            return np.array(list(values), dtype=np.int64)

        self.adr = Addresses(
            root=int(self._poser.root_qpos),
            pose_pos=int(bind(vm.pose_pos).adr),
            pose_quat=int(bind(vm.pose_quat).adr),
            encoders=ints(int(bind(s).adr) for s in vm.wheel_encoders),
            hitch_qpos=ints(self._poser.hitch_qpos),
            pots=ints(int(bind(s).adr) for s in vm.hitch_sensors),
            lateral=ints(int(bind(s).adr) + 1 for s in vm.axle_sensors),  # velocimeter y: sideways
            rims=ints(int(bind(s).adr) for s in vm.wheel_sensors),
            centres=ints(int(bind(s).adr) for s in vm.wheel_centre_sensors),  # velocimeter x: forward
            quats=ints(int(bind(s).adr) for s in vm.body_quats),
            ground=ints(int(bind(s).adr) for s in vm.ground_sensors),
            obstacles=ints(int(bind(s).adr) for s in vm.obstacle_sensors),
            chassis=ints(int(bind(s).adr) for s in vm.chassis_sensors),
            forward=int(bind(vm.axle_sensors[0]).adr),  # velocimeter x: forward
            yaw_rate=int(bind(vm.robot_gyro).adr),
            torques=ints(int(bind(s).adr) for s in vm.motor_forces),
            torque_max_nm=float(params.wheel_torque_max_nm),
            motor=np.array(
                [
                    params.motor_torque_constant / params.motor_resistance_ohm,
                    params.motor_voltage_v,
                    params.motor_torque_constant,
                ]
                if params.drive == "dc_motor"
                else [0.0, 0.0, 0.0]
            ),
            cols=cols,
            steer_actuators=ints(int(bind(a).element_id) for a in vm.steer_actuators),
            steer_angles=ints(int(bind(a).adr) for a in vm.steer_sensors),
            car=np.array(
                [params.car.wheelbase_m, params.robot.track_m] if params.car is not None else [0.0, 0.0]
            ),
            steer=np.zeros(1),
        )
        self._chassis_geoms = {int(bind(s.geom1).element_id): i for i, s in enumerate(vm.chassis_sensors)}
        self._obstacle_geoms = {int(bind(s.geom1).element_id): i for i, s in enumerate(vm.obstacle_sensors)}
        self.wheel = np.array([params.robot.wheel_radius_m, params.robot.track_m], dtype=float)
        self.theta = np.array([float(q0[2])])  # the last true heading, continued across ±π
        self._act = np.array(self.actuators, dtype=np.int64)
        thetas = q0[2:]
        phi = [thetas[i - 1] - thetas[i] for i in range(1, len(thetas))]
        self._poser.set(self.data.qpos, q0[0], q0[1], q0[2], phi)
        self.data.qpos[self._poser.root_qpos + 2] += self._ground_under(q0)
        mujoco.mj_forward(self.model, self.data)
        self._warnings = self.data.warning.number  # a live view of MuJoCo's warning counters
        settle = round(SETTLE_S / params.timestep_s)
        why = self.advance(0.0, 0.0, SETTLE_S, steps=settle)
        if why is not None:
            raise PlantError(f"the model diverged while settling at rest: {why}")
        # the state at rest, for reset(): MuJoCo's integration state and the sensors read from it
        self._q0 = [float(q) for q in q0]
        self._rest = np.empty(mujoco.mj_stateSize(self.model, REST_STATE))
        mujoco.mj_getState(self.model, self.data, self._rest, REST_STATE)
        self._rest_sensors = self.data.sensordata.copy()

    def _ground_under(self, q0: Sequence[float]) -> float:
        """How high the height field rises under the train at ``q0`` [m] (0 without one): the train is placed
        that much higher, and settles onto it."""
        field = self.world.heightfield
        if field is None:
            return 0.0
        v = self.params.vehicle
        thetas = list(q0[2:])
        axles = np.array(axle_positions(v, q0[0], q0[1], thetas))
        (cx, cy), (sx, sy), res = field.center, field.size, field.resolution_m
        reach = 1.0  # [m] around each axle: its wheels and casters
        lo = np.floor((axles.min(axis=0) - reach - [cx - sx / 2, cy - sy / 2]) / res).astype(int)
        hi = np.ceil((axles.max(axis=0) + reach - [cx - sx / 2, cy - sy / 2]) / res).astype(int) + 1
        rows, cols = field.heights.shape
        patch = field.heights[max(lo[1], 0) : min(hi[1], rows), max(lo[0], 0) : min(hi[0], cols)]
        return float(patch.max()) + 0.002 if patch.size else 0.0

    @mujoco_warnings
    def reset(self, q0: Sequence[float]) -> None:
        """Back to rest at ``q0 = (x0, y0, θ0..θn)`` without building or settling the model again.

        The state at rest after construction is restored (at the construction's ``q0``, exactly the state
        a new plant would have); another ``q0`` moves that settled train rigidly in the plane to the new
        pose and sets its hitches, at rest (Gymnasium v5's ``reset_model``: only the state changes).
        """
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        mujoco.mj_setState(m, d, self._rest, REST_STATE)
        q0 = [float(q) for q in q0]
        self.theta[0] = q0[2]
        self.adr.steer[0] = 0.0  # a car's steering straight, as at rest
        if q0 == self._q0:
            d.sensordata[:] = self._rest_sensors
            return
        a = self._poser.root_qpos
        x, y, _ = self._q0[:3]
        turn = q0[2] - self._q0[2]
        c, s = math.cos(turn), math.sin(turn)
        dx, dy = d.qpos[a] - x, d.qpos[a + 1] - y
        d.qpos[a], d.qpos[a + 1] = q0[0] + c * dx - s * dy, q0[1] + s * dx + c * dy
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, np.array(yaw_quat(turn)), d.qpos[a + 3 : a + 7])
        d.qpos[a + 3 : a + 7] = quat
        thetas = q0[2:]
        for adr, (ahead, behind) in zip(self._poser.hitch_qpos, itertools.pairwise(thetas), strict=True):
            d.qpos[adr] = HITCH_SIGN * (ahead - behind)
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)

    def wheel_speeds(self, v0: float, w0: float) -> tuple[float, float]:
        """Driven wheel speed commands ``(left, right)`` [rad/s] for ``(v0 [m/s], ω0 [rad/s])``."""
        robot = self.params.robot
        return wheel_speeds(v0, w0, robot.wheel_radius_m, robot.track_m)

    def read_into(self, buffers: Buffers) -> None:
        """The true state and the sensors now (see :func:`read_kernel`)."""
        read_kernel(self.data.qpos, self.data.sensordata, self.adr, self.theta, float(self.wheel[0]), buffers)

    def _read(self) -> Buffers:
        n = self.params.vehicle.trailers
        buffers = Buffers(np.zeros(n + 3), np.zeros(n + 3), np.zeros(2), np.zeros(len(self.extra_columns)))
        self.read_into(buffers)
        return buffers

    def pose(self) -> tuple[float, float, float]:
        """True pose from the free joint (the robot frame is its axle midpoint; θ0 continuous)."""
        return tuple(self._read().true[:3].tolist())

    def hitch(self) -> list[float]:
        return self._read().true[3:].tolist()

    @mujoco_warnings
    def advance(self, v0: float, w0: float, dt: float, steps: int | None = None) -> str | Stop | None:
        """Drive the wheels at the speeds of ``(v0, ω0)`` (a car's steering at its angle) for one control
        period."""
        drive_kernel(self.adr, self.data.ctrl, self._act, self.wheel, float(v0), float(w0))
        mujoco.mj_step(self.model, self.data, nstep=steps or self.nstep)
        why = self.warning()
        if why is None and steps is None:
            what = touch_kernel(self.data.sensordata, self.adr)
            if what != CONTINUE:
                return Stop(what, self.touch_reason())
        return why

    def touch_reason(self) -> str:
        """Which body touched which obstacle (or which chassis touched which), from MuJoCo's contacts."""
        d = self.data
        body_of = self._body_of_geom()
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            for a, b in ((g1, g2), (g2, g1)):
                if a in self._obstacle_geoms and b in body_of:
                    return (
                        f"{body_name(body_of[b])} touched {self.world.obstacles[self._obstacle_geoms[a]][0]}"
                    )
            if g1 in body_of and g2 in body_of and body_of[g1] != body_of[g2]:
                i, j = sorted((body_of[g1], body_of[g2]))
                return f"{body_name(i)} and {body_name(j)} touched (a fold)"
        return "a contact of the train with an obstacle or itself (between MuJoCo's steps)"

    def _body_of_geom(self) -> dict[int, int]:
        """Each of the train's geoms' body (0: the robot), from the bodies' names (``trailer_1/.../``)."""
        m, out = self.model, {}
        for g in range(m.ngeom):
            body = int(m.geom_bodyid[g])
            if body:  # not the world's
                parts = m.body(body).name.split("/")[:-1]
                out[g] = sum(part.startswith("trailer_") for part in parts)
        return out

    def warning(self) -> str | None:
        """Every MuJoCo warning is fatal: the first one ends the run. MuJoCo checks qpos, qvel and qacc for
        NaN and huge values at each step, so a non-finite state shows up here too (and the loop also checks
        the state it reads)."""
        if self._warnings.any():
            names = [mujoco.mjtWarning(i).name for i, c in enumerate(self._warnings) if c]
            return "MuJoCo warning " + ", ".join(names)
        return None

    @mujoco_warnings
    def run_compiled(
        self, args: Packed, until: int, entries: np.ndarray | None = None
    ) -> tuple[int, str | None]:
        """Control periods up to step ``until`` (``entries``: the step's parts, by default
        :func:`~trailersim.engines.loop.entries_for` of ``args``).

        With MuJoCo's C library at hand (:func:`mj_step_c`) the whole loop is compiled
        (:func:`physics_kernel`); a subclass or a patch that changes :meth:`advance` or :meth:`read_into`
        keeps them: then a compiled call per period and :meth:`advance` from Python.
        """
        d = self.data
        step = mj_step_c()
        cls = type(self)
        if step is not None and cls.advance is _ADVANCE and cls.read_into is _READ_INTO:
            what = physics_kernel(
                args,
                entries_for(args) if entries is None else entries,
                d.qpos,
                d.sensordata,
                d.ctrl,
                self.adr,
                self.theta,
                self.wheel,
                self._act,
                self._warnings,
                step,
                self.model._address,
                self.data._address,
                self.nstep,
                until,
            )
            if what in (COLLISION, FOLD):
                return what, self.touch_reason()
            return what, self.warning() if what == PLANT_DIVERGED else None
        return python_driven(self, args, until, entries)


_ADVANCE, _READ_INTO = PhysicsPlant.advance, PhysicsPlant.read_into
