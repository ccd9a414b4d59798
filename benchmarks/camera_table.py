"""A rear camera on the robot in place of hitch sensors: what it sees, and how the hitch Kalman filter does.

Rows are sensing set-ups, each run in both engines with the default stack (the hitch Kalman filter,
VLTM on the PSR2, the scenario's controller on the truck):

- the paper's circle (``scenarios/circle_r2.toml``) from its straight start, and from its steady state
  (``scenarios/circle_camera.toml``'s start: every hitch at 0.526 rad, trailer 3 in the camera's view);
- the truck's figure-eight (``scenarios/truck_tractor_only.toml``: the tractor's hitch sensed and the
  camera; its filter's process noise 0.3°/√s), with the potentiometers of ``truck_figure_eight.toml`` for
  comparison.

Each cell: the status, the settled RMS of the hinge error, and the share of the camera's frames that saw
each trailer (kinematic). The camera's noise is drawn from the seed, so the figures are exact on one
machine (one draw: another seed gives another).

    python benchmarks/camera_table.py [--workers 2]
"""

from __future__ import annotations

import argparse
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


def _jobs() -> list[tuple[str, str]]:
    return [
        (row, start) for row, (f, _) in ROWS.items() for start in (STARTS if f == CIRCLE else ["straight"])
    ]


def _run(job):
    from trailersim.runs.single import run_scenario
    from trailersim.scenario import load_scenario

    row, start = job
    scenario, overrides = ROWS[row]
    sc = load_scenario(scenario, overrides | (STARTS[start] if scenario == CIRCLE else {}))
    return job, {e: r.summary for e, r in run_scenario(sc, ["kinematic", "physics"]).runs.items()}


def _cell(s) -> str:
    rms = s["tracking"]["settled_rms_m"]
    status = s["status"].replace("_", " ")
    return status if rms is None or s["status"] != "ok" else f"{status} {1000 * rms:.1f} mm"


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    with ProcessPoolExecutor(args.workers) as pool:
        results = dict(pool.map(_run, _jobs()))
    print("| sensing | start | kinematic · physics | camera saw (per trailer) | observable |")
    print("|---|---|---|---|---|")
    for row, start in _jobs():
        runs = results[(row, start)]
        est = runs["kinematic"]["estimation"]
        saw = est.get("camera_seen_fraction")
        saw = "–" if saw is None else " / ".join(f"{100 * x:.0f} %" for x in saw)
        observable = "".join("✓" if o else "✗" for o in est["observable"])
        cells = (row, start, " · ".join(_cell(runs[e]) for e in ("kinematic", "physics")))
        print("| " + " | ".join((*cells, saw, observable)) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
