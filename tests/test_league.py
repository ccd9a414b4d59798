"""The league (`trailersim compare`) and the survival maps of `trailersim batch`."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from trailersim.cli import main
from trailersim.runs.batch import run_batch
from trailersim.runs.league import league_runs, league_table
from trailersim.runs.single import run_engine
from trailersim.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]
KINDS = "vltm,lq_path,pursuit_lq"


@pytest.fixture
def inputs(tmp_path) -> list[Path]:
    """A short circle with pot noise (the seed matters), and a forward run the reversing controllers skip."""
    circle = tmp_path / "noisy_circle.toml"
    circle.write_text(
        f'base = "{ROOT / "scenarios" / "circle_r2.toml"}"\nseeds = 2\nengines = ["kinematic"]\n'
        '[set]\nduration_s = 4.0\n"sensors.pot_noise_deg" = 1.0\n'
    )
    forward = tmp_path / "forward.toml"
    forward.write_text(
        (ROOT / "scenarios" / "forward_segments.toml")
        .read_text()
        .replace("duration_s = ", "duration_s = 3.0 #")
    )
    return [circle, forward]


def test_the_league_runs_every_scenario_with_every_controller_on_the_same_seeds(tmp_path, inputs, capsys):
    out = tmp_path / "league"
    assert (
        main(
            ["compare", *map(str, inputs), "--controllers", KINDS, "--engine", "kinematic", "--out", str(out)]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "circle_r2" in printed and "unsupported" in printed
    results = pq.read_table(out / "results.parquet").to_pylist()
    circle = [r for r in results if r["scenario"] == "circle_r2"]
    assert len(circle) == 2 * 3  # 2 seeds × 3 controllers
    seeds = {
        k: sorted(r["seed"] for r in circle if r["swept.controller.kind"] == k) for k in KINDS.split(",")
    }
    assert seeds["vltm"] == seeds["lq_path"] == seeds["pursuit_lq"] and len(set(seeds["vltm"])) == 2
    # a row is the run itself: the same numbers as a direct run of that scenario, seed and controller
    row = next(r for r in circle if r["swept.controller.kind"] == "pursuit_lq")
    sc = load_scenario(
        ROOT / "scenarios" / "circle_r2.toml",
        {
            "duration_s": 4.0,
            "sensors.pot_noise_deg": 1.0,
            "seed": row["seed"],
            "controller.kind": "pursuit_lq",
        },
    )
    assert row["tracking.rms_m"] == run_engine(sc, "kinematic").summary["tracking"]["rms_m"]
    league = {(r["scenario"], r["controller"]): r for r in pq.read_table(out / "league.parquet").to_pylist()}
    assert len(league) == 2 * 3
    assert league[("forward", "vltm")]["status"] == "ok"
    for kind in ("lq_path", "pursuit_lq"):
        cell = league[("forward", kind)]
        assert cell["status"] == "unsupported" and "controller.direction" in cell["reason"]
    assert league[("circle_r2", "lq_path")]["runs"] == 2
    assert (out / "league.csv").read_text().count("\n") == 1 + 6
    assert (out / "league.png").stat().st_size > 10_000


def test_league_cells_aggregate_seeds_honestly():
    rows = [
        {
            "scenario": "s",
            "engine": "kinematic",
            "swept.controller.kind": "a",
            "status": "ok",
            "tracking.settled_rms_m": 1.0,
        },
        {
            "scenario": "s",
            "engine": "kinematic",
            "swept.controller.kind": "a",
            "status": "ok",
            "tracking.settled_rms_m": 3.0,
        },
        {
            "scenario": "s",
            "engine": "kinematic",
            "swept.controller.kind": "b",
            "status": "ok",
            "tracking.settled_rms_m": 0.5,
        },
        {
            "scenario": "s",
            "engine": "kinematic",
            "swept.controller.kind": "b",
            "status": "jackknife",
            "reason": "phi",
        },
        {
            "scenario": "s",
            "engine": "kinematic",
            "swept.controller.kind": "b",
            "status": "jackknife",
            "reason": "phi",
        },
    ]
    table = {r["controller"]: r for r in league_table(rows, ["b", "a"])}
    assert [r["controller"] for r in league_table(rows, ["b", "a"])] == ["b", "a"]  # the order asked
    assert table["a"]["status"] == "ok" and table["a"]["settled_rms_m"] == 2.0
    # one seed of three survived: the cell is the failure, its metric only from the survivor
    assert (table["b"]["status"], table["b"]["ok_runs"], table["b"]["runs"]) == ("jackknife", 1, 3)
    assert table["b"]["settled_rms_m"] == 0.5 and table["b"]["reason"] == "phi"


def test_a_controller_no_scenario_accepts_is_bad_input(tmp_path, inputs, capsys):
    forward = str(inputs[1])
    assert main(["compare", forward, "--controllers", "lq_path", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "controller.direction" in err and "Traceback" not in err
    assert main(["compare", forward, "--controllers", "vltm,nonsense", "--out", str(tmp_path / "o")]) == 2
    assert "controller.kind" in capsys.readouterr().err
    with pytest.raises(ScenarioError, match="twice"):
        league_runs([forward], ["vltm", "vltm"])
    assert not (tmp_path / "o").exists()  # nothing written before the inputs are known good


def test_batch_draws_a_survival_map_per_controller(tmp_path, capsys):
    sweep = tmp_path / "map.toml"
    sweep.write_text(
        f'base = "{ROOT / "scenarios" / "line_offset.toml"}"\nengines = ["kinematic"]\n'
        '[set]\nduration_s = 12.0\n"metrics.settle_after_s" = 6.0\n'
        '[grid]\n"controller.kind" = ["vltm", "lq_path"]\n'
        '"initial.lateral_offset_m" = [0.0, 1.5]\n"initial.heading_offset_rad" = [0.0, 0.3]\n'
    )
    out = tmp_path / "out"
    assert main(["batch", str(sweep), "--out", str(out), "--quiet"]) == 0
    assert {p.name for p in out.glob("map_*.png")} == {"map_vltm.png", "map_lq_path.png"}
    rows = pq.read_table(out / "results.parquet").to_pylist()
    # 1.5 m off the line is beyond lost_track_m: the map has failed cells to show
    assert {r["status"] for r in rows if r["swept.initial.lateral_offset_m"] == 1.5} == {"lost_track"}
    assert (
        main(["batch", str(sweep), "--out", str(out), "--quiet", "--map", "seed,initial.lateral_offset_m"])
        == 2
    )
    assert "not a swept key" in capsys.readouterr().err


def test_maps_and_metric_plots_draw_failed_grids_too(tmp_path):
    from trailersim.outputs.plots import plot_metric, plot_survival_maps

    rows = [
        {
            "engine": "physics",
            "swept.a": a,
            "swept.b": b,
            "status": "jackknife",
            "tracking.settled_rms_m": None,
        }
        for a in (1, 2)
        for b in (0.1, 0.2)
    ]
    assert [p.name for p in plot_survival_maps(tmp_path, rows, "a", "b")] == ["map.png"]
    assert plot_metric(tmp_path, rows, "tracking.settled_rms_m", "a").is_file()


def test_the_league_does_not_depend_on_the_number_of_workers(tmp_path, inputs):
    tables = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        args = ["compare", str(inputs[0]), "--controllers", "vltm,pursuit_lq", "--engine", "kinematic"]
        assert main([*args, "--workers", workers, "--out", str(out), "--quiet"]) == 0
        rows = pq.read_table(out / "league.parquet").to_pylist()
        tables.append([{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows])
    assert tables[0] == tables[1]


def test_a_league_runs_a_scenario_with_sensor_error_over_seeds_and_an_ideal_one_once(tmp_path):
    from trailersim.runs.sweep import derived_seeds

    noisy, ideal = tmp_path / "noisy.toml", tmp_path / "ideal.toml"
    noisy.write_text("duration_s = 1.0\nseed = 5\n[sensors]\npot_noise_deg = 1.0\n")
    ideal.write_text("duration_s = 1.0\n")
    league = league_runs([noisy, ideal], ["vltm", "lq_path"], engines=("kinematic",), seeds=3)
    by_file = {}
    for spec in league.specs:
        by_file.setdefault((spec.scenario.rsplit("/", 1)[-1], spec.overrides["controller.kind"]), []).append(
            spec
        )
    assert sorted(s.overrides["seed"] for s in by_file[("noisy.toml", "vltm")]) == sorted(derived_seeds(5, 3))
    assert (
        len(by_file[("ideal.toml", "vltm")]) == 1
        and "seed" not in by_file[("ideal.toml", "vltm")][0].overrides
    )
    rows = run_batch(league.specs, tmp_path / "out", workers=1).rows
    table = league_table(rows, league.controllers)
    cell = next(r for r in table if r["scenario"] == "noisy" and r["controller"] == "vltm")
    assert cell["runs"] == 3
