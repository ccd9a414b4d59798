"""The physics step: MuJoCo's timestep and the ground contact's time constant, declared or chosen by rule.

How far a physics run is from converged was measured (``benchmarks/convergence.py``, the README's
"Verdicts that hold"): the tracked hinge's RMS distance from a converged reference grows with the
product of the timestep and the ground contact's time constant, and with the square of the driven
wheels' spin rate,

    distance ≈ CREEP_M · timestep · time_constant · (v / r)²,

with ``v`` the path's speed and ``r`` the driven wheels' radius. Halving either setting halves it;
doubling the wheels' radius at the same speed quarters it; the bodies' masses, the casters, the floor's
friction, MuJoCo's no-slip solver, the friction cone's impedance ratio and the contact's impedance
(``solimp``) leave it where it is (measured on the fast rectangle). :data:`CREEP_M` is the largest ratio
measured over VLTM's speed map at five settings.

``physics.timestep_s = "auto"`` (the default) takes the coarsest rung of a ladder whose predicted distance
is within :data:`TOLERANCE_M`: first 0.3's fixed 2 ms step with an 8 ms contact (where that is within the
tolerance, a run is the same as it was, bit for bit), then 1 ms, 0.5 ms, … with the contact's time constant
at two steps, the least MuJoCo keeps (``refsafe``), which for the same cost halves the distance again.
Each step is the largest divisor of the control period at or under the rung's. A declared step is kept;
:func:`coarser_than_rule` says when it is coarser than the rule's for the scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

CREEP_M = 110.0  # [m] distance / (timestep · time constant · spin²): the largest measured
TOLERANCE_M = 0.002  # [m] the rule's bound on the predicted distance from converged
COARSE_S = (0.002, 0.008)  # [s] 0.3's fixed timestep and ground contact time constant: the first rung
FINEST_S = 1e-4  # [s] the finest timestep a run may take (physics.timestep_s's bound)
STEPS_PER_CONTACT = 2.0  # the finer rungs' time constant in timesteps (MuJoCo's refsafe least)


@dataclass(frozen=True)
class PhysicsStep:
    """The step a physics run takes, and why.

    Attributes:
        timestep_s: MuJoCo's timestep [s].
        ground_time_constant_s: the ground contact's time constant [s].
        rule: ``"auto"`` (chosen by :func:`auto_step`), ``"declared"``, or ``"verify"`` (a verifying run's).
        wheel_spin_radps: the driven wheels' spin at the path's speed [rad/s].
    """

    timestep_s: float
    ground_time_constant_s: float
    rule: str
    wheel_spin_radps: float

    @property
    def predicted_m(self) -> float:
        """The rule's predicted distance from converged [m]."""
        return predicted_distance(self.timestep_s, self.ground_time_constant_s, self.wheel_spin_radps)

    @property
    def within_tolerance(self) -> bool:
        return self.predicted_m <= TOLERANCE_M

    def figures(self) -> dict[str, float | str | bool]:
        """The summary's ``physics_step`` block."""
        return {
            "timestep_s": self.timestep_s,
            "ground_time_constant_s": self.ground_time_constant_s,
            "rule": self.rule,
            "wheel_spin_radps": self.wheel_spin_radps,
            "predicted_distance_m": self.predicted_m,
            "tolerance_m": TOLERANCE_M,
            "within_tolerance": self.within_tolerance,
        }


def predicted_distance(timestep_s: float, time_constant_s: float, spin_radps: float) -> float:
    """The rule's predicted distance from converged [m] (the module's law)."""
    return CREEP_M * timestep_s * time_constant_s * spin_radps**2


def divisor_at_most(step_s: float, period_s: float) -> float:
    """The largest divisor of ``period_s`` (``period / k``, k whole) at or under ``step_s``."""
    return period_s / math.ceil(period_s / step_s - 1e-9)


def rungs(period_s: float) -> list[tuple[float, float]]:
    """The ladder of (timestep, time constant), coarsest first, each timestep a divisor of the period."""
    dt = divisor_at_most(COARSE_S[0], period_s)
    out = [(dt, max(COARSE_S[1], STEPS_PER_CONTACT * dt))]
    rung = COARSE_S[0] / 2
    while rung >= FINEST_S * (1 - 1e-9):
        dt = divisor_at_most(rung, period_s)
        if dt < out[-1][0]:
            out.append((dt, STEPS_PER_CONTACT * dt))
        rung /= 2
    return out


def spin(speed_mps: float, wheel_radius_m: float) -> float:
    """The driven wheels' spin rate [rad/s] at ``speed_mps``."""
    return abs(speed_mps) / wheel_radius_m


def auto_step(spin_radps: float, period_s: float) -> PhysicsStep:
    """The coarsest rung within :data:`TOLERANCE_M` at the driven wheels' ``spin_radps`` (the finest when
    none is)."""
    for dt, tc in rungs(period_s):
        if predicted_distance(dt, tc, spin_radps) <= TOLERANCE_M:
            break
    return PhysicsStep(dt, tc, "auto", spin_radps)


def coarser_than_rule(step: PhysicsStep, period_s: float) -> str | None:
    """What ``check`` says of a declared step coarser than the rule's and over the tolerance (or None)."""
    if step.rule != "declared" or step.within_tolerance:
        return None
    auto = auto_step(step.wheel_spin_radps, period_s)
    if auto.timestep_s * auto.ground_time_constant_s >= step.timestep_s * step.ground_time_constant_s:
        return None
    return (
        f"physics.timestep_s: {1e3 * step.timestep_s:g} ms with the ground contact at "
        f"{1e3 * step.ground_time_constant_s:g} ms is coarser than the rule's "
        f"{1e3 * auto.timestep_s:g} ms with "
        f'{1e3 * auto.ground_time_constant_s:g} ms ("auto") for the driven wheels\' '
        f"{step.wheel_spin_radps:.3g} rad/s: predicted {1e3 * step.predicted_m:.3g} mm from converged, "
        f"against {1e3 * TOLERANCE_M:g} mm"
    )
