"""Progress cells shared by a running kernel and the thread that watches it.

An int64 array ``cells = [done, total, stop]``: a progress counter as keyposes._progress
describes (the kernel raises ``cells[CELL_DONE]`` with atomic stores, :func:`publish`, read by
another thread while the kernel runs without the GIL; the caller sets ``cells[CELL_TOTAL]``),
and a stop cell: once ``cells[CELL_STOP]`` is nonzero (read with :func:`peek`) the kernel
returns early. The lazy DP's work units: column j of a segment done = j (j + 1) / 2.
"""

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

CELL_DONE, CELL_TOTAL, CELL_STOP = 0, 1, 2


def _cell_pointer(context, builder, signature, args):
    aryty = signature.args[0]
    ary = context.make_array(aryty)(context, builder, args[0])
    return cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False)


@intrinsic
def publish(typingctx, cells, k, value):
    """cells[k] = value as an atomic (relaxed) store: never kept in a register, so a thread
    reading ``cells`` sees the kernel's progress while it runs."""
    if not (isinstance(cells, types.Array) and cells.dtype == types.int64):
        return None

    def codegen(context, builder, signature, args):
        val = context.cast(builder, args[2], signature.args[2], types.int64)
        builder.store_atomic(val, _cell_pointer(context, builder, signature, args),
                             "monotonic", 8)
        return context.get_dummy_value()

    return types.void(cells, k, value), codegen


@intrinsic
def peek(typingctx, cells, k):
    """cells[k] as an atomic (relaxed) load: written by another thread while the kernel runs."""
    if not (isinstance(cells, types.Array) and cells.dtype == types.int64):
        return None

    def codegen(context, builder, signature, args):
        return builder.load_atomic(_cell_pointer(context, builder, signature, args),
                                   "monotonic", 8)

    return types.int64(cells, k), codegen
