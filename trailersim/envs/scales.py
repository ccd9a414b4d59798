"""How an observation's parts are scaled: v1's by the limits alone, v2's by their spread as well.

v1 divides each part by a limit (the hitch angles by ``hitch_max_rad``, the errors by ``lost_track_m``,
the path ahead by the farthest look-ahead plus ``lost_track_m``), so each part's bound is about 1. Under
the reference controller most parts then move by a hundredth of that or less: on v1's default task
(one trailer, VLTM, 20 starts) the along-path error's spread is 0.003, the heading's cosine's 0.006 and
the path ahead's 0.001–0.04, and a millimetre of error is 0.001 of the input, which a policy's first
layer barely sees.

v2 keeps v1's values and passes the parts that tracking is about through a signed logarithm,
``asinh((x − centre) / width)``: linear, of slope ``1 / width``, within a width of the centre, and
logarithmic beyond, so a part's bound stays a few units while its typical values are of order one.
The widths are physical, each about that part's spread under VLTM on v1's default task (the figures
above, rounded), so the same width serves any scenario:

==================  ==================================  ==============================================
part                centre                              width
==================  ==================================  ==============================================
``hitch``           0                                   :data:`HITCH_WIDTH_RAD` (VLTM's spread 0.076)
``error``           0                                   :data:`ERROR_WIDTH_M` (spread 3 mm along, 17 mm
                                                        across)
``heading`` sin     0                                   :data:`HEADING_WIDTH` (spread 0.058)
``heading`` cos     1                                   ``HEADING_WIDTH² / 2`` (1 − cos ≈ angle² / 2)
                                                        (spread 0.006)
``ahead``           the look-ahead point on a straight  along: :data:`ERROR_WIDTH_M` (spread 3–10 mm);
                    path, ``(d, 0)``                    across: :data:`AHEAD_WIDTH` × the look-ahead
                                                        distance ``d`` (spread 20–115 mm for 0.25–2 m)
==================  ==================================  ==============================================

``speed``, ``command`` and ``time_left`` are already of order one and are kept as v1 has them. A
signed logarithm is monotone, so the pair (sin, cos − 1) still names the heading without a wrap; its
slope is at most ``1 / width``, so a part's jump per step is at most v1's divided by the width (the
environment's ``jump_bounds``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

HITCH_WIDTH_RAD = 0.05  # [rad]
ERROR_WIDTH_M = 0.01  # [m]
HEADING_WIDTH = 0.05  # [1] of the heading's sine
AHEAD_WIDTH = 0.05  # [m per m of look-ahead]
SCALINGS = ("limits", "spread")  # v1's, v2's


@dataclass(frozen=True)
class Squash:
    """Each component's centre and width in v1's units; a width of 0 keeps the component as it is."""

    center: np.ndarray
    width: np.ndarray

    @property
    def active(self) -> np.ndarray:
        return self.width > 0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """v1's observation (shape ``(d,)`` or ``(N, d)``) as this scaling has it."""
        on = self.active
        if not on.any():
            return x
        out = np.array(x, dtype=np.float64)
        out[..., on] = np.arcsinh((out[..., on] - self.center[on]) / self.width[on])
        return out

    def jump(self, bound: np.ndarray) -> np.ndarray:
        """v1's jump bounds as bounds of the scaled components (the slope is at most ``1 / width``)."""
        on = self.active
        out = np.array(bound, dtype=np.float64)
        out[on] = out[on] / self.width[on]
        return out


def squash_for(
    scaling: str, structure: Mapping[str, slice], scales: Sequence[float], lookahead_m: Sequence[float]
) -> Squash:
    """The scaling ``scaling`` (one of :data:`SCALINGS`) of an observation laid out by ``structure``.

    ``scales`` are v1's ``(hitch_max_rad, lost_track_m, ahead scale [m], v_max, ω_max)``.
    """
    if scaling not in SCALINGS:
        raise ValueError(f"observation_scales: expected one of {', '.join(SCALINGS)}, got {scaling!r}")
    width = max(s.stop for s in structure.values())
    center, widths = np.zeros(width), np.zeros(width)
    if scaling == "limits":
        return Squash(center, widths)
    hitch_max, lost, ahead = float(scales[0]), float(scales[1]), float(scales[2])
    widths[structure["hitch"]] = HITCH_WIDTH_RAD / hitch_max
    widths[structure["error"]] = ERROR_WIDTH_M / lost
    heading = structure["heading"]
    widths[heading.start] = HEADING_WIDTH
    center[heading.start + 1], widths[heading.start + 1] = 1.0, HEADING_WIDTH**2 / 2
    at = structure["ahead"].start
    for d in lookahead_m:
        center[at] = float(d) / ahead
        widths[at], widths[at + 1] = ERROR_WIDTH_M / ahead, AHEAD_WIDTH * float(d) / ahead
        at += 2
    return Squash(center, widths)
