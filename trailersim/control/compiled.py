"""The built-in controllers' kernels behind one compiled call, for the engines' compiled loops.

Each built-in controller class (``vltm``, ``lq_path``, ``pursuit_lq``) keeps its
per-step law in a numba kernel and carries ``code``, ``prm``, ``table`` and
``state`` for it; its ``step`` is a thin wrapper of the kernel. A controller
of one of these exact classes runs inside the compiled loop; any other (a
user's, or a subclass that overrides ``step``) runs at Python speed through
the same loop, between its compiled halves.
"""

from __future__ import annotations

from numba import njit

from trailersim.control.lq_path import LQPathController, lq_path_kernel
from trailersim.control.pursuit_lq import PursuitLQController, pursuit_kernel
from trailersim.control.vltm import VLTMController, vltm_kernel

PYTHON, VLTM, LQ_PATH, PURSUIT_LQ = 0, 1, 2, 3  # kernel codes (0: no kernel, call ``step``)
COMPILED = {VLTMController: VLTM, LQPathController: LQ_PATH, PursuitLQController: PURSUIT_LQ}


def kernel_code(controller: object) -> int:
    """The kernel code of a controller: its class's, or :data:`PYTHON` for any other class."""
    code = COMPILED.get(type(controller), PYTHON)
    if code == LQ_PATH and not len(controller.table):
        controller.prepare()
    return code


@njit(cache=True)
def controller_kernel(
    code, prm, table, state, rear, front, path, pose, phi, ref_x, ref_y, ref_psi, ref_s, lo, hi
):
    """The step of the built-in controller ``code``: ``(v0, ω0, ref_speed)`` (see each kernel)."""
    if code == VLTM:
        return vltm_kernel(prm, rear, front, pose, phi, ref_x, ref_y, ref_psi, lo, hi)
    if code == LQ_PATH:
        return lq_path_kernel(prm, table, state, rear, front, path, pose, phi, ref_s, lo, hi)
    return pursuit_kernel(prm, table, state, rear, front, path, pose, phi, ref_s, lo, hi)
