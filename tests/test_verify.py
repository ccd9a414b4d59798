"""``--verify``: a physics verdict checked against the same run at a finer step.

The solver's failure is the README's fast rectangle (0.79 m/s, the limits raised): at the 2 ms step the
physics engine jackknifes, at 0.5 ms (and the ground contact's time constant a quarter) it tracks within
millimetres, so its verdict does not hold. The body's failure is the ramp (the train's weight on the
slope): both steps jackknife at the same time, so it holds. The batch's ``verdict_holds`` is recomputed
here from the two runs' figures by the stated rule, written again.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from trailersim.cli import main
from trailersim.outputs import plots
from trailersim.runs import verify
from trailersim.runs.single import format_table, run_scenario
from trailersim.runs.sweep import RunSpec
from trailersim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
FAST = {  # the README's fast rectangle (why the engines part), at 0.3's fixed 2 ms step and 8 ms contact
    "physics.timestep_s": 0.002,
    "path.speed_mps": 0.79,
    "limits.v_max_mps": 2.0,
    "limits.w_max_radps": 2.0,
    "limits.dv_max_mps2": 1.0,
    "limits.dw_max_radps2": 1.0,
    "physics.floor_friction": 1.0,
}
SWEEP = """base = "{base}"
engines = ["physics"]
[set]
{fixed}
duration_s = 31.0
[grid]
"path.speed_mps" = [0.05, 0.79]
"limits.hitch_max_rad" = [1.2]
"""


@pytest.fixture(scope="module")
def verified_batch(tmp_path_factory) -> Path:
    """A slow and the fast rectangle in physics, every run verified (the fast one jackknifes at 29 s)."""
    folder = tmp_path_factory.mktemp("verified")
    fixed = "\n".join(f'"{k}" = {v}' for k, v in FAST.items() if k != "path.speed_mps")
    sweep = folder / "sweep.toml"
    sweep.write_text(SWEEP.format(base=ROOT / "scenarios" / "rectangle.toml", fixed=fixed))
    out = folder / "out"
    code = main(["batch", str(sweep), "--verify", "all", "--workers", "1", "--out", str(out), "--quiet"])
    assert code == 0
    return out


def _rows(out: Path) -> list[dict]:
    return pq.read_table(out / "results.parquet").to_pylist()


def test_the_solvers_failure_does_not_hold(verified_batch):
    fast = next(r for r in _rows(verified_batch) if r["swept.path.speed_mps"] == 0.79)
    assert fast["status"] == "jackknife"
    assert fast["verification.status"] == "ok"  # the fine run's, reported
    assert fast["verification.verdict_holds"] is False
    assert "status jackknife against ok" in fast["verification.disagrees"]
    assert fast["verification.timestep_s"] == pytest.approx(0.002 / 4)
    assert fast["verification.max_m"] < 0.05 < fast["tracking.max_m"]
    assert fast["verification.hinge_max_diff_m"] >= fast["verification.hinge_rms_diff_m"] > 0.01


def _agree(a, b, floor):  # the stated rule, written again
    if a is None or b is None or (isinstance(a, float) and math.isnan(a)):
        return (a is None or math.isnan(a)) and (b is None or math.isnan(b))
    return abs(a - b) <= max(floor, 0.25 * max(abs(a), abs(b)))


def test_verdict_holds_in_the_table_is_the_rule_on_the_two_runs(verified_batch):
    rows = _rows(verified_batch)
    assert len(rows) == 2 and all("verification.verdict_holds" in r for r in rows)
    for r in rows:
        longer = max(r["sim_time_s"], r["verification.sim_time_s"])
        expected = (
            r["status"] == r["verification.status"]
            and abs(r["sim_time_s"] - r["verification.sim_time_s"]) <= max(1.0, 0.25 * longer)
            and _agree(r["tracking.settled_rms_m"], r["verification.settled_rms_m"], 0.001)
            and _agree(r["tracking.max_m"], r["verification.max_m"], 0.005)
        )
        assert r["verification.verdict_holds"] is expected, r["run_id"]
    slow = next(r for r in rows if r["swept.path.speed_mps"] == 0.05)
    assert slow["status"] == "ok" and slow["verification.verdict_holds"] is True  # verified though ok


def test_the_report_counts_the_verdicts(verified_batch):
    assert main(["report", str(verified_batch)]) == 0
    page = (verified_batch / "report.html").read_text()
    assert "Physics verdicts checked at a finer step (<code>--verify</code>): 2, of which 1 held." in page


def test_the_bodys_failure_holds():
    sc = load_scenario(ROOT / "scenarios" / "ramp.toml")  # it jackknifes at 60 s of 280
    result = run_scenario(sc, ["physics"], verify="failures")
    summary = result.runs["physics"].summary
    check = summary["verification"]
    assert summary["status"] == check["status"] == "jackknife"
    ends = summary["sim_time_s"], check["sim_time_s"]  # on the slope both (60 and 70 s here)
    assert abs(ends[0] - ends[1]) <= 0.25 * max(ends)
    assert check["verdict_holds"] is True and check["disagrees"] == ""
    assert "the verdict holds" in format_table(result)


def test_the_finer_scenario_divides_the_step_and_the_ground_contact_only():
    """...and says so: its step's rule is ``verify``."""
    sc = load_scenario(ROOT / "scenarios" / "rectangle.toml")
    fine = verify.finer_scenario(sc)
    assert fine.physics.timestep_s == sc.physics.timestep_s / 4
    assert fine.physics.ground_time_constant_s == sc.physics.ground_time_constant_s / 4
    same = dataclasses.replace(fine.physics, timestep_s=sc.physics.timestep_s)
    assert dataclasses.replace(same, ground_time_constant_s=sc.physics.ground_time_constant_s) == sc.physics
    assert fine.step.rule == "verify" and fine.step.timestep_s == fine.physics.timestep_s
    assert dataclasses.replace(fine, physics=sc.physics, chosen_step=sc.chosen_step) == sc
    assert round(sc.controller.period_s / fine.physics.timestep_s) * fine.physics.timestep_s == pytest.approx(
        sc.controller.period_s
    )  # still a whole number of steps per control period


