"""Hostile input, round four: the world's files, user estimators, the report, the vector env (issue
items are numbered as in the round's list)."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from trailersim.cli import main

LINE = '[path]\nkind = "line"\nstart = [0.0, 0.0]\nheading_rad = 0.0\nlength_m = 5.0\n'
FIELD = '[world.heightfield]\nfile = "floor.npy"\nresolution_m = 0.5\ncenter = [1.0, 0.0]\n'


def _field_scenario(tmp_path, heights, duration=2.0):
    np.save(tmp_path / "floor.npy", heights)
    scenario = tmp_path / "s.toml"
    scenario.write_text(f"duration_s = {duration}\n" + LINE + FIELD)
    return scenario


def _check(scenario, capsys) -> tuple[int, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning on stderr before the one line
        code = main(["check", str(scenario)])
    return code, capsys.readouterr().err


def test_01_an_edited_height_field_file_is_a_new_run_on_resume(tmp_path, capsys):
    heights = np.zeros((30, 30))
    scenario = _field_scenario(tmp_path, heights)
    out = tmp_path / "batch"
    args = ["batch", str(scenario), "--engine", "kinematic", "--workers", "1", "--out", str(out)]
    assert main(args) == 0
    assert main(args) == 0
    assert "1 reused" in capsys.readouterr().out
    heights[10:20, 10:20] = 0.05  # the same file name, other heights
    np.save(tmp_path / "floor.npy", heights)
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "(0 reused, 1 recomputed" in text


@pytest.mark.parametrize("dtype", ["int8", "int64", "uint8"])
def test_05_an_integer_height_fields_span_is_measured_in_metres_without_wrapping(tmp_path, capsys, dtype):
    info = np.iinfo(dtype)
    heights = np.zeros((8, 8), dtype=dtype)
    heights[0, 0], heights[-1, -1] = info.min, info.max  # a span of 255 m (or far more)
    code, err = _check(_field_scenario(tmp_path, heights), capsys)
    assert code == 2 and "world.heightfield.file" in err and "within 5 m" in err and "Traceback" not in err


def test_05_a_small_integer_height_field_is_accepted_as_metres(tmp_path, capsys):
    heights = np.zeros((30, 30), dtype=np.int8)
    heights[5, 5] = 1
    code, err = _check(_field_scenario(tmp_path, heights), capsys)
    assert code == 0, err


def test_18_an_npz_named_npy_is_refused(tmp_path, capsys):
    scenario = _field_scenario(tmp_path, np.zeros((4, 4)))
    with open(tmp_path / "floor.npy", "wb") as fh:
        np.savez(fh, heights=np.zeros((4, 4)))
    code, err = _check(scenario, capsys)
    assert code == 2 and "an .npz archive" in err and "Traceback" not in err


def test_19_a_header_claiming_a_huge_array_is_refused_before_reading(tmp_path, capsys):
    scenario = _field_scenario(tmp_path, np.zeros((4, 4)))
    with open(tmp_path / "floor.npy", "wb") as fh:  # a header only: 2^22 x 2^22 doubles (128 TiB)
        np.lib.format.write_array_header_1_0(
            fh, {"descr": "<f8", "fortran_order": False, "shape": (2**22, 2**22)}
        )
    code, err = _check(scenario, capsys)
    assert code == 2 and "at most 1e+06 heights, got 4194304 x 4194304" in err and "Traceback" not in err


@pytest.mark.parametrize("kind", ["folder", "fifo", "device"])
def test_20_a_heights_path_that_is_no_file_says_what_it_is(tmp_path, capsys, kind):
    scenario = _field_scenario(tmp_path, np.zeros((4, 4)))
    target = tmp_path / "floor.npy"
    target.unlink()
    if kind == "folder":
        target.mkdir()
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.symlink_to("/dev/zero")
    code, err = _check(scenario, capsys)
    what = {"folder": "is a folder", "fifo": "is a pipe", "device": "is a device"}[kind]
    assert code == 2 and what in err and "no such file" not in err and "Traceback" not in err


def test_20_a_float16_field_gives_no_numpy_warning(tmp_path, capsys):
    heights = np.zeros((8, 8), dtype=np.float16)
    heights[0, 0] = np.float16(60000.0)
    code, err = _check(_field_scenario(tmp_path, heights), capsys)
    assert code == 2 and "within 5 m" in err and "Warning" not in err


@pytest.mark.parametrize(
    "wall",
    [
        "{ from = [5.0, 1e-200], to = [5.0, 2e-200] }",
        "{ from = [0.0, 1e-200], to = [1e-200, 1e-200] }",
        "{ from = [4.0, 2.0], to = [4.001, 2.0] }",
    ],
)
def test_17_a_wall_too_short_to_have_a_direction_is_exit_2(tmp_path, capsys, wall):
    scenario = tmp_path / "s.toml"
    scenario.write_text(f"duration_s = 1.0\n[world]\nwalls = [{wall}]\n")
    for command in (
        ["check", str(scenario)],
        ["run", str(scenario), "--out", str(tmp_path / "o"), "--quiet"],
    ):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert "world.walls: expected walls of non-zero length, at least 0.005 m: wall 0" in err
        assert "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_23_too_many_elements_names_the_list_that_goes_over_and_says_it_once(tmp_path, capsys):
    walls = ",".join(f"{{ from = [{0.1 * i:.1f}, 3.0], to = [{0.1 * i:.1f}, 3.5] }}" for i in range(201))
    scenario = tmp_path / "s.toml"
    scenario.write_text(f"duration_s = 1.0\n[world]\nwalls = [{walls}]\n")
    assert main(["check", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert "world.walls: expected at most 200 walls, boxes and cylinders in all (201 with this list)" in err
    assert "world.boxes" not in err and err.count("got") == 1


def test_24_model_checks_the_scenes_path_before_writing_the_model(tmp_path, capsys):
    (tmp_path / "scene_m.xml").mkdir()
    assert main(["model", "--trailers", "1", "--out", str(tmp_path / "m.xml"), "--scene"]) == 2
    assert "scene_m.xml: is not a regular file" in capsys.readouterr().err
    assert not (tmp_path / "m.xml").exists()


def _run_summary(folder, **extra):
    import json

    folder.mkdir(parents=True, exist_ok=True)
    summary = {"scenario": "s", "seed": 0, "engines": {"kinematic": {"status": "ok", "reason": ""}}, **extra}
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


@pytest.mark.parametrize("target", ["/etc/passwd", "/dev/zero", "../elsewhere.toml"])
def test_11_the_report_shows_no_file_that_is_not_a_scenario(tmp_path, target):
    (tmp_path / "elsewhere.toml").write_text("secret = 'kept out'\n[x\n")  # not TOML: no scenario
    folder = _run_summary(tmp_path / "run", scenario_file=target)
    assert main(["report", str(folder)]) == 0
    page = (folder / "report.html").read_text()
    assert "not shown (no scenario file at hand)" in page
    assert "root:" not in page and "kept out" not in page
    assert (folder / "report.html").stat().st_size < 100_000


def test_11_the_report_embeds_no_picture_from_outside_its_folder(tmp_path):
    import base64

    outside = tmp_path / "secret.png"
    outside.write_bytes(b"\x89PNG\r\n\x1a\n" + b"SECRET" * 10)
    folder = _run_summary(tmp_path / "run")
    (folder / "plots").mkdir()
    (folder / "plots" / "xy.png").symlink_to(outside)
    (folder / "plots" / "fifo.png").unlink(missing_ok=True)
    os.mkfifo(folder / "plots" / "fifo.png")
    assert main(["report", str(folder)]) == 0
    page = (folder / "report.html").read_text()
    assert base64.b64encode(outside.read_bytes()).decode()[:20] not in page
    assert page.count("not shown (not a PNG file of this folder") == 2


@pytest.mark.parametrize(
    ("summary", "message"),
    [
        ('{"engines": []}', "engines: expected a table, got list"),
        ('{"engines": null}', "engines: expected a table, got NoneType"),
        ('{"engines": 3}', "engines: expected a table, got int"),
        ("[1, 2]", "the summary: expected a table, got list"),
        ('{"engines": {"kinematic": {}}, "versions": "x"}', "versions: expected a dict, got str"),
        ('{"engines": {"kinematic": 4}}', "engines: expected a table of each engine's summary"),
        ('{"engines": ' + "[" * 100000 + "]" * 100000 + "}", "RecursionError"),
    ],
    ids=["list", "null", "int", "top-list", "versions", "engine-int", "deep"],
)
def test_21_a_wrong_shaped_summary_is_exit_2_naming_the_part(tmp_path, capsys, summary, message):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "summary.json").write_text(summary)
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "summary.json: not a run's summary" in err and message in err and "Traceback" not in err
    assert not (folder / "report.html").exists()


def test_21_a_table_with_mixed_types_in_the_hitch_columns_still_reports(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = tmp_path / "batch"
    folder.mkdir()
    table = {"run_id": ["a"], "status": ["ok"], "hitch.max_abs_rad.1": [0.5], "hitch.max_abs_rad.2": ["x"]}
    pq.write_table(pa.table(table), folder / "results.parquet")
    assert main(["report", str(folder)]) == 0
    assert "0.5" in (folder / "report.html").read_text()


BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "sensor_error_table.py"


@pytest.mark.parametrize(
    ("args", "content", "message"),
    [
        (["--check", "missing.json"], None, "FileNotFoundError"),
        (["--check", "f.json"], "{not json", "expected a JSON file of published medians"),
        (["--check", "f.json"], "{}", "with at least one row"),
        (["--check", "f.json"], '{"medians": {}}', "with at least one row"),
        (["--check", "f.json"], "[1, 2]", "with at least one row"),
        (["--check", "f.json"], '{"medians": {"a": {"settled_rms_mm": "x"}}}', "expected a number"),
        (["--seeds", "-1"], None, "--seeds: expected an integer from 1 to 1000"),
        (["--workers", "0"], None, "--workers: expected an integer >= 1"),
    ],
)
def test_22_the_sensor_error_tables_arguments_are_checked_before_it_runs(tmp_path, args, content, message):
    if content is not None:
        (tmp_path / "f.json").write_text(content)
    done = subprocess.run(
        [sys.executable, str(BENCH), *args], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr
    assert "median [min–max]" not in done.stdout  # refused before the table ran


def test_22_the_published_medians_read_as_a_check():
    sys.path.insert(0, str(BENCH.parent))
    try:
        from sensor_error_table import read_published
    finally:
        sys.path.remove(str(BENCH.parent))
    medians = read_published(BENCH.parent / "published_noisy.json")
    assert len(medians) == 12 and all(len(f) == 6 for f in medians.values())


ESTIMATOR = """
import math
class E:
    def __init__(self, n):
        self.n = n
    def step(self, obs):
{body}
def make(context):
    return E(context.vehicle.trailers)
