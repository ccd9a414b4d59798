"""Why the engines part at speed: the fast rectangle in physics with one effect changed at a time.

The repository's rectangle reversed at 0.79 m/s (limits raised to 2 m/s, 2 rad/s, 1 m/s², 1 rad/s²,
floor friction 1), 60 s: the kinematic engine, then the physics engine at 0.3's fixed 2 ms step with an
8 ms ground contact, with the masses halved and doubled, swivel casters, more floor friction, a stiffer
ground contact, a finer timestep, both with a larger ``impratio``, MuJoCo's no-slip solver, a harder
contact impedance (``solimp``), driven wheels of twice the radius, MuJoCo's Euler and RK4 integrators and
the pyramidal friction cone, and last the steps ``"auto"`` takes (under a declared ``implicitfast``, and the
default: ``Euler`` on the finer rungs).
Prints each run's status, largest error and dynamics figures (the README's table).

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
COARSE = {"physics.timestep_s": 0.002}  # 0.3's fixed step (its contact: 8 ms)


def main() -> None:
    base = load_scenario(ROOT / "scenarios" / "rectangle.toml", {**FAST, **COARSE})
    auto = load_scenario(ROOT / "scenarios" / "rectangle.toml", FAST)
    implicit = load_scenario(
        ROOT / "scenarios" / "rectangle.toml", {**FAST, "physics.integrator": "implicitfast"}
    )
    p = base.physics
    kin = run_engine(base, "kinematic").summary
    print(f"kinematic: {kin['status']}, max error {1e3 * kin['tracking']['max_m']:.1f} mm")
    variants = [
        ("2 ms step, 8 ms ground contact", p, None),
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
        ("no-slip solver, 10 passes", dc.replace(p, noslip_iterations=10), None),
        ("contact impedance 0.99 (solimp)", dc.replace(p, ground_solimp=(0.99, 0.99, 0.001)), None),
        ("driven wheels 0.2 m", dc.replace(p, robot=dc.replace(p.robot, wheel_radius_m=0.2)), None),
        ("integrator Euler", dc.replace(p, integrator="Euler"), None),
        ("integrator RK4", dc.replace(p, integrator="RK4"), None),
        ("friction cone pyramidal", dc.replace(p, cone="pyramidal"), None),
        *(
            (
                f'"auto" ({label}): {sc.physics.integrator}, {1e3 * sc.physics.timestep_s:g} ms, '
                f"{1e3 * sc.physics.ground_time_constant_s:g} ms",
                sc.physics,
                None,
            )
            for label, sc in (("implicitfast declared", implicit), ("the default", auto))
        ),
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
