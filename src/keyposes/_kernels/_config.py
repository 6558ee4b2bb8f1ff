"""Compilation flags shared by every kernel.

``fastmath=True`` would also assume no inf/NaN, which breaks the inf sentinels of the dynamic
programme; these flags allow reassociation and contraction only.
"""

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

# Kernels on validated finite data with no inf/NaN sentinels (the error tables) may also
# assume no NaN/inf, which lets LLVM vectorise their max-reductions.
FASTMATH_FINITE = FASTMATH | {"nnan", "ninf"}
