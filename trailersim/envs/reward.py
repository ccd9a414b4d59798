"""The reward of ``TrailerTracking-v1``: its terms and their product, one function for one world or many.

The single environment calls it with one world's numbers, the native vector environment with arrays of
every world's; the operations are the same, in the same order, so both give the same bits.

- ``tracking`` = ``1 − min(err / error_scale_m, 1)`` (v1), or with an ``error_floor_m`` (v2)
  ``1 − min(log(1 + err / floor) / log(1 + error_scale_m / floor), 1)``, 0 when the error is not finite:
  the true hinge error against the scale; with a ``linear_share`` w the cost is ``(1 − w)`` times the
  logarithm's plus ``w · err / error_scale_m``, so a step far off the path still pays at least ``w`` of
  v1's;
- ``smoothness`` = ``w_smooth · min(½ (Δv0² + Δω0²), 1)``, each change of the command over the step
  measured against what the rate limits allow in that time;
- ``saturation`` = ``w_sat ·`` the share of the step's periods the safety layer changed;
- reward = ``tracking · (1 − smoothness − saturation)``, and 0 on a step that ends the episode in a
  failure (failing never pays).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from trailersim.kinematics.limits import Limits


def reward_terms(
    err,
    cmd,
    last_cmd,
    saturated,
    periods,
    *,
    limits: Limits,
    period_s: float,
    weights: Mapping[str, float],
    error_scale_m: float,
    error_floor_m: float | None = None,
    linear_share: float = 0.0,
) -> dict[str, np.ndarray]:
    """The reward's terms of a step (or of N steps: arrays).

    Args:
        err: the true hinge error [m], shape ``()`` or ``(N,)``.
        cmd, last_cmd: the command applied last in the step and before it ``(v0, ω0)``, shape ``(2,)`` or
            ``(N, 2)``.
        saturated: the periods the safety layer changed; periods: the periods run.
        limits: the rate limits the changes are measured against; period_s: the control period [s].
        weights: ``smoothness`` and ``saturation``.
        error_scale_m: the error at which tracking pays nothing [m].
        error_floor_m: None for v1's linear tracking term, or the error [m] below which v2's logarithmic
            one is about linear: every doubling of a larger error costs the same share of the pay.
        linear_share: with a floor, the share of the tracking term that is v1's linear one (the rest the
            logarithm's): what a step at a large error still pays.
    """
    err, cmd, last_cmd = np.asarray(err, dtype=float), np.asarray(cmd), np.asarray(last_cmd)
    tau = np.maximum(periods, 1) * period_s
    dv = (cmd[..., 0] - last_cmd[..., 0]) / (limits.dv_max_mps2 * tau)
    dw = (cmd[..., 1] - last_cmd[..., 1]) / (limits.dw_max_radps2 * tau)
    with np.errstate(invalid="ignore"):  # a non-finite error pays nothing, below
        if error_floor_m is None:
            cost = err / error_scale_m
        else:
            cost = np.log1p(err / error_floor_m) / math.log1p(error_scale_m / error_floor_m)
            if linear_share:
                cost = (1.0 - linear_share) * np.minimum(cost, 1.0) + linear_share * (err / error_scale_m)
        tracking = np.where(np.isfinite(err), 1.0 - np.minimum(cost, 1.0), 0.0)
    return {
        "tracking": tracking,
        "smoothness": weights["smoothness"] * np.minimum(0.5 * (dv * dv + dw * dw), 1.0),
        "saturation": weights["saturation"] * saturated / np.maximum(periods, 1),
    }


def reward(terms: Mapping[str, np.ndarray], terminated) -> np.ndarray:
    """``tracking · (1 − smoothness − saturation)``, 0 where the step ended the episode in a failure."""
    return np.where(terminated, 0.0, terms["tracking"] * (1.0 - terms["smoothness"] - terms["saturation"]))
