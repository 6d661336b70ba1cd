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

import sys

import numpy as np

from uavfire._numba import cttz, min8, njit, prefetch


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
def entry_heap_fits(h, size, extra):
    """Whether entry heap ``h`` (``size`` entries) has room for ``extra`` more: :func:`entry_heap_grow`
    would return it unchanged."""
    return size + extra <= h.shape[0] // 3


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


@njit(inline="always")
def entry_heap_pop_bottom_up(h, size):
    """:func:`entry_heap_pop`, bottom-up: the same minimum, the same heap after it.

    The sift-down of the entry heap compares, at each level, the two children with each
    other and the smaller with the moved last entry ``x``, which belongs near the bottom
    (it was a leaf); here the hole first goes down to a leaf along the smaller children
    (one comparison a level), then ``x`` rises from
    there while the entry above it is not smaller. The smaller-child path is the same and
    the entries along it are in heap order, so ``x`` ends at the first place on it whose
    entry is not smaller than ``x``: where the sift-down puts it, ties included (test
    ``test_bottom_up_pop_is_the_entry_heaps_pop``). Measured: the entry heap's pop was
    29 % of the SIPP time on the bench legs (a lazy-deletion heap, 1.7 stale pops per
    expansion).

    Inlined (numba ``inline="always"``) into SIPP's search loop
    (:func:`uavfire.fleet.sipp._sipp_search`): called, it cost a call
    and its argument's (null) reference count at every pop. The choice of child as a 0/1
    added to the index (no branch) measured no faster than LLVM's branch.
    """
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
            # the grandchildren (the next level's choice, 96 bytes): asked for while this one is made
            gc = ((c << _ONE) + _ONE) * _THREE
            prefetch(h, gc)
            prefetch(h, gc + np.uint64(8))
            cf = h[b]
            cg = h[b + _ONE]
            if c + _ONE < n:
                df = h[b + _THREE]
                dg = h[b + np.uint64(4)]
                right = (df < cf) | ((df == cf) & (dg > cg))
                c = c + _ONE if right else c
                b = b + _THREE if right else b
                cf = df if right else cf
                cg = dg if right else cg
            a = i * _THREE
            h[a] = cf
            h[a + _ONE] = cg
            h[a + _TWO] = h[b + _TWO]
            i = c
        while i > 0:
            p = (i - _ONE) >> _ONE
            b = p * _THREE
            pf = h[b]
            pg = h[b + _ONE]
            if pf < lf or (pf == lf and pg > lg):
                break
            a = i * _THREE
            h[a] = pf
            h[a + _ONE] = pg
            h[a + _TWO] = h[b + _TWO]
            i = p
        a = i * _THREE
        h[a] = lf
        h[a + _ONE] = lg
        h[a + _TWO] = lv
    return v, f, g, size


# ---------------------------------------------------------------------------
# The indexed 8-ary heap of the lattice searches, exact and general (decrease-key): the same order as the
# entry heap (f, ties to the larger g), but each node is in the heap at most once and a node has 8 children
# (``8 i + 1 .. 8 i + 8``, parent ``(i - 1) >> 3``). The low 32 bits of the caller's
# per-voxel state word of a node (uint64) hold its position in the heap; the functions
# get the words as a uint32 view ``pos`` (``pos[2 v + LO]`` is node ``v``'s position,
# :data:`LO` the low half's index on this machine), so every sift step that moves an
# entry writes its node's position with a plain 32-bit store: no read of a word that is
# mostly not in cache (a read-modify-write of the whole word measured about 10 % of a
# large-city search, all of it waiting for that read). An improved node is sifted up in
# place (:func:`split_heap_decrease`) instead of being pushed again.
#
# Why (large city, one run, docs/benchmarks.md): lazy deletion kept 5.3 stale copies
# per expansion, a heap of 1.7 M entries for 0.1 M open voxels, mostly out of cache;
# with decrease-key the heap is the open set. With 5.3 decrease-keys and one pop per
# expansion, a shallow heap pays: 8 children measured ~20 % faster than 2 (4: ~10 %,
# 16: the same as 8). Which of several equal-key entries comes out first depends on
# the layout, so this heap does not pop in the order of the binary ones.

