"""Adding a compiled controller is its module, one catalogue entry and one dispatch branch: done here, in a
copy of the package, with a controller that copies VLTM under another name; its runs are VLTM's to the bit,
and they run compiled (not through Python).

The copy compiles the kinematic loop afresh (its own numba cache), so this is one of the suite's longer
tests; it runs one short kinematic scenario."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from trailersim.control.catalogue import CHOICES, CONTROLLERS, HITCH_ESTIMATORS, POSE_ESTIMATORS
from trailersim.engines.dispatch import ControllerPart, HitchPart, PosePart

ROOT = Path(__file__).resolve().parents[1]

ENTRY = """
CONTROLLERS["vltm_copy"] = Entry(
    name="vltm_copy",
    description="VLTM again (a test's copy)",
    factory=lambda context, p: vltm_copy.make(context),
    cls=vltm_copy.VLTMController,
    code=VLTM_COPY,
    idle=vltm_copy.idle_face,
    keys=(vltm_copy.GAIN, vltm_copy.FEEDFORWARD),
)
"""
BRANCH = """    if part.code == VLTM_COPY:
        return vltm_copy.vltm_kernel(part.vltm_copy, rear, front, pose, phi, ref_x, ref_y, ref_psi, lo, hi)
    raise ValueError("no built-in controller has this kernel code")"""

RUN = """
import json, sys
import numpy as np
from trailersim.build import make_loop
from trailersim.engines.loop import run_closed_loop
from trailersim.scenario import load_scenario

out = {}
for kind in ("vltm", "vltm_copy"):
    sc = load_scenario("scenarios/circle_r2.toml", {"duration_s": 20.0, "controller.kind": kind})
    loop = make_loop(sc, "kinematic")
    compiled = loop.compiled()
    trace = run_closed_loop(loop)
    out[kind] = {"compiled": compiled, "status": trace.status.value, "data": trace.data.tobytes().hex()}
json.dump(out, sys.stdout)
"""


def _package_with_a_copy_of_vltm(root: Path) -> None:
    shutil.copytree(ROOT / "trailersim", root / "trailersim", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "scenarios", root / "scenarios")
    control = root / "trailersim" / "control"
    # 1. its module
    shutil.copy(control / "vltm.py", control / "vltm_copy.py")
    # 2. one catalogue entry (and its code)
    catalogue = control / "catalogue.py"
    text = catalogue.read_text()
    text = text.replace(
        "from trailersim.control import linear,", "from trailersim.control import vltm_copy, linear,"
    )
    text = text.replace(
        "VLTM, LQ_PATH, PURSUIT_LQ = 1, 2, 3", "VLTM, LQ_PATH, PURSUIT_LQ, VLTM_COPY = 1, 2, 3, 4"
    )
    text = text.replace(
        "\nHITCH_ESTIMATORS: dict[str, Entry]", ENTRY + "\nHITCH_ESTIMATORS: dict[str, Entry]"
    )
    catalogue.write_text(text)
    # 3. one dispatch branch
    dispatch = root / "trailersim" / "engines" / "dispatch.py"
    text = dispatch.read_text()
    text = text.replace("    VLTM,\n", "    VLTM,\n    VLTM_COPY,\n", 1)
    text = text.replace(
        "from trailersim.control.vltm import vltm_kernel",
        "from trailersim.control import vltm_copy\nfrom trailersim.control.vltm import vltm_kernel",
    )
    text = text.replace('    raise ValueError("no built-in controller has this kernel code")', BRANCH, 1)
    dispatch.write_text(text)


def test_a_compiled_controller_added_in_three_places_runs_compiled_and_as_its_original(tmp_path):
    _package_with_a_copy_of_vltm(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    result = subprocess.run(
        [sys.executable, "-c", RUN], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900
    )
    assert result.returncode == 0, result.stderr[-3000:]
    runs = json.loads(result.stdout)
    assert runs["vltm_copy"]["compiled"] and runs["vltm"]["compiled"]
    assert runs["vltm"]["status"] == "ok"
    assert runs["vltm_copy"]["status"] == runs["vltm"]["status"]
    assert runs["vltm_copy"]["data"] == runs["vltm"]["data"]  # every logged value, to the bit


def test_the_parts_have_one_face_per_catalogue_entry_with_a_face():
    for part, entries in (
        (ControllerPart, CONTROLLERS),
        (HitchPart, HITCH_ESTIMATORS),
        (PosePart, POSE_ESTIMATORS),
    ):
        faces = [name for name in part._fields if name not in ("code", "state")]
        assert faces == [e.name for e in entries.values() if e.idle is not None]


def test_every_entry_has_its_own_kernel_code_and_user_code_none():
    for entries in CHOICES.values():
        codes = [e.code for e in entries.values()]
        assert len(set(codes)) == len(codes) and 0 not in codes  # 0: user code (PYTHON)
