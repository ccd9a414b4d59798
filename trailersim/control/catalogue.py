"""The catalogue of built-in choices: controllers, hitch-angle and pose estimators, one entry each.

An entry is everything about one choice in one call: its name and description
(what ``trailersim controllers`` prints), its factory, the class whose
instances run compiled, its kernel code (its branch in the dispatch kernels,
:mod:`trailersim.engines.dispatch`), its idle face (what the compiled loop
carries while another choice runs) and the scenario keys it owns (declared
beside its code; the schema, :mod:`trailersim.scenario.schema`, reads them
from here). A choice that is not in the catalogue names user code
(:mod:`trailersim.control.user_code`).

Adding a compiled controller (an estimator is the same): its module (a
NamedTuple face, its kernel, a class with ``face`` and ``step``, an
``idle_face()``, its keys), its entry here, and its branch in
:func:`trailersim.engines.dispatch.control_kernel`. ``docs/controllers.md``
walks through it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from trailersim.control import linear, lq_path, pursuit_lq, vltm
from trailersim.control.estimators import hitch, pose
from trailersim.keys import Key
from trailersim.world.records import footprint_array

DEG = math.pi / 180.0  # [rad/deg]
# The kernel codes are compiled into the kernels (trailersim.jit_cache watches this file).
PYTHON = 0  # the kernel code of user code: called from Python between the compiled halves of a step
VLTM, LQ_PATH, PURSUIT_LQ = 1, 2, 3  # the built-in controllers' kernel codes
RAW_HITCH, OBSERVER, KALMAN = 1, 2, 3  # the built-in hitch estimators'
RAW_POSE, DEAD_RECKONING, EKF = 1, 2, 3  # the built-in pose estimators'


@dataclass(frozen=True, kw_only=True)
class Entry:
    """One built-in choice.

    Attributes:
        name: what the scenario names it by (also its face's field in the compiled part).
        description: one line for ``trailersim controllers``.
        factory: ``factory(context, params)`` → the component (``context``: the controllers' context;
            ``params``: the values of the scenario's table by dotted key, ``"estimator.hitch_filter_s"``).
        cls: the class whose instances run compiled (a subclass runs from Python).
        code: its kernel code (its branch in the dispatch kernel).
        idle: ``idle()`` → its face while another choice runs; None for a choice without a face.
        keys: the scenario keys it owns.
        backward_only: it drives backward only (a reversing controller).
        input_map: reversing, it needs the backward input map (every ``R_0..R_{n-1} ≠ 0``: no on-axle
            hitch).
    """

    name: str
    description: str
    factory: Callable[..., Any]
    cls: type
    code: int
    idle: Callable[[], Any] | None = None
    keys: tuple[Key, ...] = ()
    backward_only: bool = False
    input_map: bool = False


CONTROLLERS: dict[str, Entry] = {
    e.name: e
    for e in (
        Entry(
            name="vltm",
            description="Virtual Link Tracking Method + recursive input map (the paper's), the reference "
            "slowed online",
            factory=lambda context, p: vltm.make(context),
            cls=vltm.VLTMController,
            code=VLTM,
            idle=vltm.idle_face,
            keys=(vltm.GAIN, vltm.FEEDFORWARD),
            input_map=True,
        ),
        Entry(
            name="lq_path",
            description="LQ path following with steady-state feedforward, gains per curvature "
            "(Ljungqvist et al., JFR 2019)",
            factory=lambda context, p: lq_path.make(context),
            cls=lq_path.LQPathController,
            code=LQ_PATH,
            idle=lq_path.idle_face,
            keys=(
                lq_path.LATERAL_WEIGHT,
                lq_path.HEADING_WEIGHT,
                linear.HITCH_WEIGHT,
                linear.INPUT_WEIGHT,
                linear.SPEED_GAIN,
            ),
            backward_only=True,
        ),
        Entry(
            name="pursuit_lq",
            description="pure pursuit by the last trailer + LQ on the hitch angles (Evestedt, Ljungqvist, "
            "Axehill, IV 2016)",
            factory=lambda context, p: pursuit_lq.make(context),
            cls=pursuit_lq.PursuitLQController,
            code=PURSUIT_LQ,
            idle=pursuit_lq.idle_face,
            keys=(pursuit_lq.LOOKAHEAD_M, linear.HITCH_WEIGHT, linear.INPUT_WEIGHT, linear.SPEED_GAIN),
            backward_only=True,
        ),
    )
}

HITCH_ESTIMATORS: dict[str, Entry] = {
    e.name: e
    for e in (
        Entry(
            name="raw",
            description="the potentiometer readings as they are",
            factory=lambda context, v: hitch.RawHitch(context.vehicle),
            cls=hitch.RawHitch,
            code=RAW_HITCH,
        ),
        Entry(
            name="observer",
            description="chain-model prediction pulled towards the readings (time constant hitch_filter_s)",
            factory=lambda context, v: hitch.HitchObserver(
                context.vehicle, context.period_s, v["estimator.hitch_filter_s"]
            ),
            cls=hitch.HitchObserver,
            code=OBSERVER,
            idle=hitch.idle_observer,
            keys=(hitch.HITCH_FILTER_S,),
        ),
        Entry(
            name="kalman",
            description="EKF on the chain model moved by the odometry (times the pose EKF's scales), "
            "potentiometer offsets and couplers' dead band as states",
            factory=lambda context, v: hitch.HitchKalman(
                context.vehicle,
                meas_std=v["estimator.hitch_noise_deg"] * DEG,
                process_std=v["estimator.hitch_process_degps"] * DEG,
                bias_prior_std=v["estimator.bias_prior_deg"] * DEG,
                bias_walk_std=v["estimator.bias_walk_degps"] * DEG,
                compliance_s=v["estimator.hitch_compliance_s"],
                backlash=v["estimator.hitch_backlash_deg"] * DEG,
                period_s=context.period_s,
                latency_s=v["estimator.hitch_latency_s"],
                range_rad=v["estimator.hitch_range_deg"] * DEG,
                camera_noise_per_m=v["estimator.camera_noise_deg_per_m"] * DEG,
                camera_latency_s=v["estimator.camera_latency_s"],
                footprints=footprint_array(context.footprints),
            ),
            cls=hitch.HitchKalman,
            code=KALMAN,
            idle=hitch.idle_kalman,
            keys=(
                hitch.HITCH_NOISE_DEG,
                hitch.HITCH_COMPLIANCE_S,
                hitch.HITCH_BACKLASH_DEG,
                hitch.HITCH_PROCESS_DEGPS,
                hitch.BIAS_PRIOR_DEG,
                hitch.BIAS_WALK_DEGPS,
                hitch.HITCH_LATENCY_S,
                hitch.HITCH_RANGE_DEG,
                hitch.CAMERA_NOISE_DEG_PER_M,
                hitch.CAMERA_LATENCY_S,
            ),
        ),
    )
}

POSE_ESTIMATORS: dict[str, Entry] = {
    e.name: e
    for e in (
        Entry(
            name="raw",
            description="the last localisation fix, held",
            factory=lambda context, v: pose.RawPose(),
            cls=pose.RawPose,
            code=RAW_POSE,
        ),
        Entry(
            name="dead_reckoning",
            description="each fix resets, wheel odometry carries the pose in between",
            factory=lambda context, v: pose.DeadReckoning(),
            cls=pose.DeadReckoning,
            code=DEAD_RECKONING,
        ),
        Entry(
            name="ekf",
            description="EKF fusing the fixes with wheel odometry, learning the odometry's scales",
            factory=lambda context, v: pose.PoseEKF(
                fix_std=v["estimator.fix_noise_m"],
                fix_heading_std=v["estimator.fix_heading_noise_deg"] * DEG,
                odometry_v_std=v["estimator.odometry_v_mps"],
                odometry_w_std=v["estimator.odometry_w_radps"],
                scale_std=v["estimator.odometry_scale_std"],
                scale_walk_std=v["estimator.odometry_scale_walk"],
            ),
            cls=pose.PoseEKF,
            code=EKF,
            idle=pose.idle_ekf,
            keys=(
                pose.FIX_NOISE_M,
                pose.FIX_HEADING_NOISE_DEG,
                pose.ODOMETRY_V_MPS,
                pose.ODOMETRY_W_RADPS,
                pose.ODOMETRY_SCALE_STD,
                pose.ODOMETRY_SCALE_WALK,
            ),
        ),
    )
}

CHOICES = {  # the scenario key that chooses → its entries
    "controller.kind": CONTROLLERS,
    "estimator.hitch": HITCH_ESTIMATORS,
    "estimator.pose": POSE_ESTIMATORS,
}
WHAT = {
    "controller.kind": "controller",
    "estimator.hitch": "hitch estimator",
    "estimator.pose": "pose estimator",
}


def _keys_of(choice: str) -> list[Key]:
    """The keys the entries of ``choice`` own, each once, with the names of the entries that own it."""
    selector = choice.rpartition(".")[2]
    merged: dict[str, Key] = {}
    owners: dict[str, list[str]] = {}
    for entry in CHOICES[choice].values():
        for key in entry.keys:
            merged.setdefault(key.name, key)
            owners.setdefault(key.name, []).append(entry.name)
    return [replace(k, kinds=tuple(owners[k.name]), selector=selector) for k in merged.values()]


def controller_keys() -> list[Key]:
    """The built-in controllers' own keys of ``[controller]``."""
    return _keys_of("controller.kind")


def estimator_keys() -> list[Key]:
    """The built-in estimators' own keys of ``[estimator]`` (the hitch estimators' first)."""
    return [*_keys_of("estimator.hitch"), *_keys_of("estimator.pose")]


def entry_of(choice: str, name: str) -> Entry | None:
    """The built-in ``name`` of ``choice`` (``"controller.kind"``...), or None for user code."""
    return CHOICES[choice].get(name)


def is_builtin(kind: str, choice: str = "controller.kind") -> bool:
    return kind in CHOICES[choice]


def code_of(choice: str, component: object) -> int:
    """The kernel code of a component: its entry's for an entry's exact class, else :data:`PYTHON`."""
    for entry in CHOICES[choice].values():
        if type(component) is entry.cls:
            return entry.code
    return PYTHON