#: Bits of a state word that hold the heap position (its low half: up to 2**32 open nodes).
POS_BITS = 32
POS_MASK = np.uint64((1 << POS_BITS) - 1)
#: index of a uint64 word's low half in its uint32 view
LO = 0 if sys.byteorder == "little" else 1
_LO = np.uint64(LO)
#: children per node, and its log2
ARITY = 8
_LOG_ARITY = np.uint64(3)


# ---------------------------------------------------------------------------
# Its layout, the split heap: the sift steps of an 8-ary heap of ``(f, g, node)`` entries
# (tests/reference.py's ``IndexedHeap8``, the same entry at every slot after every
# operation, ties included: test ``test_split_heap_is_the_indexed_heap``) with the keys
# apart. ``hf`` holds the ``f`` of each slot, and ``hf[1]`` lies on a 64-byte line, so
# the 8 children ``8 i + 1 .. 8 i + 8`` of a slot are one cache line; ``hgv[2 i]`` is the
# slot's ``g`` and ``hgv[2 i + 1]`` its node (a float64 holding an integer below 2**53).
# A pop's step picks the least child with one vector load and compare (:func:`~uavfire.
# _numba.min8`) and compares ``g`` only on ties of ``f``, instead of 8 branchy comparisons
# over the 3-4 lines of 24-byte entries; slots past the end hold ``+inf`` so that every
# group of 8 can be read whole.
#
# Why (large city, docs/benchmarks.md): the pop of the entry heap was about 30 % of the
# exact search (``perf``), much of it in the child scan's mispredicted branches. Alone,
# the split heap measured no faster (the wait moved to the chosen child's lines); with the
# lines of the next two levels asked for ahead it is part of the search's 1.5x.


