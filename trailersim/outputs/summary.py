"""The one place a run's summary is assembled: tracking, hitch, inputs, reference, slip, comparison.

:func:`engine_summary` is the ``SUMMARY`` of one engine (``summary.json``'s
``engines.ENGINE``); :func:`compare` is the ``comparison`` of two engines.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

import numpy as np

import trailersim
from trailersim.engines import Engine
from trailersim.engines.loop import Trace
from trailersim.kinematics.reference import SpeedProfile


@functools.cache  # reading the package metadata costs milliseconds: once per process
def _versions() -> tuple[tuple[str, str], ...]:
    return tuple(_read_versions().items())


def versions() -> dict[str, str]:
    """Versions of trailersim, mujoco and numpy (mujoco's without importing it)."""
    return dict(_versions())


def _read_versions() -> dict[str, str]:
    from importlib import metadata

    try:
        mujoco_version = metadata.version("mujoco")
    except metadata.PackageNotFoundError:  # pragma: no cover - mujoco is a dependency
        mujoco_version = "missing"
    return {"trailersim": trailersim.__version__, "mujoco": mujoco_version, "numpy": np.__version__}


def run_summary(
    *,
    scenario: str,
    scenario_file: str,
    seed: int,
    engines: Mapping[Engine, dict[str, Any]],
    traces: Mapping[Engine, Trace],
) -> dict[str, Any]:
    """The contents of ``summary.json``: identity, versions, each engine's SUMMARY, and the comparison.

    ``comparison`` (:func:`compare`) is there only when both engines ran.
    """
    summary: dict[str, Any] = {
        "scenario": scenario,
        "scenario_file": scenario_file,
        "seed": seed,
        "versions": versions(),
        "engines": {e.value: s for e, s in engines.items()},
    }
    if Engine.KINEMATIC in traces and Engine.PHYSICS in traces:
        summary["comparison"] = compare(traces[Engine.KINEMATIC], traces[Engine.PHYSICS])
    return summary


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def _mean(x: np.ndarray) -> float:
    return float(np.mean(x)) if x.size else float("nan")


def _std(x: np.ndarray) -> float:
    return float(np.std(x)) if x.size else float("nan")


def _sign_changes(x: np.ndarray) -> int:
    """How often ``x`` changes sign (zeros are skipped)."""
    signs = np.sign(x[x != 0.0])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def _max(x: np.ndarray) -> float:
    return float(np.max(x)) if x.size else float("nan")


def engine_summary(
    trace: Trace,
    engine: Engine,
    *,
    settle_after_s: float,
    period_s: float,
    reference: dict[str, Any],
) -> dict[str, Any]:
    """The SUMMARY dict of one engine run.

    Blocks: ``status``, ``reason``, times and counts; ``tracking``, ``hitch``,
    ``inputs`` (:func:`summarize`); ``reference`` (given, see
    :func:`reference_figures`); for physics ``slip`` (:func:`slip`).
    """
    summary = summarize(trace, settle_after_s=settle_after_s, period_s=period_s)
    summary["reference"] = reference
    if engine is Engine.PHYSICS and len(trace.data):
        summary["slip"] = slip(trace)
        summary["dynamics"] = dynamics(trace)
    return summary


def _achieved_errors(trace: Trace) -> tuple[np.ndarray, np.ndarray]:
    """Achieved minus commanded ``(v0, ω0)`` per row: row k's speed and yaw rate, measured at ``t_k``,
    against the command held over the period before it (row k − 1's); row 0 against (0, 0)."""
    dv = trace.column("v0_actual") - np.concatenate([[0.0], trace.column("v0_cmd")[:-1]])
    dw = trace.column("w0_actual") - np.concatenate([[0.0], trace.column("w0_cmd")[:-1]])
    return dv, dw


def dynamics(trace: Trace) -> dict[str, Any]:
    """The ``dynamics`` block of a physics trace: how the body followed the commands.

    ``v0_tracking_rms_mps`` and ``w0_tracking_rms_radps``: RMS of the achieved minus the commanded robot
    speed and yaw rate (measured at the robot's axle); ``v0_tracking_max_mps``, ``w0_tracking_max_radps``
    their largest; ``torque_saturated_fraction``: the share of control steps with a driven wheel's servo
    at its torque bound.
    """
    dv, dw = _achieved_errors(trace)
    return {
        "v0_tracking_rms_mps": _rms(dv),
        "v0_tracking_max_mps": _max(np.abs(dv)),
        "w0_tracking_rms_radps": _rms(dw),
        "w0_tracking_max_radps": _max(np.abs(dw)),
        "torque_saturated_fraction": _mean(trace.column("torque_saturated")),
    }


def reference_figures(
    profile: SpeedProfile, *, path_kind: str, path_length_m: float, distance_m: float
) -> dict[str, Any]:
    """The ``reference`` block: the path, how far the reference went, and the plan's figures."""
    return {
        "path_kind": path_kind,
        "path_length_m": path_length_m,
        "distance_m": distance_m,
        "planned_lap_s": profile.planned_duration_s,
        "max_nominal_hitch_rad": profile.max_nominal_hitch_rad,
        "feasible": profile.feasible,
        "infeasible_reason": profile.reason,
    }


def slip(trace: Trace) -> dict[str, Any]:
    """The ``slip`` block of a physics trace: sideways axle speed per body, driven-wheel slip.

    ``axle_lateral_rms_mps`` / ``_max_mps``: RMS and max of ``|lat_vel_i|`` (the
    violated non-holonomic constraint) for ``body_0`` (the robot) to ``body_n``;
    ``wheel_slip_rms_mps``: RMS rim speed minus ground speed of each driven wheel.
    """
    lat = trace.columns_like("lat_vel_")
    wheels = np.column_stack([trace.column("wheel_slip_left"), trace.column("wheel_slip_right")])
    lat_rms = np.sqrt(np.mean(np.square(lat), axis=0))
    lat_max = np.max(np.abs(lat), axis=0)
    slip_rms = np.sqrt(np.mean(np.square(wheels), axis=0))
    bodies = [f"body_{i}" for i in range(lat.shape[1])]
    return {
        "axle_lateral_rms_mps": dict(zip(bodies, lat_rms.tolist(), strict=True)),
        "axle_lateral_max_mps": dict(zip(bodies, lat_max.tolist(), strict=True)),
        "wheel_slip_rms_mps": {"left": float(slip_rms[0]), "right": float(slip_rms[1])},
    }


def terrain(trace: Trace, period_s: float) -> dict[str, Any]:
    """The ``terrain`` block of a physics trace: the largest pitch and roll of any body [rad] and the time
    [s] any wheel (driven or a trailer's; not the casters) was off the ground."""
    if not len(trace.data):
        return {"max_pitch_rad": None, "max_roll_rad": None, "wheel_lift_s": None}
    return {
        "max_pitch_rad": float(np.max(trace.column("pitch_max"))),
        "max_roll_rad": float(np.max(trace.column("roll_max"))),
        "wheel_lift_s": float(np.count_nonzero(trace.column("wheels_off") > 0) * period_s),
    }


def summarize(trace: Trace, *, settle_after_s: float, period_s: float) -> dict[str, Any]:
    """The engine-independent blocks of a SUMMARY.

    ``err = |p_d − h|`` per row; "settled" rows have ``t ≥ settle_after_s``
    (empty when the run stopped earlier: those figures are then NaN, written
    as null). ``dv``/``dw`` are changes between consecutive logged commands
    over the control period, starting from rest. The *ripple* of ``v0`` and
    ``ω0`` is their std over the settled rows; ``v_sign_changes_settled``
    counts the reversals of ``v0`` there. ``saturated_fraction`` counts the
    steps the safety layer changed at all; ``speed_limited_fraction`` and
    ``rate_limited_fraction`` those it scaled to the speed limits and those a
    rate limit bound. A car-like tractor's runs add ``curvature_limited_fraction``
    (the steps its steering changed the command), and its steering angle's
    largest size and rate.
    """
    t = trace.column("t")
    err = trace.column("err_m")
    in_settled = t >= settle_after_s - 1e-9
    settled = err[in_settled]
    phi = trace.columns_like("phi_")
    v, w = trace.column("v0_cmd"), trace.column("w0_cmd")
    dv = np.diff(v, prepend=0.0) / period_s
    dw = np.diff(w, prepend=0.0) / period_s
    inputs = {
        "v_abs_max": _max(np.abs(v)),
        "w_abs_max": _max(np.abs(w)),
        "dv_abs_max": _max(np.abs(dv)),
        "dw_abs_max": _max(np.abs(dw)),
        "saturated_fraction": _mean(trace.column("saturated")),
        "speed_limited_fraction": _mean(trace.column("speed_limited")),
        "rate_limited_fraction": _mean(trace.column("rate_limited")),
        "v_ripple_mps": _std(v[in_settled]),
        "w_ripple_radps": _std(w[in_settled]),
        "v_sign_changes_settled": _sign_changes(v[in_settled]),
    }
    if "steer_cmd" in trace.columns:  # a car-like tractor's steering
        steer = trace.column("steer_cmd")
        inputs["curvature_limited_fraction"] = _mean(trace.column("curvature_limited"))
        inputs["steer_abs_max_rad"] = _max(np.abs(steer))
        inputs["steer_rate_abs_max_radps"] = _max(np.abs(np.diff(steer, prepend=0.0) / period_s))
    return {
        "status": trace.status.value,
        "reason": trace.reason,
        "sim_time_s": float(t[-1]) if t.size else 0.0,
        "wall_time_s": trace.wall_time_s,
        "control_steps": trace.control_steps,
        "tracking": {
            "rms_m": _rms(err),
            "max_m": _max(err),
            "final_m": float(err[-1]) if err.size else float("nan"),
            "settled_rms_m": _rms(settled),
            "settled_max_m": _max(settled),
        },
        "hitch": {
            "final_rad": phi[-1].tolist() if len(phi) else [],
            "max_abs_rad": np.max(np.abs(phi), axis=0).tolist() if phi.shape[1] and len(phi) else [],
        },
        "inputs": inputs,
    }


PARTED_M = 0.01  # [m] the engines have parted once their hinges are this far apart


def hinge_distances(a: Trace, b: Trace) -> np.ndarray:
    """The distance [m] between two runs' tracked hinges, row by row over the rows both logged (the same
    control clock)."""
    rows = min(len(a.data), len(b.data))
    return np.hypot(
        a.column("hinge_x")[:rows] - b.column("hinge_x")[:rows],
        a.column("hinge_y")[:rows] - b.column("hinge_y")[:rows],
    )


def compare(kinematic: Trace, physics: Trace) -> dict[str, Any]:
    """Physics against kinematic over their common rows (same control clock).

    Returns:
        ``hinge_rms_diff_m``: RMS over time of ``|h_physics − h_kinematic|``;
        ``hitch_rms_diff_rad``: RMS over time and joints of ``φ`` differences;
        ``hinge_max_diff_m`` and the number of rows compared;
        ``parted_at_s``: the first time the hinges are more than :data:`PARTED_M` apart (None if never),
        and ``at_parting``: what the body was doing then (:func:`at_parting`; None if never).
    """
    dh = hinge_distances(physics, kinematic)
    rows = len(dh)
    dphi = physics.columns_like("phi_")[:rows] - kinematic.columns_like("phi_")[:rows]
    apart = np.flatnonzero(dh > PARTED_M)
    row = int(apart[0]) if apart.size else None
    return {
        "rows_compared": rows,
        "hinge_rms_diff_m": _rms(dh),
        "hinge_max_diff_m": _max(dh),
        "hitch_rms_diff_rad": _rms(dphi) if dphi.size else 0.0,
        "parted_at_s": None if row is None else float(physics.column("t")[row]),
        "at_parting": None if row is None else at_parting(physics, row, dh[row], dphi[row]),
    }


def at_parting(physics: Trace, row: int, hinge_diff: float, hitch_diff: np.ndarray) -> dict[str, Any]:
    """The physics run's figures at the row where the engines parted, to name why: the commands, how far
    the body's speed and yaw rate were from them (the drive), the torque bound (the motors), the axles'
    sideways speed and the wheels' slip (the contacts), over the second before it as RMS and at the row.
    """
    if "v0_actual" not in physics.columns:
        return {}
    dv, dw = _achieved_errors(physics)
    period = float(physics.column("t")[1] - physics.column("t")[0]) if len(physics.data) > 1 else 1.0
    lo = max(0, row - round(1.0 / period))
    lat = np.abs(physics.columns_like("lat_vel_")[lo : row + 1])
    slip_ = np.abs(np.column_stack([physics.column("wheel_slip_left"), physics.column("wheel_slip_right")]))
    return {
        "hinge_diff_m": float(hinge_diff),
        "hitch_diff_max_rad": float(np.max(np.abs(hitch_diff))) if hitch_diff.size else 0.0,
        "v0_cmd_mps": float(physics.column("v0_cmd")[row]),
        "w0_cmd_radps": float(physics.column("w0_cmd")[row]),
        "v0_error_rms_mps": _rms(dv[lo : row + 1]),
        "w0_error_rms_radps": _rms(dw[lo : row + 1]),
        "torque_saturated_fraction": _mean(physics.column("torque_saturated")[lo : row + 1]),
        "axle_lateral_max_mps": _max(lat),
        "wheel_slip_max_mps": _max(slip_[lo : row + 1]),
    }
