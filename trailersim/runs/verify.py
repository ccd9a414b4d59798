"""Physics verdicts that hold: a physics run checked against the same run at a finer step.

At speed, MuJoCo's contact at the default step can creep and ring where a real floor would not, so a
physics "jackknife" may be the solver's and not the body's. A verified run (``run_scenario``'s
``verify``) runs the physics engine again with the timestep and the ground contact's time constant
both divided by :data:`FINER` (:func:`finer_scenario`: the contact's spring as stiff relative to its
step as before, the same body otherwise) and writes what the two runs share into the coarse run's
summary, ``verification`` (:func:`verification`):

- ``status``, ``reason``, ``sim_time_s``, ``settled_rms_m``, ``max_m``: the fine run's (its end, its
  tracking's settled RMS and largest error);
- ``timestep_s``, ``ground_time_constant_s``: the fine run's settings;
- ``hinge_rms_diff_m``, ``hinge_max_diff_m``: the tracked hinges' distance between the two runs, row by
  row over the rows both logged;
- ``verdict_holds``: the two runs agree (:func:`holds`), and ``disagrees``: where they do not, in words.

The verdict holds when the status is the same, the runs ended at about the same time (a failure's time:
within :data:`END_TOL_S` or :data:`REL_TOL` of the run), and the tracking figures, the settled RMS and
the largest error, agree within :data:`REL_TOL` of the larger or an absolute floor
(:data:`SETTLED_RMS_TOL_M`, :data:`MAX_ERROR_TOL_M`, below which two figures are the same to a reader of
a table). Two runs that both end ``ok`` with 560 mm and 59 mm of largest error do not agree.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from trailersim.outputs.summary import hinge_distances
from trailersim.scenario import Scenario

FINER = 4  # the fine run's timestep and ground time constant are the run's divided by this
MODES = ("failures", "all")  # --verify failures (the physics runs that did not end ok) or all of them
REL_TOL = 0.25  # figures agree within this share of the larger of the two...
SETTLED_RMS_TOL_M = 0.001  # [m] ...or within this of each other (settled RMS)
MAX_ERROR_TOL_M = 0.005  # [m] ...or this (the largest error)
END_TOL_S = 1.0  # [s] two runs end at the same time within this (or REL_TOL of the longer run)


def finer_scenario(sc: Scenario) -> Scenario:
    """``sc`` with the physics timestep and the ground contact's time constant divided by :data:`FINER`."""
    p = sc.physics
    physics = dataclasses.replace(
        p, timestep_s=p.timestep_s / FINER, ground_time_constant_s=p.ground_time_constant_s / FINER
    )
    step = dataclasses.replace(
        sc.step,
        timestep_s=physics.timestep_s,
        ground_time_constant_s=physics.ground_time_constant_s,
        rule="verify",
    )
    return dataclasses.replace(sc, physics=physics, chosen_step=step)


def wanted(mode: str | None, figures: Mapping[str, Any]) -> bool:
    """Whether a physics run's summary ``figures`` is to be verified under ``mode`` (None: never)."""
    if mode is None:
        return False
    if mode not in MODES:
        raise ValueError(f"verify: expected one of {list(MODES)}, got {mode!r}")
    return mode == "all" or figures["status"] != "ok"


def _agree(a: Any, b: Any, floor: float) -> bool:
    """Two figures agree: both missing, or within ``floor`` or :data:`REL_TOL` of the larger."""
    if a is None or b is None:
        return a is None and b is None
    a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b)):
        return a == b or (math.isnan(a) and math.isnan(b))
    return abs(a - b) <= max(floor, REL_TOL * max(abs(a), abs(b)))


def holds(coarse: Mapping[str, Any], fine: Mapping[str, Any]) -> list[str]:
    """Where two physics summaries' verdicts part, in words (empty: the verdict holds)."""
    parts = []
    if coarse["status"] != fine["status"]:
        parts.append(f"status {coarse['status']} against {fine['status']}")
    goal_c, goal_f = (bool(s.get("final", {}).get("stopped_at_goal")) for s in (coarse, fine))
    if goal_c != goal_f:  # both ok, but one stopped at its goal and the other did not reach it
        parts.append(f"{'stopped' if goal_c else 'did not stop'} at the goal against "
                     f"{'stopped' if goal_f else 'did not stop'}")  # fmt: skip
    t_c, t_f = float(coarse["sim_time_s"]), float(fine["sim_time_s"])
    if abs(t_c - t_f) > max(END_TOL_S, REL_TOL * max(t_c, t_f)):
        parts.append(f"ended at {t_c:.2f} s against {t_f:.2f} s")
    tc, tf = coarse["tracking"], fine["tracking"]
    for key, floor, what in (
        ("settled_rms_m", SETTLED_RMS_TOL_M, "settled RMS"),
        ("max_m", MAX_ERROR_TOL_M, "largest error"),
    ):
        if not _agree(tc.get(key), tf.get(key), floor):
            parts.append(f"{what} {_mm(tc.get(key))} against {_mm(tf.get(key))}")
    return parts


def _mm(value: Any) -> str:
    return "none" if value is None else f"{1e3 * float(value):.3g} mm"


def hinge_differences(coarse: Any, fine: Any) -> tuple[float | None, float | None]:
    """RMS and largest distance [m] between two traces' tracked hinges over the rows both logged (None
    when they share none)."""
    d = hinge_distances(coarse, fine)
    if not d.size:
        return None, None
    return float(np.sqrt(np.mean(np.square(d)))), float(np.max(d))


def verification(sc: Scenario, coarse: Any, fine: Any) -> dict[str, Any]:
    """The ``verification`` block of a coarse physics run (``EngineRun``) checked by a fine one."""
    rms, worst = hinge_differences(coarse.trace, fine.trace)
    parts = holds(coarse.summary, fine.summary)
    p = finer_scenario(sc).physics
    return {
        "status": fine.summary["status"],
        "reason": fine.summary["reason"],
        "sim_time_s": fine.summary["sim_time_s"],
        "settled_rms_m": fine.summary["tracking"]["settled_rms_m"],
        "max_m": fine.summary["tracking"]["max_m"],
        "timestep_s": p.timestep_s,
        "ground_time_constant_s": p.ground_time_constant_s,
        "hinge_rms_diff_m": rms,
        "hinge_max_diff_m": worst,
        "verdict_holds": not parts,
        "disagrees": "; ".join(parts),
    }
