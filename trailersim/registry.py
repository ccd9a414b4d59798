"""One registry of the built-in choices: controllers, hitch-angle and pose estimators.

Each choice is one :class:`Entry` here: its name and description (what
``trailersim controllers`` prints), its factory, its kernel code (its branch
in the dispatch kernels below), what it covers, and the scenario keys it owns
(the schema reads them from here, :mod:`trailersim.scenario.schema`). A choice
that is not built in names user code, ``"package.module:factory"`` or
``"file.py:factory"`` (relative to the scenario file's folder), which runs at
Python speed through the same loop (:func:`resolve`); an unknown kernel code
is an error, never a fallback.

The compiled loop reaches the chosen component through a *part*
(:class:`ControllerPart`, :class:`HitchPart`, :class:`PosePart`): the kernel
code, every built-in's face (the chosen one's own, the others idle, so that
one compiled loop serves every choice) and, for the estimators, the state.

Adding a compiled hitch estimator (a pose estimator or a controller is the
same): write its module (a NamedTuple of its settings, its kernels, and a
class with ``face``, ``state``, ``predict`` and ``update``), then here its
entry (a new code constant, its keys), its branch in :func:`estimate_hitch`
and its field in :class:`HitchPart`.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from trailersim.control import lq_path, pursuit_lq, vltm
from trailersim.control.estimators.hitch import (
    HitchKalman,
    HitchObserver,
    HitchState,
    KalmanFace,
    ObserverFace,
    RawHitch,
    kalman_predict,
    kalman_update,
    observer_predict,
    observer_update,
    raw_update,
)
from trailersim.control.estimators.pose import (
    DeadReckoning,
    EKFFace,
    PoseEKF,
    PoseState,
    RawPose,
    dead_reckoning_predict,
    ekf_predict,
    ekf_update,
    reset_update,
)
from trailersim.control.lq_path import LQPathController, LQPathFace, lq_path_kernel
from trailersim.control.pursuit_lq import PursuitFace, PursuitLQController, pursuit_kernel
from trailersim.control.vltm import VLTMController, VLTMFace, vltm_kernel
from trailersim.scenario.keys import Derived, Key, Values

DEG = math.pi / 180.0  # [rad/deg]
PYTHON = 0  # the kernel code of user code: called from Python between the compiled halves of a step
VLTM, LQ_PATH, PURSUIT_LQ = 1, 2, 3  # the built-in controllers' kernel codes
RAW_HITCH, OBSERVER, KALMAN = 1, 2, 3  # the built-in hitch estimators'
RAW_POSE, DEAD_RECKONING, EKF = 1, 2, 3  # the built-in pose estimators'


# -- the keys the built-ins own (their kinds and selector are set by the entries that list them) -------


def _pot_noise_deg(values: Values) -> float:
    """The reading error the sensors declare: white noise, the ADC step, and the backlash.

    The backlash error is not white (it sticks, then flips when the turn does); counting the whole
    band as one standard deviation keeps the filter from chasing it.
    """
    quantum = (
        values["sensors.pot_range_deg"] / 2 ** values["sensors.adc_bits"]
        if values["sensors.adc_bits"]
        else 0.0
    )
    var = values["sensors.pot_noise_deg"] ** 2 + quantum**2 / 12 + values["sensors.pot_backlash_deg"] ** 2
    return min(max(math.sqrt(var), 0.05), 90.0)  # within the key's own bound


def _bias_prior_deg(values: Values) -> float:
    """The offset a potentiometer may read with: its declared bias, or where the coupler sits in its band."""
    bias = max((abs(b) for b in values["sensors.pot_bias_deg"]), default=0.0)
    return max(bias, values["sensors.pot_backlash_deg"] / 2, 0.01)


GAIN = Key(
    name="controller.gain",
    type="number",
    doc="k of the hinge error feedback",
    default=1.0,
    unit="1/s",
    gt=0.0,
    le=1000.0,
)
FEEDFORWARD = Key(
    name="controller.feedforward",
    type="boolean",
    doc="add the reference velocity ṗ_d to the feedback (false: the paper's pure form)",
    default=True,
)
LOOKAHEAD_M = Key(
    name="controller.lookahead_m",
    type="number",
    doc="pure pursuit's look-ahead along the path from the tracked point",
    default=0.5,
    unit="m",
    ge=0.05,
    le=100.0,
)
LATERAL_WEIGHT = Key(
    name="controller.lateral_weight",
    type="number",
    doc="LQ weight on the tracked point's lateral offset z",
    default=100.0,
    unit="1/m²",
    gt=0.0,
    le=1e6,
)
HEADING_WEIGHT = Key(
    name="controller.heading_weight",
    type="number",
    doc="LQ weight on the last trailer's heading error θ̃",
    default=10.0,
    unit="1/rad²",
    ge=0.0,
    le=1e6,
)
HITCH_WEIGHT = Key(
    name="controller.hitch_weight",
    type="number",
    doc="LQ weight on each hitch angle's deviation from the steady state φ_i − φ*_i",
    default=1.0,
    unit="1/rad²",
    ge=0.0,
    le=1e6,
)
INPUT_WEIGHT = Key(
    name="controller.input_weight",
    type="number",
    doc="LQ weight on the yaw rate per unit speed (larger: gentler steering)",
    default=1.0,
    unit="m²",
    gt=0.0,
    le=1e6,
)
SPEED_GAIN = Key(
    name="controller.speed_gain",
    type="number",
    doc="along-track feedback: the tracked point speeds up by this times the arc length it lags",
    default=1.0,
    unit="1/s",
    ge=0.0,
    le=100.0,
)
HITCH_FILTER_S = Key(
    name="estimator.hitch_filter_s",
    type="number",
    doc="time constant of the observer's pull towards the readings (0: raw readings)",
    default=0.3,
    unit="s",
    ge=0.0,
    le=100.0,
)
HITCH_NOISE_DEG = Key(
    name="estimator.hitch_noise_deg",
    type="number",
    doc="the filter's std of a reading's error",
    default=Derived("from [sensors]: √(noise² + backlash² + ADC step²/12), at least 0.05°", _pot_noise_deg),
    unit="deg",
    gt=0.0,
    le=90.0,
)
HITCH_COMPLIANCE_S = Key(
    name="estimator.hitch_compliance_s",
    type="number",
    doc="the filter's lag of the potentiometer shafts behind the kingpins",
    default=Derived("sensors.pot_compliance_s", lambda v: v["sensors.pot_compliance_s"]),
    unit="s",
    ge=0.0,
    le=100.0,
)
HITCH_BACKLASH_DEG = Key(
    name="estimator.hitch_backlash_deg",
    type="number",
    doc="the filter's dead band of the potentiometer couplers "
    "(how far the kingpin turns back before the shaft follows)",
    default=Derived("sensors.pot_backlash_deg", lambda v: v["sensors.pot_backlash_deg"]),
    unit="deg",
    ge=0.0,
    le=90.0,
)
HITCH_PROCESS_DEGPS = Key(
    name="estimator.hitch_process_degps",
    type="number",
    doc="the filter's process noise of each angle (model error, slip) per √s: worse readings, more model",
    default=Derived(
        "0.15 deg²/√s ÷ estimator.hitch_noise_deg", lambda v: 0.15 / v["estimator.hitch_noise_deg"]
    ),
    unit="deg/√s",
    gt=0.0,
    le=100.0,
)
BIAS_PRIOR_DEG = Key(
    name="estimator.bias_prior_deg",
    type="number",
    doc="the filter's initial std of each potentiometer's bias",
    default=Derived("the declared bias or half the backlash, at least 0.01°", _bias_prior_deg),
    unit="deg",
    gt=0.0,
    le=90.0,
)
BIAS_WALK_DEGPS = Key(
    name="estimator.bias_walk_degps",
    type="number",
    doc="the filter's random walk of each bias (a backlash offset drifts), std per √s",
    default=0.0,
    unit="deg/√s",
    ge=0.0,
    le=100.0,
)
FIX_NOISE_M = Key(
    name="estimator.fix_noise_m",
    type="number",
    doc="the filter's std of a fix's position error, per axis",
    default=Derived("sensors.loc_noise_m (at least 1 mm)", lambda v: max(v["sensors.loc_noise_m"], 1e-3)),
    unit="m",
    gt=0.0,
    le=10.0,
)
FIX_HEADING_NOISE_DEG = Key(
    name="estimator.fix_heading_noise_deg",
    type="number",
    doc="the filter's std of a fix's heading error",
    default=Derived(
        "sensors.loc_heading_noise_deg (at least 0.05°)",
        lambda v: max(v["sensors.loc_heading_noise_deg"], 0.05),
    ),
    unit="deg",
    gt=0.0,
    le=90.0,
)
ODOMETRY_V_MPS = Key(
    name="estimator.odometry_v_mps",
    type="number",
    doc="the filter's std of the odometry's speed error (wheel slip, encoder)",
    default=0.002,
    unit="m/s",
    gt=0.0,
    le=10.0,
)
ODOMETRY_W_RADPS = Key(
    name="estimator.odometry_w_radps",
    type="number",
    doc="the filter's std of the odometry's yaw-rate error (wheel slip, encoder)",
    default=0.005,
    unit="rad/s",
    gt=0.0,
    le=10.0,
)
ODOMETRY_SCALE_STD = Key(
    name="estimator.odometry_scale_std",
    type="number",
    doc="the filter's initial std of the odometry's speed and yaw-rate scales (slip, rolling radius): "
    "it learns them from the fixes (0: the odometry's scale is exact)",
    default=Derived(
        "0.02, or 3 × sensors.encoder_scale_std if larger",
        lambda v: max(0.02, 3.0 * v["sensors.encoder_scale_std"]),
    ),
    ge=0.0,
    le=1.0,
)
ODOMETRY_SCALE_WALK = Key(
    name="estimator.odometry_scale_walk",
    type="number",
    doc="the filter's random walk of the odometry's scales (slip that changes with the floor), per √s",
    default=0.0002,
    unit="1/√s",
    ge=0.0,
    le=1.0,
)


# -- the entries ---------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Entry:
    """One built-in choice.

    Attributes:
        name: what the scenario names it by.
        description: one line for ``trailersim controllers``.
        factory: ``factory(context, params)`` → the component (``context``: the controllers' context;
            ``params``: the values of the scenario's table by dotted key, ``"estimator.hitch_filter_s"``).
        cls: the class whose instances run compiled (a subclass runs from Python).
        code: its kernel code (its branch in the dispatch kernel).
        keys: the scenario keys it owns.
        backward_only: it drives backward only (a reversing controller).
    """

    name: str
    description: str
    factory: Callable[..., Any]
    cls: type
    code: int
    keys: tuple[Key, ...] = ()
    backward_only: bool = False


CONTROLLERS: dict[str, Entry] = {
    e.name: e
    for e in (
        Entry(
            name="vltm",
            description="Virtual Link Tracking Method + recursive input map (the paper's), the reference "
            "slowed online",
            factory=lambda context, p: vltm.make(context),
            cls=VLTMController,
            code=VLTM,
            keys=(GAIN, FEEDFORWARD),
        ),
        Entry(
            name="lq_path",
            description="LQ path following with steady-state feedforward, gains per curvature "
            "(Ljungqvist et al., JFR 2019)",
            factory=lambda context, p: lq_path.make(context),
            cls=LQPathController,
            code=LQ_PATH,
            keys=(LATERAL_WEIGHT, HEADING_WEIGHT, HITCH_WEIGHT, INPUT_WEIGHT, SPEED_GAIN),
            backward_only=True,
        ),
        Entry(
            name="pursuit_lq",
            description="pure pursuit by the last trailer + LQ on the hitch angles (Evestedt, Ljungqvist, "
            "Axehill, IV 2016)",
            factory=lambda context, p: pursuit_lq.make(context),
            cls=PursuitLQController,
            code=PURSUIT_LQ,
            keys=(LOOKAHEAD_M, HITCH_WEIGHT, INPUT_WEIGHT, SPEED_GAIN),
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
            factory=lambda context, v: RawHitch(context.vehicle),
            cls=RawHitch,
            code=RAW_HITCH,
        ),
        Entry(
            name="observer",
            description="chain-model prediction pulled towards the readings (time constant hitch_filter_s)",
            factory=lambda context, v: HitchObserver(
                context.vehicle, context.period_s, v["estimator.hitch_filter_s"]
            ),
            cls=HitchObserver,
            code=OBSERVER,
            keys=(HITCH_FILTER_S,),
        ),
        Entry(
            name="kalman",
            description="EKF on the chain model moved by the odometry (times the pose EKF's scales), "
            "potentiometer offsets and couplers' dead band as states",
            factory=lambda context, v: HitchKalman(
                context.vehicle,
                meas_std=v["estimator.hitch_noise_deg"] * DEG,
                process_std=v["estimator.hitch_process_degps"] * DEG,
                bias_prior_std=v["estimator.bias_prior_deg"] * DEG,
                bias_walk_std=v["estimator.bias_walk_degps"] * DEG,
                compliance_s=v["estimator.hitch_compliance_s"],
                backlash=v["estimator.hitch_backlash_deg"] * DEG,
                period_s=context.period_s,
            ),
            cls=HitchKalman,
            code=KALMAN,
            keys=(
                HITCH_NOISE_DEG,
                HITCH_COMPLIANCE_S,
                HITCH_BACKLASH_DEG,
                HITCH_PROCESS_DEGPS,
                BIAS_PRIOR_DEG,
                BIAS_WALK_DEGPS,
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
            factory=lambda context, v: RawPose(),
            cls=RawPose,
            code=RAW_POSE,
        ),
        Entry(
            name="dead_reckoning",
            description="each fix resets, wheel odometry carries the pose in between",
            factory=lambda context, v: DeadReckoning(),
            cls=DeadReckoning,
            code=DEAD_RECKONING,
        ),
        Entry(
            name="ekf",
            description="EKF fusing the fixes with wheel odometry, learning the odometry's scales",
            factory=lambda context, v: PoseEKF(
                fix_std=v["estimator.fix_noise_m"],
                fix_heading_std=v["estimator.fix_heading_noise_deg"] * DEG,
                odometry_v_std=v["estimator.odometry_v_mps"],
                odometry_w_std=v["estimator.odometry_w_radps"],
                scale_std=v["estimator.odometry_scale_std"],
                scale_walk_std=v["estimator.odometry_scale_walk"],
            ),
            cls=PoseEKF,
            code=EKF,
            keys=(
                FIX_NOISE_M,
                FIX_HEADING_NOISE_DEG,
                ODOMETRY_V_MPS,
                ODOMETRY_W_RADPS,
                ODOMETRY_SCALE_STD,
                ODOMETRY_SCALE_WALK,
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


def code_of(choice: str, component: object) -> int:
    """The kernel code of a component: its entry's for an entry's exact class, else :data:`PYTHON`."""
    for entry in CHOICES[choice].values():
        if type(component) is entry.cls:
            return entry.code
    return PYTHON


# -- user code ---------------------------------------------------------------------------------------


class PluginImportError(ValueError):
    """A choice that names no built-in and cannot be imported."""


def _load_file(path: Path):
    """The module of a Python file, loaded once per process and content (an edited file loads anew)."""
    name = f"trailersim_user_{hashlib.sha1(str(path).encode() + path.read_bytes()).hexdigest()[:12]}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def import_factory(spec: str, base: str | Path = ".", choice: str = "controller.kind") -> Callable:
    """The factory a user's ``"package.module:factory"`` or ``"file.py:factory"`` names.

    Args:
        spec: the scenario's value.
        base: the folder a ``file.py`` is relative to (the scenario file's).
        choice: the key that chose it (for the message).

    Raises:
        PluginImportError: the message says what was expected.
    """
    module_name, sep, attribute = spec.rpartition(":")
    if not sep or not module_name or not attribute:
        builtins = ", ".join(CHOICES[choice])
        raise PluginImportError(
            f"a built-in {WHAT[choice]} ({builtins}), package.module:factory or file.py:factory, got {spec!r}"
        )
    try:
        if module_name.endswith(".py"):
            path = (Path(base) / module_name).resolve()
            if not path.is_file():
                raise FileNotFoundError(f"no such file {path}")
            module = _load_file(path)
        else:
            module = importlib.import_module(module_name)
    except (Exception, SystemExit) as err:  # any failure to import is the user's to see, an exit too
        raise PluginImportError(f"an importable module for {spec!r} ({type(err).__name__}: {err})") from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise PluginImportError(f"a callable {attribute!r} in module {module_name!r} for {spec!r}")
    return factory


def is_builtin(kind: str, choice: str = "controller.kind") -> bool:
    return kind in CHOICES[choice]


def source_digest(kind: str, base: str | Path = ".", choice: str = "controller.kind") -> str:
    """SHA-256 of user code's sources ("" for a built-in): edited user code is a new run.

    For ``file.py:factory``, every ``*.py`` in that file's folder (the helpers it may import from there);
    for ``package.module:factory``, the module's own file (what it imports from elsewhere is not seen).
    """
    if kind in CHOICES[choice]:
        return ""
    module_name = kind.rpartition(":")[0]
    if module_name.endswith(".py"):
        path = (Path(base) / module_name).resolve()
        # and every Python file beside it: the helpers it may import from its folder
        files = sorted(path.parent.glob("*.py")) if path.is_file() else []
    else:
        try:
            spec = importlib.util.find_spec(module_name)
        except (ImportError, ValueError):
            spec = None
        path = Path(spec.origin) if spec and spec.origin else None
        files = [path] if path and path.is_file() else []
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest() if files else ""


# -- the parts the compiled loop reads, and the dispatch kernels ---------------------------------------


class ControllerPart(NamedTuple):
    """The controller as the compiled loop sees it: its code and every built-in's face (the others idle)."""

    code: int
    vltm: VLTMFace
    lq_path: LQPathFace
    pursuit_lq: PursuitFace


class HitchPart(NamedTuple):
    """The hitch estimator as the compiled loop sees it: its code, the built-ins' faces, its state."""

    code: int
    observer: ObserverFace
    kalman: KalmanFace
    state: HitchState


class PosePart(NamedTuple):
    """The pose estimator as the compiled loop sees it: its code, the EKF's face, its state."""

    code: int
    ekf: EKFFace
    state: PoseState


_IDLE_TABLE = np.zeros((0, 0))


def controller_part(controller: object) -> ControllerPart:
    """The part of ``controller`` (code :data:`PYTHON` for user code: the faces all idle)."""
    code = code_of("controller.kind", controller)
    return ControllerPart(
        code,
        controller.face if code == VLTM else VLTMFace(0.0, 0.0, False, False, 0.0, 0.0),
        controller.face if code == LQ_PATH else LQPathFace(0.0, 0.0, 0.0, 0.0, 0.0, _IDLE_TABLE, np.zeros(2)),
        controller.face
        if code == PURSUIT_LQ
        else PursuitFace(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, _IDLE_TABLE, np.zeros(2)),
    )


def hitch_part(estimator: object, state: HitchState) -> HitchPart:
    """The part of a hitch estimator (``state``: the built-in's own, or where user code's estimates go)."""
    code = code_of("estimator.hitch", estimator)
    return HitchPart(
        code,
        estimator.face if code == OBSERVER else ObserverFace(0.0),
        estimator.face if code == KALMAN else KalmanFace(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        state,
    )


def pose_part(estimator: object, state: PoseState) -> PosePart:
    """The part of a pose estimator (``state`` as for :func:`hitch_part`)."""
    code = code_of("estimator.pose", estimator)
    idle = EKFFace(np.zeros(3), np.zeros(2), 0.0, 0.0)
    return PosePart(code, estimator.face if code == EKF else idle, state)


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
def estimate_hitch(part, rear, front, v0, w0, dt, readings):
    """The built-in hitch estimator's prediction under the robot's ``(v0, ω0)`` over ``dt`` [s], then its
    update with the readings (user code: nothing here)."""
    state = part.state
    if part.code == RAW_HITCH:
        raw_update(state, readings)
    elif part.code == OBSERVER:
        observer_predict(part.observer, state, rear, front, v0, w0, dt)
        observer_update(part.observer, state, readings)
    elif part.code == KALMAN:
        kalman_predict(part.kalman, state, rear, front, v0, w0, dt)
        kalman_update(part.kalman, state, readings)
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