def _summary(status="ok", t=30.0, settled=0.002, largest=0.01):
    return {"status": status, "sim_time_s": t, "tracking": {"settled_rms_m": settled, "max_m": largest}}


@pytest.mark.parametrize(
    ("fine", "part"),
    [
        (_summary(), None),
        (_summary(settled=0.0029), None),  # within the 1 mm floor
        (_summary(largest=0.0124), None),  # within 25 %
        (_summary(status="jackknife"), "status ok against jackknife"),
        (_summary(t=20.0), "ended at 30.00 s against 20.00 s"),
        (_summary(settled=0.004), "settled RMS"),
        (_summary(largest=0.56), "largest error"),
        (_summary(settled=None), "settled RMS"),
    ],
)
def test_holds_names_what_parts(fine, part):
    parts = verify.holds(_summary(), fine)
    if part is None:
        assert parts == []
    else:
        assert len(parts) == 1 and part in parts[0]


def test_which_runs_are_verified():
    assert not verify.wanted(None, {"status": "jackknife"})
    assert verify.wanted("failures", {"status": "jackknife"})
    assert not verify.wanted("failures", {"status": "ok"})
    assert verify.wanted("all", {"status": "ok"})
    with pytest.raises(ValueError, match="verify"):
        verify.wanted("some", {"status": "ok"})


def test_a_verified_run_has_its_own_identity():
    spec = RunSpec(run_id="r", scenario="s.toml", overrides={}, fingerprint="f")
    assert spec.identity == RunSpec(run_id="r", scenario="s.toml", overrides={}, fingerprint="f").identity
    assert dataclasses.replace(spec, verify="failures").identity != spec.identity
    assert (
        dataclasses.replace(spec, verify="all").identity
        != dataclasses.replace(spec, verify="failures").identity
    )


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["run", "scenarios/circle_r2.toml", "--engine", "kinematic", "--verify"],
            "--engine kinematic runs none",
        ),
        (
            ["batch", "scenarios/circle_r2.toml", "--engine", "kinematic", "--verify"],
            "none of these runs physics",
        ),
        (
            [
                "compare",
                "scenarios/circle_r2.toml",
                "--controllers",
                "vltm",
                "--engine",
                "kinematic",
                "--verify",
            ],
            "none of these runs physics",
        ),
    ],
)
def test_verify_without_physics_is_refused(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_an_unknown_verify_mode_is_refused(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "scenarios/circle_r2.toml", "--verify", "some"])
    assert stop.value.code == 2
    assert "--verify" in capsys.readouterr().err


def test_maps_and_the_league_mark_cells_whose_verdict_did_not_hold(monkeypatch, tmp_path):
    drawn = []
    monkeypatch.setattr(plots, "_heatmap", lambda ax, values, marks, **kw: drawn.append(marks))

    def row(x, holds, status="jackknife"):
        r = {
            "engine": "physics",
            "status": status,
            "swept.a": x,
            "swept.b": 1,
            "tracking.settled_rms_m": 0.001,
        }
        if holds is not None:
            r["verification.verdict_holds"] = holds
        return r

    plots.plot_survival_maps(tmp_path, [row(0, False), row(1, True), row(2, None, "ok")], "a", "b")
    survival = drawn[0]
    assert survival == [["J*", "J", ""]]
    drawn.clear()
    cell = {"scenario": "s", "engine": "physics", "status": "jackknife", "settled_rms_m": None}
    table = [{**cell, "controller": "vltm", "verified": 2, "verdicts_held": 1}]
    table += [{**cell, "controller": "lq_path", "verified": 1, "verdicts_held": 1}]
    plots.plot_league(tmp_path, table, ["vltm", "lq_path"])
    assert drawn[0] == [["J*", "J"]]


def test_the_command_line_offers_the_modes_the_check_knows():
    from trailersim import cli

    assert cli.VERIFY_MODES == verify.MODES  # written twice so that --help need not import the engines