"""
BODIES = {
    "generator_exit": "        raise GeneratorExit('stop')",
    "keyboard_interrupt": "        raise KeyboardInterrupt",
    "base_exception": "        raise BaseException('mine')",
    "endless": "        import itertools\n        return itertools.repeat(0.0)",
    "os_exit": "        import os\n        os._exit(0)",
}


def _estimator_scenario(folder, body, name="est.py"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text(ESTIMATOR.format(body=body))
    scenario = folder / f"{name[:-3]}.toml"
    scenario.write_text(f'duration_s = 2.0\n[estimator]\nhitch = "{name}:make"\n')
    return scenario


@pytest.mark.parametrize(
    "kind", ["generator_exit", "keyboard_interrupt", "base_exception", "endless", "os_exit"]
)
def test_06_07_08_whatever_a_user_estimator_does_run_is_exit_2_naming_it(tmp_path, capsys, kind):
    scenario = _estimator_scenario(tmp_path, BODIES[kind])
    out = tmp_path / "out"
    code = main(["run", str(scenario), "--engine", "kinematic", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "est.py:make" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    if kind == "endless":
        assert "more than 3 values" in err
    if kind == "os_exit":
        assert "ended the run's process" in err
    assert not (out / "summary.json").exists()


def test_06_a_base_exception_from_user_code_is_its_runs_error_row(tmp_path):
    import pyarrow.parquet as pq

    folder = tmp_path / "scen"
    for kind in ("generator_exit", "keyboard_interrupt"):
        _estimator_scenario(folder, BODIES[kind], name=f"{kind}.py")
    (folder / "good.toml").write_text("duration_s = 2.0\n")
    out = tmp_path / "batch"
    assert (
        main(["batch", str(folder), "--engine", "kinematic", "--workers", "2", "--out", str(out), "--quiet"])
        == 0
    )
    rows = {r["scenario"]: r for r in pq.read_table(out / "results.parquet").to_pylist()}
    assert rows["good"]["status"] == "ok"
    assert rows["generator_exit"]["status"] == "error" and "GeneratorExit" in rows["generator_exit"]["reason"]
    assert (
        rows["keyboard_interrupt"]["status"] == "error"
        and "KeyboardInterrupt" in rows["keyboard_interrupt"]["reason"]
    )


def test_09_a_timeout_in_user_code_says_timed_out(tmp_path):
    import pyarrow.parquet as pq

    scenario = _estimator_scenario(
        tmp_path, "        import time\n        time.sleep(10)\n        return [0.0] * self.n"
    )
    out = tmp_path / "batch"
    args = [
        "batch",
        str(scenario),
        "--engine",
        "kinematic",
        "--workers",
        "1",
        "--timeout",
        "1",
        "--out",
        str(out),
    ]
    assert main([*args, "--quiet"]) == 0
    (row,) = pq.read_table(out / "results.parquet").to_pylist()
    assert row["status"] == "error" and row["reason"].startswith("timed out after 1 s")
    assert "estimator" not in row["reason"]


COUNTER = """
CALLS = [0]
class E:
    def __init__(self, n):
        self.n = n
    def step(self, obs):
        CALLS[0] += 1
        return [0.001 * CALLS[0]] * self.n
