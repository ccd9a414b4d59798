"""Hostile input: random and mutated scenario files only ever give exit 0, or exit 2 with one line."""

from __future__ import annotations

import math
import time
import tomllib
import warnings

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from trailersim.cli import main
from trailersim.scenario.schema import KEYS

KEY_NAMES = [k.name for k in KEYS if "[]" not in k.name] + ["bogus", "path.bogus", "physics.patches"]
VALUES = st.one_of(
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-12, 1e12, 1e308, -1e308, 0.5, 3, 20, 21]),
    st.text(max_size=12),
    st.sampled_from(
        ["line", "circle", "polyline", "segments", "ball", "swivel", "kalman", "ekf", "vltm", "x:y"]
    ),
    st.lists(st.floats(-1e6, 1e6), max_size=6),
    st.lists(st.lists(st.floats(-50, 50), min_size=2, max_size=2), max_size=5),
    st.lists(
        st.fixed_dictionaries(
            {"center": st.just([0.0, 0.0]), "size": st.just([1.0, 1.0]), "friction": st.floats(-1, 20)}
        ),
        max_size=3,
    ),
)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return (
            '"' + v.replace("\\\\", "\\\\\\\\").replace('"', '\\\\"').encode("unicode_escape").decode() + '"'
        )
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    return "[" + ", ".join(_toml_value(x) for x in v) + "]"


def _render(settings_: dict) -> str:
    top, tables = [], {}
    for dotted, value in settings_.items():
        section, _, leaf = dotted.rpartition(".")
        line = f"{leaf} = {_toml_value(value)}"
        (tables.setdefault(section, []) if section else top).append(line)
    text = "\n".join(top) + "\n"
    for section, lines in tables.items():
        text += f"[{section}]\n" + "\n".join(lines) + "\n"
    return text


FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _one_line_or_ok(rc: int, err: str) -> None:
    assert rc in (0, 2), err
    if rc == 2:
        assert err.count("\n") == 1 and "Traceback" not in err, err


@FUZZ
@given(st.dictionaries(st.sampled_from(KEY_NAMES), VALUES, max_size=5))
def test_mutated_scenarios_check_and_run_cleanly(tmp_path, capsys, settings_):
    text = _render(settings_)
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        pass  # invalid TOML is a case too
    path = tmp_path / "fuzz.toml"
    path.write_text(text)
    start = time.perf_counter()
    rc = main(["check", str(path)])
    _one_line_or_ok(rc, capsys.readouterr().err)
    assert time.perf_counter() - start < 10.0
    rc = main(
        [
            "run",
            str(path),
            "--engine",
            "kinematic",
            "--duration",
            "0.3",
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ]
    )
    _one_line_or_ok(rc, capsys.readouterr().err)
    assert time.perf_counter() - start < 30.0


@FUZZ
@given(st.binary(max_size=300))
def test_random_bytes_are_bad_input_not_a_crash(tmp_path, capsys, data):
    path = tmp_path / "junk.toml"
    path.write_bytes(data)
    _one_line_or_ok(main(["check", str(path)]), capsys.readouterr().err)


# -- user code and sweeps thrown at run and batch -------------------------------------------------------

ANSWERS = [  # what a hostile user controller's step does
    "return (float('nan'), 0.0)",
    "return (0.05, 0.0, 1.0)",
    "return 'fast'",
    "return None",
    "raise RuntimeError('no')",
    "import sys; sys.exit(1)",
    "return __import__('trailersim.control.protocol', fromlist=['P']).Proposal(0.05, 0.0, 'x')",
    "return (1e300, -1e300)",
    "return [0.05, 0.01]",
]
SWEPT = st.sampled_from(
    [
        ('"vehicle.trailers"', "[0, 1, 21]"),
        ('"path.speed_mps"', "[0.05, -1.0]"),
        ('"path.center"', "[[0.0, 0.0], [1.0, 0.0]]"),
        ('"seed"', "[1, 18446744073709551615]"),
        ('"world.bumps.0.height_m"', "[0.01]"),
        ('"controller.kind"', '["vltm", "ctl.py:make", "nope"]'),
        ('"sensors.pot_noise_deg"', '[0.0, "a"]'),
    ]
)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(ANSWERS), st.lists(SWEPT, min_size=1, max_size=2, unique_by=lambda kv: kv[0]))
def test_user_controllers_and_sweeps_thrown_at_run_and_batch_end_cleanly(tmp_path, capsys, answer, grid):
    (tmp_path / "ctl.py").write_text(
        f"class C:\n    def step(self, obs):\n        {answer}\n\ndef make(context):\n    return C()\n"
    )
    scenario = tmp_path / "s.toml"
    scenario.write_text('duration_s = 0.3\n[controller]\nkind = "ctl.py:make"\n')
    rc = main(["run", str(scenario), "--engine", "kinematic", "--out", str(tmp_path / "o"), "--quiet"])
    _one_line_or_ok(rc, capsys.readouterr().err)
    sweep = tmp_path / "sweep.toml"
    lines = "\n".join(f"{k} = {v}" for k, v in grid)
    sweep.write_text(f'base = "s.toml"\nengines = ["kinematic"]\n[grid]\n{lines}\n')
    rc = main(["batch", str(sweep), "--workers", "1", "--quiet", "--out", str(tmp_path / "b")])
    _one_line_or_ok(rc, capsys.readouterr().err)


