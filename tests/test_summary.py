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
    from trailersim.engines.trace import physics_columns

    tr = _trace(np.random.default_rng(4), extra=physics_columns(2))
    kw = {"settle_after_s": 1.0, "period_s": 0.01, "reference": {"path_kind": "line"}}
    physics, kinematic = engine_summary(tr, Engine.PHYSICS, **kw), engine_summary(tr, Engine.KINEMATIC, **kw)
    assert physics["slip"] == slip(tr) and "slip" not in kinematic and "dynamics" not in kinematic
    assert physics["reference"] == kinematic["reference"] == {"path_kind": "line"}
    assert (
        physics["status"] == "ok"
        and physics["tracking"] == summarize(tr, settle_after_s=1.0, period_s=0.01)["tracking"]
    )


def test_dynamics_block_and_the_parting_time_equal_a_plain_loop():
    """Achieved against commanded, row by row: row k's measured speed against the command of row k − 1;
    the engines part at the first row where the hinges are more than 1 cm apart."""
    from trailersim.engines.trace import physics_columns
    from trailersim.outputs.summary import dynamics

    rng = np.random.default_rng(7)
    phys = _trace(rng, n=2, extra=physics_columns(2))
    cols = phys.columns
    phys.data[:, cols.index("torque_saturated")] = rng.integers(0, 2, len(phys.data))
    d = dynamics(phys)
    v, vc = phys.column("v0_actual"), phys.column("v0_cmd")
    errors = [v[0]] + [v[k] - vc[k - 1] for k in range(1, len(v))]
    assert d["v0_tracking_rms_mps"] == pytest.approx(math.sqrt(sum(e * e for e in errors) / len(errors)))
    assert d["v0_tracking_max_mps"] == pytest.approx(max(abs(e) for e in errors))
    assert d["torque_saturated_fraction"] == pytest.approx(phys.column("torque_saturated").mean())
    kin = _trace(np.random.default_rng(8), n=2)
    kin.data[:, kin.columns.index("hinge_x")] = phys.column("hinge_x")
    kin.data[:, kin.columns.index("hinge_y")] = phys.column("hinge_y")
    assert compare(kin, phys)["parted_at_s"] is None  # the same hinges: never apart
    kin.data[120:, kin.columns.index("hinge_x")] += 0.0101
    kin.data[60, kin.columns.index("hinge_y")] += 0.009  # close, but not apart
    c = compare(kin, phys)
    assert c["parted_at_s"] == pytest.approx(1.2)
    assert c["at_parting"]["hinge_diff_m"] == pytest.approx(0.0101)
    assert c["at_parting"]["v0_cmd_mps"] == phys.column("v0_cmd")[120]
