"""Calls by address (:mod:`trailersim.engines.linked`): the same results as a direct call, errors passed
on, a wrong or empty entries array refused with ValueError (never a call into the wrong code), and the
caller's library free of the callee's code (what makes each loop compile only its own)."""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
import pytest
from numba import njit, types

from trailersim.build import make_loop
from trailersim.engines import linked
from trailersim.engines.loop import UNLINKED, entries_for

from .conftest import defaults


class Args(NamedTuple):
    state: np.ndarray
    gain: float


@njit
def part_body(args, x):
    if not np.isfinite(x):
        raise ValueError("x must be finite")
    args.state[0] += args.gain * x
    return args.state[0], x * x


@njit
def part_entry(ref, x):
    return part_body(linked.deref(ref), x)


RESULT = types.UniTuple(types.float64, 2)
call_part = linked.caller(1, RESULT, (types.float64,))


@njit
def linked_loop(entries, args, xs):
    ref = linked.ref_of(args)
    total = 0.0
    for x in xs:
        _, sq = call_part(entries, (ref, x))
        total += sq
    return total


@njit
def direct_loop(args, xs):
    total = 0.0
    for x in xs:
        _, sq = part_body(args, x)
        total += sq
    return total


def _entries(args) -> np.ndarray:
    ty = numba.typeof(args)
    return np.array(
        [linked.type_key(ty), linked.address(part_entry, (linked.Ref(ty), types.float64), RESULT)],
        dtype=np.int64,
    )


def test_a_call_by_address_does_what_the_direct_call_does():
    xs = np.linspace(-1.0, 2.0, 7)
    by_address, direct = Args(np.zeros(1), 0.5), Args(np.zeros(1), 0.5)
    assert linked_loop(_entries(by_address), by_address, xs) == direct_loop(direct, xs)
    assert by_address.state[0] == direct.state[0] == pytest.approx(0.5 * xs.sum())  # the part's writes


def test_what_the_part_raises_comes_out_of_the_caller():
    args = Args(np.zeros(1), 1.0)
    with pytest.raises(ValueError, match="x must be finite"):
        linked_loop(_entries(args), args, np.array([1.0, np.nan]))
    assert args.state[0] == 1.0  # the first call ran, the second raised before writing


def test_entries_of_another_type_or_none_are_refused_not_called():
    args = Args(np.zeros(1), 1.0)
    other = Args(np.zeros(1), 1)  # gain an int: another numba type, so another key
    assert linked.type_key(numba.typeof(other)) != linked.type_key(numba.typeof(args))
    for entries in (_entries(other), np.zeros(2, dtype=np.int64)):
        with pytest.raises(ValueError, match="made for other argument types"):
            linked_loop(entries, args, np.ones(3))
    assert args.state[0] == 0.0


def test_a_call_with_other_trailing_types_does_not_compile():
    @njit
    def wrong(entries, args):
        return call_part(entries, (linked.ref_of(args), 1))  # an int where the part takes a float

    with pytest.raises(Exception, match="must be a Ref and"):
        wrong(np.zeros(2, dtype=np.int64), Args(np.zeros(1), 1.0))


def test_an_address_of_another_result_type_is_refused():
    ty = numba.typeof(Args(np.zeros(1), 1.0))
    with pytest.raises(TypeError, match="its callers read"):
        linked.address(part_entry, (linked.Ref(ty), types.float64), types.float64)


def test_the_caller_holds_no_code_of_the_part():
    """numba would copy a directly called function into the caller's library (and optimise it there
    again); a call by address leaves it out."""
    args, xs = Args(np.zeros(1), 1.0), np.ones(2)
    linked_loop(_entries(args), args, xs)
    direct_loop(args, xs)

    def code(dispatcher) -> str:
        (cres,) = dispatcher.overloads.values()
        return cres.library.get_llvm_str()

    assert "part_body" in code(direct_loop)
    assert "part_body" not in code(linked_loop)


def test_an_engine_loop_refuses_unlinked_entries_and_compiling_it_runs_no_step():
    loop = make_loop(defaults(duration_s=0.2), "kinematic")
    loop.compile_loop()  # the loop compiled (or loaded) for these arguments, with UNLINKED entries
    assert loop.k == 0 and loop.rows == 0
    with pytest.raises(ValueError, match="made for other argument types"):
        loop.plant.run_compiled(loop.kernel_args(), 5, entries=UNLINKED)
    assert loop.k == 0


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_the_entries_found_by_fingerprint_are_those_of_the_arguments_type(engine):
    """``entries_for`` looks its entries up by numba's fingerprint of the arguments (fast); they must be the
    ones made for the arguments' numba type, whatever run they come from."""
    for trailers in (1, 3):
        args = make_loop(defaults(duration_s=0.2, **{"vehicle.trailers": trailers}), engine).kernel_args()
        assert entries_for(args)[linked.KEY] == linked.type_key(numba.typeof(args))