# -- round four's surfaces: the world's lists, height-field files, report inputs, environment options ----

NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, 1e-200, -1.0, 1e6, 0.3, 2.0])
)
POINT = st.lists(NUMBER, min_size=0, max_size=3)
ELEMENT = st.sampled_from(["walls", "boxes", "cylinders", "ramps", "bumps"])
TABLE = st.dictionaries(
    st.sampled_from(
        [
            "from",
            "to",
            "center",
            "size",
            "radius_m",
            "height_m",
            "thickness_m",
            "rise_m",
            "yaw_rad",
            "length_m",
            "width_m",
            "bogus",
        ]
    ),
    st.one_of(NUMBER, POINT),
    max_size=6,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(ELEMENT, st.lists(TABLE, max_size=3), max_size=3))
def test_random_world_lists_check_cleanly(tmp_path, capsys, lists):
    text = "duration_s = 1.0\n[world]\n" + "".join(
        f"{key} = [{', '.join(_toml_value(t) for t in tables)}]\n" for key, tables in lists.items()
    )
    path = tmp_path / "world.toml"
    path.write_text(text)
    _one_line_or_ok(main(["check", str(path)]), capsys.readouterr().err)


HEIGHTS = st.one_of(
    st.tuples(
        st.sampled_from(["f8", "f4", "f2", "i1", "i8", "u1", "?", "c16", "U3"]),
        st.integers(0, 40),
        st.integers(0, 40),
    ),
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(HEIGHTS, st.floats(allow_nan=True, allow_infinity=True), st.booleans())
def test_random_height_field_files_check_cleanly(tmp_path, capsys, spec, value, truncate):
    import numpy as np

    dtype, rows, cols = spec
    heights = np.zeros((rows, cols), dtype=np.dtype(dtype))
    if heights.size and dtype[0] in "fc":
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a float16 or float32 overflows to inf: a case too
            heights.flat[0] = value
    np.save(tmp_path / "floor.npy", heights)
    if truncate:  # a file cut short
        data = (tmp_path / "floor.npy").read_bytes()
        (tmp_path / "floor.npy").write_bytes(data[: len(data) // 2])
    path = tmp_path / "s.toml"
    path.write_text('duration_s = 1.0\n[world.heightfield]\nfile = "floor.npy"\nresolution_m = 1.0\n')
    _one_line_or_ok(main(["check", str(path)]), capsys.readouterr().err)


JSON = st.recursive(
    st.one_of(st.none(), st.booleans(), st.floats(allow_nan=False), st.text(max_size=8)),
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=12,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.one_of(
        JSON,
        st.fixed_dictionaries(
            {"engines": JSON}, optional={"versions": JSON, "comparison": JSON, "scenario_file": JSON}
        ),
    )
)
def test_random_summaries_report_cleanly(tmp_path, capsys, summary):
    import json

    folder = tmp_path / "run"
    folder.mkdir(exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(summary))
    _one_line_or_ok(main(["report", str(folder)]), capsys.readouterr().err)


_ENV = {}


@settings(max_examples=25, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(["scenario", "overrides", "start", "overide", "seed"]),
        st.one_of(
            st.integers(-3, 3),
            st.dictionaries(st.sampled_from(["limits.v_max_mps", "bogus", "duration_s"]), NUMBER, max_size=2),
            st.dictionaries(
                st.sampled_from(["lateral_offset_m", "hitch_rad", "speed"]),
                st.tuples(NUMBER, NUMBER),
                max_size=2,
            ),
            st.text(max_size=5),
        ),
        max_size=3,
    )
)
def test_random_reset_options_are_a_value_error_or_an_episode(options):
    """Any options: an episode that starts (its observation inside the space) or a ValueError/ScenarioError
    that says what was wrong; never another exception."""
    from trailersim.envs.v1 import DEFAULT_SCENARIO, TrailerTrackingV1Env
    from trailersim.scenario import ScenarioError

    if "env" not in _ENV:
        short = {**DEFAULT_SCENARIO, "duration_s": 2.0}
        _ENV["env"] = TrailerTrackingV1Env(scenarios=[short, {**short, "path": {"radius_m": 3.0}}])
    env = _ENV["env"]
    try:
        obs, _ = env.reset(seed=0, options=options)
    except (ValueError, ScenarioError) as err:
        assert str(err)
        return
    assert env.observation_space.contains(obs)
