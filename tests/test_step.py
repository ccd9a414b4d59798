"""The physics step: ``physics.timestep_s = "auto"`` and its rule (:mod:`trailersim.mjcf.step`).

The rule is checked three ways: the ladder against what MuJoCo and the loop need (each step a divisor of
the control period, the contact's time constant at least two steps), the choice against a brute-force
search of the ladder, and the law itself against the physics engine: at 0.5 m/s the rule's step runs
within its tolerance of a run four times finer, where 0.3's fixed 2 ms step does not (and where the same
2 ms step under MuJoCo's explicit Euler integrator does: the creep is the implicit integrator's).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from trailersim.cli import main
from trailersim.mjcf import step as rule
from trailersim.outputs.summary import hinge_distances
from trailersim.runs.single import ScenarioResult, format_table, run_engine
from trailersim.scenario import ScenarioError, load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]
FAST = {  # the rectangle at 0.5 m/s on a 1.5 m corner, the limits raised (the speed map's cell)
    "path.speed_mps": 0.5,
    "path.corner_radius_m": 1.5,
    "limits.v_max_mps": 2.0,
    "limits.w_max_radps": 2.0,
    "limits.dv_max_mps2": 1.0,
    "limits.dw_max_radps2": 1.0,
    "physics.floor_friction": 1.0,
    "duration_s": 12.0,
}


@pytest.mark.parametrize("rate_hz", [50.0, 30.0, 7.0, 400.0, 7000.0, 10000.0])
def test_every_rung_divides_the_control_period_and_keeps_two_steps_of_contact(rate_hz):
    period = 1.0 / rate_hz
    ladder = rule.rungs(period)
    products = [dt * tc for dt, tc in ladder]
    assert products == sorted(products, reverse=True) and len(set(products)) == len(products)
    for dt, tc in ladder:
        k = period / dt
        assert abs(k - round(k)) < 1e-6 * k  # a whole number of steps per control period
        assert rule.FINEST_S * (1 - 1e-9) <= dt <= rule.COARSE_S[0]  # what a declared step may be
        assert tc >= 2.0 * dt * (1 - 1e-12)  # MuJoCo keeps a contact of at least two steps
    assert ladder[0][1] == max(rule.COARSE_S[1], 2 * ladder[0][0])  # 0.3's contact on the first rung
    assert ladder[-1][1] == pytest.approx(2 * ladder[-1][0])  # the finest has the least contact
    if rate_hz == 50.0:  # 0.3's default first, then halving, each with a contact of two steps
        assert ladder == [
            (0.002, 0.008),
            (0.001, 0.002),
            (0.0005, 0.001),
            (0.00025, 0.0005),
            (0.000125, 0.00025),
        ]


def _slow_choice(spin: float, period: float, integrator: str = "implicitfast") -> tuple[float, float, str]:
    """The rule written out: every step a period's divisor k = 1, 2, ... gives at or under 2 ms and at least
    0.1 ms, with 8 ms at the coarsest and two steps after, halving from 2 ms; the first within 2 mm by
    implicitfast's law (110 m · step · contact · spin²). With the "auto" integrator: the coarsest rung under
    implicitfast where that is within 2 mm, else the finer rungs under Euler by its law (0.1 mm + 75 mm ·
    step · spin; the coarsest rung with two steps of contact where there is no finer one)."""
    candidates, rung = [], 0.002
    while rung >= 1e-4:
        k = 1
        while period / k > rung + 1e-15:
            k += 1
        dt = period / k
        if dt >= 1e-4 - 1e-15:
            tc = max(0.008, 2 * dt) if not candidates else 2 * dt
            if not candidates or dt * tc < candidates[-1][0] * candidates[-1][1] * (1 - 1e-9):
                candidates.append((dt, tc))
        rung /= 2
    if integrator == "auto":
        dt, tc = candidates[0]
        if 110.0 * dt * tc * spin**2 <= 0.002:
            return dt, tc, "implicitfast"
        finer = candidates[1:] or [(dt, 2 * dt)]
        for dt, tc in finer:
            if 1e-4 + 0.075 * dt * spin <= 0.002:
                return dt, tc, "Euler"
        return (*finer[-1], "Euler")
    for dt, tc in candidates:
        if 110.0 * dt * tc * spin**2 <= 0.002:
            return dt, tc, integrator
    return (*candidates[-1], integrator)


@pytest.mark.parametrize("integrator", ["auto", "implicitfast"])
@pytest.mark.parametrize("spin", [0.0, 0.3, 1.0, 1.07, 1.08, 2.0, 5.0, 8.0, 12.0, 30.0, 60.0, 1e3])
@pytest.mark.parametrize("rate_hz", [50.0, 30.0, 10000.0])
def test_auto_takes_the_coarsest_rung_within_the_tolerance(spin, rate_hz, integrator):
    chosen = rule.auto_step(spin, 1.0 / rate_hz, integrator=integrator)
    dt, tc, kind = _slow_choice(spin, 1.0 / rate_hz, integrator)
    assert (chosen.timestep_s, chosen.ground_time_constant_s) == pytest.approx((dt, tc))
    assert chosen.integrator == kind
    law = 110.0 * dt * tc * spin**2 if kind == "implicitfast" else 1e-4 + 0.075 * dt * spin
    assert chosen.predicted_m == pytest.approx(law, rel=1e-12, abs=1e-18)
    assert chosen.within_tolerance == (law <= 0.002)


def test_the_repository_scenarios_at_their_speeds_keep_the_old_step_and_only_the_trucks_move():
    """0.05 m/s on 0.1 m wheels is within the tolerance at 2 ms / 8 ms: those runs are 0.3's, bit for bit."""
    moved = set()
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        sc = load_scenario(path)
        assert sc.step.rule == "auto" and sc.step.within_tolerance
        if (sc.physics.timestep_s, sc.physics.ground_time_constant_s) != (0.002, 0.008):
            moved.add(path.stem)
        assert (sc.physics.integrator == "implicitfast") == (path.stem not in moved)
    # the trucks: 1 m/s on 0.5 m wheels, 2 rad/s: Euler's first rung
    assert moved == {"truck_bay", "truck_figure_eight", "truck_tractor_only"}
    truck = load_scenario(ROOT / "scenarios" / "truck_bay.toml")
    assert (truck.physics.timestep_s, truck.physics.ground_time_constant_s) == (0.001, 0.002)
    assert truck.physics.integrator == "Euler" and truck.step.within_tolerance


