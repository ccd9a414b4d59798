"""The scenario schema drives the loader and the docs: every declared range is enforced, docs are fresh."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from trailersim.scenario import ScenarioError, scenario_from_dict
from trailersim.scenario.docs import render
from trailersim.scenario.schema import KEYS, OPTIONAL, REQUIRED, Derived

ROOT = Path(__file__).resolve().parents[1]
NUMERIC = [k for k in KEYS if k.type in ("number", "integer") and not k.kinds and "[]" not in k.name]


def _nested(dotted: str, value) -> dict:
    *parents, leaf = dotted.split(".")
    out = {leaf: value}
    for p in reversed(parents):
        out = {p: out}
    return out


def test_docs_scenario_md_is_what_the_schema_generates():
    assert (ROOT / "docs" / "scenario.md").read_text(encoding="utf-8") == render(), (
        "regenerate with: python -m trailersim.scenario.docs"
    )


def test_the_docs_list_every_key():
    text = render()
    for key in KEYS:
        leaf = key.name.rpartition(".")[2] if "[]" not in key.name else key.name.split(".", 1)[1]
        assert f"`{leaf}`" in text, key.name


@pytest.mark.parametrize("key", NUMERIC, ids=[k.name for k in NUMERIC])
def test_every_declared_bound_is_enforced_with_the_key_named(key):
    """Just outside each static bound the loader refuses, naming the key; the bound itself is accepted."""
    outside = []
    if isinstance(key.gt, float | int):
        outside.append(key.gt)
    if isinstance(key.ge, float | int):
        outside.append(key.ge - (1 if key.type == "integer" else 1e-6 * max(1.0, abs(key.ge))))
    if isinstance(key.lt, float | int):
        outside.append(key.lt)
    if isinstance(key.le, float | int):
        outside.append(key.le + (1 if key.type == "integer" else 1e-6 * max(1.0, abs(key.le))))
    assert outside, f"{key.name} declares no static bound"
    for value in outside:
        with pytest.raises(ScenarioError, match=re.escape(f"<scenario>: {key.name}: expected")):
            scenario_from_dict(_nested(key.name, value))


@pytest.mark.parametrize("key", NUMERIC, ids=[k.name for k in NUMERIC])
def test_every_static_default_lies_in_its_own_range(key):
    if isinstance(key.default, str) and key.type == "number":  # a word such as "auto"
        assert key.default in key.words
        return
    if isinstance(key.default, Derived) or key.default in (REQUIRED, OPTIONAL):
        pytest.skip("derived or no default")
    d = key.default
    assert key.gt is None or isinstance(key.gt, Derived) or d > key.gt
    assert key.ge is None or isinstance(key.ge, Derived) or d >= key.ge
    assert key.lt is None or isinstance(key.lt, Derived) or d < key.lt
    assert key.le is None or isinstance(key.le, Derived) or d <= key.le


def test_the_objects_carry_the_schema_defaults():
    """The parameter objects hold no defaults of their own: what they get is the schema's."""
    defaults = {k.name: k.default for k in KEYS}
    sc = scenario_from_dict({})
    assert sc.duration_s == defaults["duration_s"]
    assert sc.limits.v_max_mps == defaults["limits.v_max_mps"]
    assert sc.limits.hitch_max_rad == defaults["limits.hitch_max_rad"]
    # derived: with exact readings and fixes the observer and dead reckoning; with declared error the filters
    assert (sc.estimator.hitch, sc.estimator.pose) == ("observer", "dead_reckoning")
    noisy = scenario_from_dict({"sensors": {"pot_backlash_deg": 2.0, "loc_noise_m": 0.005}})
    assert (noisy.estimator.hitch, noisy.estimator.pose) == ("kalman", "ekf")
    assert sc.controller.virtual_link_m == sc.vehicle.hitch_rear_m[-1]  # derived: R_n when reversing
    assert defaults["physics.timestep_s"] == defaults["physics.ground_time_constant_s"] == "auto"
    assert (sc.physics.timestep_s, sc.physics.ground_time_constant_s, sc.step.rule) == (0.002, 0.008, "auto")
    assert sc.physics.floor_friction == defaults["physics.floor_friction"]
    assert sc.physics.caster == defaults["physics.caster"]
    assert sc.metrics.settle_after_s == sc.duration_s / 2  # derived
    assert sc.sensors.adc_bits == defaults["sensors.adc_bits"]
    assert sc.sensors.pot_range_rad == pytest.approx(math.radians(defaults["sensors.pot_range_deg"]))


def test_derived_bounds_follow_the_key_they_depend_on():
    with pytest.raises(
        ScenarioError, match=re.escape("initial.hitch_rad: expected a number > -0.5 and < 0.5")
    ):
        scenario_from_dict({"limits": {"hitch_max_rad": 0.5}, "initial": {"hitch_rad": 0.6}})
    scenario_from_dict({"limits": {"hitch_max_rad": 0.7}, "initial": {"hitch_rad": 0.6}})


def test_a_path_kinds_keys_are_unknown_under_another_kind():
    with pytest.raises(ScenarioError, match=re.escape("path.length_m: unknown key")):
        scenario_from_dict({"path": {"kind": "circle", "length_m": 3.0}})
    with pytest.raises(ScenarioError, match=re.escape("path.radius_m: unknown key")):
        scenario_from_dict({"path": {"kind": "line", "radius_m": 3.0}})


def test_a_segment_is_a_line_or_an_arc_not_both():
    seg = {"line_m": 1.0, "arc_radius_m": 2.0, "arc_angle_rad": 1.0}
    with pytest.raises(ScenarioError, match=r"path.segments\[0\]: expected line_m, or arc_radius_m"):
        scenario_from_dict({"path": {"kind": "segments", "segments": [seg]}})
    arc = {k: v for k, v in seg.items() if k != "line_m"}
    sc = scenario_from_dict({"path": {"kind": "segments", "segments": [{"line_m": 1.0}, arc]}})
    assert sc.path.length == pytest.approx(1.0 + 2.0)
