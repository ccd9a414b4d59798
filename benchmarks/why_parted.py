"""Why the engines part at speed: the fast rectangle in physics with one effect changed at a time.

The repository's rectangle reversed at 0.79 m/s (limits raised to 2 m/s, 2 rad/s, 1 m/s², 1 rad/s²,
floor friction 1), 60 s: the kinematic engine, then the physics engine as declared, with the masses
halved and doubled, swivel casters, more floor friction, a stiffer ground contact (its time constant
is ``ModelParams.ground_time_constant_s``, not a scenario key: set here for the experiment), a finer
timestep, and the last two with a larger ``impratio``. Prints each run's status, largest error and
dynamics figures (the README's table).

    python benchmarks/why_parted.py
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

from trailersim.runs.single import run_engine
from trailersim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
FAST = {
    "path.speed_mps": 0.79,
    "limits.v_max_mps": 2.0,
    "limits.w_max_radps": 2.0,
    "limits.dv_max_mps2": 1.0,
    "limits.dw_max_radps2": 1.0,
    "physics.floor_friction": 1.0,
    "duration_s": 60.0,
}


def main() -> None:
    base = load_scenario(ROOT / "scenarios" / "rectangle.toml", FAST)
    p = base.physics
    kin = run_engine(base, "kinematic").summary
    print(f"kinematic: {kin['status']}, max error {1e3 * kin['tracking']['max_m']:.1f} mm")
    variants = [
        ("as declared", p, None),
        (
            "masses halved",
            dc.replace(
                p, robot=dc.replace(p.robot, mass_kg=30.0), trailer=dc.replace(p.trailer, mass_kg=6.0)
            ),
            None,
        ),
        (
            "masses doubled",
            dc.replace(
                p, robot=dc.replace(p.robot, mass_kg=120.0), trailer=dc.replace(p.trailer, mass_kg=24.0)
            ),
            None,
        ),
        ("swivel casters", dc.replace(p, caster="swivel"), None),
        ("floor friction 3", dc.replace(p, floor_friction=3.0), None),
        ("ground contact 2 ms", p, 0.002),
        ("timestep 0.5 ms", dc.replace(p, timestep_s=0.0005), None),
        ("both, and impratio 100", dc.replace(p, timestep_s=0.0005, impratio=100.0), 0.002),
    ]
    for name, params, solref in variants:
        if solref:
            params = dc.replace(params, ground_time_constant_s=solref)
        s = run_engine(dc.replace(base, physics=params), "physics").summary
        d = s["dynamics"]
        print(
            f"{name}: {s['status']}, max error {1e3 * s['tracking']['max_m']:.1f} mm, "
            f"v0 error RMS {1e3 * d['v0_tracking_rms_mps']:.1f} mm/s, "
            f"w0 error RMS {1e3 * d['w0_tracking_rms_radps']:.1f} mrad/s, "
            f"torque at bound {d['torque_saturated_fraction']:.0%}, "
            f"wheel slip RMS {1e3 * max(s['slip']['wheel_slip_rms_mps'].values()):.1f} mm/s, "
            f"axle sideways max {1e3 * max(s['slip']['axle_lateral_max_mps'].values()):.1f} mm/s",
            flush=True,
        )


if __name__ == "__main__":
    main()