def test_a_declared_step_or_contact_is_kept_and_bad_ones_refused():
    sc = scenario_from_dict({"physics": {"timestep_s": 0.002}})  # 0.3's step keeps 0.3's contact
    assert (sc.physics.timestep_s, sc.physics.ground_time_constant_s, sc.step.rule) == (
        0.002,
        0.008,
        "declared",
    )
    sc = scenario_from_dict({"physics": {"timestep_s": 0.0005}})  # a finer one gets two steps, as its rung
    assert (sc.physics.timestep_s, sc.physics.ground_time_constant_s) == (0.0005, 0.001)
    fast = {"path": {"speed_mps": 0.5}, "limits": {"v_max_mps": 2.0}}
    sc = scenario_from_dict({**fast, "physics": {"ground_time_constant_s": 0.02}})  # "auto" steps under it
    assert sc.step.rule == "auto" and sc.physics.ground_time_constant_s == 0.02
    assert sc.physics.timestep_s == pytest.approx(0.000125) and not sc.step.within_tolerance  # the finest
    sc = scenario_from_dict({"physics": {"ground_time_constant_s": 0.003}})  # a contact a 1 ms step takes
    assert (sc.physics.timestep_s, sc.physics.ground_time_constant_s) == (0.001, 0.003)
    words = r'physics\.timestep_s: expected a number >= 0\.0001 and <= 0\.1 or "auto", got '
    for bad in ("fine", True, [0.001]):
        with pytest.raises(ScenarioError, match=words):
            scenario_from_dict({"physics": {"timestep_s": bad}})
    with pytest.raises(
        ScenarioError, match=r"physics\.ground_time_constant_s: expected at least two timesteps"
    ):
        scenario_from_dict({"physics": {"timestep_s": 0.001, "ground_time_constant_s": 0.0015}})
    with pytest.raises(ScenarioError, match=r"expected at least two of the finest timesteps, 0\.0002 s"):
        scenario_from_dict({"physics": {"ground_time_constant_s": 0.00015}})
    sc = scenario_from_dict({**fast, "physics": {"timestep_s": 0.001}})  # a declared step: implicitfast
    assert sc.physics.integrator == "implicitfast" and sc.step.rule == "declared"
    euler = scenario_from_dict({**fast, "physics": {"integrator": "Euler", "timestep_s": 0.002}})
    assert (
        euler.step.integrator == "Euler" and euler.step.within_tolerance is None
    )  # Euler's law is measured with a contact of two steps
    assert euler.step.figures()["predicted_distance_m"] is None and rule.warning(euler.step, 0.02) is None
    short = scenario_from_dict(
        {**fast, "duration_s": 0.2, "physics": {"integrator": "Euler", "timestep_s": 0.002}}
    )
    printed = format_table(
        ScenarioResult(scenario=short, runs={"physics": run_engine(short, "physics")}, summary={})
    )
    assert "step 2 ms, ground contact 8 ms, Euler (declared; no law measured for this integrator" in printed


