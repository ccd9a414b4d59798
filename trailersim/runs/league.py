"""A league: every scenario of a batch with every controller, same seeds, one table.

:func:`league_runs` turns the runs of a batch (scenario files, folders, sweep
files: :func:`trailersim.runs.sweep.collect_runs`) into one run per controller,
the controller set as ``controller.kind`` and swept like any key, so the batch
machinery (pool or Ray, resume, per-run time limit) runs them. A scenario that
a controller does not cover (a reversing controller on a forward path; a file
that sets another controller's keys) is not run: it is a row with status
``unsupported`` and the reason, so the league still shows the cell. A
controller that covers no scenario at all is bad input.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from trailersim.engines import Engine, Status
from trailersim.outputs.tables import verdicts
from trailersim.runs.execute import error_rows
from trailersim.runs.sweep import RunSpec, collect_runs, derived_seeds, safe_name
from trailersim.scenario import ScenarioError, load_scenario

KIND = "controller.kind"
LEAGUE_COLUMNS = (  # (column of the results table, heading of the league's)
    ("status", "status"),
    ("tracking.settled_rms_m", "settled_rms_m"),
    ("tracking.max_m", "max_m"),
    ("inputs.w_ripple_radps", "w_ripple_radps"),
    ("inputs.rate_limited_fraction", "rate_limited_fraction"),
    ("wall_time_s", "wall_time_s"),
)


@dataclass(frozen=True)
class League:
    """The runs of a league and the cells that are not run.

    Attributes:
        specs: the runs, scenario-major then controller.
        unsupported: one row per engine for each (run, controller) the controller does not cover.
        controllers: the controllers, in the order asked.
    """

    specs: list[RunSpec]
    unsupported: list[dict[str, Any]]
    controllers: tuple[str, ...]


NOISY_SEEDS = 12  # seeds of a scenario with sensor error in a league, unless said otherwise


def declares_sensor_error(sc) -> bool:
    """Whether a scenario's sensors err (then a run is one draw: a league runs it over seeds)."""
    p = sc.sensors
    return bool(
        p.pot_noise_rad
        or any(p.pot_bias_rad)
        or p.pot_backlash_rad
        or p.pot_compliance_s
        or p.loc_noise_m
        or p.loc_heading_noise_rad
        or p.encoder_scale_std
        or p.encoder_ticks_per_rev
    )


def _over_seeds(spec: RunSpec, seeds: int) -> list[RunSpec]:
    """A plain scenario file's run, over ``seeds`` seeds when it declares sensor error (drawn from its
    seed as a sweep draws them); a sweep's runs keep their own."""
    if seeds <= 1 or spec.swept or "seed" in spec.overrides:
        return [spec]
    sc = load_scenario(spec.scenario, spec.overrides)
    if not declares_sensor_error(sc):
        return [spec]
    return [
        replace(spec, run_id=f"{spec.run_id}__seed{k}", overrides={**spec.overrides, "seed": seed})
        for k, seed in enumerate(derived_seeds(sc.seed, seeds))
    ]


