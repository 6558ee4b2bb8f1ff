"""Scalar steps of the lazy DP's kernel (``lazy.py``) that compile nothing of their own.

``min2(a, b)`` and ``max2(a, b)`` are Python's ``min`` and ``max`` of two numbers, value for
value (NaN included): ``b if b < a else a`` and ``b if b > a else a``, as Numba's builtins
compute them. The builtins are overloads, each compiled as a function of its own per pair of
argument types (four in the lazy DP's kernel, ~0.2 s); these are intrinsics, emitted in place.

``fma(a, b, c)`` is a * b + c rounded once (LLVM's ``llvm.fma``, vectorised like any
arithmetic): an expression written in fmas, with no product left to feed a sum, rounds the
same in every kernel it is inlined into and in a vectorised loop as in a scalar one, whatever
contractions LLVM chooses for the rest (``cubic.frame_term``).
"""

from llvmlite import ir
from numba import types
from numba.extending import intrinsic


def _pick(name, op):
    def pick(typingctx, a, b):
        ty = typingctx.unify_types(a, b)
        if not isinstance(ty, (types.Integer, types.Float)):
            return None

        def codegen(context, builder, signature, args):
            x, y = (context.cast(builder, v, t, ty)
                    for v, t in zip(args, signature.args, strict=True))
            if isinstance(ty, types.Float):
                takes = builder.fcmp_ordered(op, y, x)
            elif ty.signed:
                takes = builder.icmp_signed(op, y, x)
            else:
                takes = builder.icmp_unsigned(op, y, x)
            return builder.select(takes, y, x)

        return ty(a, b), codegen

    pick.__name__ = pick.__qualname__ = name
    return intrinsic(pick)


min2 = _pick("min2", "<")
min2.__doc__ = """min(a, b) of two numbers: b if b < a else a."""
max2 = _pick("max2", ">")
max2.__doc__ = """max(a, b) of two numbers: b if b > a else a."""


@intrinsic
def fma(typingctx, a, b, c):
    if not all(isinstance(x, types.Float) for x in (a, b, c)):
        return None

    def codegen(context, builder, signature, args):
        x, y, z = (context.cast(builder, v, t, types.float64)
                   for v, t in zip(args, signature.args, strict=True))
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, [x, y, z])

    return types.float64(a, b, c), codegen


fma.__doc__ = """a * b + c, rounded once (float64)."""