def make(context):
    return E(context.vehicle.trailers)
"""


def test_04_rows_of_stateful_user_code_do_not_depend_on_the_worker_count(tmp_path):
    import pyarrow.parquet as pq

    folder = tmp_path / "scen"
    folder.mkdir()
    (folder / "counter.py").write_text(COUNTER)
    for i in range(3):
        (folder / f"s{i}.toml").write_text(
            f'duration_s = 1.0\nseed = {i}\n[estimator]\nhitch = "counter.py:make"\n'
        )
    tables = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        assert (
            main(
                [
                    "batch",
                    str(folder),
                    "--engine",
                    "kinematic",
                    "--workers",
                    str(workers),
                    "--out",
                    str(out),
                    "--quiet",
                ]
            )
            == 0
        )
        rows = pq.read_table(out / "results.parquet").to_pylist()
        tables[workers] = {r["run_id"]: r["hitch.final_rad.1"] for r in rows}
    assert tables[1] == tables[2] and len(set(tables[1].values())) == 1  # each run starts its counter afresh


def test_30_the_videos_last_frame_is_the_runs_end():
    from trailersim.engines import Status
    from trailersim.engines.trace import Trace
    from trailersim.outputs.video import VideoOptions, frame_rows

    rows = 7425  # a run that ended at t = 74.24 s, at 100 Hz
    data = np.zeros((rows, 1))
    data[:, 0] = np.arange(rows) / 100.0
    trace = Trace(
        columns=("t",), data=data, status=Status.JACKKNIFE, reason="", control_steps=rows - 1, wall_time_s=0.0
    )
    options = VideoOptions(fps=30, speedup=20.0)
    shown = frame_rows(trace, 100.0, options)
    assert shown[-1] == rows - 1 and shown == sorted(set(shown))
    assert len(shown) <= options.frames(74.24)
    even = Trace(
        columns=("t",), data=data[:7401], status=Status.OK, reason="", control_steps=7400, wall_time_s=0.0
    )
    assert frame_rows(even, 100.0, options)[-1] == 7400  # on a frame already: no frame twice
    assert len(frame_rows(even, 100.0, options)) == len(set(frame_rows(even, 100.0, options)))


def test_10_a_broken_kernel_cache_in_numba_cache_dir_is_dropped_and_compiled_again(tmp_path):
    cache = tmp_path / "numba"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    code = "from trailersim.kinematics.angles import hypot; print(hypot(3.0, 4.0))"
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0 and first.stdout.strip() == "5.0", first.stderr[-2000:]
    cached = sorted(cache.rglob("*.nb[ic]"))
    assert cached  # the kernel went to NUMBA_CACHE_DIR
    for path in cached:  # cut short, as by a full disk or a killed process
        path.write_bytes(path.read_bytes()[: max(1, path.stat().st_size // 2)])
    again = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and again.stdout.strip() == "5.0", again.stderr[-2000:]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (  # 13: 1 cm outside the robot's footprint (0.225 m half width) but on its wheels (to 0.27 m)
            "[world]\nwalls = [{ from = [-3.8, 0.285], to = [-3.4, 0.285], thickness_m = 0.05 }]\n",
            "world.walls[0]: expected an obstacle clear of the train's start, it overlaps the wheels of the robot",
        ),
        (  # 14: a sill under the robot's wheels
            "[world]\nbumps = [{ center = [-3.64, 0.0], length_m = 0.1, width_m = 1.0, height_m = 0.3 }]\n",
            "world.bumps[0]: expected ground clear of the wheels at the train's start",
        ),
        (  # 15: a 4 m footprint of the last trailer, over the first
            "[vehicle.trailer]\nfront_m = [0.25, 0.25, 4.0]\n",
            "vehicle.trailer: expected footprints (front_m, rear_m, width_m) of bodies that are not neighbours "
            "that do not overlap at the start, the robot's and trailer 3's do",
        ),
        (  # 16: a start past the hitch's stop
            "[vehicle.trailer]\nhitch_stop_rad = 0.3\n[initial]\nhitch_rad = [0.4, 0.0, 0.0]\n",
            "initial.hitch_rad: expected start angles within limits.hitch_max_rad",
        ),
    ],
    ids=["13-wheels-on-a-wall", "14-sill-under-wheels", "15-fold", "16-past-the-stop"],
)
def test_13_to_16_a_start_the_run_could_not_leave_is_exit_2_at_check(tmp_path, capsys, text, message):
    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 2.0\n" + LINE + text)
    assert main(["check", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err


FAST = """duration_s = 3.0
[path]
kind = "line"
start = [0.0, 0.0]
heading_rad = 0.0
length_m = 30.0
speed_mps = {speed}
[limits]
v_max_mps = {speed}
dv_max_mps2 = 1000.0
[controller]
rate_hz = {rate}
[vehicle]
trailers = 1
[world]
walls = [{{ from = [6.0, -2.0], to = [6.0, 2.0], thickness_m = 0.01 }}]
"""


@pytest.mark.parametrize(("speed", "rate"), [(8.0, 10.0), (20.0, 2.0)])
def test_03_a_fast_kinematic_train_does_not_pass_through_a_thin_wall(tmp_path, speed, rate):
    import json

    scenario = tmp_path / "fast.toml"
    scenario.write_text(FAST.format(speed=speed, rate=rate))
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--engine", "kinematic", "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())["engines"]["kinematic"]
    assert summary["status"] == "collision" and "wall" in summary["reason"], summary


# --- the environments (items 2, 12, 25-29) ------------------------------------------------------------


def _v1():
    from trailersim.envs.v1 import DEFAULT_SCENARIO, TrailerTrackingV1Env

    return TrailerTrackingV1Env, {**DEFAULT_SCENARIO, "duration_s": 4.0}


def test_02_a_vector_env_of_scenarios_with_other_limits_is_refused():
    from trailersim.envs.vector import TrailerTrackingVectorEnv

    _, short = _v1()
    slower = {**short, "limits": {"v_max_mps": 0.08}}
    with pytest.raises(
        ValueError, match=r"scenarios\[1\]: its limits, lost-track bound or control period differ"
    ):
        TrailerTrackingVectorEnv(2, scenarios=[short, slower])


def test_02_a_curriculum_that_changes_the_limits_is_refused_at_its_reset():
    from trailersim.envs.vector import TrailerTrackingVectorEnv

    _, short = _v1()

    def curriculum(episode, rng):  # the second world's episodes on other limits
        return {"overrides": {"limits.v_max_mps": 0.08}} if episode >= 1 else {}

    envs = TrailerTrackingVectorEnv(2, scenario=short, curriculum=curriculum)
    envs.envs[1].episode = 1  # world 1 is one episode ahead
    with pytest.raises(ValueError, match="world 1: its scenario's limits"):
        envs.reset(seed=0)


def test_12_a_vector_env_beyond_the_memory_is_refused_naming_the_figures(monkeypatch):
    from trailersim.envs import vector

    _, short = _v1()
    monkeypatch.setattr(vector, "_available_bytes", lambda: 2**30)  # 1 GiB available
    with pytest.raises(ValueError, match=r"num_envs: 100000 worlds need about .* GiB .* allows \d+"):
        vector.TrailerTrackingVectorEnv(100_000, scenario=short)


def test_25_mixed_trailer_counts_are_refused_at_construction():
    from trailersim.envs.vector import TrailerTrackingVectorEnv

    _, short = _v1()
    with pytest.raises(ValueError, match=r"scenarios\[1\]: has 2 trailers, scenarios\[0\] 1"):
        TrailerTrackingVectorEnv(2, scenarios=[short, {**short, "vehicle": {"trailers": 2}}])


def test_26_render_after_a_reset_to_another_scenario_draws_that_one():
    Env, short = _v1()
    env = Env(
        scenarios=[short, {**short, "vehicle": {"trailers": 2}, "path": {"radius_m": 3.0}}],
        render_mode="rgb_array",
        width=160,
        height=120,
    )
    env.reset(seed=0, options={"scenario": 0})
    first = env.render()
    env.reset(seed=0, options={"scenario": 1})
    second = env.render()  # a crash before (3 trailers drawn for 2), or the first path
    assert second.shape == first.shape == (120, 160, 3) and not np.array_equal(first, second)
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lookahead_m": (float("nan"),)}, "lookahead_m: expected 1 to 32 distances"),
        ({"lookahead_m": ()}, "lookahead_m: expected 1 to 32 distances"),
        ({"lookahead_m": (1.0, -2.0)}, "lookahead_m: expected 1 to 32 distances"),
        ({"residual_scale": float("inf")}, "residual_scale <= 10"),
        ({"error_scale_m": float("inf")}, "error_scale_m and residual_scale"),
    ],
)
def test_27_non_finite_environment_arguments_are_refused(kwargs, message):
    Env, short = _v1()
    with pytest.raises(ValueError, match=re.escape(message)):
        Env(short, **kwargs)


def test_28_a_misspelt_reset_option_is_refused_and_a_numpy_index_accepted():
    Env, short = _v1()
    env = Env(scenarios=[short, {**short, "path": {"radius_m": 3.0}}])
    with pytest.raises(
        ValueError, match=r"reset options: unknown 'overide' \(expected overrides, scenario, start\)"
    ):
        env.reset(seed=0, options={"overide": {"sensors.pot_noise_deg": 2.0}})
    env.reset(seed=0, options={"scenario": np.int64(1)})
    assert env.scenario.path.length == pytest.approx(2 * math.pi * 3.0)
    with pytest.raises(ValueError, match="scenario: expected an index from 0 to 1"):
        env.reset(seed=0, options={"scenario": 2})


def test_29_a_scenario_of_no_control_step_is_refused_by_the_env():
    Env, short = _v1()
    with pytest.raises(ValueError, match="duration_s: expected at least one control period"):
        Env({**short, "duration_s": 0.004})
