"""Calling a compiled kernel by its address, so that a loop compiles only its own code.

numba copies every compiled function a kernel calls into the kernel's own library, and optimises and
emits it there again: each engine's loop, and the environment's agent step, compiled the whole control
step (sensors, the estimators, every built-in controller, the safety layer, the log) once more, and
could not start compiling before the step had been compiled on its own. Here a loop calls the step's
parts through their addresses instead, with the calling convention numba uses between its own
functions: a loop's library holds only the loop, it compiles beside the step's parts, not after them,
and a cold compile of both engines does the step's work once.

The packed arguments go by reference (:class:`Ref`, made by :func:`ref_of` once before a loop, read by
:func:`deref` in the part): by value, numba passes a NamedTuple field by field, 601 machine words for
the engines' arguments, at every call.

The addresses come in at run time, in an *entries* array (int64): slot :data:`KEY` is a key of the
type the parts were compiled for (the packed arguments'), then one address per part; the other
arguments' types are fixed where the call is declared (:func:`caller`). A call checks the key against
the type it was compiled with and raises ``ValueError`` where they differ (or where the entries were
never filled: all zeros), so a part is never called with arguments of another layout. Addresses are
valid in the process that looked them up (and its forks): keep entries per process, never pickle them.

With numba's JIT off (``NUMBA_DISABLE_JIT=1``, the kernels run as Python) a call calls the part's Python
function, a reference is the value itself, and the entries are not read.
"""

from __future__ import annotations

import hashlib

from numba import types
from numba.core import cgutils, config, datamodel
from numba.extending import intrinsic, register_model

# what this module defines is compiled into the kernels: an edit drops the cached ones (trailersim.jit_cache)
KEY = 0  # the entries' slot of the argument types' key (the parts' addresses follow)


class Ref(types.Type):
    """A reference to a value of numba type ``of`` (a pointer to it, in the caller's frame): what a part
    called by address gets instead of the value."""

    def __init__(self, of: types.Type) -> None:
        self.of = of
        super().__init__(name=f"Ref({of})")


@register_model(Ref)
class RefModel(datamodel.models.PrimitiveModel):
    def __init__(self, dmm, fe_type: Ref) -> None:
        super().__init__(dmm, fe_type, dmm.lookup(fe_type.of).get_value_type().as_pointer())


@intrinsic
def ref_of(typingctx, value):
    """A :class:`Ref` to ``value``, valid while the calling function runs (stored once, where it is
    called: call it before a loop, not in it)."""

    def codegen(context, builder, signature, args):
        slot = cgutils.alloca_once(builder, context.get_value_type(value))
        builder.store(args[0], slot)
        return slot

    return Ref(value)(value), codegen


@intrinsic
def deref(typingctx, ref):
    """The value ``ref`` refers to."""
    if not isinstance(ref, Ref):
        raise TypeError(f"deref takes a Ref, not {ref}")

    def codegen(context, builder, signature, args):
        value = builder.load(args[0])
        context.nrt.incref(builder, ref.of, value)  # an intrinsic's result is a new reference
        return value

    return ref.of(ref), codegen


def type_key(ty) -> int:
    """A key of a numba type, the same in every process (56 bits of a digest of its name: never 0)."""
    digest = hashlib.blake2b(str(ty).encode(), digest_size=7).digest()
    return int.from_bytes(digest, "little") | 1


def address(dispatcher, argtypes: tuple, restype) -> int:
    """The address of ``dispatcher`` compiled (or loaded from the cache) for ``argtypes``; raises
    ``TypeError`` where its result is not of ``restype`` (the type its callers were compiled to read).
    0 with the JIT off (nothing is compiled)."""
    if config.DISABLE_JIT:
        return 0
    argtypes = tuple(argtypes)
    dispatcher.compile(argtypes)
    cres = dispatcher.overloads[argtypes]
    if cres.signature.return_type != restype:
        name = dispatcher.py_func.__qualname__
        raise TypeError(f"{name} returns {cres.signature.return_type}, its callers read {restype}")
    return int(cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name))


def caller(slot: int, restype, rest: tuple = (), python=None):
    """A compiled call of the function at ``entries[slot]``: ``call(entries, (ref, *others))`` returns
    its result (of type ``restype``) and passes on what it raises (with the JIT off: ``python(ref,
    *others)``, the function whose compiled form the address is).

    ``ref`` is a :class:`Ref`; the others must be of the types ``rest`` (else the call does not compile:
    the function at the address was compiled for them). The call reads the address at run time;
    ``entries[KEY]`` must be :func:`type_key` of the type ``ref`` refers to, else it raises ``ValueError``.
    """
    if config.DISABLE_JIT:
        return lambda entries, arguments: python(*arguments)

    @intrinsic
    def call(typingctx, entries, arguments):
        if not isinstance(entries, types.Array) or entries.dtype != types.int64 or entries.ndim != 1:
            raise TypeError(f"entries must be a 1-d int64 array, not {entries}")
        if not isinstance(arguments, types.BaseTuple) or len(arguments) != len(rest) + 1:
            raise TypeError(f"the arguments come as a tuple of {len(rest) + 1}, not {arguments}")
        argtypes = tuple(arguments.types)
        if not isinstance(argtypes[0], Ref) or argtypes[1:] != tuple(rest):
            raise TypeError(f"the arguments must be a Ref and {rest}, not {argtypes}")
        key = type_key(argtypes[0].of)

        def codegen(context, builder, signature, args):
            table, packed = args
            array = context.make_array(signature.args[0])(context, builder, table)
            i64 = context.get_value_type(types.int64)
            stored = builder.load(cgutils.gep(builder, array.data, KEY))
            with cgutils.if_unlikely(builder, builder.icmp_signed("!=", stored, i64(key))):
                context.call_conv.return_user_exc(
                    builder, ValueError, ("the compiled step's entries were made for other argument types",)
                )
            where = builder.load(cgutils.gep(builder, array.data, slot))
            fnty = context.call_conv.get_function_type(restype, argtypes)
            fn = builder.inttoptr(where, fnty.as_pointer())
            values = cgutils.unpack_tuple(builder, packed, len(argtypes))
            status, out = context.call_conv.call_function(builder, fn, restype, argtypes, values)
            with cgutils.if_unlikely(builder, status.is_error):
                context.call_conv.return_status_propagate(builder, status)
            return out

        return restype(entries, arguments), codegen

    return call


if config.DISABLE_JIT:  # the kernels run as Python: a reference is the value

    def ref_of(value):
        return value

    def deref(ref):
        return ref
