"""The paper's sensor error, before and after the estimators, over seeds: medians and their spread.

For each scenario with sensor error it runs the control stack of version 0.1
(hitch observer, dead reckoning between fixes) and the default stack (hitch
Kalman filter, pose EKF) in both engines over ``--seeds`` seeds (drawn from the
scenario's seed as a sweep draws them), and prints for each the runs that
ended ``ok``, and the median and range (min–max) over the seeds of: the settled
ripple of ω0 and v0, the sign changes of v0 once settled, the settled RMS hinge
error, and the fractions of steps the safety layer limited by speed and by rate.

Under sensor error a run is one draw from a distribution: its bits depend on
the machine and the library versions. The medians are the published figures;
``--check FILE`` re-runs the table and exits 1 when a published median
(``benchmarks/published_noisy.json``, the README's table) lies outside the range
measured now; ``--write FILE`` writes the medians measured now in that format.

    python benchmarks/sensor_error_table.py [--workers 2] [--seeds 12]
        [--check benchmarks/published_noisy.json] [--write FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

STACKS = {
    "0.1 (observer + dead reckoning)": {"estimator.hitch": "observer", "estimator.pose": "dead_reckoning"},
    "default (kalman + ekf)": {},
}
SCENARIOS = (
    "scenarios/circle_pot_error.toml",
    "scenarios/rectangle_pot_error.toml",
    "scenarios/circle_coupler.toml",
)
FIGURES = {  # published figure → (its value in a summary, its format)
    "w_ripple_radps": (lambda s: s["inputs"]["w_ripple_radps"], "{:.4f}"),
    "v_ripple_mps": (lambda s: s["inputs"]["v_ripple_mps"], "{:.4f}"),
    "v_sign_changes": (lambda s: s["inputs"]["v_sign_changes_settled"], "{:.0f}"),
    "settled_rms_mm": (lambda s: 1e3 * s["tracking"]["settled_rms_m"], "{:.1f}"),
    "speed_limited": (lambda s: 100 * s["inputs"]["speed_limited_fraction"], "{:.0f}%"),
    "rate_limited": (lambda s: 100 * s["inputs"]["rate_limited_fraction"], "{:.0f}%"),
}


def _run(job):
    from trailersim.runs.single import run_engine
    from trailersim.scenario import load_scenario

    scenario, stack, engine, seed, duration = job
    overrides = {**STACKS[stack], "seed": seed}
    if duration:
        overrides |= {"duration_s": duration, "metrics.settle_after_s": duration / 2}
    return job, run_engine(load_scenario(scenario, overrides), engine).summary


def _cell(values: list[float], fmt: str) -> str:
    if not values:
        return "—"
    med, lo, hi = statistics.median(values), min(values), max(values)
    return f"{fmt.format(med)} [{fmt.format(lo)}–{fmt.format(hi)}]"


def read_published(path: Path) -> dict[str, dict[str, float]]:
    """The published medians of ``path`` (``{"medians": {ROW: {FIGURE: number}}}``), checked.

    Raises:
        ValueError: the file is missing, not JSON, or not of that shape (the message says which); an empty
            table is no check either.
    """
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as err:
        raise ValueError(
            f"{path}: expected a JSON file of published medians ({type(err).__name__}: {err})"
        ) from None
    medians = data.get("medians") if isinstance(data, dict) else None
    if not isinstance(medians, dict) or not medians:
        raise ValueError(f'{path}: expected {{"medians": {{ROW: {{FIGURE: number}}}}}} with at least one row')
    for row, figures in medians.items():
        if not isinstance(figures, dict) or not figures:
            raise ValueError(f"{path}: medians[{row!r}]: expected a table of figures, got {figures!r:.60}")
        for figure, value in figures.items():
            if figure not in FIGURES or isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(
                    f"{path}: medians[{row!r}][{figure!r}]: expected a number for one of {', '.join(FIGURES)}"
                )
    return medians


def main() -> int:
    from trailersim.runs.sweep import derived_seeds
    from trailersim.scenario import load_scenario

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=12, help="seeds per scenario, stack and engine (default 12)")
    ap.add_argument("--duration", type=float, help="override duration_s (default: each scenario's)")
    ap.add_argument("--check", type=Path, help="published medians to check against the spread measured now")
    ap.add_argument("--write", type=Path, help="write the medians measured now (the format of --check)")
    args = ap.parse_args()
    try:  # every argument checked before the table runs (exit 2, as the command line's bad input)
        if not 1 <= args.seeds <= 1000:
            raise ValueError(f"--seeds: expected an integer from 1 to 1000, got {args.seeds}")
        if args.workers < 1:
            raise ValueError(f"--workers: expected an integer >= 1, got {args.workers}")
        if args.duration is not None and not 0 < args.duration <= 3600:
            raise ValueError(f"--duration: expected seconds > 0 and <= 3600, got {args.duration}")
        published = read_published(args.check) if args.check else None
        if args.write and not args.write.parent.is_dir():
            raise ValueError(f"--write: no such folder {args.write.parent}")
    except ValueError as err:
        print(f"sensor_error_table: {err}", file=sys.stderr)
        return 2
    seeds = {sc: derived_seeds(load_scenario(sc).seed, args.seeds) for sc in SCENARIOS}
    jobs = [
        (sc, st, e, seed, args.duration)
        for sc in SCENARIOS
        for st in STACKS
        for e in ("kinematic", "physics")
        for seed in seeds[sc]
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(_run, jobs))
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for (scenario, stack, engine, _, _), s in results:
        name = scenario.rsplit("/", 1)[-1].removesuffix(".toml")
        groups.setdefault((name, stack, engine), []).append(s)
    head = ["scenario", "stack", "engine", "ok", "ω0 ripple [rad/s]", "v0 ripple [m/s]"]
    head += ["v0 sign changes", "settled RMS [mm]", "speed-limited", "rate-limited"]
    print(f"median [min–max] over {args.seeds} seeds")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    measured: dict[str, dict[str, list[float]]] = {}
    for (name, stack, engine), summaries in groups.items():
        ok = [s for s in summaries if s["status"] == "ok"]
        row = {}
        cells = [name, stack, engine, f"{len(ok)}/{len(summaries)}"]
        for figure, (get, fmt) in FIGURES.items():
            values = [float(get(s)) for s in summaries if get(s) is not None]
            row[figure] = values
            cells.append(_cell(values, fmt))
        measured[f"{name} | {stack} | {engine}"] = row
        print("| " + " | ".join(cells) + " |")
    if args.write:
        medians = {k: {f: statistics.median(v) for f, v in row.items() if v} for k, row in measured.items()}
        args.write.write_text(json.dumps({"seeds": args.seeds, "medians": medians}, indent=2) + "\n")
    if published is not None:
        off = []
        for key, figures in published.items():
            for figure, median in figures.items():
                values = measured.get(key, {}).get(figure, [])
                if not values or not min(values) <= median <= max(values):
                    off.append(f"{key}: {figure} published {median:.4g}, measured {_cell(values, '{:.4g}')}")
        for line in off:
            print("OUTSIDE THE SPREAD:", line)
        print(
            f"{len(off)} published medians outside the spread measured now"
            if off
            else "every published median holds"
        )
        return 1 if off else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
