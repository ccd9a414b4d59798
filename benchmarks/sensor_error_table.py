"""The paper's sensor error, before and after the estimators: a table of what the default stack does.

For each scenario with sensor error it runs the control stack of version 0.1
(hitch observer, dead reckoning between fixes) and the default stack (hitch
Kalman filter, pose EKF) in both engines, and prints the settled ripple of
ω0 and v0, the sign changes of v0 once settled, the settled RMS hinge error,
and the fractions of steps the safety layer limited by speed and by rate.

    python benchmarks/sensor_error_table.py [--workers 2] [--duration S]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

STACKS = {
    "0.1 (observer + dead reckoning)": {"estimator.hitch": "observer", "estimator.pose": "dead_reckoning"},
    "default (kalman + ekf)": {},
}
SCENARIOS = (
    "scenarios/circle_pot_error.toml",
    "scenarios/rectangle_pot_error.toml",
    "scenarios/circle_coupler.toml",
)


def _run(job):
    from trailersim.runs.single import run_engine
    from trailersim.scenario import load_scenario

    scenario, stack, engine, duration = job
    overrides = dict(STACKS[stack])
    if duration:
        overrides |= {"duration_s": duration, "metrics.settle_after_s": duration / 2}
    s = run_engine(load_scenario(scenario, overrides), engine).summary
    return job, s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, help="override duration_s (default: each scenario's)")
    args = ap.parse_args()
    jobs = [(sc, st, e, args.duration) for sc in SCENARIOS for st in STACKS for e in ("kinematic", "physics")]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(_run, jobs))
    head = ["scenario", "stack", "engine", "status", "ω0 ripple [rad/s]", "v0 ripple [m/s]"]
    head += ["v0 sign changes", "settled RMS [mm]", "speed-limited", "rate-limited"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for (scenario, stack, engine, _), s in results:
        i, tr = s["inputs"], s["tracking"]
        name = scenario.rsplit("/", 1)[-1].removesuffix(".toml")
        cells = [name, stack, engine, s["status"], f"{i['w_ripple_radps']:.4f}", f"{i['v_ripple_mps']:.4f}"]
        cells += [str(i["v_sign_changes_settled"]), f"{1e3 * tr['settled_rms_m']:.1f}"]
        cells += [f"{i['speed_limited_fraction']:.0%}", f"{i['rate_limited_fraction']:.0%}"]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
