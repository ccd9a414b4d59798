"""The benchmark: suites whose tasks are feasible by construction, dock tasks a witness docks, outcomes and
a scorecard recomputed from its rows by an obvious slow implementation, the Wilson interval at known
points, the same scorecard whatever the workers, and user code scored through the same path."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from trailersim.bench.outcomes import OUTCOMES, outcome
from trailersim.bench.scorecard import scorecard, wilson
from trailersim.bench.suites import SUITES_DIR, VEHICLES, generate, read_suite
from trailersim.bench.tasks import Goal, Task
from trailersim.build import plan
from trailersim.cli import main
from trailersim.outputs.tables import flatten
from trailersim.runs.single import run_scenario
from trailersim.runs.verify import holds
from trailersim.scenario import ScenarioError, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634), (10, 10, 0.7225, 1.0), (81, 100, 0.7222, 0.8749)],
)
def test_the_wilson_interval_at_known_points(k, n, low, high):
    lo, hi = wilson(k, n)
    assert (lo, hi) == pytest.approx((low, high), abs=5e-5)


def _steady(rear, front, radius, link):
    """The steady circle written out (the tracked point on ``radius``): the axles' radii r_n..r_0 and the
    hitch angles, r_{i-1}² = r_i² + F_i² − R_{i-1}², |φ_i| = atan(R_{i-1}/r_{i-1}) + atan(F_i/r_i)."""
    n = len(front)
    r = [0.0] * (n + 1)
    r[n] = math.sqrt(radius**2 - link**2)
    for i in range(n, 0, -1):
        r[i - 1] = math.sqrt(r[i] ** 2 + front[i - 1] ** 2 - rear[i - 1] ** 2)
    return r, [math.atan(rear[i - 1] / r[i - 1]) + math.atan(front[i - 1] / r[i]) for i in range(1, n + 1)]


@pytest.mark.parametrize("name", ["tracks", "tracks_hard"])
def test_every_track_arc_is_feasible_with_the_stated_margin(name):
    suite = read_suite(SUITES_DIR / f"{name}.toml")
    assert suite.kind == "tracks"
    margin, (fewest, most) = suite.knobs["margin"], suite.knobs["arcs"]
    tasks = generate(suite, 10)
    assert {t.vehicle for t in tasks} == {"psr2", "car"} and len(tasks) == 20
    for task in tasks:
        sc = scenario_from_dict(task.scenario)  # a valid scenario, feasible at check
        rear, front = sc.vehicle.hitch_rear_m, sc.vehicle.hitch_front_m
        car = task.scenario["vehicle"].get("robot", {})
        arcs = [s for s in task.scenario["path"]["segments"] if "arc_radius_m" in s]
        assert fewest <= len(arcs) <= most
        for arc in arcs:
            radii, phi = _steady(rear, front, arc["arc_radius_m"], rear[-1])
            assert max(phi) <= sc.limits.hitch_max_rad / margin
            if car:
                assert radii[0] >= margin * car["wheelbase_m"] / math.tan(car["steer_max_rad"])


def test_a_suites_first_tasks_do_not_depend_on_how_many_are_drawn():
    suite = read_suite(SUITES_DIR / "recover.toml")
    few, more = generate(suite, 2), generate(suite, 4)
    assert [t.scenario for t in few] == [t.scenario for t in more if int(t.name[-3:]) < 2]
    assert suite.id_of(few) != suite.id_of(more)  # the id says which tasks were drawn


def test_every_dock_task_is_docked_by_the_witness_between_its_walls(tmp_path):
    """The generator's own witness (VLTM, kinematic) reaches the bay's pose through the walls placed for it,
    run again here from the written-out task file."""
    from trailersim.runs.single import run_scenario
    from trailersim.scenario import load_scenario

    suite = read_suite(SUITES_DIR / "dock.toml")
    for task in generate(suite, 1):
        assert len(task.scenario["world"]["walls"]) == 3 and task.goal.kind == "pose"
        path = tmp_path / f"{task.name}.toml"
        import tomli_w

        path.write_text(tomli_w.dumps(task.scenario))
        sc = load_scenario(path, {"controller.kind": "vltm"})
        run = run_scenario(sc, ["kinematic"]).runs["kinematic"]
        assert run.summary["status"] == "ok", run.summary["reason"]
        x, y, heading = (run.summary["final"][k] for k in ("x_m", "y_m", "heading_rad"))
        gx, gy, gh = task.goal.pose
        assert math.hypot(x - gx, y - gy) < 0.15 and abs(math.remainder(heading - gh, 2 * math.pi)) < 0.1
        assert run.summary["clearance"]["min_m"] > 0.0


def _row(name, controller, engine, status, final=0.01, end=100.0, rms=0.002, largest=0.01):
    return {
        "scenario": name,
        "swept.controller.kind": controller,
        "engine": engine,
        "status": status,
        "tracking.final_m": final,
        "final.path_end_s": end,
        "tracking.settled_rms_m": rms,
        "tracking.max_m": largest,
    }


def test_outcomes_follow_the_status_and_the_goal():
    end = Goal("end", error_m=0.05)
    assert outcome(_row("t", "vltm", "kinematic", "ok"), end) == "goal"
    assert outcome(_row("t", "vltm", "kinematic", "ok", final=0.06), end) == "timeout"
    assert outcome(_row("t", "vltm", "kinematic", "ok", end=None), end) == "timeout"
    assert outcome(_row("t", "vltm", "kinematic", "stalled"), end) == "timeout"
    for status in ("jackknife", "collision", "lost_track"):
        assert outcome(_row("t", "vltm", "kinematic", status), end) == status
    for status in ("diverged", "error", "unsupported"):
        assert outcome(_row("t", "vltm", "kinematic", status), end) == "error"
    bay = Goal("pose", pose=(1.0, 2.0, math.pi - 0.01), position_m=0.15, heading_rad=0.1)
    at = {"status": "ok", "final.x_m": 1.1, "final.y_m": 2.0, "final.heading_rad": -math.pi + 0.05}
    assert outcome(at, bay) == "goal"  # the heading wraps
    assert outcome({**at, "final.x_m": 1.2}, bay) == "timeout"


def test_the_scorecard_names_the_physics_step_rule_which_moves_with_any_of_its_constants(monkeypatch):
    """Suite ids name the tasks, not the physics defaults: the scorecard's ``physics_step_rule`` does, and
    it changes when any constant the default step rule chooses by changes."""
    from trailersim.bench.scorecard import markdown
    from trailersim.mjcf import step

    card = scorecard([{"name": "s", "id": "s-v1-0", "kind": "tracks", "tasks": 0, "vehicles": []}], [], {})
    assert card["physics_step_rule"] == step.rule_id() and card["physics_step_rule"] in markdown(card)
    seen = {step.rule_id()}
    for name, value in (("EULER_CREEP_M", 0.08), ("TOLERANCE_M", 0.001), ("COARSE_S", (0.001, 0.008))):
        with monkeypatch.context() as m:
            m.setattr(step, name, value)
            seen.add(step.rule_id())
    assert len(seen) == 4 and step.rule_id() == card["physics_step_rule"]


def test_the_scorecard_equals_a_recomputation_from_its_rows():
    rng = np.random.default_rng(5)
    tasks = {
        f"s_psr2_{k:03d}": ("s", Task(f"s_psr2_{k:03d}", "psr2", {}, Goal("end", error_m=0.05)))
        for k in range(30)
    }
    statuses = ["ok", "ok", "ok", "jackknife", "collision", "lost_track", "stalled", "error"]
    rows = []
    for name in tasks:
        for controller in ("a", "b"):
            for engine in ("kinematic", "physics"):
                rows.append(
                    _row(
                        name,
                        controller,
                        engine,
                        str(rng.choice(statuses)),
                        final=float(rng.uniform(0, 0.08)),
                        rms=float(rng.uniform(0, 0.01)),
                        largest=float(rng.uniform(0, 0.1)),
                        end=float(rng.uniform(50, 150)),
                    )
                )
    rows.append(_row("not_a_task", "a", "kinematic", "ok"))
    card = scorecard([{"name": "s"}], rows, tasks)
    assert len(card["cells"]) == 4
    for cell in card["cells"]:
        mine = [
            r
            for r in rows
            if r["scenario"] in tasks
            and (r["swept.controller.kind"], r["engine"]) == (cell["controller"], cell["engine"])
        ]
        goal = [r for r in mine if r["status"] == "ok" and r["tracking.final_m"] <= 0.05]
        assert cell["tasks"] == len(mine) == 30 and cell["goals"] == len(goal)
        assert cell["success_rate"] == len(goal) / 30
        assert (cell["success_ci95_low"], cell["success_ci95_high"]) == wilson(len(goal), 30)
        assert sum(cell[f"share_{o}"] for o in OUTCOMES) == pytest.approx(1.0)
        ended = sorted(r["tracking.settled_rms_m"] for r in mine if r["status"] == "ok")
        assert cell["settled_rms_median_m"] == pytest.approx(float(np.median(ended)))
        assert cell["time_to_goal_median_s"] == pytest.approx(
            float(np.median([r["final.path_end_s"] for r in goal]))
        )
    for gap in card["gaps"]:
        kin = {
            r["scenario"]: r
            for r in rows
            if r["scenario"] in tasks
            and r["swept.controller.kind"] == gap["controller"]
            and r["engine"] == "kinematic"
        }
        phy = {
            r["scenario"]: r
            for r in rows
            if r["scenario"] in tasks
            and r["swept.controller.kind"] == gap["controller"]
            and r["engine"] == "physics"
        }

        def ok(r):
            return r["status"] == "ok" and r["tracking.final_m"] <= 0.05

        only = sorted(t for t in tasks if ok(kin[t]) and not ok(phy[t]))
        assert gap["fail_only_on_body"] == only
        assert gap["physics_minus_kinematic"] == pytest.approx(
            (sum(map(ok, phy.values())) - sum(map(ok, kin.values()))) / 30
        )


SMALL = """suite = "recover"
version = 1
seed = 7
tasks = 2
vehicles = ["psr2"]

