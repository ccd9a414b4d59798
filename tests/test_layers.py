"""The package's layers, as ``pyproject.toml`` writes them, hold: no import runs up a layer, none closes a cycle.

The contracts are import-linter's (``[tool.importlinter]``); these tests run them, check that every
subpackage and top-level module of ``trailersim`` sits in a layer (a new one cannot slip past the
contracts), and that the contracts do fail on a planted upward import and a planted cycle (so the checks
are not vacuous).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("importlinter")

ROOT = Path(__file__).resolve().parents[1]


def _config() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]


LINT = "import sys; from importlinter.cli import lint_imports; sys.exit(lint_imports(no_cache=True))"


def _lint(root: Path) -> subprocess.CompletedProcess:
    """import-linter on the package in ``root`` (its own process: the package found is that one)."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run(
        [sys.executable, "-c", LINT], cwd=root, env=env, capture_output=True, text=True, timeout=300
    )


def test_the_import_contracts_are_kept():
    result = _lint(ROOT)
    assert result.returncode == 0, result.stdout[-3000:]


def test_every_part_of_the_package_is_in_a_layer():
    (layers,) = [c for c in _config()["contracts"] if c["type"] == "layers"]
    placed = {m.strip() for layer in layers["layers"] for m in layer.split("|")}
    package = ROOT / "trailersim"
    parts = {f"trailersim.{p.name}" for p in package.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    parts |= {f"trailersim.{p.stem}" for p in package.glob("*.py") if p.stem not in ("__init__", "__main__")}
    assert parts - placed == set(), "a part of the package in no layer"
    assert placed - parts == set(), "a layer names no part of the package"


def _copy_with(tmp_path: Path, module: str, line: str) -> Path:
    """A copy of the package (and its contracts) whose ``module`` (a path under ``trailersim/``) ends with
    ``line``."""
    copy = tmp_path / "copy"
    shutil.copytree(ROOT / "trailersim", copy / "trailersim", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", copy / "pyproject.toml")
    path = copy / "trailersim" / module
    path.write_text(path.read_text() + f"\n{line}  # noqa\n")
    return copy


def test_an_upward_import_breaks_the_layers(tmp_path):
    # the kinematics (a low layer) reaching up to the scenario loader
    copy = _copy_with(tmp_path, "kinematics/chain.py", "from trailersim.scenario import loader as _up")
    result = _lint(copy)
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]
    assert "trailersim.kinematics.chain -> trailersim.scenario.loader" in result.stdout


def test_a_cycle_inside_a_layer_breaks_the_acyclic_contract(tmp_path):
    # paths ← reference already; paths → reference closes a circle within one layer
    copy = _copy_with(
        tmp_path, "kinematics/paths.py", "from trailersim.kinematics import reference as _circle"
    )
    result = _lint(copy)
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]
    assert "No cycles" in result.stdout and "BROKEN" in result.stdout
    assert "trailersim.kinematics" in result.stdout and ".paths" in result.stdout
