"""Summary metrics against an obvious loop over a hand-made trace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.engines import Engine, Status
from trailersim.engines.loop import Trace, trace_columns
from trailersim.outputs.summary import compare, engine_summary, slip, summarize

PHYSICS_COLUMNS = ("lat_vel_0", "lat_vel_1", "lat_vel_2", "wheel_slip_left", "wheel_slip_right")


def _trace(rng, rows=200, n=2, extra=()):
    cols = trace_columns(n, extra)
    data = rng.normal(0.0, 0.05, (rows, len(cols)))
    data[:, cols.index("t")] = np.arange(rows) * 0.01
    data[:, cols.index("err_m")] = np.abs(data[:, cols.index("err_m")])
    data[:, cols.index("saturated")] = rng.integers(0, 2, rows)
    return Trace(
        columns=cols, data=data, status=Status.OK, reason="", control_steps=rows - 1, wall_time_s=0.1
    )


def test_summary_equals_a_plain_loop():
    tr = _trace(np.random.default_rng(5))
    s = summarize(tr, settle_after_s=1.0, period_s=0.01)
    t, err = tr.column("t"), tr.column("err_m")
    settled = [e for ti, e in zip(t, err, strict=True) if ti >= 1.0]
    assert s["tracking"]["rms_m"] == pytest.approx(math.sqrt(sum(e * e for e in err) / len(err)))
    assert s["tracking"]["settled_rms_m"] == pytest.approx(
        math.sqrt(sum(e * e for e in settled) / len(settled))
    )
    assert s["tracking"]["settled_max_m"] == max(settled)
    v = tr.column("v0_cmd")
    rates = [abs(v[0]) / 0.01] + [abs(v[k] - v[k - 1]) / 0.01 for k in range(1, len(v))]
    assert s["inputs"]["dv_abs_max"] == pytest.approx(max(rates))
    assert s["inputs"]["saturated_fraction"] == pytest.approx(tr.column("saturated").mean())
    assert s["hitch"]["final_rad"] == pytest.approx(
        list(tr.data[-1, [tr.columns.index("phi_1"), tr.columns.index("phi_2")]])
    )


def test_settled_figures_are_null_when_the_run_stopped_before_settling():
    s = summarize(_trace(np.random.default_rng(1)), settle_after_s=100.0, period_s=0.01)
    assert math.isnan(s["tracking"]["settled_rms_m"])


def test_comparison_over_common_rows():
    rng = np.random.default_rng(2)
    a, b = _trace(rng), _trace(rng, rows=150)
    c = compare(a, b)
    assert c["rows_compared"] == 150
    dx = b.column("hinge_x") - a.column("hinge_x")[:150]
    dy = b.column("hinge_y") - a.column("hinge_y")[:150]
    assert c["hinge_rms_diff_m"] == pytest.approx(math.sqrt(np.mean(dx**2 + dy**2)))


def test_slip_block_equals_a_plain_loop():
    tr = _trace(np.random.default_rng(3), extra=PHYSICS_COLUMNS)
    s = slip(tr)
    for i in range(3):
        col = tr.column(f"lat_vel_{i}")
        assert s["axle_lateral_rms_mps"][f"body_{i}"] == pytest.approx(
            math.sqrt(sum(x * x for x in col) / len(col))
        )
        assert s["axle_lateral_max_mps"][f"body_{i}"] == max(abs(x) for x in col)
    left = tr.column("wheel_slip_left")
    assert s["wheel_slip_rms_mps"]["left"] == pytest.approx(math.sqrt(sum(x * x for x in left) / len(left)))


def test_only_physics_summaries_have_a_slip_block():
    tr = _trace(np.random.default_rng(4), extra=PHYSICS_COLUMNS)
    kw = {"settle_after_s": 1.0, "period_s": 0.01, "reference": {"path_kind": "line"}}
    physics, kinematic = engine_summary(tr, Engine.PHYSICS, **kw), engine_summary(tr, Engine.KINEMATIC, **kw)
    assert physics["slip"] == slip(tr) and "slip" not in kinematic
    assert physics["reference"] == kinematic["reference"] == {"path_kind": "line"}
    assert (
        physics["status"] == "ok"
        and physics["tracking"] == summarize(tr, settle_after_s=1.0, period_s=0.01)["tracking"]
    )
