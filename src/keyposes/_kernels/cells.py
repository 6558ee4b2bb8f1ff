"""Progress cells shared by a running kernel and the thread that watches it.

An int64 array ``cells = [done, total, stop]``: a progress counter as keyposes._progress
describes (the kernel raises ``cells[CELL_DONE]`` with atomic stores, :func:`publish`, read by
another thread while the kernel runs without the GIL; the caller sets ``cells[CELL_TOTAL]``),
and a stop cell: once ``cells[CELL_STOP]`` is nonzero (read with :func:`peek`) the kernel
returns early. The lazy DP's work units: column j of a segment done = j (j + 1) / 2.
"""

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

CELL_DONE, CELL_TOTAL, CELL_STOP = 0, 1, 2


def _cell_pointer(context, builder, signature, args):
    aryty = signature.args[0]
    ary = context.make_array(aryty)(context, builder, args[0])
    return cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False)


def _store(ordering):
    def store(typingctx, cells, k, value):
        if not (isinstance(cells, types.Array) and cells.dtype == types.int64):
            return None

        def codegen(context, builder, signature, args):
            val = context.cast(builder, args[2], signature.args[2], types.int64)
            builder.store_atomic(val, _cell_pointer(context, builder, signature, args),
                                 ordering, 8)
            return context.get_dummy_value()

        return types.void(cells, k, value), codegen

    return store


def _load(ordering):
    def load(typingctx, cells, k):
        if not (isinstance(cells, types.Array) and cells.dtype == types.int64):
            return None

        def codegen(context, builder, signature, args):
            return builder.load_atomic(_cell_pointer(context, builder, signature, args),
                                       ordering, 8)

        return types.int64(cells, k), codegen

    return load


release = intrinsic(_store("release"))
release.__doc__ = """cells[k] = value as a release store: every write this thread made before it is
seen by a thread that reads the cell with :func:`acquire` (and sees this value)."""
acquire = intrinsic(_load("acquire"))
acquire.__doc__ = """cells[k] as an acquire load (see :func:`release`)."""


@intrinsic
def yield_cpu(typingctx):
    """sched_yield(): a thread waiting on another gives way to it (on a loaded machine the
    other may be waiting for this core)."""

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(32), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "sched_yield")
        builder.call(fn, [])
        return context.get_dummy_value()

    return types.void(), codegen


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


@intrinsic
def prefetch(typingctx, arr, index):
    """A hint to bring the cache line of ``arr[index]`` in for reading (``index`` an integer
    for a 1-d array, a tuple of integers for a 2-d one): no effect on any value, and no fault
    for an index out of range (nothing is read)."""
    if isinstance(index, types.Integer):
        ndim = 1
    elif isinstance(index, types.UniTuple) and isinstance(index.dtype, types.Integer):
        ndim = index.count
    else:
        return None
    if not (isinstance(arr, types.Array) and arr.ndim == ndim):
        return None

    def codegen(context, builder, signature, args):
        aryty, indty = signature.args
        ary = context.make_array(aryty)(context, builder, args[0])
        if ndim == 1:
            idx = [context.cast(builder, args[1], indty, types.intp)]
        else:
            idx = [context.cast(builder, v, indty.dtype, types.intp)
                   for v in cgutils.unpack_tuple(builder, args[1], ndim)]
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, idx, wraparound=False)
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [ptr.type, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [ptr, i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return types.void(arr, index), codegen
