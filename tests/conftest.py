"""Shared fixtures: the scenario files and short runs of them."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


def scenario_ids(paths):
    return [p.stem for p in paths]


@pytest.fixture(params=SCENARIOS, ids=scenario_ids(SCENARIOS))
def scenario_file(request) -> Path:
    """Every file in scenarios/."""
    return request.param
