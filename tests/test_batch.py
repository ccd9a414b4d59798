"""Batches and sweeps: rows against direct runs, worker-count independence, failures, resume, Ray."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from trailersim.cli import main
from trailersim.runs.batch import run_batch
from trailersim.runs.single import run_engine
from trailersim.runs.sweep import RunSpec, collect_runs, load_sweep
from trailersim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

SWEEP = f"""
base = "{ROOT / "scenarios" / "circle_r2.toml"}"
seeds = 2
engines = ["kinematic"]

[set]
duration_s = 3.0

[grid]
"vehicle.trailers" = [1, 2]
"sensors.pot_noise_deg" = [0.0, 1.0]
"""


def without_wall_time(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


@pytest.fixture
def sweep(tmp_path) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    return path


def test_sweep_rows_are_the_grid_times_the_seeds_and_match_direct_runs(tmp_path, sweep):
    result = run_batch(load_sweep(sweep), tmp_path / "out", workers=1)
    rows = result.rows
    assert len(rows) == 8
    seeds = [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(0).spawn(2)]  # base seed 0
    expected = [(n, noise, s) for n in (1, 2) for noise in (0.0, 1.0) for s in seeds]
    got = [(r["swept.vehicle.trailers"], r["swept.sensors.pot_noise_deg"], r["seed"]) for r in rows]
    assert got == expected
    for r in rows[::3]:  # the table holds what a direct run of the same scenario gives
        sc = load_scenario(
            ROOT / "scenarios" / "circle_r2.toml",
            {
                "duration_s": 3.0,
                "vehicle.trailers": r["swept.vehicle.trailers"],
                "sensors.pot_noise_deg": r["swept.sensors.pot_noise_deg"],
                "seed": r["seed"],
            },
        )
        direct = run_engine(sc, "kinematic").summary
        assert r["status"] == direct["status"] == "ok"
        assert r["tracking.rms_m"] == direct["tracking"]["rms_m"]
        assert r["hitch.final_rad.1"] == direct["hitch"]["final_rad"][0]
    table = pq.read_table(tmp_path / "out" / "results.parquet")
    assert table.num_rows == 8 and "tracking.settled_rms_m" in table.column_names
    assert (tmp_path / "out" / "results.csv").read_text().count("\n") == 9


def test_one_and_two_workers_give_the_same_rows(tmp_path, sweep):
    specs = load_sweep(sweep)
    one = run_batch(specs, tmp_path / "w1", workers=1).rows
    two = run_batch(specs, tmp_path / "w2", workers=2).rows
    assert without_wall_time(one) == without_wall_time(two)


def test_a_failing_run_is_a_row_and_the_others_complete(tmp_path, sweep):
    specs = load_sweep(sweep)[:3]
    broken = RunSpec(
        run_id="broken", scenario=str(tmp_path / "missing.toml"), overrides={}, engines=("kinematic",)
    )
    # an hour of physics: far past the limit, which leaves room for the short runs on a loaded machine
    # (a worker's first run also loads the kernels)
    slow = RunSpec(
        run_id="slow",
        scenario=str(ROOT / "scenarios" / "circle_r2.toml"),
        overrides={"duration_s": 3600.0},
        engines=("physics",),
    )
    rows = run_batch(
        [specs[0], broken, specs[1], slow, specs[2]], tmp_path / "out", workers=2, timeout_s=8.0
    ).rows
    by_id = {r["run_id"]: r for r in rows}
    assert by_id["broken"]["status"] == "error" and "no such file" in by_id["broken"]["reason"]
    assert by_id["slow"]["status"] == "error" and "timed out" in by_id["slow"]["reason"]
    assert [r["status"] for r in rows if r["run_id"] not in ("broken", "slow")] == ["ok"] * 3
    assert [r["run_id"] for r in rows] == [
        specs[0].run_id,
        "broken",
        specs[1].run_id,
        "slow",
        specs[2].run_id,
    ]


def test_rerun_with_the_same_out_skips_finished_runs(tmp_path, sweep):
    specs = load_sweep(sweep)
    first = run_batch(specs, tmp_path / "out", workers=1)
    assert first.skipped == 0
    (tmp_path / "out" / "runs" / f"{specs[5].run_id}.json").unlink()
    again = run_batch(specs, tmp_path / "out", workers=1)
    assert again.skipped == 7
    assert without_wall_time(again.rows) == without_wall_time(first.rows)
    saved = json.loads((tmp_path / "out" / "runs" / f"{specs[0].run_id}.json").read_text())
    assert saved["rows"][0]["wall_time_s"] == first.rows[0]["wall_time_s"]  # untouched: it was not run again


def test_ray_backend_gives_the_same_rows_as_the_process_backend(tmp_path, sweep):
    pytest.importorskip("ray", reason="the Ray backend is the optional extra trailersim[ray]")
    specs = load_sweep(sweep)[:4]
    local = run_batch(specs, tmp_path / "p", workers=2).rows
    ray_rows = run_batch(specs, tmp_path / "r", backend="ray").rows
    assert without_wall_time(ray_rows) == without_wall_time(local)


BAD_SWEEPS = [
    ("unknown_key", 'base = "B"\nbogus = 1\n[grid]\n"seed" = [1]\n', "bogus: unknown key"),
    ("empty_grid", 'base = "B"\n[grid]\n', "grid: expected at least one key"),
    (
        "empty_values",
        'base = "B"\n[grid]\n"vehicle.trailers" = []\n',
        "grid.vehicle.trailers: expected a non-empty list",
    ),
    (
        "values_not_a_list",
        'base = "B"\n[grid]\n"vehicle.trailers" = 3\n',
        "grid.vehicle.trailers: expected a non-empty list",
    ),
    ("seeds_type", 'base = "B"\nseeds = "two"\n[grid]\n"seed" = [1]\n', "seeds: expected an integer"),
    (
        "engines",
        'base = "B"\nengines = ["fast"]\n[grid]\n"seed" = [1]\n',
        "engines: expected a non-empty list",
    ),
    ("bad_grid_key", 'base = "B"\n[grid]\n"vehicle.trailerz" = [1, 2]\n', "vehicle.trailerz: unknown key"),
    ("bad_grid_value", 'base = "B"\n[grid]\n"vehicle.trailers" = [2, -1]\n', "vehicle.trailers = -1"),
    ("missing_base", 'base = "nope.toml"\n[grid]\n"seed" = [1]\n', "base: expected a scenario file"),
]


@pytest.mark.parametrize("name,text,message", BAD_SWEEPS, ids=[b[0] for b in BAD_SWEEPS])
def test_bad_sweep_files_exit_2_with_one_line(tmp_path, capsys, name, text, message):
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace('"B"', f'"{ROOT / "scenarios" / "circle_r2.toml"}"'))
    out = tmp_path / "out"
    assert main(["batch", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and message in err, err
    assert not out.exists()


def test_cli_batch_over_a_folder_with_table_and_plot(tmp_path, sweep, capsys):
    folder = tmp_path / "scen"
    folder.mkdir()
    for name in ("circle_r2", "line_offset"):
        (folder / f"{name}.toml").write_text(
            (ROOT / "scenarios" / f"{name}.toml").read_text().replace("duration_s = ", "duration_s = 2.0 #")
        )
    assert len(collect_runs([folder])) == 2
    out = tmp_path / "out"
    assert (
        main(["batch", str(folder), str(sweep), "--workers", "2", "--engine", "kinematic", "--out", str(out)])
        == 0
    )
    text = capsys.readouterr().out
    assert "status: ok 10" in text
    assert (out / "plot_tracking_settled_rms_m_vs_vehicle_trailers.png").stat().st_size > 10_000


def test_per_run_outputs_are_the_run_command_outputs(tmp_path, sweep):
    spec = load_sweep(sweep)[0]
    run_batch([spec], tmp_path / "out", workers=1, per_run=True)
    folder = tmp_path / "out" / "runs" / spec.run_id
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["seed"] == spec.overrides["seed"]
    assert (folder / "kinematic.csv").read_text().count(
        "\n"
    ) == 1 + 301  # header; 3 s at 100 Hz and the final row


def test_a_resume_reuses_only_runs_made_by_the_same_inputs(tmp_path, sweep):
    """Same run ids, other inputs: an edited [set], other engines, another file with the same stem."""
    out = tmp_path / "out"
    first = run_batch(load_sweep(sweep), out, workers=1)
    assert (first.skipped, first.recomputed) == (0, 0)
    again = run_batch(load_sweep(sweep), out, workers=1)
    assert (again.skipped, again.recomputed) == (8, 0)
    sweep.write_text(sweep.read_text().replace("duration_s = 3.0", "duration_s = 2.0"))
    edited = run_batch(load_sweep(sweep), out, workers=1)
    assert (edited.skipped, edited.recomputed) == (0, 8)
    assert all(r["sim_time_s"] == 2.0 for r in edited.rows)  # the new inputs' results, not the old rows
    both = run_batch(collect_runs([sweep], engines=("kinematic", "physics"))[:1], out, workers=1)
    assert (both.skipped, both.recomputed) == (0, 1)
    a, b = tmp_path / "a", tmp_path / "b"
    for folder, radius in ((a, 2.0), (b, 2.5)):
        folder.mkdir()
        (folder / "same.toml").write_text(f"duration_s = 2.0\n[path]\nradius_m = {radius}\n")
    run_batch(collect_runs([a], engines=("kinematic",)), tmp_path / "stem", workers=1)
    other = run_batch(collect_runs([b], engines=("kinematic",)), tmp_path / "stem", workers=1)
    assert (other.skipped, other.recomputed) == (0, 1)


def test_an_explosive_grid_is_refused_before_any_point_is_built(tmp_path, capsys):
    values = ", ".join(str(v) for v in range(100))
    path = tmp_path / "big.toml"
    path.write_text(
        f'base = "{ROOT / "scenarios" / "circle_r2.toml"}"\n[grid]\n"seed" = [{values}]\n'
        f'"sensors.pot_noise_deg" = [{values}]\n"physics.payload_kg" = [{values}]\n"metrics.lost_track_m" = [{", ".join(str(v + 1) for v in range(100))}]\n'
    )
    import time

    start = time.perf_counter()
    assert main(["batch", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert time.perf_counter() - start < 5.0  # refused at once, not validated point by point
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "at most 100000 runs, got 100000000" in err


KILLER = """
import os, signal