def test_check_names_the_step_and_warns_of_a_declared_one_coarser_than_the_rule(tmp_path, capsys):
    rectangle = (ROOT / "scenarios" / "rectangle.toml").read_text(encoding="utf-8")
    fast = tmp_path / "fast.toml"
    fast.write_text(
        rectangle.replace("speed_mps = 0.05", "speed_mps = 0.5") + "\n[limits]\nv_max_mps = 2.0\n"
    )
    assert main(["check", str(fast)]) == 0
    out = capsys.readouterr()
    assert "physics step 1 ms, ground contact 2 ms (auto, Euler)" in out.out and "warning" not in out.err
    fast.write_text(fast.read_text(encoding="utf-8") + "\n[physics]\ntimestep_s = 0.002\n")  # implicitfast
    assert main(["check", str(fast)]) == 0
    err = capsys.readouterr().err
    assert (
        "warning: physics.timestep_s: 2 ms with the ground contact at 8 ms is coarser than the rule's 0.5 ms"
        in err
    )
    assert f"against {1e3 * rule.TOLERANCE_M:g} mm" in err
    finest = fast.read_text(encoding="utf-8").replace("timestep_s = 0.002", "ground_time_constant_s = 0.05")
    fast.write_text(finest)  # "auto" under a soft declared contact: over the tolerance at its finest
    assert main(["check", str(fast)]) == 0
    assert 'warning: physics.timestep_s: "auto" takes its finest, 0.125 ms' in capsys.readouterr().err


