"""How far the physics engine is from converged, per step and ground contact, on the speed map.

For VLTM on ``sweeps/speed_radius.toml`` (the rectangle at six speeds and three corner radii, 200 s,
limits raised) it runs the physics engine at each of a few settings — the timestep and the ground
contact's time constant, and the rule's ``"auto"`` — and at a converged reference (0.125 ms, 0.25 ms:
finer than any rung the rule takes on the map), and prints, per setting and
cell, the status, the settled RMS and the tracked hinge's RMS distance from the reference's, row by
row (mm), then per setting the cost: CPU seconds per simulated second, against the default's.

    python benchmarks/convergence.py [--workers 2] [--duration S] [--settings 0,5,7] [--json F]

(The README's table: ``--duration 100 --settings 0,5,6,7``, 13 minutes on two cores.)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# (label, timestep [s], ground contact time constant [s][, integrator]); the last is the reference; None:
# the rule's (for the integrator named, else the scenario's "auto")
SETTINGS = [
    ("2 ms, 8 ms (0.3's default)", 0.002, 0.008, "implicitfast"),
    ("1 ms, 8 ms", 0.001, 0.008, "implicitfast"),
    ("1 ms, 4 ms", 0.001, 0.004, "implicitfast"),
    ("0.5 ms, 8 ms", 0.0005, 0.008, "implicitfast"),
    ("0.5 ms, 2 ms (--verify's of 2 ms)", 0.0005, 0.002, "implicitfast"),
    ("1 ms, 2 ms", 0.001, 0.002, "implicitfast"),
    ("0.5 ms, 1 ms", 0.0005, 0.001, "implicitfast"),
    ('"auto" (the rule\'s, per cell)', None, None),
    ("Euler 2 ms, 8 ms", 0.002, 0.008, "Euler"),
    ("Euler 1 ms, 2 ms", 0.001, 0.002, "Euler"),
    ("Euler 0.5 ms, 1 ms", 0.0005, 0.001, "Euler"),
    ('implicitfast "auto" (0.4-dev\'s rule)', None, None, "implicitfast"),
    ("0.125 ms, 0.25 ms (reference)", 0.000125, 0.00025, "implicitfast"),
]


def _one(task):
    spec_overrides, scenario, setting, duration = task
    from trailersim.runs.single import run_engine
    from trailersim.scenario import load_scenario

    overrides = dict(spec_overrides)
    if duration:
        overrides["duration_s"] = duration
    sc = load_scenario(scenario, overrides)
    _, dt, tc, *integrator = setting
    if dt is None and integrator:  # the rule's step for that integrator
        sc = load_scenario(scenario, {**overrides, "physics.integrator": integrator[0]})
    elif dt is not None:
        sc = dataclasses.replace(
            sc,
            physics=dataclasses.replace(
                sc.physics, timestep_s=dt, ground_time_constant_s=tc, integrator=integrator[0]
            ),
        )
    start = time.process_time()
    run = run_engine(sc, "physics")
    cpu = time.process_time() - start
    trace = run.trace
    return {
        "status": run.summary["status"],
        "settled_rms_m": run.summary["tracking"]["settled_rms_m"],
        "max_m": run.summary["tracking"]["max_m"],
        "sim_time_s": run.summary["sim_time_s"],
        "cpu_s": cpu,
        "timestep_s": sc.physics.timestep_s,
        "ground_time_constant_s": sc.physics.ground_time_constant_s,
        "integrator": sc.physics.integrator,
        "hinge": np.column_stack([trace.column("hinge_x"), trace.column("hinge_y")]).tolist(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the sweep's)")
    ap.add_argument("--json", default=None, help="write the figures (without the traces) here")
    ap.add_argument(
        "--settings",
        default=None,
        help="comma-separated indices into SETTINGS to run (the reference always runs; default: all)",
    )
    args = ap.parse_args()
    settings = SETTINGS
    if args.settings:
        chosen = sorted({int(i) for i in args.settings.split(",")} | {len(SETTINGS) - 1})
        settings = [SETTINGS[i] for i in chosen]
    from trailersim.runs.sweep import load_sweep

    specs = [
        s
        for s in load_sweep(ROOT / "sweeps" / "speed_radius.toml")
        if s.overrides["controller.kind"] == "vltm"
    ]
    tasks = [(dict(s.overrides), s.scenario, st, args.duration) for s in specs for st in settings]
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        results = pool.map(_one, tasks, chunksize=1)
    by = {(i, j): results[i * len(settings) + j] for i in range(len(specs)) for j in range(len(settings))}
    ref = len(settings) - 1
    figures = []
    for i, s in enumerate(specs):
        r_hinge = np.array(by[i, ref]["hinge"])
        for j, (label, *_) in enumerate(settings):
            r = by[i, j]
            h = np.array(r["hinge"])
            n = min(len(h), len(r_hinge))
            diff = float(np.sqrt(np.mean(np.sum((h[:n] - r_hinge[:n]) ** 2, axis=1)))) if n else float("nan")
            figures.append(
                {
                    "speed_mps": s.overrides["path.speed_mps"],
                    "corner_radius_m": s.overrides["path.corner_radius_m"],
                    "setting": label,
                    "timestep_s": r["timestep_s"],
                    "ground_time_constant_s": r["ground_time_constant_s"],
                    "integrator": r["integrator"],
                    "status": r["status"],
                    "settled_rms_m": r["settled_rms_m"],
                    "max_m": r["max_m"],
                    "sim_time_s": r["sim_time_s"],
                    "cpu_s": r["cpu_s"],
                    "hinge_rms_diff_from_reference_m": diff,
                }
            )
    speeds = sorted({f["speed_mps"] for f in figures})
    radii = sorted({f["corner_radius_m"] for f in figures})
    for label, *_ in settings:
        print(f"\n{label}: hinge RMS distance from the reference [mm] (status when not ok)")
        print("radius  " + "  ".join(f"{v:>8g}" for v in speeds))
        for rad in radii:
            cells = []
            for v in speeds:
                f = next(
                    f
                    for f in figures
                    if f["setting"] == label and f["speed_mps"] == v and f["corner_radius_m"] == rad
                )
                mark = "" if f["status"] == "ok" else f["status"][0].upper()
                cells.append(f"{1e3 * f['hinge_rms_diff_from_reference_m']:>7.2f}{mark or ' '}")
            print(f"{rad:>5g} m " + "  ".join(cells))
    base = sum(f["cpu_s"] for f in figures if f["setting"] == settings[0][0]) / sum(
        f["sim_time_s"] for f in figures if f["setting"] == settings[0][0]
    )
    print(f"\ncost: CPU seconds per simulated second (against {settings[0][0]})")
    for label, *_ in settings:
        mine = [f for f in figures if f["setting"] == label]
        per = sum(f["cpu_s"] for f in mine) / sum(f["sim_time_s"] for f in mine)
        print(f"  {label:<28} {per:.4f}  ({per / base:.2f}x)")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