[knobs]
line_m = 2.0
speed_mps = [0.1, 0.1]
"""


def _bench(suite: Path, out: Path, controllers: str, *extra: str) -> dict:
    args = ["bench", str(suite), "--engine", "kinematic", "--controllers", controllers, "--out", str(out)]
    assert main([*args, *extra, "--quiet"]) == 0
    return json.loads((out / "scorecard.json").read_text())


def test_a_bench_gives_the_same_scorecard_with_one_and_two_workers(tmp_path):
    suite = tmp_path / "small.toml"
    suite.write_text(SMALL)
    one = _bench(suite, tmp_path / "w1", "vltm,lq_path", "--workers", "1")
    two = _bench(suite, tmp_path / "w2", "vltm,lq_path", "--workers", "2", "--report")
    assert one == two
    page = (tmp_path / "w2" / "report.html").read_text()
    assert one["suites"][0]["id"] in page and 'id="scorecard_0"' in page and 'data-kind="bench"' in page
    assert (tmp_path / "w1" / "tasks" / "small" / "small_psr2_000.toml").is_file()
    assert {c["controller"] for c in one["cells"]} == {"vltm", "lq_path"}
    assert all(c["tasks"] == 2 for c in one["cells"]) and one["suites"][0]["id"].startswith("small-v1-")


def test_user_code_scores_through_the_same_path(tmp_path):
    suite = tmp_path / "small.toml"
    suite.write_text(SMALL)
    user = f"{ROOT / 'examples' / 'pure_pursuit.py'}:make"
    card = _bench(suite, tmp_path / "out", user, "--tasks", "1", "--workers", "1")
    (cell,) = card["cells"]
    assert cell["controller"] == user and cell["tasks"] == 1 and cell["share_error"] == 0.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (SMALL.replace('"recover"', '"parking"'), "suite: expected one of tracks, dock, recover, sensing"),
        (SMALL.replace("line_m = 2.0", "line_m = -1.0"), "knobs.line_m: expected a number > 0"),
        (SMALL.replace("line_m = 2.0", "radius_m = [1, 2]"), "knobs.radius_m: expected one of"),
        (SMALL.replace('["psr2"]', '["truck"]'), "vehicles: expected a non-empty list of psr2, car"),
        (SMALL.replace("tasks = 2", "tasks = 0"), "tasks: expected an integer from 1"),
        (SMALL + "extra = 1\n", "extra: expected one of"),
    ],
)
def test_a_bad_suite_file_is_refused_naming_the_file_and_the_key(tmp_path, capsys, text, message):
    suite = tmp_path / "bad.toml"
    suite.write_text(text)
    with pytest.raises(ScenarioError, match=message):
        read_suite(suite)
    assert main(["bench", str(suite), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert str(suite) in capsys.readouterr().err and not (tmp_path / "out" / "scorecard.json").exists()


def test_an_unknown_suite_name_lists_the_repositorys_suites(capsys, tmp_path):
    assert main(["bench", "parking", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "parking: no such suite" in err and "dock, recover, sensing, tracks" in err


def test_the_suites_vehicles_are_valid_scenarios():
    for name, tables in VEHICLES.items():
        assert scenario_from_dict(tables).vehicle.trailers == (3 if name == "psr2" else 2)


def test_a_bad_controller_is_refused_and_leaves_no_task_files(tmp_path, capsys):
    suite = tmp_path / "small.toml"
    suite.write_text(SMALL)
    out = tmp_path / "out"
    assert (
        main(["bench", str(suite), "--controllers", "vltm,no_such_controller", "--out", str(out), "--quiet"])
        == 2
    )
    assert "--controllers: expected a built-in controller" in capsys.readouterr().err
    assert not [p for p in out.rglob("*") if p.is_file()]


def _line(**metrics) -> dict:
    """One trailer backed 1.5 m down a line at 0.1 m/s, with 15 s to spare."""
    return {
        "duration_s": 30.0,
        "vehicle": {"trailers": 1},
        "path": {"kind": "line", "start": [0.0, 0.0], "heading_rad": 0.0, "length_m": 1.5, "speed_mps": 0.1},
        "metrics": metrics,
    }


@pytest.mark.parametrize(("engine", "goal"), [("kinematic", 1e-5), ("physics", 5e-5)])
def test_a_run_stops_at_its_goal_and_is_until_then_the_run_that_goes_on(engine, goal):
    # goals finer than the tracked point's error when the reference arrives (14 µm on paper, 0.13 mm on
    # the body), so that both conditions decide
    full = run_scenario(scenario_from_dict(_line()), [engine]).runs[engine]
    run = run_scenario(scenario_from_dict(_line(stop_at_goal_m=goal)), [engine]).runs[engine]
    trace, stopped = full.trace, run.trace
    # the first row at which the reference stands on the path's end and the hinge is within the goal
    ref = np.column_stack([trace.column("ref_x"), trace.column("ref_y")])
    at_end = np.hypot(*(ref - [1.5, 0.0]).T) < 1e-6  # (the reference slows to the end: within a µm)
    arrival = int(np.flatnonzero(at_end)[0])
    first = int(np.flatnonzero(at_end & (trace.column("err_m") <= goal))[0])
    assert arrival < first < len(trace.data) - 100  # met after the reference arrived, over a second early
    assert stopped.status.value == "ok" and trace.status.value == "ok"
    assert len(stopped.data) == first + 1
    np.testing.assert_array_equal(stopped.data, trace.data[: first + 1])  # until then, bit for bit
    assert "metrics.stop_at_goal_m" in stopped.reason
    assert run.summary["final"]["stopped_at_goal"] and not full.summary["final"]["stopped_at_goal"]
    assert (
        run.summary["final"]["path_end_s"]
        == full.summary["final"]["path_end_s"]
        == trace.column("t")[arrival]
    )
    rows = []
    for summary in (run.summary, full.summary):
        rows.append({})
        flatten("", summary, rows[-1])
    # the bench's outcome from the summaries as the batch tables have them: a goal either way here
    assert [outcome(row, Goal("end", error_m=goal)) for row in rows] == ["goal", "goal"]
    # a goal the run never meets: the same run to its end, a timeout
    never = run_scenario(scenario_from_dict(_line(stop_at_goal_m=1e-12)), [engine]).runs[engine]
    np.testing.assert_array_equal(never.trace.data, trace.data)
    flat: dict = {}
    flatten("", never.summary, flat)
    assert (
        outcome(flat, Goal("end", error_m=1e-12)) == "timeout"
        and not never.summary["final"]["stopped_at_goal"]
    )


def test_a_verdict_does_not_hold_where_one_run_stopped_at_its_goal_and_the_other_did_not():
    summary = (
        run_scenario(scenario_from_dict(_line(stop_at_goal_m=0.001)), ["kinematic"]).runs["kinematic"].summary
    )
    missed = json.loads(json.dumps(summary))
    missed["final"]["stopped_at_goal"] = False
    assert holds(summary, summary) == []
    assert any("goal" in part for part in holds(summary, missed))


def test_the_summary_finds_the_end_of_a_path_that_ends_where_it_starts():
    """A closed loop of segments declared open (a figure-eight's shape): at its end at the first row too."""
    loop = {"kind": "segments", "start": [0.0, 0.0], "heading_rad": 0.0, "speed_mps": 0.1}
    loop["segments"] = [{"arc_radius_m": 1.5, "arc_angle_rad": 2 * math.pi}]
    data = {"duration_s": 120.0, "vehicle": {"trailers": 1}, "path": loop}
    trace = run_scenario(scenario_from_dict(data), ["kinematic"]).runs["kinematic"]
    t = trace.trace.column("t")
    ref = np.column_stack([trace.trace.column("ref_x"), trace.trace.column("ref_y")])
    away = np.flatnonzero(np.hypot(*ref.T) >= 1e-6)
    assert away.size and away[0] == 1  # it leaves its start (and end) at once
    assert trace.summary["final"]["path_end_s"] == t[away[-1] + 1] > 0.9 * 2 * math.pi * 1.5 / 0.1


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"path": {"kind": "circle"}}, r"metrics\.stop_at_goal_m.*closed path"),
        (
            {"path": {"kind": "polyline", "points": [[0, 0], [3, 0], [3, 3]], "closed": True}},
            r"metrics\.stop_at_goal_m.*closed path",
        ),
        (
            {"path": {"kind": "line"}, "metrics": {"lost_track_m": 0.5}},
            r"metrics\.stop_at_goal_m.*lost_track_m",
        ),
    ],
)
def test_a_goal_that_cannot_stop_a_run_is_refused_naming_the_key(data, message):
    data = json.loads(json.dumps(data))
    data.setdefault("metrics", {})["stop_at_goal_m"] = 0.5
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict(data)


