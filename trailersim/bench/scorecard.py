"""The scorecard: per suite, vehicle, controller and engine, how often and how well each task was done.

Each cell: the tasks, the successes (``goal``) and their rate with its 95 % Wilson score interval, each
outcome's share, the median and 95th percentile of the settled RMS and the largest error over the runs
that ended ``ok`` (reached or not), the goal pose error (a dock: the last axle's distance and heading from
the bay's pose, medians over the runs that ended ``ok``), and the median time to the goal. And, per suite,
vehicle and controller, the gap only two engines can give: physics success minus kinematic success, with
the tasks that reached the goal on paper but not on the body.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from trailersim.bench.outcomes import OUTCOMES, outcome, pose_error
from trailersim.bench.tasks import Task

SCHEMA_VERSION = 1
Z95 = 1.959963984540054  # the normal quantile of 97.5 %


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (``(nan, nan)`` for no trials)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    if not finite:
        return None, None
    return float(np.median(finite)), float(np.percentile(finite, 95))


def _number(row: Mapping[str, Any], key: str) -> float | None:
    v = row.get(key)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) else None


def scored_rows(rows: Sequence[Mapping[str, Any]], tasks: Mapping[str, tuple[str, Task]]) -> list[dict]:
    """Each result row of a task (``tasks``: task name → (suite name, task)) with its suite, vehicle,
    controller and outcome; rows of other scenarios are left out."""
    out = []
    for row in rows:
        found = tasks.get(str(row.get("scenario")))
        if found is None:
            continue
        suite, task = found
        scored = dict(row)
        scored.update(
            suite=suite,
            vehicle=task.vehicle,
            task=task.name,
            controller=row.get("swept.controller.kind"),
            outcome=outcome(row, task.goal),
        )
        if task.goal.kind == "pose":
            scored["goal_distance_m"], scored["goal_heading_rad"] = pose_error(row, task.goal)
        out.append(scored)
    return sorted(out, key=lambda r: (r["suite"], r["vehicle"], str(r["controller"]), r["engine"], r["task"]))


def scorecard(
    suites: Sequence[Mapping[str, Any]],
    rows: Sequence[Mapping[str, Any]],
    tasks: Mapping[str, tuple[str, Task]],
) -> dict[str, Any]:
    """The scorecard of a bench's rows (``suites``: each suite's ``name``, ``id``, ``kind``, ``tasks`` per
    vehicle, ``vehicles``)."""
    from trailersim import __version__
    from trailersim.mjcf.step import rule_id

    scored = scored_rows(rows, tasks)
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in scored:
        groups[(r["suite"], r["vehicle"], r["controller"], r["engine"])].append(r)
    cells = []
    for (suite, vehicle, controller, engine), group in sorted(
        groups.items(), key=lambda kv: tuple(map(str, kv[0]))
    ):
        n = len(group)
        goals = sum(r["outcome"] == "goal" for r in group)
        lo, hi = wilson(goals, n)
        ended = [r for r in group if r.get("status") == "ok"]
        rms_median, rms_p95 = _stats([_number(r, "tracking.settled_rms_m") for r in ended])
        max_median, max_p95 = _stats([_number(r, "tracking.max_m") for r in ended])
        time_median, _ = _stats([_number(r, "final.path_end_s") for r in group if r["outcome"] == "goal"])
        cell = {
            "suite": suite,
            "vehicle": vehicle,
            "controller": controller,
            "engine": engine,
            "tasks": n,
            "goals": goals,
            "success_rate": goals / n,
            "success_ci95_low": lo,
            "success_ci95_high": hi,
            **{f"share_{o}": sum(r["outcome"] == o for r in group) / n for o in OUTCOMES},
            "settled_rms_median_m": rms_median,
            "settled_rms_p95_m": rms_p95,
            "max_error_median_m": max_median,
            "max_error_p95_m": max_p95,
            "time_to_goal_median_s": time_median,
        }
        if any("goal_distance_m" in r for r in group):
            cell["goal_distance_median_m"], _ = _stats([r.get("goal_distance_m") for r in ended])
            cell["goal_heading_median_rad"], _ = _stats([r.get("goal_heading_rad") for r in ended])
        cells.append(cell)
    gaps = []
    by_engine: dict[tuple, dict[str, dict[str, str]]] = defaultdict(lambda: defaultdict(dict))
    for r in scored:
        by_engine[(r["suite"], r["vehicle"], r["controller"])][r["engine"]][r["task"]] = r["outcome"]
    for (suite, vehicle, controller), engines in sorted(
        by_engine.items(), key=lambda kv: tuple(map(str, kv[0]))
    ):
        kin, phy = engines.get("kinematic"), engines.get("physics")
        if not kin or not phy:
            continue
        common = sorted(set(kin) & set(phy))
        rate = {
            e: sum(o[t] == "goal" for t in common) / len(common)
            for e, o in (("kinematic", kin), ("physics", phy))
        }
        gaps.append(
            {
                "suite": suite,
                "vehicle": vehicle,
                "controller": controller,
                "tasks": len(common),
                "physics_minus_kinematic": rate["physics"] - rate["kinematic"],
                "fail_only_on_body": [t for t in common if kin[t] == "goal" and phy[t] != "goal"],
                "fail_only_on_paper": [t for t in common if phy[t] == "goal" and kin[t] != "goal"],
            }
        )
    return {
        "schema_version": SCHEMA_VERSION,
        "trailersim": __version__,
        "physics_step_rule": rule_id(),
        "suites": list(suites),
        "outcomes": list(OUTCOMES),
        "cells": cells,
        "gaps": gaps,
    }


def _pct(x: float | None) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.0f} %"


def _mm(x: float | None) -> str:
    return "–" if x is None else f"{1000 * x:.1f}"


def markdown(card: Mapping[str, Any]) -> str:
    """The scorecard as Markdown: per suite, a table of its cells and the physics − kinematic gaps."""
    lines = [
        f"# Scorecard (schema {card['schema_version']}, trailersim {card['trailersim']}, physics step rule "
        f"`{card.get('physics_step_rule', '?')}`)",
        "",
    ]
    for suite in card["suites"]:
        lines += [
            f"## {suite['name']} — `{suite['id']}`",
            "",
            f"{suite['kind']}: {suite['tasks']} tasks per vehicle ({', '.join(suite['vehicles'])}).",
            "",
            "| vehicle | controller | engine | success (95 % CI) | "
            + " | ".join(o.replace("_", " ") for o in OUTCOMES[1:])
            + " | settled RMS median / p95 [mm] | largest error median / p95 [mm] | time to goal [s] |",
            "|" + "---|" * (7 + len(OUTCOMES) - 1),
        ]
        for c in (c for c in card["cells"] if c["suite"] == suite["name"]):
            shares = " | ".join(_pct(c[f"share_{o}"]) for o in OUTCOMES[1:])
            time = "–" if c["time_to_goal_median_s"] is None else f"{c['time_to_goal_median_s']:.0f}"
            lines.append(
                f"| {c['vehicle']} | {c['controller']} | {c['engine']} | {c['goals']}/{c['tasks']} = "
                f"{_pct(c['success_rate'])} ({_pct(c['success_ci95_low'])}–{_pct(c['success_ci95_high'])}) | "
                f"{shares} | {_mm(c['settled_rms_median_m'])} / {_mm(c['settled_rms_p95_m'])} | "
                f"{_mm(c['max_error_median_m'])} / {_mm(c['max_error_p95_m'])} | {time} |"
            )
        gaps = [g for g in card["gaps"] if g["suite"] == suite["name"]]
        if gaps:
            lines += [
                "",
                "| vehicle | controller | physics − kinematic | fail only on the body |",
                "|---|---|---|---|",
            ]
            for g in gaps:
                only = ", ".join(g["fail_only_on_body"]) or "none"
                gap = f"{100 * g['physics_minus_kinematic']:+.0f} pts"
                lines.append(f"| {g['vehicle']} | {g['controller']} | {gap} | {only} |")
        lines.append("")
    return "\n".join(lines)
