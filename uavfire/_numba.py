"""Numba flags for every kernel in uavfire, in one place.

Kernels import :func:`njit` from here and never pass flags themselves, so that
caching, fastmath and bounds checking are decided once for the whole package.

``cache=True`` writes compiled kernels next to their source modules (inside the
checkout for an editable install), or into ``NUMBA_CACHE_DIR`` when set. CI
compiles everything cold, so large kernels should stay few.
"""

from __future__ import annotations

import numba

#: Flags shared by every kernel. ``fastmath`` stays off: A* costs are compared
#: to MovingAI optimal lengths at 1e-3 and must not depend on reassociation.
JIT_FLAGS: dict = {"cache": True, "nogil": True, "fastmath": False, "boundscheck": False}


def njit(*args, **kwargs):
    """``numba.njit`` with the package flags (extra keyword arguments override)."""
    flags = {**JIT_FLAGS, **kwargs}
    if args and callable(args[0]) and len(args) == 1:
        return numba.njit(**flags)(args[0])
    return numba.njit(*args, **flags)
