"""How much memory a new allocation may take: the machine's and the process's limits."""

from __future__ import annotations

import os

__all__ = ["address_space_room", "available_memory"]


def available_memory() -> float | None:
    """Bytes a new allocation may take, or None where the system does not say: the smaller
    of the memory available (Linux MemAvailable, else the free physical pages) and the
    room left under the process's address-space limit (``ulimit -v``, RLIMIT_AS)."""
    avail = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = float(line.split()[1]) * 1024.0
                    break
    except OSError:
        pass
    if avail is None:
        try:
            avail = float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (ValueError, OSError, AttributeError):
            avail = None
    room = address_space_room()
    if room is None:
        return avail
    return room if avail is None else min(avail, room)


def address_space_room() -> float | None:
    """Bytes of address space left under RLIMIT_AS (its soft limit less the process's
    VmSize), or None without a limit (or where the system does not say)."""
    try:
        import resource
    except ImportError:  # not on Windows
        return None
    soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    used = 0.0
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    used = float(line.split()[1]) * 1024.0
                    break
    except OSError:
        pass
    return max(float(soft) - used, 0.0)
