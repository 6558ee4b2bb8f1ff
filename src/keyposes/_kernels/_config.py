"""Compilation flags shared by every kernel.

``fastmath=True`` would also assume no inf/NaN, which breaks the inf sentinels of the dynamic
programme; these flags allow reassociation and contraction only.
"""

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
