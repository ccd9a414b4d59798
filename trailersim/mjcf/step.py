"""The physics step: MuJoCo's timestep and the ground contact's time constant, declared or chosen by rule.

How far a physics run is from converged was measured (``benchmarks/convergence.py``, the README's
"Verdicts that hold"): under MuJoCo's ``implicitfast`` integrator the tracked hinge's RMS distance from a
converged reference grows with the product of the timestep and the ground contact's time constant, and
with the square of the driven wheels' spin rate,

    distance ≈ CREEP_M · timestep · time_constant · (v / r)²,

with ``v`` the path's speed and ``r`` the driven wheels' radius. Halving either setting halves it;
doubling the wheels' radius at the same speed quarters it; the bodies' masses, the casters, the floor's
friction, MuJoCo's no-slip solver, the friction cone's impedance ratio and kind and the contact's impedance
(``solimp``) leave it where it is (measured on the fast rectangle).

Under MuJoCo's explicit ``Euler`` integrator the creep is mostly gone, and another law holds on the
ladder's finer rungs (a contact of two steps): the distance grows with how far the driven wheels turn
in one step,

    distance ≈ EULER_FLOOR_M + EULER_CREEP_M · timestep · (v / r),

about 0.1 mm plus 75 mm per radian (:data:`EULER_FLOOR_M`, :data:`EULER_CREEP_M`: bounds of the
measured distances of 1 ms with 2 ms and 0.5 ms with 1 ms on VLTM's speed map, 0.1–1.2 m/s, that is up
to 12 rad/s on the PSR2's wheels; beyond that the law is extrapolated). ``Euler`` at 0.3's 2 ms with the
8 ms contact is not on the ladder: on a patch of friction 0.02 it jackknifes where every finer setting,
``Euler`` at 1 ms with 2 ms included, tracks within 0.15 mm. Other integrators have no law
(:attr:`PhysicsStep.applies`).

:data:`CREEP_M` bounds the measured ratio at every rung the rule takes on VLTM's speed map (at most 95
there, ``benchmarks/convergence.json``). It is a fit, not a bound for every setting: the same file has
rungs the rule does not take for a cell above it (141 for 2 ms at 0.8 m/s on the tightest corner, where
the rule takes 0.25 ms; 131 for 0.5 ms at 0.1 m/s, where the distance is at the reference's own accuracy).

``physics.timestep_s = "auto"`` (the default) takes the coarsest rung of a ladder whose predicted distance
is within :data:`TOLERANCE_M`: first 0.3's fixed 2 ms step with an 8 ms contact under ``implicitfast``
(where that is within the tolerance, a run is the same as it was, bit for bit), then 1 ms, 0.5 ms, … with
the contact's time constant at two steps, the least MuJoCo keeps (``refsafe``). With
``physics.integrator = "auto"`` (the default) those finer rungs are ``Euler``'s, by its law: on the speed
map the 1 ms rung serves every cell, at about 1.6× the first rung's cost where ``implicitfast`` needed
0.25 ms (3.6× over the map). With a declared integrator the rungs are that integrator's
(``implicitfast``'s law for one without a law of its own); with a declared step or contact,
``"auto"`` is ``implicitfast``, whose law covers any contact.
Each step is the largest divisor of the control period at or under the rung's, never under
:data:`FINEST_S`. With a declared contact, ``"auto"`` takes the coarsest step of at most half of it that
is within the tolerance with that contact. A declared step is kept; its ``"auto"`` contact is 8 ms (at least
two steps) from the first rung's step up, else two steps (:func:`declared_contact`). :func:`warning` says
when the step is over the tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

CREEP_M = 110.0  # [m] distance / (timestep · time constant · spin²), fit to the rungs the rule takes
TOLERANCE_M = 0.002  # [m] the rule's bound on the predicted distance from converged
COARSE_S = (0.002, 0.008)  # [s] 0.3's fixed timestep and ground contact time constant: the first rung
FINEST_S = 1e-4  # [s] the finest timestep a run may take (physics.timestep_s's bound)
STEPS_PER_CONTACT = 2.0  # the finer rungs' time constant in timesteps (MuJoCo's refsafe least)
LAW_INTEGRATOR = "implicitfast"  # the integrator the first law is measured for
EULER = "Euler"  # the explicit integrator of the finer rungs
AUTO = "auto"  # physics.integrator's default: implicitfast on the first rung, else Euler
EULER_CREEP_M = 0.075  # [m] per radian of wheel turn in one step, above the floor (Euler, 2-step contact)
EULER_FLOOR_M = 1e-4  # [m] Euler's distance at any step on the speed map's slowest cells
MEASURED_SPIN_RADPS = 12.0  # [rad/s] the fastest spin the laws were measured at (1.2 m/s on 0.1 m wheels)


def rule_id() -> str:
    """The default step rule's identity: ``step-`` and a hash of every constant it chooses by, so that two
    runs' (or scorecards') physics defaults are the same exactly when their ids are."""
    import hashlib

    constants = (CREEP_M, TOLERANCE_M, COARSE_S, FINEST_S, STEPS_PER_CONTACT, LAW_INTEGRATOR, EULER, AUTO)
    constants += (EULER_CREEP_M, EULER_FLOOR_M, MEASURED_SPIN_RADPS)
    return "step-" + hashlib.sha256(repr(constants).encode()).hexdigest()[:12]


@dataclass(frozen=True)
class PhysicsStep:
    """The step a physics run takes, and why.

    Attributes:
        timestep_s: MuJoCo's timestep [s].
        ground_time_constant_s: the ground contact's time constant [s].
        rule: ``"auto"`` (the timestep chosen by :func:`auto_step`), ``"declared"``, or ``"verify"``
            (a verifying run's).
        wheel_spin_radps: the driven wheels' spin at the path's speed [rad/s].
        integrator: MuJoCo's integrator (a law is measured for :data:`LAW_INTEGRATOR` and, with a contact
            of two steps, for :data:`EULER`).
    """

    timestep_s: float
    ground_time_constant_s: float
    rule: str
    wheel_spin_radps: float
    integrator: str = LAW_INTEGRATOR

    @property
    def applies(self) -> bool:
        """Whether a law's prediction applies (an integrator and contact it was measured for)."""
        return self.integrator == LAW_INTEGRATOR or (
            self.integrator == EULER and _two_steps(self.timestep_s, self.ground_time_constant_s)
        )

    @property
    def predicted_m(self) -> float:
        """The rule's predicted distance from converged [m] (NaN where no law applies)."""
        if not self.applies:
            return math.nan
        if self.integrator == EULER:
            return euler_distance(self.timestep_s, self.wheel_spin_radps)
        return predicted_distance(self.timestep_s, self.ground_time_constant_s, self.wheel_spin_radps)

    @property
    def within_tolerance(self) -> bool | None:
        """Whether :attr:`predicted_m` ≤ :data:`TOLERANCE_M` (None where the law does not apply)."""
        return self.predicted_m <= TOLERANCE_M if self.applies else None

    def figures(self) -> dict[str, float | str | bool | None]:
        """The summary's ``physics_step`` block."""
        return {
            "timestep_s": self.timestep_s,
            "ground_time_constant_s": self.ground_time_constant_s,
            "rule": self.rule,
            "integrator": self.integrator,
            "wheel_spin_radps": self.wheel_spin_radps,
            "predicted_distance_m": self.predicted_m if self.applies else None,
            "tolerance_m": TOLERANCE_M,
            "within_tolerance": self.within_tolerance,
        }


