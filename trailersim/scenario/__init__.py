"""Scenario files: the schema of every key, the strict loader, and the generated key reference.

- :mod:`~trailersim.scenario.keys`: what a key is (type, default, unit, range, meaning).
- :mod:`~trailersim.scenario.schema`: every key once.
- :mod:`~trailersim.scenario.reader`: typed TOML table reading with one-line errors.
- :mod:`~trailersim.scenario.loader`: from a file to a validated :class:`Scenario`.
- :mod:`~trailersim.scenario.docs`: ``docs/scenario.md``, generated from the schema.

The names below are loaded when first used, so that :mod:`trailersim.registry` can describe its keys with
:mod:`~trailersim.scenario.keys` while the schema reads the registry.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from trailersim.scenario.loader import Scenario, load_scenario, scenario_from_dict
    from trailersim.scenario.reader import ScenarioError, read_toml_file

_HOME = {
    "Scenario": "trailersim.scenario.loader",
    "load_scenario": "trailersim.scenario.loader",
    "scenario_from_dict": "trailersim.scenario.loader",
    "ScenarioError": "trailersim.scenario.reader",
    "read_toml_file": "trailersim.scenario.reader",
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(importlib.import_module(_HOME[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Scenario", "ScenarioError", "load_scenario", "read_toml_file", "scenario_from_dict"]