class Killer:
    def step(self, obs):
        if obs.t > 0.5:
            os.kill(os.getpid(), signal.SIGKILL)  # the worker dies, as if the OOM killer took it
        return (0.0, 0.0)

def make(context):
    return Killer()
"""


def test_a_dead_worker_costs_only_its_own_run(tmp_path):
    folder = tmp_path / "scen"
    folder.mkdir()
    (folder / "killer.py").write_text(KILLER)
    for name in ("a_good", "b_killer", "c_good", "d_good", "e_good"):
        kind = '[controller]\nkind = "killer.py:make"\n' if "killer" in name else ""
        (folder / f"{name}.toml").write_text(f"duration_s = 2.0\nseed = 3\n{kind}")
    rows = run_batch(collect_runs([folder], engines=("kinematic",)), tmp_path / "out", workers=2).rows
    by_id = {r["run_id"]: r for r in rows}
    assert [r["run_id"] for r in rows] == ["a_good", "b_killer", "c_good", "d_good", "e_good"]
    killed = by_id["b_killer"]
    assert killed["status"] == "error" and "worker process died" in killed["reason"]
    assert (killed["scenario"] == "b_killer" and killed["seed"] is None) or killed["seed"] == 3
    assert [by_id[k]["status"] for k in ("a_good", "c_good", "d_good", "e_good")] == ["ok"] * 4


def _children(pid):
    import pathlib

    out = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def test_workers_die_with_the_main_process(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    folder = tmp_path / "scen"
    folder.mkdir()
    for name in ("a", "b", "c"):
        (folder / f"{name}.toml").write_text("duration_s = 120.0\n")
    main_proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "trailersim",
            "batch",
            str(folder),
            "--workers",
            "2",
            "--quiet",
            "--out",
            str(tmp_path / "o"),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    workers = []
    while time.monotonic() < deadline and len(workers) < 2:
        workers = [p for p in _children(main_proc.pid) if "spawn_main" in _read(f"/proc/{p}/cmdline")]
        time.sleep(0.2)
    assert len(workers) >= 2, "the workers did not start"
    os.kill(main_proc.pid, signal.SIGKILL)
    main_proc.wait()
    # a worker still importing when the main process dies ends once its import is done (its initializer
    # finds another parent): seconds here, more on a loaded machine (it took over 10 s once)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers), "orphaned workers"


def _read(path):
    import pathlib

    try:
        return pathlib.Path(path).read_text(errors="replace")
    except OSError:
        return ""


def _alive(pid):
    stat = _read(f"/proc/{pid}/stat")
    return bool(stat) and stat.rsplit(")", 1)[1].split()[0] != "Z"


def test_two_batches_into_one_out_do_not_trip_over_each_other(tmp_path, sweep):
    """Unique temporary names and atomic renames: both finish, and the tables are whole."""
    import subprocess
    import sys

    out = tmp_path / "shared"
    cmd = [
        sys.executable,
        "-m",
        "trailersim",
        "batch",
        str(sweep),
        "--workers",
        "1",
        "--quiet",
        "--out",
        str(out),
    ]
    procs = [subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    errors = [p.communicate(timeout=300)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errors
    assert pq.read_table(out / "results.parquet").num_rows == 8
    assert not list(out.rglob("*.tmp"))
