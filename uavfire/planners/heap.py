"""The binary min-heaps the search kernels share (exact A*, improved A*, SIPP, lattice).

A heap is two flat arrays: ``hn`` (uint64 node ids) and ``hk`` (float64 keys
interleaved as ``hk[2i] = f``, ``hk[2i + 1] = g``, so one cache line serves a
comparison: measured about 8 % faster than separate f and g arrays). Entries are
ordered by ``f``, ties by the *larger* ``g`` (the deeper node first, which cuts
expansions in open space). Lazy deletion: a kernel pushes a node again when its
cost improves and skips stale entries when it pops them.

The functions are small ``@njit`` kernels that LLVM inlines into their callers;
a push never allocates: a kernel calls :func:`heap_reserve` once per expansion
for all the pushes that expansion may make.

The *entry heap* (:func:`entry_heap_new` and friends, used by exact A*) is the
same heap with the same order and the same sift steps, laid out as one float64
array of ``(f, g, node)`` triples: a sift step moves one 24-byte entry in one
array. With it and with the unsigned heap indices below, exact A* measured about
8 % faster on Simple.3dmap than with the two-array heap.
"""

from __future__ import annotations

import numpy as np

from uavfire._numba import njit


@njit
def heap_new(cap):
    """Empty heap arrays for ``cap`` entries."""
    return np.empty(cap, np.uint64), np.empty(2 * cap, np.float64)


@njit
def heap_reserve(hn, hk, size, extra):
    """Arrays with room for ``size + extra`` entries (the same ones if they already fit)."""
    cap = hn.shape[0]
    if size + extra <= cap:
        return hn, hk
    while cap < size + extra:
        cap *= 2
    n2 = np.empty(cap, np.uint64)
    k2 = np.empty(2 * cap, np.float64)
    n2[:size] = hn[:size]
    k2[: 2 * size] = hk[: 2 * size]
    return n2, k2


# Indices are unsigned inside: numba then emits no negative-index wraparound
# select on every heap read (measured a few % of a whole A* search).
_ONE = np.uint64(1)
_TWO = np.uint64(2)


@njit
def heap_push(hn, hk, size, v, f, g):
    """Insert ``(f, g, v)`` (room must be reserved); returns the new size."""
    i = np.uint64(size)
    while i > 0:
        p = (i - _ONE) >> _ONE
        pf = hk[p << _ONE]
        pg = hk[(p << _ONE) + _ONE]
        if f < pf or (f == pf and g > pg):
            hn[i] = hn[p]
            hk[i << _ONE] = pf
            hk[(i << _ONE) + _ONE] = pg
            i = p
        else:
            break
    hn[i] = v
    hk[i << _ONE] = f
    hk[(i << _ONE) + _ONE] = g
    return size + 1


@njit
def heap_pop(hn, hk, size):
    """Remove the minimum; returns ``(v, f, g, new_size)``. ``size`` must be > 0."""
    v = hn[0]
    f = hk[0]
    g = hk[1]
    size -= 1
    if size > 0:
        n = np.uint64(size)
        ln = hn[n]
        lf = hk[n << _ONE]
        lg = hk[(n << _ONE) + _ONE]
        i = np.uint64(0)
        while True:
            c = (i << _ONE) + _ONE
            if c >= n:
                break
            cf = hk[c << _ONE]
            cg = hk[(c << _ONE) + _ONE]
            if c + _ONE < n:
                df = hk[(c << _ONE) + _TWO]
                dg = hk[(c << _ONE) + np.uint64(3)]
                if df < cf or (df == cf and dg > cg):
                    c += _ONE
                    cf = df
                    cg = dg
            if cf < lf or (cf == lf and cg > lg):
                hn[i] = hn[c]
                hk[i << _ONE] = cf
                hk[(i << _ONE) + _ONE] = cg
                i = c
            else:
                break
        hn[i] = ln
        hk[i << _ONE] = lf
        hk[(i << _ONE) + _ONE] = lg
    return v, f, g, size


# ---------------------------------------------------------------------------
# The same heap with each entry in one place: ``h[3i] = f``, ``h[3i + 1] = g``,
# ``h[3i + 2] = node`` (a float64 holding an integer below 2**53, exact), so a
# sift step moves one 24-byte entry within one array, as a C++ array of structs does.
# The order (f, ties to larger g) and the sift steps are exactly those above.

_THREE = np.uint64(3)


@njit
def entry_heap_new(cap):
    """Empty entry heap for ``cap`` entries (float64, three per entry)."""
    return np.empty(3 * cap, np.float64)


@njit
def entry_heap_grow(h, size, extra):
    """An entry heap with room for ``size + extra`` entries (the same one if it already fits)."""
    cap = h.shape[0] // 3
    if size + extra <= cap:
        return h
    while cap < size + extra:
        cap *= 2
    h2 = np.empty(3 * cap, np.float64)
    h2[: 3 * size] = h[: 3 * size]
    return h2


@njit
def entry_heap_push(h, size, v, f, g):
    """Insert ``(f, g, v)`` (room must be reserved); returns the new size."""
    i = np.uint64(size)
    fv = np.float64(np.int64(v))
    while i > 0:
        p = (i - _ONE) >> _ONE
        b = p * _THREE
        pf = h[b]
        pg = h[b + _ONE]
        if f < pf or (f == pf and g > pg):
            a = i * _THREE
            h[a] = pf
            h[a + _ONE] = pg
            h[a + _TWO] = h[b + _TWO]
            i = p
        else:
            break
    a = i * _THREE
    h[a] = f
    h[a + _ONE] = g
    h[a + _TWO] = fv
    return size + 1


@njit
def entry_heap_pop(h, size):
    """Remove the minimum; returns ``(v, f, g, new_size)`` with ``v`` as uint64. ``size`` must be > 0."""
    f = h[0]
    g = h[1]
    v = np.uint64(np.int64(h[2]))
    size -= 1
    if size > 0:
        n = np.uint64(size)
        a = n * _THREE
        lf = h[a]
        lg = h[a + _ONE]
        lv = h[a + _TWO]
        i = np.uint64(0)
        while True:
            c = (i << _ONE) + _ONE
            if c >= n:
                break
            b = c * _THREE
            cf = h[b]
            cg = h[b + _ONE]
            if c + _ONE < n:
                df = h[b + _THREE]
                dg = h[b + np.uint64(4)]
                if df < cf or (df == cf and dg > cg):
                    c += _ONE
                    b += _THREE
                    cf = df
                    cg = dg
            if cf < lf or (cf == lf and cg > lg):
                a = i * _THREE
                h[a] = cf
                h[a + _ONE] = cg
                h[a + _TWO] = h[b + _TWO]
                i = c
            else:
                break
        a = i * _THREE
        h[a] = lf
        h[a + _ONE] = lg
        h[a + _TWO] = lv
    return v, f, g, size