def predicted_distance(timestep_s: float, time_constant_s: float, spin_radps: float) -> float:
    """The law's predicted distance from converged [m] (under :data:`LAW_INTEGRATOR`)."""
    return CREEP_M * timestep_s * time_constant_s * spin_radps**2


def euler_distance(timestep_s: float, spin_radps: float) -> float:
    """:data:`EULER`'s predicted distance from converged [m], with a contact of two steps."""
    return EULER_FLOOR_M + EULER_CREEP_M * timestep_s * spin_radps


def _two_steps(timestep_s: float, time_constant_s: float) -> bool:
    return abs(time_constant_s - STEPS_PER_CONTACT * timestep_s) <= 1e-9 * time_constant_s


def divisor_at_most(step_s: float, period_s: float) -> float:
    """The largest divisor of ``period_s`` (``period / k``, k whole) at or under ``step_s``."""
    return period_s / math.ceil(period_s / step_s - 1e-9)


def rungs(period_s: float) -> list[tuple[float, float]]:
    """The ladder of (timestep, time constant), coarsest first: each timestep a divisor of the period and
    at least :data:`FINEST_S`, each rung's product smaller than the one before. The first is 0.3's (its
    2 ms step, or the period's largest divisor under it, with the 8 ms contact); the others halve the step
    with a contact of two steps."""
    out: list[tuple[float, float]] = []
    rung = COARSE_S[0]
    while True:
        dt = divisor_at_most(rung, period_s)
        if dt < FINEST_S * (1 - 1e-9):
            break
        tc = max(COARSE_S[1], STEPS_PER_CONTACT * dt) if not out else STEPS_PER_CONTACT * dt
        if not out or dt * tc < out[-1][0] * out[-1][1] * (1 - 1e-9):
            out.append((dt, tc))
        rung /= 2
    if not out:  # a control period under the finest step: the schema refuses it first
        raise ValueError(f"a control period of {period_s:g} s has no timestep of at least {FINEST_S:g} s")
    return out


