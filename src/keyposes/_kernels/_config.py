"""Compilation flags shared by every kernel.

``fastmath=True`` would also assume no inf/NaN, which breaks the inf sentinels of the dynamic
programme; these flags allow reciprocals, contraction and approximate functions only.

No kernel reassociates: an error-table entry is computed in several places (the table's vector
lanes and its scalar path, the band table, the lazy exact DP), and they must agree bitwise, or
ties between equal entries would break differently. With reassociation LLVM reorders each
sum by the context it was inlined into (measured: 20% of the table's entries differed in the
last bits between its two paths).
"""

FASTMATH = {"nsz", "arcp", "contract", "afn"}

# Kernels on validated finite data with no inf/NaN sentinels (the error tables) may also
# assume no NaN/inf.
FASTMATH_FINITE = FASTMATH | {"nnan", "ninf"}

# A kernel whose values no other kernel computes may also reassociate its sums: LLVM then
# vectorises them (measured 9x faster per element). Its results are still deterministic; only
# another evaluation order would differ in the last bits, and there is none (the cubic error's
# interval records, _kernels/cubic.py: computed by one kernel called from Python, read by both
# the table and the lazy DP).
FASTMATH_REDUCE = FASTMATH_FINITE | {"reassoc"}
