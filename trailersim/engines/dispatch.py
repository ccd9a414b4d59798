"""The compiled dispatch: the parts the loop's kernels read, and one branch per built-in choice.

The compiled loop reaches the chosen component through a *part*
(:class:`ControllerPart`, :class:`HitchPart`, :class:`PosePart`): the kernel
code and every built-in's face (the chosen one's own, the others idle, so one
compiled loop serves every choice) and, for the estimators, the state. The
parts' fields are made from the catalogue (:mod:`trailersim.control.catalogue`):
one field per entry that has a face, named as the entry. A kernel code of
:data:`~trailersim.control.catalogue.PYTHON` is user code, called from Python
between the compiled halves of a step; an unknown code is an error, never a
fallback.
"""

from __future__ import annotations

from typing import NamedTuple

from numba import njit

from trailersim.control.catalogue import (
    CONTROLLERS,
    DEAD_RECKONING,
    EKF,
    HITCH_ESTIMATORS,
    KALMAN,
    LQ_PATH,
    OBSERVER,
    POSE_ESTIMATORS,
    PURSUIT_LQ,
    PYTHON,
    RAW_HITCH,
    RAW_POSE,
    VLTM,
    Entry,
    code_of,
)
from trailersim.control.estimators.hitch import (
    HitchState,
    kalman_step,
    observer_predict,
    observer_update,
    raw_update,
)
from trailersim.control.estimators.pose import (
    PoseState,
    dead_reckoning_predict,
    ekf_predict,
    ekf_update,
    reset_update,
)
from trailersim.control.lq_path import lq_path_kernel
from trailersim.control.pursuit_lq import pursuit_kernel
from trailersim.control.vltm import vltm_kernel


def _faces(entries: dict[str, Entry]) -> list[tuple[str, type]]:
    """The part's face fields: ``(entry name, its face's type)`` for every entry with a face."""
    return [(e.name, type(e.idle())) for e in entries.values() if e.idle is not None]


# The controller as the compiled loop sees it: its code and every built-in's face (the others idle).
ControllerPart = NamedTuple("ControllerPart", [("code", int), *_faces(CONTROLLERS)])
# The hitch estimator as the compiled loop sees it: its code, the built-ins' faces, its state.
HitchPart = NamedTuple("HitchPart", [("code", int), *_faces(HITCH_ESTIMATORS), ("state", HitchState)])
# The pose estimator as the compiled loop sees it: its code, the built-ins' faces, its state.
PosePart = NamedTuple("PosePart", [("code", int), *_faces(POSE_ESTIMATORS), ("state", PoseState)])


def _part(cls, entries: dict[str, Entry], choice: str, component: object, *tail):
    """``cls(code, faces..., *tail)``: the chosen entry's face its own, the others' idle."""
    code = code_of(choice, component)
    faces = [component.face if e.code == code else e.idle() for e in entries.values() if e.idle is not None]
    return cls(code, *faces, *tail)


def controller_part(controller: object) -> ControllerPart:
    """The part of ``controller`` (code :data:`PYTHON` for user code: the faces all idle)."""
    return _part(ControllerPart, CONTROLLERS, "controller.kind", controller)


def hitch_part(estimator: object, state: HitchState) -> HitchPart:
    """The part of a hitch estimator (``state``: the built-in's own, or where user code's estimates go)."""
    return _part(HitchPart, HITCH_ESTIMATORS, "estimator.hitch", estimator, state)


def pose_part(estimator: object, state: PoseState) -> PosePart:
    """The part of a pose estimator (``state`` as for :func:`hitch_part`)."""
    return _part(PosePart, POSE_ESTIMATORS, "estimator.pose", estimator, state)


@njit(cache=True, inline="always")
def control_kernel(part, rear, front, path, pose, phi, ref_x, ref_y, ref_psi, ref_s, lo, hi):
    """The built-in controller's step: ``(v0, ω0, ref_speed)`` (see each kernel)."""
    if part.code == VLTM:
        return vltm_kernel(part.vltm, rear, front, pose, phi, ref_x, ref_y, ref_psi, lo, hi)
    if part.code == LQ_PATH:
        return lq_path_kernel(part.lq_path, rear, front, path, pose, phi, ref_s, lo, hi)
    if part.code == PURSUIT_LQ:
        return pursuit_kernel(part.pursuit_lq, rear, front, path, pose, phi, ref_s, lo, hi)
    raise ValueError("no built-in controller has this kernel code")


@njit(cache=True, inline="always")
def estimate_hitch(part, rear, front, v0, w0, dt, readings, camera):
    """The built-in hitch estimator's prediction under the robot's ``(v0, ω0)`` over ``dt`` [s], then its
    update with the potentiometer readings (and the camera's: the Kalman filter alone fuses them; user
    code: nothing here)."""
    state = part.state
    if part.code == RAW_HITCH:
        raw_update(state, readings)
    elif part.code == OBSERVER:
        observer_predict(part.observer, state, rear, front, v0, w0, dt)
        observer_update(part.observer, state, readings)
    elif part.code == KALMAN:
        kalman_step(part.kalman, state, rear, front, v0, w0, dt, readings, camera)
    elif part.code != PYTHON:
        raise ValueError("no built-in hitch estimator has this kernel code")


@njit(cache=True, inline="always")
def estimate_pose(part, has_odometry, v, w, dt, has_fix, fix):
    """The built-in pose estimator's prediction with the odometry, then its update with a fix (user code:
    nothing here)."""
    state = part.state
    if part.code == RAW_POSE:
        reset_update(state, has_fix, fix)
    elif part.code == DEAD_RECKONING:
        dead_reckoning_predict(state, has_odometry, v, w, dt)
        reset_update(state, has_fix, fix)
    elif part.code == EKF:
        ekf_predict(part.ekf, state, has_odometry, v, w, dt)
        ekf_update(part.ekf, state, has_fix, fix)
    elif part.code != PYTHON:
        raise ValueError("no built-in pose estimator has this kernel code")
