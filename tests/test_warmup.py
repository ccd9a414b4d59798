"""``trailersim warmup`` compiles what a run needs: after it, a run of either engine only loads kernels
from the cache (numba's own cache log says so), and the command refuses bad input."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from trailersim.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _trailersim(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "trailersim", *args],
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_after_the_warmup_a_run_compiles_nothing(tmp_path, engine):
    warm = _trailersim("warmup", "--engine", engine, "--quiet")
    assert warm.returncode == 0, warm.stderr[-2000:]
    run = _trailersim(
        "run",
        "scenarios/rectangle.toml",  # another scenario than the warm-up's: the kernels' types are the same
        "--engine",
        engine,
        "--duration",
        "2",
        "--out",
        str(tmp_path / "out"),
        "--quiet",
        env={"NUMBA_DEBUG_CACHE": "1"},
    )
    assert run.returncode == 0, run.stderr[-2000:]
    log = run.stdout + run.stderr
    assert "[cache] data loaded" in log  # it did use the cache
    assert "[cache] data saved" not in log  # and compiled nothing new


def test_warmup_refuses_bad_workers(capsys):
    assert main(["warmup", "--workers", "0"]) == 2
    assert "--workers: expected an integer from 1 to 64" in capsys.readouterr().err
