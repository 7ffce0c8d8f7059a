"""A software prefetch hint usable inside kernels.

``prefetch(array, index)`` asks the CPU to start loading the cache line that
holds ``array.ravel()[index]`` and returns at once; it never faults, even for
an index outside the array, and changes no value. Kernels whose loads jump
around memory (trilinear and cubic interpolation at random points) issue it a
few dozen points ahead so that the loads of many points overlap instead of
each waiting for memory in turn.

This is a numba intrinsic (it emits LLVM's ``llvm.prefetch``), not a kernel:
it carries no compile options of its own and is inlined into the kernels that
call it, so their caching is unaffected.
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

__all__ = ["prefetch"]

_I8P = ir.IntType(8).as_pointer()
_I32 = ir.IntType(32)
_PREFETCH_TYPE = ir.FunctionType(ir.VoidType(), [_I8P, _I32, _I32, _I32])


@intrinsic
def prefetch(typingctx, array, index):
    """Hint that ``array.ravel()[index]`` (a C-contiguous array, integer index) is needed soon."""
    if not isinstance(array, types.Array) or not isinstance(index, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = builder.bitcast(builder.gep(ary.data, [args[1]]), _I8P)
        fn = cgutils.get_or_insert_function(builder.module, _PREFETCH_TYPE, "llvm.prefetch.p0")
        # read access, locality 1 (into the outer caches: prefetches then do not
        # compete with the kernel's own loads for the L1 fill buffers), data cache
        builder.call(fn, [ptr, _I32(0), _I32(1), _I32(1)])
        return context.get_dummy_value()

    return types.void(array, index), codegen
