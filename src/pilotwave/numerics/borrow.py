"""``borrowed(a)``: a view of a numba array without a reference count, for hot inner calls.

numba increments and decrements the reference count of every array argument of an inlined
call, two atomic operations (about 20 cycles each) per array per call, and LLVM's pruning of
those pairs gives up on branchy code. ``features.record_step`` takes ten arrays and runs once per
accepted step: measured in the lane kernel, the counts cost about 110 ns of a 170 ns step. A
borrowed view has no memory-info pointer, so numba's count updates on it are a test of a null
pointer. It must not outlive the array it borrows from: the kernels borrow their own buffers
once, at the top, and use the views only while those buffers exist.
"""

from __future__ import annotations

import numba as nb
from numba.extending import intrinsic

__all__ = ["borrowed"]


@intrinsic
def borrowed(typingctx, arr):
    """The array ``arr`` itself (same data, shape and strides) without its reference count."""
    if not isinstance(arr, nb.types.Array):
        return None
    sig = arr(arr)

    def codegen(context, builder, signature, args):
        src = context.make_array(signature.args[0])(context, builder, value=args[0])
        out = context.make_array(signature.return_type)(context, builder)
        context.populate_array(out, data=src.data, shape=src.shape, strides=src.strides,
                               itemsize=src.itemsize, meminfo=None, parent=None)
        return out._getvalue()
    return sig, codegen
