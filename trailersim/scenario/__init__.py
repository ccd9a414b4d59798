"""Scenario files: the schema of every key, the strict loader, and the generated key reference.

- :mod:`trailersim.keys` (below every layer): what a key is (type, default, unit, range, meaning).
- :mod:`~trailersim.scenario.schema`: every key once (the built-ins' own from the catalogue).
- :mod:`~trailersim.scenario.reader`: typed TOML table reading with one-line errors.
- :mod:`~trailersim.scenario.loader`: from a file to a validated :class:`Scenario`.
- :mod:`~trailersim.scenario.docs`: ``docs/scenario.md``, generated from the schema.
"""

from __future__ import annotations

from trailersim.scenario.loader import Scenario, load_scenario, scenario_from_dict
from trailersim.scenario.reader import ScenarioError, read_toml_file

__all__ = ["Scenario", "ScenarioError", "load_scenario", "read_toml_file", "scenario_from_dict"]