def test_an_environment_refuses_a_run_that_would_stop_at_its_goal():
    import gymnasium

    import trailersim.envs

    with pytest.raises(ValueError, match=r"metrics\.stop_at_goal_m"):
        gymnasium.make(trailersim.envs.ENV_ID_V1, scenario=_line(stop_at_goal_m=0.01))


def test_every_task_with_a_goal_at_the_end_stops_there_and_settles_over_the_drives_second_half():
    for name in ("tracks", "tracks_hard", "recover", "sensing", "dock"):
        for task in generate(read_suite(SUITES_DIR / f"{name}.toml"), 2):
            sc = scenario_from_dict(task.scenario)
            if task.goal.kind == "pose":  # the dock's goal is a pose: it runs its time
                assert sc.metrics.stop_at_goal_m is None and name == "dock"
                continue
            assert sc.metrics.stop_at_goal_m == task.goal.error_m and name != "dock"
            drive = sc.path.length / task.scenario["path"]["speed_mps"]
            if (
                name != "recover"
            ):  # a track's reference is planned slower through its arcs: its time is the plan's
                drive = max(drive, plan(sc).planned_duration_s)
            assert sc.metrics.settle_after_s == pytest.approx(drive / 2, abs=0.05)
            assert sc.duration_s >= 1.25 * drive  # time for the planned reference to finish, with a margin
