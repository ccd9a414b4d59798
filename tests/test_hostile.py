"""Hostile input, round three: user code that exits, sweeps that lie, limits that do not hold."""

from __future__ import annotations

import pytest

from trailersim.cli import main
from trailersim.runs.batch import run_batch
from trailersim.runs.sweep import collect_runs, load_sweep
from trailersim.scenario import ScenarioError, scenario_from_dict

EXITS = {
    "import": "import sys\nsys.exit(3)\n",
    "factory": "import sys\ndef make(context):\n    sys.exit('bye')\n",
    "step": "import sys\nclass C:\n    def step(self, obs):\n        sys.exit(0)\n\ndef make(context):\n    return C()\n",
}


@pytest.mark.parametrize("where", list(EXITS))
def test_user_code_that_calls_sys_exit_is_exit_2_for_run_and_check(tmp_path, capsys, where):
    (tmp_path / "ctl.py").write_text(EXITS[where])
    scenario = tmp_path / "s.toml"
    scenario.write_text('duration_s = 1.0\n[controller]\nkind = "ctl.py:make"\n')
    assert main(["check", str(scenario)]) == (2 if where == "import" else 0)
    code = main(["run", str(scenario), "--engine", "kinematic", "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "ctl.py:make" in err and "SystemExit" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "summary.json").exists()  # nothing half-written


@pytest.mark.parametrize("workers", [1, 2])
def test_user_code_that_ends_its_process_costs_only_its_run_in_a_batch(tmp_path, workers):
    folder = tmp_path / "scen"
    folder.mkdir()
    (folder / "ctl.py").write_text(EXITS["step"])
    (folder / "killer.py").write_text(
        "import os\nclass C:\n    def step(self, obs):\n        os._exit(0)\n\ndef make(context):\n    return C()\n"
    )
    for name, kind in (
        ("a_good", ""),
        ("b_exit", "ctl.py:make"),
        ("c_kill", "killer.py:make"),
        ("d_good", ""),
    ):
        table = f'[controller]\nkind = "{kind}"\n' if kind else ""
        (folder / f"{name}.toml").write_text(f"duration_s = 1.0\n{table}")
    rows = run_batch(collect_runs([folder], engines=("kinematic",)), tmp_path / "out", workers=workers).rows
    by_id = {r["run_id"]: r for r in rows}
    assert by_id["a_good"]["status"] == by_id["d_good"]["status"] == "ok"
    assert by_id["b_exit"]["status"] == "error" and "SystemExit" in by_id["b_exit"]["reason"]
    assert by_id["c_kill"]["status"] == "error" and "process died" in by_id["c_kill"]["reason"]
    assert (tmp_path / "out" / "results.parquet").is_file()


def test_a_swept_seed_is_the_seed(tmp_path):
    sweep = tmp_path / "sweep.toml"
    base = tmp_path / "base.toml"
    base.write_text("duration_s = 1.0\n")
    sweep.write_text('base = "base.toml"\nengines = ["kinematic"]\n[grid]\nseed = [1, 2, 3]\n')
    specs = load_sweep(sweep)
    assert [s.overrides["seed"] for s in specs] == [1, 2, 3] == [s.swept["seed"] for s in specs]
    sweep.write_text('base = "base.toml"\nseeds = 2\n[grid]\nseed = [1, 2]\n')
    with pytest.raises(ScenarioError, match=r"seeds: expected one seed per grid point"):
        load_sweep(sweep)


def test_a_train_that_starts_beyond_the_tiled_floor_is_refused():
    data = {
        "vehicle": {"trailers": 3, "hitch_front_m": 20.0, "hitch_rear_m": 20.0},
        "path": {"kind": "line", "start": [0.0, 0.0], "heading_rad": 0.0, "length_m": 5.0},
        "physics": {"patches": [{"center": [2.0, 0.0], "size": [1.0, 1.0], "friction": 0.3}]},
    }
    with pytest.raises(
        ScenarioError, match=r"vehicle\.hitch_front_m: expected a train that stays within 100 m"
    ):
        scenario_from_dict(data)


def test_noise_drawn_ahead_counts_against_the_memory_rule():
    data = {
        "duration_s": 1e6,
        "controller": {"rate_hz": 1.0},
        "sensors": {"loc_rate_hz": 1e4, "loc_noise_m": 0.01},
    }
    with pytest.raises(
        ScenarioError, match=r"duration_s: expected at most \d+ s with these rates .* noise drawn"
    ):
        scenario_from_dict(data)
    scenario_from_dict({**data, "sensors": {"loc_rate_hz": 1e4}})  # without noise nothing is drawn ahead


@pytest.mark.parametrize(
    ("returned", "message"),
    [
        ("Proposal(0.05, 0.0, 'fast')", "expected a real number for ref_speed, got 'fast'"),
        ("Proposal(0.05, 0.0, 1j)", "expected a real number for ref_speed"),
        ("(0.05, 0.0, 0.1)", "expected (v0, w0) or a Proposal, got 3 values"),
        ("('0.05', 0.0)", "expected a real number for v0, got '0.05'"),
    ],
)
def test_a_controller_answer_that_is_not_the_protocol_is_exit_2_naming_it(
    tmp_path, capsys, returned, message
):
    (tmp_path / "ctl.py").write_text(
        "from trailersim.control.protocol import Proposal\n"
        f"class C:\n    def step(self, obs):\n        return {returned}\n\ndef make(context):\n    return C()\n"
    )
    scenario = tmp_path / "s.toml"
    scenario.write_text('duration_s = 1.0\n[controller]\nkind = "ctl.py:make"\n')
    assert (
        main(["run", str(scenario), "--engine", "kinematic", "--out", str(tmp_path / "out"), "--quiet"]) == 2
    )
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_the_environment_refuses_actions_that_are_not_two_finite_numbers_and_takes_any_gymnasium_seed():
    import gymnasium
    import numpy as np

    import trailersim.envs

    env = gymnasium.make(trailersim.envs.ENV_ID, scenario={"duration_s": 2.0}).unwrapped
    env.reset(seed=2**64 - 1)
    for action in ([np.nan, 0.0], None, [0.5], 0.5, [0.1, 0.2, 0.3], ["a", "b"]):
        with pytest.raises(ValueError, match="action: expected 2 finite numbers"):
            env.step(action)
    _, reward, *_ = env.step([0.5, 0.0])
    assert np.isfinite(reward)
    frames = gymnasium.make(
        trailersim.envs.ENV_ID, scenario={"duration_s": 2.0}, render_mode="rgb_array_list"
    )
    frames.reset(seed=0)
    frames.step(np.zeros(2))
    assert len(frames.render()) >= 1
    frames.close()


def test_the_largest_documented_pot_noise_is_accepted():
    sc = scenario_from_dict({"sensors": {"pot_noise_deg": 90.0}})
    assert sc.estimator.params["estimator.hitch_noise_deg"] == 90.0


def test_video_options_that_cannot_be_honoured_are_refused_before_the_run(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 2.0\n")
    for speedup, message in (
        ("nan", "speedup must be within"),
        ("inf", "speedup must be within"),
        ("1e-300", "within"),
    ):
        out = tmp_path / f"out_{speedup}"
        assert (
            main(
                [
                    "run",
                    str(scenario),
                    "--engine",
                    "kinematic",
                    "--out",
                    str(out),
                    "--video",
                    "--speedup",
                    speedup,
                    "--quiet",
                ]
            )
            == 2
        )
        assert message in capsys.readouterr().err and not out.exists()
    scenario.write_text("duration_s = 10000.0\n")
    out = tmp_path / "out_long"
    assert main(["run", str(scenario), "--out", str(out), "--video", "--speedup", "2", "--quiet"]) == 2
    assert "--speedup: expected at least" in capsys.readouterr().err and not out.exists()


def test_more_workers_than_cores_are_capped_and_said(tmp_path, capsys):
    import os

    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 0.5\n")
    assert (
        main(
            [
                "batch",
                str(scenario),
                "--engine",
                "kinematic",
                "--workers",
                "1000",
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 0
    )
    assert f"--workers 1000: capped at {os.cpu_count()}" in capsys.readouterr().err


def test_a_sweep_over_a_list_valued_key_plots_and_set_is_validated_with_the_grid(tmp_path, capsys):
    base = tmp_path / "base.toml"
    base.write_text('duration_s = 1.0\n[path]\nkind = "circle"\n')
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        'base = "base.toml"\nengines = ["kinematic"]\n[set]\n"initial.hitch_rad" = 1.3\n'
        '[grid]\n"path.center" = [[0.0, 0.0], [1.0, 0.0]]\n"limits.hitch_max_rad" = [1.5, 2.0]\n'
    )
    assert main(["batch", str(sweep), "--workers", "1", "--out", str(tmp_path / "o")]) == 0
    assert list((tmp_path / "o").glob("plot_*.png"))


@pytest.mark.parametrize("closed", [False, True])
def test_the_caps_near_curvature_breaks_are_the_whole_grid_test(closed):
    """The planner caps the speed near each curvature jump in a window (linear in the breaks); the obvious
    reference tests every grid point against every break: the same caps, bit for bit."""
    import numpy as np

    from trailersim.kinematics.reference import cap_near_breaks

    rng = np.random.default_rng(4)
    length = 37.3
    s = np.linspace(0.0, length, 3731)
    breaks = [
        (float(b), float(c))
        for b, c in zip(rng.uniform(0, length, 300), rng.uniform(0.01, 0.1, 300), strict=True)
    ]
    breaks += [(0.0, 0.02), (length, 0.03)]
    cap = rng.uniform(0.05, 0.2, len(s))
    expected = cap.copy()
    for s_break, limit in breaks:
        d = np.abs(s - s_break)
        if closed:
            d = np.minimum(d, length - d)
        expected = np.where(d <= 3.1, np.minimum(expected, limit), expected)
    cap_near_breaks(cap, s, breaks, 3.1, length if closed else None)
    np.testing.assert_array_equal(cap, expected)


def test_output_files_have_the_usual_mode_and_a_scenario_file_in_out_is_not_deleted(tmp_path, capsys):
    import os
    import stat

    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 0.5\n")
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--engine", "kinematic", "--out", str(out), "--quiet"]) == 0
    mask = os.umask(0)
    os.umask(mask)
    for name in ("summary.json", "kinematic.csv"):
        assert stat.S_IMODE((out / name).stat().st_mode) == 0o666 & ~mask
    mine = out / "video.mp4"
    mine.write_text("duration_s = 0.5\n")  # a scenario file with a run file's name, in the output folder
    assert main(["run", str(mine), "--engine", "kinematic", "--out", str(out), "--quiet"]) == 2
    assert "is the scenario file" in capsys.readouterr().err and mine.read_text() == "duration_s = 0.5\n"


def test_odd_names_and_model_outputs_are_exit_2_with_one_line(tmp_path, capsys):
    import os

    for toml_name in ('"a\\u0000b"', '"' + "x" * 300 + '"'):  # a NUL (TOML's escape), 300 characters
        scenario = tmp_path / "s.toml"
        scenario.write_text(f"name = {toml_name}\nduration_s = 0.5\n")
        assert main(["check", str(scenario)]) == 2
        assert "name: expected a name of 1 to 100 printable characters" in capsys.readouterr().err
    fifo = tmp_path / "pipe.xml"
    os.mkfifo(fifo)
    for out, message in (
        (tmp_path, "is a folder"),
        (tmp_path / "missing" / "x.xml", "no such folder"),
        (fifo, "is not a regular file"),
    ):
        assert main(["model", "--trailers", "1", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err
    assert fifo.exists() and not fifo.is_file()  # left as it was


def test_an_edited_helper_beside_a_user_controller_is_a_new_run(tmp_path):
    from trailersim.scenario import load_scenario

    (tmp_path / "helper.py").write_text("GAIN = 1.0\n")
    (tmp_path / "ctl.py").write_text(
        "from helper import GAIN\nclass C:\n    def step(self, obs):\n        return (0.0, 0.0)\n\ndef make(c):\n    return C()\n"
    )
    scenario = tmp_path / "s.toml"
    scenario.write_text('[controller]\nkind = "ctl.py:make"\n')
    import sys

    sys.path.insert(0, str(tmp_path))  # the user's controller imports its helper from its folder
    try:
        before = load_scenario(scenario).fingerprint
        (tmp_path / "helper.py").write_text("GAIN = 2.0\n")
        assert load_scenario(scenario).fingerprint != before
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("helper", None)


def test_error_and_unsupported_rows_carry_the_scenarios_name_and_seed(tmp_path):
    from trailersim.engines import Status
    from trailersim.runs.execute import error_rows
    from trailersim.runs.sweep import RunSpec

    scenario = tmp_path / "file_stem.toml"
    scenario.write_text('name = "Fancy"\nseed = 7\n')
    rows = error_rows(RunSpec(run_id="r", scenario=str(scenario), overrides={}), "no", Status.UNSUPPORTED)
    assert {(r["scenario"], r["seed"]) for r in rows} == {("Fancy", 7)}


@pytest.mark.parametrize(("timeout", "code"), [("inf", 2), ("1e300", 2), ("nan", 2), ("1e-6", 0)])
def test_timeouts_that_cannot_be_set_are_refused_and_a_tiny_one_is_a_timed_out_row(
    tmp_path, capsys, timeout, code
):
    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 0.5\n")
    out = tmp_path / "o"
    argv = [
        "batch",
        str(scenario),
        "--engine",
        "kinematic",
        "--workers",
        "1",
        "--timeout",
        timeout,
        "--out",
        str(out),
    ]
    assert main(argv) == code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if code == 2:
        assert "--timeout: expected a number of seconds" in err
    else:
        import pyarrow.parquet as pq

        rows = pq.read_table(out / "results.parquet").to_pylist()
        assert rows[0]["status"] == "error" and "timed out" in rows[0]["reason"]


def test_per_run_on_a_resumed_batch_gives_every_run_its_own_fresh_folder(tmp_path):
    from trailersim.runs.sweep import RunSpec

    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 0.5\n")
    specs = [
        RunSpec(run_id=f"r{k}", scenario=str(scenario), overrides={"seed": k}, engines=("kinematic",))
        for k in range(2)
    ]
    out = tmp_path / "out"
    run_batch(specs, out, workers=1)  # no per-run files
    stray = out / "runs" / "r1" / "stray.txt"
    stray.parent.mkdir()
    stray.write_text("left by an earlier run")
    result = run_batch(specs, out, workers=1, per_run=True)
    assert result.skipped == 0  # reused runs without their files are made again
    for k in range(2):
        assert (out / "runs" / f"r{k}" / "summary.json").is_file()
    assert not stray.exists()
    assert run_batch(specs, out, workers=1, per_run=True).skipped == 2


def test_ctrl_c_ends_a_batch_at_once_with_status_130(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 3000.0\n")  # minutes of physics per run
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'base = "{scenario}"\nengines = ["physics"]\nseeds = 4\n')
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "trailersim",
            "batch",
            str(sweep),
            "--workers",
            "2",
            "--out",
            str(tmp_path / "o"),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    time.sleep(6.0)  # the workers have started their runs
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole group
    start = time.monotonic()
    try:
        code = proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert code == 130
    assert time.monotonic() - start < 5.0  # [s] at once, not after the runs in flight


@pytest.mark.parametrize("workers", [1, 2])
def test_a_run_whose_code_swallows_the_time_limit_has_its_worker_killed(tmp_path, workers):
    import time

    folder = tmp_path / "scen"
    folder.mkdir()
    (folder / "stubborn.py").write_text(
        "import time\nclass C:\n    def step(self, obs):\n        while True:\n            try:\n"
        "                time.sleep(10)\n            except BaseException:\n                pass\n\n"
        "def make(context):\n    return C()\n"
    )
    (folder / "a_good.toml").write_text("duration_s = 0.5\n")
    (folder / "b_stubborn.toml").write_text('duration_s = 0.5\n[controller]\nkind = "stubborn.py:make"\n')
    start = time.monotonic()
    # a limit the good run keeps on a loaded machine (a worker's first run also loads the kernels)
    rows = run_batch(
        collect_runs([folder], engines=("kinematic",)), tmp_path / "out", workers=workers, timeout_s=5.0
    ).rows
    by_id = {r["run_id"]: r for r in rows}
    assert by_id["a_good"]["status"] == "ok"
    assert by_id["b_stubborn"]["status"] == "error" and "timed out after 5 s" in by_id["b_stubborn"]["reason"]
    assert time.monotonic() - start < 60.0  # [s] it ended: the limit, the grace, the pool's restarts


def test_output_paths_of_the_wrong_kind_are_refused_before_the_first_run(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 0.5\n")
    cases = [
        (["run", str(scenario), "--engine", "kinematic", "--plots"], "plots", "file", "should be a folder"),
        (["run", str(scenario), "--engine", "kinematic"], "summary.json", "folder", "should be a file"),
        (
            ["batch", str(scenario), "--engine", "kinematic", "--workers", "1"],
            "runs",
            "file",
            "should be a folder",
        ),
        (
            ["batch", str(scenario), "--engine", "kinematic", "--workers", "1"],
            "results.parquet",
            "folder",
            "should be a file",
        ),
        (
            ["compare", str(scenario), "--controllers", "vltm", "--engine", "kinematic", "--workers", "1"],
            "league.png",
            "folder",
            "should be a file",
        ),
    ]
    for k, (argv, name, kind, message) in enumerate(cases):
        out = tmp_path / f"out{k}"
        out.mkdir()
        (out / name).mkdir() if kind == "folder" else (out / name).write_text("in the way")
        assert main([*argv, "--out", str(out)]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and name in err and "Traceback" not in err
        assert sorted(p.name for p in out.iterdir()) == [name]  # nothing ran, nothing was written
