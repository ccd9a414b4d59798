"""A rear camera on the robot in place of hitch sensors: what it sees, and how the hitch Kalman filter does.

Rows are sensing set-ups, each run in both engines with the default stack (the hitch Kalman filter,
VLTM on the PSR2, the scenario's controller on the truck):

- the paper's circle (``scenarios/circle_r2.toml``) from its straight start, and from its steady state
  (``scenarios/circle_camera.toml``'s start: every hitch at 0.526 rad, trailer 3 in the camera's view);
- the truck's figure-eight (``scenarios/truck_tractor_only.toml``: the tractor's hitch sensed and the
  camera; its filter's process noise 0.3°/√s), with the potentiometers of ``truck_figure_eight.toml`` for
  comparison.

Each cell: the status and the settled RMS of the hinge error, and the share of the camera's frames that
saw each trailer (kinematic, the first seed). A noisy camera's run is one draw of its noise, so the rows
with camera noise run ``--seeds`` seeds (the scenario's ``seed`` 0, 1, ...) and give how many ended ok,
their median settled RMS and its range over the seeds, and the other endings' counts; the rows without
camera noise are one run (their sensing is exact).

    python benchmarks/camera_table.py [--workers 2] [--seeds 5] [--only truck]
"""

from __future__ import annotations

import argparse
import statistics
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

CAMERA = {"sensors.hitch_sensor": "camera"}
HITCH_1 = {"sensors.hitch_sensed": [True, False, False]}
CIRCLE, TRUCK = "scenarios/circle_r2.toml", "scenarios/truck_figure_eight.toml"
TRACTOR = {"sensors.hitch_sensed": [True, False]}
ROWS = {  # the sensing: its scenario file and overrides
    "potentiometers on every hitch": (CIRCLE, {}),
    "hitch 1 only": (CIRCLE, HITCH_1),
    "camera only": (CIRCLE, CAMERA),
    "hitch 1 + camera (0.5°/m)": (CIRCLE, CAMERA | HITCH_1),
    "hitch 1 + camera (0.1°/m)": (CIRCLE, CAMERA | HITCH_1 | {"sensors.camera_noise_deg_per_m": 0.1}),
    "hitch 1 + exact camera": (CIRCLE, CAMERA | HITCH_1 | {"sensors.camera_noise_deg_per_m": 0.0}),
    "truck: both hitches": (TRUCK, {}),
    "truck: the tractor's hitch only": (TRUCK, TRACTOR),
    "truck: the tractor's hitch + camera, default filter": (TRUCK, CAMERA | TRACTOR),
    "truck: truck_tractor_only.toml (process noise 0.3°/√s)": ("scenarios/truck_tractor_only.toml", {}),
}
STARTS = {"straight": {"initial.hitch_rad": 0.0}, "steady": {"initial.hitch_rad": 0.526}}


def _cells(only: str = "") -> list[tuple[str, str]]:
    return [
        (row, start)
        for row, (f, _) in ROWS.items()
        if row.startswith(only)
        for start in (STARTS if f == CIRCLE else ["straight"])
    ]


def _noisy(row: str) -> bool:
    """Whether the row's camera draws noise (its runs are draws: several seeds)."""
    from trailersim.scenario import load_scenario

    scenario, overrides = ROWS[row]
    s = load_scenario(scenario, overrides).sensors
    return bool(s.camera and s.camera_noise_deg_per_m)


def _run(job):
    from trailersim.runs.single import run_scenario
    from trailersim.scenario import load_scenario

    row, start, seed = job
    scenario, overrides = ROWS[row]
    sc = load_scenario(scenario, overrides | (STARTS[start] if scenario == CIRCLE else {}) | {"seed": seed})
    return job, {e: r.summary for e, r in run_scenario(sc, ["kinematic", "physics"]).runs.items()}


def _cell(runs: list[dict]) -> str:
    """One run: its status and settled RMS; several seeds: "ok k/n:" with the median and range of the settled
    RMS (a run ok but never settled counts as ok, without a figure), then the other endings by count."""
    ok = [s["tracking"]["settled_rms_m"] for s in runs if s["status"] == "ok"]
    mm = sorted(1000 * r for r in ok if r is not None)
    if len(runs) == 1:
        return (f"ok {mm[0]:.1f} mm" if mm else "ok") if ok else runs[0]["status"].replace("_", " ")
    n, parts = len(runs), []
    if ok:
        spread = f" ({mm[0]:.1f}–{mm[-1]:.1f})" if len(mm) > 1 else ""
        parts.append(f"ok {len(ok)}/{n}" + (f": {statistics.median(mm):.1f} mm{spread}" if mm else ""))
    ends = Counter(s["status"] for s in runs if s["status"] != "ok")
    parts += [f"{status.replace('_', ' ')} {k}/{n}" for status, k in ends.most_common()]
    return ", ".join(parts)


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=5, help="seeds of each row with camera noise")
    parser.add_argument("--only", default="", help="the rows whose name begins so (e.g. 'truck')")
    args = parser.parse_args()
    seeds = {row: range(args.seeds if _noisy(row) else 1) for row in ROWS}
    jobs = [(row, start, seed) for row, start in _cells(args.only) for seed in seeds[row]]
    with ProcessPoolExecutor(args.workers) as pool:
        results = dict(pool.map(_run, jobs))
    print("| sensing | start | kinematic · physics | camera saw (per trailer) | observable |")
    print("|---|---|---|---|---|")
    for row, start in _cells(args.only):
        runs = [results[(row, start, seed)] for seed in seeds[row]]
        est = runs[0]["kinematic"]["estimation"]
        saw = est.get("camera_seen_fraction")
        saw = "–" if saw is None else " / ".join(f"{100 * x:.0f} %" for x in saw)
        observable = "".join("✓" if o else "✗" for o in est["observable"])
        cells = (row, start, " · ".join(_cell([r[e] for r in runs]) for e in ("kinematic", "physics")))
        print("| " + " | ".join((*cells, saw, observable)) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
