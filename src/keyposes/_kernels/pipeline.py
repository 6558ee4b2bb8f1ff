"""The lazy DP's pipeline (``lazy.py``, docs/lazy.md): the ring of its latest DP values, the
threads' progress cells, and the two steps that use them, waiting for the other thread and
moving a block of columns from the ring to ``V``.

The steps are ``inline="always"``: inlined into the sweep before typing, so they are the
sweep's own code (no call, no reference count), kept apart so that the sweep's module holds
the sweep.
"""

from numba import njit

from keyposes._kernels._config import FASTMATH
from keyposes._kernels.cells import CELL_STOP, acquire, peek, release, yield_cpu
from keyposes._kernels.lazy_ops import max2

# The DP values of the last columns stay in a ring, vbuf[j % RING, m] (written column by
# column in one place), until a block of VCOLS columns goes to V together, a cache line of
# each level at a time. The ring is longer than the block: with two threads, a column may
# read the values of columns up to 2 VCOLS + 1 back from it before they are in V.
VCOLS = 8  # a power of two
RING = 64  # a power of two
# Threads' progress cells (int64, see cells.release/acquire): prog[PROG_FLUSHED] the last column
# in V, prog[PROG_STRIDE * (t + 1)] thread t's (column * (m_max + 2) + level), a cache line
# apart.
PROG_FLUSHED = 0
PROG_STRIDE = 8
# A thread waiting for the other gives way (sched_yield) after this many reads.
SPINS = 200
# stats: triples (frames evaluated), candidate visits, redos, entries completed, entries
# touched, levels that waited for the other thread, times it gave way (sched_yield), frames
# evaluated directly from X (O(D) each).
N_STATS = 8


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def wait_for(prog, pslot, need, seen, stats, cells):
    """Wait until the other thread's progress ``prog[pslot]`` is at least ``need``, from its
    last read ``seen``: an acquire load, spinning, giving way (sched_yield) every SPINS reads.
    ``stats`` counts a level that waited and each time it gave way. Returns the last read and
    whether the run was stopped meanwhile (``cells[CELL_STOP]``), then not waited for."""
    spins = 0
    if seen < need:
        seen = acquire(prog, pslot)
        if seen < need:
            stats[5] += 1
    while seen < need:
        seen = acquire(prog, pslot)
        if seen < need:
            spins += 1
            if spins >= SPINS:
                stats[6] += 1
                if peek(cells, CELL_STOP) != 0:
                    return seen, True
                yield_cpu()
                spins = 0
    return seen, False


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def flush(V, vbuf, vo, prog, j, last):
    """Columns j - j % VCOLS .. j (complete, levels 1 .. ``last``) from the ring ``vbuf`` to
    ``V``, then say so (``prog[PROG_FLUSHED] = j``)."""
    for m in range(1, last + 1):
        for c in range(max2(j - j % VCOLS, m - 1), j + 1):
            V[vo[m] + c - (m - 1)] = vbuf[c & (RING - 1), m]
    release(prog, PROG_FLUSHED, j)
