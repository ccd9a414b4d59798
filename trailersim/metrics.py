"""Summary metrics of a trace (the SUMMARY block of DESIGN §5) and engine comparison."""

from __future__ import annotations

from typing import Any

import numpy as np

from trailersim.simulation import Trace


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


def _max(x: np.ndarray) -> float:
    return float(np.max(x)) if x.size else float("nan")


def summarize(trace: Trace, *, settle_after_s: float, period_s: float) -> dict[str, Any]:
    """The SUMMARY dict of one engine run.

    ``err = |p_d − h|`` per row; "settled" rows have ``t ≥ settle_after_s``
    (empty when the run stopped earlier: those figures are then NaN, written
    as null). ``dv``/``dw`` are changes between consecutive logged commands
    over the control period, starting from rest.
    """
    t = trace.column("t")
    err = trace.column("err_m")
    settled = err[t >= settle_after_s - 1e-9]
    phi = trace.columns_like("phi_")
    v, w = trace.column("v0_cmd"), trace.column("w0_cmd")
    dv = np.diff(v, prepend=0.0) / period_s
    dw = np.diff(w, prepend=0.0) / period_s
    return {
        "status": trace.status,
        "reason": trace.reason,
        "sim_time_s": float(t[-1]) if t.size else 0.0,
        "wall_time_s": trace.wall_time_s,
        "control_steps": trace.control_steps,
        "tracking": {
            "rms_m": _rms(err),
            "max_m": _max(err),
            "final_m": float(err[-1]),
            "settled_rms_m": _rms(settled),
            "settled_max_m": _max(settled),
        },
        "hitch": {
            "final_rad": phi[-1].tolist(),
            "max_abs_rad": np.max(np.abs(phi), axis=0).tolist() if phi.shape[1] else [],
        },
        "inputs": {
            "v_abs_max": _max(np.abs(v)),
            "w_abs_max": _max(np.abs(w)),
            "dv_abs_max": _max(np.abs(dv)),
            "dw_abs_max": _max(np.abs(dw)),
            "saturated_fraction": float(np.mean(trace.column("saturated"))),
        },
    }


def compare(kinematic: Trace, physics: Trace) -> dict[str, Any]:
    """Physics against kinematic over their common rows (same control clock).

    Returns:
        ``hinge_rms_diff_m``: RMS over time of ``|h_physics − h_kinematic|``;
        ``hitch_rms_diff_rad``: RMS over time and joints of ``φ`` differences;
        ``hinge_max_diff_m`` and the number of rows compared.
    """
    rows = min(len(kinematic.data), len(physics.data))
    dh = np.hypot(
        physics.column("hinge_x")[:rows] - kinematic.column("hinge_x")[:rows],
        physics.column("hinge_y")[:rows] - kinematic.column("hinge_y")[:rows],
    )
    dphi = physics.columns_like("phi_")[:rows] - kinematic.columns_like("phi_")[:rows]
    return {
        "rows_compared": rows,
        "hinge_rms_diff_m": _rms(dh),
        "hinge_max_diff_m": _max(dh),
        "hitch_rms_diff_rad": _rms(dphi) if dphi.size else 0.0,
    }