def split_heap_new(cap: int) -> tuple[np.ndarray, np.ndarray]:
    """An empty split heap for ``cap`` entries: ``(hf, hgv)``, ``hf`` all ``+inf``."""
    raw = np.full(cap + 16, np.inf)
    # first element such that hf[1] starts a 64-byte line (numpy aligns to 16 bytes only)
    off = (-(raw.ctypes.data // 8) - 1) % 8
    return raw[off: off + cap + 8], np.empty(2 * cap, np.float64)


def split_heap_cap(hgv: np.ndarray) -> int:
    """Entries a split heap has room for."""
    return hgv.shape[0] // 2


def split_heap_grow(hf: np.ndarray, hgv: np.ndarray, size: int, extra: int) -> tuple[np.ndarray, np.ndarray]:
    """A split heap with room for ``size + extra`` entries and the first ``size`` of ``(hf, hgv)``
    (the same arrays if they already fit)."""
    cap = split_heap_cap(hgv)
    if size + extra <= cap:
        return hf, hgv
    while cap < size + extra:
        cap *= 2
    hf2, hgv2 = split_heap_new(cap)
    hf2[:size] = hf[:size]
    hgv2[: 2 * size] = hgv[: 2 * size]
    return hf2, hgv2


def split_heap_clear(hf: np.ndarray, size: int) -> None:
    """Empty a split heap of ``size`` entries (its ``f`` slots back to ``+inf``)."""
    hf[:size] = np.inf


@njit(inline="always")
def _split_sift_up(hf, hgv, pos, i, v, f, g):
    """Place ``(f, g, v)`` at slot ``i`` or above, moving the parents it beats down; returns its slot."""
    fv = np.float64(np.int64(v))
    while i > 0:
        p = (i - _ONE) >> _LOG_ARITY
        pf = hf[p]
        if f < pf or (f == pf and g > hgv[p << _ONE]):
            hf[i] = pf
            a = i << _ONE
            b = p << _ONE
            hgv[a] = hgv[b]
            pv = hgv[b + _ONE]
            hgv[a + _ONE] = pv
            pos[(np.uint64(np.int64(pv)) << _ONE) + _LO] = np.uint32(i)
            i = p
        else:
            break
    hf[i] = f
    a = i << _ONE
    hgv[a] = g
    hgv[a + _ONE] = fv
    pos[(v << _ONE) + _LO] = np.uint32(i)
    return i


@njit(inline="always")
def split_heap_push(hf, hgv, pos, size, v, f, g):
    """Insert node ``v`` with key ``(f, g)`` (room must be reserved; ``v`` not in the heap).
    Writes its position into ``pos``; returns the new size."""
    _split_sift_up(hf, hgv, pos, np.uint64(size), np.uint64(v), f, g)
    return size + 1


@njit(inline="always")
def split_heap_decrease(hf, hgv, pos, v, f, g):
    """Lower the key of node ``v`` (in the heap, at ``pos[2 v + LO]``) to ``(f, g)``, which
    must not come after its old key."""
    v = np.uint64(v)
    _split_sift_up(hf, hgv, pos, np.uint64(pos[(v << _ONE) + _LO]), v, f, g)


@njit(inline="always")
def split_heap_update(hf, hgv, pos, size, v, f, g):
    """Change the key of node ``v`` (in the heap, at ``pos[2 v + LO]``) to ``(f, g)``, before or
    after its old key: sifted up as :func:`split_heap_decrease` does, or down (a search whose
    key is not monotone in ``g``, e.g. eq. 16's bound weighted with the weights in force)."""
    v = np.uint64(v)
    i = np.uint64(pos[(v << _ONE) + _LO])
    of = hf[i]
    if f < of or (f == of and g >= hgv[i << _ONE]):
        _split_sift_up(hf, hgv, pos, i, v, f, g)
    else:
        _split_sift_down(hf, hgv, pos, np.uint64(size), i, f, g, np.float64(np.int64(v)))


@njit(inline="always")
def _split_sift_down(hf, hgv, pos, n, i, lf, lg, lv):
    """Place the entry ``(lf, lg, node lv)`` at slot ``i`` or below in a heap of ``n`` slots,
    moving up the least child it does not beat at each level (slots ``>= n`` hold ``+inf``).

    At each level the least ``f`` of the 8 children and the children that have it come
    from one vector compare; among several, the larger ``g`` wins, then the first. The
    children of the chosen child are asked for (prefetch) before the move is written.
    """
    while True:
        c0 = (i << _LOG_ARITY) + _ONE
        if c0 >= n:
            break
        cf, mask = min8(hf, c0)
        if cf > lf:
            break
        c = c0 + np.uint64(cttz(mask))
        # asked for ahead (the lower levels are out of cache): the (g, node) of c's children,
        # which the next level picks from, and the f of their children, which the one after scans
        c1 = (c << _LOG_ARITY) + _ONE
        prefetch(hgv, c1 << _ONE)
        prefetch(hgv, (c1 << _ONE) + np.uint64(8))
        c2 = (c1 << _LOG_ARITY) + _ONE
        for k in range(8):
            prefetch(hf, c2 + np.uint64(8 * k))
        cg = hgv[c << _ONE]
        rest = mask & (mask - 1)
        while rest:  # equal f: the larger g, then the first
            j = c0 + np.uint64(cttz(rest))
            dg = hgv[j << _ONE]
            if dg > cg:
                c = j
                cg = dg
            rest &= rest - 1
        if cf == lf and not cg > lg:
            break
        hf[i] = cf
        a = i << _ONE
        b = c << _ONE
        hgv[a] = cg
        cv = hgv[b + _ONE]
        hgv[a + _ONE] = cv
        pos[(np.uint64(np.int64(cv)) << _ONE) + _LO] = np.uint32(i)
        i = c
    hf[i] = lf
    a = i << _ONE
    hgv[a] = lg
    hgv[a + _ONE] = lv
    pos[(np.uint64(np.int64(lv)) << _ONE) + _LO] = np.uint32(i)


@njit(inline="always")
def split_heap_pop(hf, hgv, pos, size):
    """Remove the minimum; returns ``(v, f, g, new_size)``. ``size`` must be > 0 (the last
    entry then sifts down from the root, :func:`_split_sift_down`)."""
    f = hf[0]
    g = hgv[0]
    v = np.uint64(np.int64(hgv[1]))
    size -= 1
    n = np.uint64(size)
    lf = hf[n]
    hf[n] = np.inf  # the last slot is vacated: a child scan reads it as absent
    if size > 0:
        a = n << _ONE
        lg = hgv[a]
        lv = hgv[a + _ONE]
        _split_sift_down(hf, hgv, pos, n, np.uint64(0), lf, lg, lv)
    return v, f, g, size
