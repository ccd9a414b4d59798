"""Summary metrics against an obvious loop over a hand-made trace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.metrics import compare, summarize
from trailersim.simulation import Trace, trace_columns


def _trace(rng, rows=200, n=2):
    cols = trace_columns(n)
    data = rng.normal(0.0, 0.05, (rows, len(cols)))
    data[:, cols.index("t")] = np.arange(rows) * 0.01
    data[:, cols.index("err_m")] = np.abs(data[:, cols.index("err_m")])
    data[:, cols.index("saturated")] = rng.integers(0, 2, rows)
    return Trace(columns=cols, data=data, status="ok", reason="", control_steps=rows - 1, wall_time_s=0.1)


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