def declared_contact(timestep_s: float, period_s: float) -> float:
    """The ``"auto"`` contact of a declared timestep: the first rung's 8 ms (at least two steps) from the
    first rung's step up, else two steps, as the ladder's finer rungs."""
    first = rungs(period_s)[0][0]
    if timestep_s >= first * (1 - 1e-9):
        return max(COARSE_S[1], STEPS_PER_CONTACT * timestep_s)
    return STEPS_PER_CONTACT * timestep_s


def spin(speed_mps: float, wheel_radius_m: float) -> float:
    """The driven wheels' spin rate [rad/s] at ``speed_mps``."""
    return abs(speed_mps) / wheel_radius_m


def auto_step(
    spin_radps: float, period_s: float, contact_s: float | None = None, integrator: str = AUTO
) -> PhysicsStep:
    """The coarsest rung within :data:`TOLERANCE_M` at the driven wheels' ``spin_radps`` (the finest when
    none is). With a declared ``contact_s``, the coarsest divisor step of at most half of it within the
    tolerance with that contact (the finest such when none is).

    ``integrator`` :data:`AUTO`: the first rung under :data:`LAW_INTEGRATOR` where that is within the
    tolerance, else the finer rungs under :data:`EULER` (with a declared contact: :data:`LAW_INTEGRATOR`).
    :data:`EULER`: the finer rungs, by its law. Any other, or any with a declared contact: the ladder, by
    the first law."""
    if integrator == AUTO:
        dt, tc = rungs(period_s)[0]
        if contact_s is not None or predicted_distance(dt, tc, spin_radps) <= TOLERANCE_M:
            return auto_step(spin_radps, period_s, contact_s, LAW_INTEGRATOR)
        integrator = EULER
    if contact_s is None and integrator == EULER:
        ladder = rungs(period_s)
        ladder = ladder[1:] or [(ladder[0][0], STEPS_PER_CONTACT * ladder[0][0])]
        dt, tc = next((r for r in ladder if euler_distance(r[0], spin_radps) <= TOLERANCE_M), ladder[-1])
        return PhysicsStep(dt, tc, "auto", spin_radps, integrator)
    if contact_s is None:
        ladder = rungs(period_s)
    else:
        steps = sorted({dt for dt, _ in rungs(period_s) if dt <= contact_s / STEPS_PER_CONTACT * (1 + 1e-9)})
        ladder = [(dt, contact_s) for dt in reversed(steps)]
        if not ladder:
            raise ValueError(f"a ground contact of {contact_s:g} s is under two of the finest steps")
    for dt, tc in ladder:
        if predicted_distance(dt, tc, spin_radps) <= TOLERANCE_M:
            break
    return PhysicsStep(dt, tc, "auto", spin_radps, integrator)


def warning(step: PhysicsStep, period_s: float) -> str | None:
    """What ``check`` says of a step over the tolerance (or None): a declared one coarser than the rule's,
    or an ``"auto"`` one that is the finest the rule may take; or that a step within it is predicted from
    beyond the spins the laws were measured at."""
    if not step.applies:
        return None
    if step.within_tolerance:
        if step.wheel_spin_radps <= MEASURED_SPIN_RADPS * (1 + 1e-9):
            return None
        return (
            f"physics.timestep_s: the driven wheels' {step.wheel_spin_radps:.3g} rad/s is beyond the "
            f"{MEASURED_SPIN_RADPS:g} rad/s the step's law was measured at: its "
            f"{1e3 * step.predicted_m:.3g} mm from converged is extrapolated (--verify all checks a run "
            "against one four times finer)"
        )
    mine = f"{1e3 * step.timestep_s:g} ms with the ground contact at {1e3 * step.ground_time_constant_s:g} ms"
    over = (
        f"for the driven wheels' {step.wheel_spin_radps:.3g} rad/s: predicted "
        f"{1e3 * step.predicted_m:.3g} mm from converged, against {1e3 * TOLERANCE_M:g} mm"
    )
    if step.rule != "declared":
        return f'physics.timestep_s: "auto" takes its finest, {mine}, and is still over the tolerance {over}'
    auto = auto_step(step.wheel_spin_radps, period_s, integrator=step.integrator)
    if auto.timestep_s * auto.ground_time_constant_s >= step.timestep_s * step.ground_time_constant_s:
        return f"physics.timestep_s: {mine} is over the tolerance {over}"
    return (
        f"physics.timestep_s: {mine} is coarser than the rule's {1e3 * auto.timestep_s:g} ms with "
        f'{1e3 * auto.ground_time_constant_s:g} ms ("auto") {over}'
    )