def league_runs(
    inputs: Sequence[str | Path],
    controllers: Sequence[str],
    engines: Sequence[Engine] | None = None,
    seeds: int = NOISY_SEEDS,
) -> League:
    """Every run of ``inputs`` with every controller of ``controllers``.

    A scenario file that declares sensor error runs over ``seeds`` seeds (its cells are medians over
    them); an ideal one, and a sweep's runs, keep their own seeds.

    Raises:
        ScenarioError: bad inputs, a controller listed twice, or a controller that no scenario accepts
            (the message is that of the first scenario).
    """
    kinds = tuple(controllers)
    if not kinds or any(not k.strip() for k in kinds):
        raise ScenarioError("--controllers: expected a comma-separated list of controller kinds")
    if len(set(kinds)) != len(kinds):
        raise ScenarioError(f"--controllers: {kinds}: a controller appears twice")
    base = [run for spec in collect_runs(inputs, engines) for run in _over_seeds(spec, seeds)]
    specs, unsupported, first_error = [], [], {}
    for spec in base:
        if KIND in spec.swept:
            raise ScenarioError(
                f"{spec.scenario}: sweeps controller.kind itself: run it with `trailersim batch`"
            )
        for kind in kinds:
            overrides = {**spec.overrides, KIND: kind}
            run = replace(
                spec,
                run_id=f"{spec.run_id}__{safe_name(kind)}",
                overrides=overrides,
                swept={KIND: kind, **spec.swept},
            )
            try:
                sc = load_scenario(spec.scenario, overrides)
            except ScenarioError as err:
                first_error.setdefault(kind, err)
                unsupported.extend(error_rows(run, str(err).split(": ", 1)[-1], Status.UNSUPPORTED))
                continue
            specs.append(replace(run, fingerprint=sc.fingerprint))
    for kind in kinds:
        if base and not any(s.overrides[KIND] == kind for s in specs):
            raise first_error[kind]
    return League(specs=specs, unsupported=unsupported, controllers=kinds)


def league_table(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str]) -> list[dict[str, Any]]:
    """One row per scenario, engine and controller: the status over its seeds and the median metrics.

    ``status`` is ``ok`` when every seed ended ``ok``, else the most frequent other status; ``runs``
    and ``ok_runs`` count the seeds. Metrics are medians over the seeds that ended ``ok`` (None
    when none did). With verified runs (``--verify``) every row also has ``verified`` and
    ``verdicts_held``: its physics verdicts checked at a finer step, and how many held.
    """
    cells: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["scenario"], r["engine"], r[f"swept.{KIND}"]), []).append(r)
    verified = verdicts(rows)[0] > 0
    order = {k: i for i, k in enumerate(controllers)}
    out = []
    for (scenario, engine, kind), runs in sorted(
        cells.items(), key=lambda item: (item[0][0], item[0][1], order.get(item[0][2], len(order)))
    ):
        ok = [r for r in runs if r.get("status") == Status.OK]
        others = [r["status"] for r in runs if r.get("status") != Status.OK]
        status = Status.OK.value if not others else max(set(others), key=others.count)
        row: dict[str, Any] = {
            "scenario": scenario,
            "engine": engine,
            "controller": kind,
            "status": status,
            "runs": len(runs),
            "ok_runs": len(ok),
            "reason": next((r.get("reason", "") for r in runs if r.get("status") == status), ""),
        }
        for column, heading in LEAGUE_COLUMNS[1:]:
            values = [r[column] for r in ok if isinstance(r.get(column), int | float)]
            row[heading] = statistics.median(values) if values else None
        if verified:  # --verify: the cell's physics verdicts checked at a finer step, and those that held
            row["verified"], row["verdicts_held"] = verdicts(runs)
        out.append(row)
    return out


def format_league(table: Sequence[Mapping[str, Any]], controllers: Sequence[str]) -> str:
    """The league as text: a line per scenario and engine, a column per controller (settled RMS [mm]
    or the failure)."""
    lines: dict[tuple[str, str], dict[str, str]] = {}
    for r in table:
        rms = r["settled_rms_m"]
        cell = f"{1e3 * rms:.2f}" if r["status"] == Status.OK and rms is not None else r["status"]
        if r["status"] == Status.OK and r["runs"] > 1:
            cell += f" ({r['ok_runs']}/{r['runs']})"
        lines.setdefault((r["scenario"], r["engine"]), {})[r["controller"]] = cell
    head = ["scenario", "engine", *controllers]
    body = [[s, e, *(cells.get(k, "-") for k in controllers)] for (s, e), cells in lines.items()]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    text = ["settled RMS of the tracked point [mm], or how the run ended"]
    text.append("  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)))
    text += ["  ".join(x.ljust(w) for x, w in zip(b, widths, strict=True)) for b in body]
    return "\n".join(text)
