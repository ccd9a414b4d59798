"""The sweep file format, and the list of runs a batch is given.

A *sweep file* (TOML) names a base scenario and a grid over scenario keys::

    base = "circle_r2.toml"          # relative to the sweep file
    seeds = 3                        # seeds per grid point (default 1)
    engines = ["kinematic", "physics"]  # default: both
    [set]                            # fixed overrides for every run
    duration_s = 60.0
    [grid]                           # every combination is run
    "vehicle.trailers" = [1, 2, 3]
    "sensors.pot_noise_deg" = [0.0, 1.0]

Seed ``k`` of a sweep is drawn from ``numpy.random.SeedSequence(base_seed)``
(its k-th spawned child), the same for every grid point, so every run is
reproducible on its own with ``trailersim run BASE --seed N`` and the grid
points share their noise (common random numbers). A grid that sweeps ``seed``
itself runs each swept seed as it is (one per grid point: ``seeds`` must be 1).
"""

from __future__ import annotations

import collections
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.engines import ENGINES, Engine
from trailersim.outputs.tables import json_text
from trailersim.scenario import ScenarioError, load_scenario, read_toml_file
from trailersim.scenario.reader import Table

MAX_RUNS = 100_000  # runs in one sweep: a day of physics runs on two cores, or a few hours kinematic


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a scenario file, the overrides to apply, the engines to run.

    Attributes:
        run_id: stable identifier (file-name safe), unique in the batch.
        scenario: path of the scenario file.
        overrides: dotted scenario keys to set, the seed included.
        swept: the swept values of this run (dotted key → value), for the table.
        engines: engines to run.
        fingerprint: the resolved scenario's fingerprint (every key after overrides and defaults,
            the seed, the trailersim version).
        verify: check the physics run against a finer step (``"failures"``, ``"all"``; None: not), see
            :mod:`trailersim.runs.verify`.
    """

    run_id: str
    scenario: str
    overrides: Mapping[str, Any]
    swept: Mapping[str, Any] = field(default_factory=dict)
    engines: tuple[Engine, ...] = ENGINES
    fingerprint: str = ""
    verify: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "engines", tuple(map(Engine, self.engines)))

    @property
    def identity(self) -> str:
        """What made the run: the scenario's fingerprint and the engines, hashed. A batch reuses a saved
        run only when its identity matches."""
        made = {"scenario": self.fingerprint, "engines": [e.value for e in self.engines]}
        if self.verify:  # a verified run has more in its rows (unverified runs keep their identity)
            made["verify"] = self.verify
        text = json.dumps(made)
        return hashlib.sha256(text.encode()).hexdigest()


def safe_name(text: str) -> str:
    """``text`` as a file name: other characters than letters, digits and ``._=-`` replaced, and a hash
    of ``text`` appended when anything was replaced or the name is long (so names stay unambiguous)."""
    safe = "".join(c if c.isalnum() or c in "._=-" else "_" for c in text)
    if len(safe) > 120 or safe != text:
        safe = f"{safe[:100]}_{hashlib.sha1(text.encode()).hexdigest()[:10]}"
    return safe


def _run_id(stem: str, swept: Mapping[str, Any], seed_index: int) -> str:
    parts = [stem] + [f"{k.split('.')[-1]}={json_text(v)}" for k, v in swept.items()] + [f"seed{seed_index}"]
    return safe_name("__".join(parts))


def derived_seeds(base_seed: int, count: int) -> list[int]:
    """``count`` seeds spawned from ``SeedSequence(base_seed)``, as scenario seeds (uint32)."""
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(base_seed).spawn(count)]


def is_sweep(raw: Mapping[str, Any]) -> bool:
    """A sweep file has a ``base`` or a ``grid``; a scenario file may have neither."""
    return "base" in raw or "grid" in raw


def load_sweep(path: str | Path) -> list[RunSpec]:
    """Expand a sweep file into its runs, validating every combination as a scenario.

    Raises:
        ScenarioError: bad sweep file (unknown key, empty grid, wrong types) or
            a grid point that is not a valid scenario; the message names the
            sweep file and the key.
    """
    path = Path(path)
    raw = read_toml_file(path)
    top = Table(str(path), "", raw)
    base_name = top.string("base")
    base = (path.parent / base_name).resolve()
    if not base.is_file():
        raise top.error("base", "a scenario file (relative to the sweep file)", base_name)
    seeds = top.integer("seeds", 1, ge=1, le=100000)
    engines = top.value("engines", [e.value for e in ENGINES])
    if (
        not isinstance(engines, list)
        or not engines
        or not set(engines) <= {e.value for e in ENGINES}
        or len(set(engines)) != len(engines)
    ):
        raise top.error("engines", 'a non-empty list of "kinematic" and "physics"', engines)
    fixed = top.table("set").data
    grid_table = top.table("grid")
    grid = grid_table.data
    top.done()
    if "grid" in raw and not grid:
        raise grid_table.error("", "at least one key with a non-empty list of values", {})
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise grid_table.error(key, "a non-empty list of values", values)
    runs = math.prod(len(v) for v in grid.values()) * seeds
    if runs > MAX_RUNS:  # refused before a single point is built
        sizes = " × ".join(str(len(v)) for v in grid.values())
        raise grid_table.error("", f"at most {MAX_RUNS} runs, got {runs} ({sizes} points × {seeds} seeds)")
    if "seed" in grid and seeds > 1:
        raise top.error(
            "seeds", 'one seed per grid point when the grid sweeps "seed" (the swept seed is the seed)', seeds
        )
    base_raw = read_toml_file(base)
    # the base seed: the same at every grid point (it is not swept), read with the first point so that
    # [set] is never validated alone (a [set] value may need a swept one beside it)
    first = {k: v[0] for k, v in grid.items() if k != "seed"}
    try:
        base_seed = load_scenario(base, {**fixed, **first}, raw=base_raw).seed
    except ScenarioError:  # the first point is bad: the loop below names it
        base_seed = 0
    seed_values = derived_seeds(base_seed, seeds)
    keys = list(grid)
    specs = []
    for combo in itertools.product(*(grid[k] for k in keys)):
        swept = dict(zip(keys, combo, strict=True))
        overrides = {**fixed, **swept}
        try:
            load_scenario(base, overrides, raw=base_raw)
        except ScenarioError as err:
            where = ", ".join(f"{k} = {json_text(v)}" for k, v in swept.items()) or "set"
            detail = str(err).split(": ", 1)[-1]
            raise ScenarioError(f"{path}: grid point {where}: {detail}") from None
        for k, seed in enumerate([swept["seed"]] if "seed" in swept else seed_values):
            spec = RunSpec(
                run_id=_run_id(base.stem, swept, k),
                scenario=str(base),
                overrides={**overrides, "seed": seed},
                swept=swept,
                engines=tuple(map(Engine, engines)),
            )
            specs.append(
                replace(spec, fingerprint=load_scenario(base, spec.overrides, raw=base_raw).fingerprint)
            )
    return specs


def collect_runs(inputs: Sequence[str | Path], engines: Sequence[Engine] | None = None) -> list[RunSpec]:
    """Runs of scenario files, folders of scenario files (sorted) and sweep files, in order."""
    specs: list[RunSpec] = []
    for item in inputs:
        p = Path(item)
        files = sorted(p.glob("*.toml")) if p.is_dir() else [p]
        if p.is_dir() and not files:
            raise ScenarioError(f"{p}: no .toml files in this folder")
        for f in files:
            raw = read_toml_file(f)
            if is_sweep(raw):
                found = load_sweep(f)
                if engines is not None:
                    found = [replace(s, engines=tuple(engines)) for s in found]
                specs.extend(found)
            else:
                sc = load_scenario(f, raw=raw)  # validate now, not in a worker
                specs.append(
                    RunSpec(
                        run_id=_run_id(f.stem, {}, 0).removesuffix("__seed0"),
                        scenario=str(f),
                        overrides={},
                        engines=tuple(engines or ENGINES),
                        fingerprint=sc.fingerprint,
                    )
                )
    counts = collections.Counter(s.run_id for s in specs)  # linear: a 100k-run sweep checks in a blink
    dupes = sorted(i for i, c in counts.items() if c > 1)
    if dupes:
        raise ScenarioError(f"{dupes[0]}: the same run appears twice in this batch")
    return specs