def test_the_rule_s_step_is_within_its_tolerance_of_a_finer_run_where_the_old_step_is_not():
    """0.5 m/s: the rule's Euler at 1 ms and its implicitfast at 0.5 ms (a declared implicitfast) are within
    2 mm of a converged run (implicitfast at 0.125 ms with 0.25 ms), 0.3's fixed step is not."""
    rectangle = ROOT / "scenarios" / "rectangle.toml"
    auto = load_scenario(rectangle, FAST)
    assert (auto.physics.integrator, auto.physics.timestep_s) == ("Euler", 0.001)
    coarse = load_scenario(rectangle, {**FAST, "physics.timestep_s": 0.002})
    assert auto.step.timestep_s < coarse.step.timestep_s and not coarse.step.within_tolerance
    implicit = load_scenario(rectangle, {**FAST, "physics.integrator": "implicitfast"})
    assert (implicit.physics.timestep_s, implicit.step.rule) == (0.0005, "auto")
    converged = load_scenario(
        rectangle, {**FAST, "physics.timestep_s": 0.000125, "physics.integrator": "implicitfast"}
    )
    assert converged.physics.ground_time_constant_s == 0.00025
    reference = run_engine(converged, "physics").trace
    euler = load_scenario(rectangle, {**FAST, "physics.timestep_s": 0.002, "physics.integrator": "Euler"})
    assert euler.physics.integrator == "Euler"
    runs = {sc.step.rule: run_engine(sc, "physics") for sc in (auto, coarse)}
    runs["euler"] = run_engine(euler, "physics")
    runs["implicitfast"] = run_engine(implicit, "physics")
    distance = {k: math.sqrt(np.mean(hinge_distances(r.trace, reference) ** 2)) for k, r in runs.items()}
    assert distance["auto"] <= rule.TOLERANCE_M < distance["declared"]
    assert distance["implicitfast"] <= rule.TOLERANCE_M and distance["auto"] <= auto.step.predicted_m
    # the creep is implicitfast's: explicit Euler at the coarse step is as close as the rule's fine one
    assert distance["euler"] <= rule.TOLERANCE_M
    assert distance["declared"] <= coarse.step.predicted_m  # and under what the law predicts for it here
    printed = format_table(ScenarioResult(scenario=auto, runs={"physics": runs["auto"]}, summary={}))
    assert f"step {1e3 * auto.physics.timestep_s:g} ms, ground contact" in printed and "(auto;" in printed
    block = runs["auto"].summary["physics_step"]
    assert block["timestep_s"] == auto.physics.timestep_s and block["rule"] == "auto"
    assert block["within_tolerance"] is True and block["tolerance_m"] == rule.TOLERANCE_M


def test_the_published_convergence_measurement_bears_the_rule_out():
    """``benchmarks/convergence.json`` (VLTM's speed map, 100 s per cell, against 0.125 ms / 0.25 ms): on
    every cell the rule's step is the one the rule gives now and within its tolerance, and at every rung
    the rule takes for a cell the measured distance is within what :data:`CREEP_M` predicts."""
    figures = json.loads((ROOT / "benchmarks" / "convergence.json").read_text(encoding="utf-8"))
    cells = {(f["speed_mps"], f["corner_radius_m"]) for f in figures}
    assert len(cells) == 18
    for speed, radius in cells:
        rows = [f for f in figures if (f["speed_mps"], f["corner_radius_m"]) == (speed, radius)]
        auto = next(f for f in rows if f["setting"].startswith('"auto"'))
        spin = speed / 0.1  # the PSR2's driven wheels
        chosen = rule.auto_step(spin, 0.02)
        assert (auto["timestep_s"], auto["ground_time_constant_s"]) == pytest.approx(
            (chosen.timestep_s, chosen.ground_time_constant_s)
        )
        assert auto["integrator"] == chosen.integrator
        assert auto["status"] == "ok" and auto["hinge_rms_diff_from_reference_m"] <= rule.TOLERANCE_M
        for f in rows:
            taken = f["integrator"] == chosen.integrator and (
                f["timestep_s"],
                f["ground_time_constant_s"],
            ) == pytest.approx((chosen.timestep_s, chosen.ground_time_constant_s))
            if taken:
                assert f["hinge_rms_diff_from_reference_m"] <= chosen.predicted_m


def test_check_says_when_the_rule_predicts_beyond_the_spins_it_was_measured_at(tmp_path, capsys):
    """The laws were fit up to 12 rad/s (1.2 m/s on the PSR2's 0.1 m wheels): at 4 m/s the step is within
    its predicted tolerance, and ``check`` says the prediction is an extrapolation; at 1.2 m/s it does not."""
    line = '[path]\nkind = "line"\nstart = [0.0, 0.0]\nheading_rad = 0.0\nlength_m = 10.0\nspeed_mps = {v}\n'
    for speed, warned in ((4.0, True), (1.2, False)):
        f = tmp_path / f"line_{speed:g}.toml"
        f.write_text("duration_s = 10.0\n" + line.format(v=speed) + "[limits]\nv_max_mps = 5.0\n")
        assert main(["check", str(f)]) == 0
        err = capsys.readouterr().err
        assert ("beyond the 12 rad/s the step's law was measured at" in err) == warned, err
        sc = load_scenario(f)
        assert sc.step.within_tolerance and sc.physics.integrator == "Euler"
