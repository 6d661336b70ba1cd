"""The shared search heaps against Python's heapq and against each other on random push/pop sequences."""

from __future__ import annotations

import heapq

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import IndexedHeap8
from uavfire.planners.heap import (POS_BITS, POS_MASK, entry_heap_grow, entry_heap_new, entry_heap_pop, entry_heap_push,
                                  heap_new, heap_pop, heap_push, heap_reserve)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=300))
def test_heap_orders_like_heapq_by_f_then_larger_g(ops):
    hn, hk = heap_new(2)  # tiny, so reserve must grow it
    size = 0
    ref = []
    for k, (push, f, g) in enumerate(ops):
        if push or not ref:
            hn, hk = heap_reserve(hn, hk, size, 1)
            size = heap_push(hn, hk, size, np.uint64(k), float(f), float(g))
            heapq.heappush(ref, (f, -g, k))
        else:
            v, pf, pg, size = heap_pop(hn, hk, size)
            rf, rg, _ = heapq.heappop(ref)
            assert (pf, pg) == (rf, -rg)  # ties between equal (f, g) may come out in any order
    assert size == len(ref)
    out = []
    while size:
        _, pf, pg, size = heap_pop(hn, hk, size)
        out.append((pf, -pg))
    assert out == sorted((f, g) for f, g, _ in ref)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=300))
def test_entry_heap_pops_exactly_like_the_two_array_heap(ops):
    # exact A*'s expansion order (and so its count, compared with the C++ reference)
    # depends on which of several equal-key entries comes out first: the entry heap
    # must make the very same sift steps, node for node
    hn, hk = heap_new(2)
    h = entry_heap_new(2)
    size = esize = 0
    for k, (push, f, g) in enumerate(ops):
        if push or not size:
            hn, hk = heap_reserve(hn, hk, size, 1)
            h = entry_heap_grow(h, esize, 1)
            size = heap_push(hn, hk, size, np.uint64(k), float(f), float(g))
            esize = entry_heap_push(h, esize, np.uint64(k), float(f), float(g))
        else:
            assert heap_pop(hn, hk, size) == entry_heap_pop(h, esize)
            size -= 1
            esize -= 1
    assert esize == size
    while size:
        assert heap_pop(hn, hk, size) == entry_heap_pop(h, esize)
        size -= 1
        esize -= 1


def test_entry_heap_keeps_large_node_ids_exact():
    h = entry_heap_new(4)
    big = np.uint64(2**52 + 12345)  # node ids are float64 inside: exact below 2**53
    size = entry_heap_push(h, 0, big, 1.0, 0.0)
    size = entry_heap_push(h, size, np.uint64(7), 2.0, 0.0)
    v, f, g, size = entry_heap_pop(h, size)
    assert (v, f, g, size) == (big, 1.0, 0.0, 1)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 40), st.integers(0, 9), st.integers(0, 9)),
                min_size=1, max_size=400))
def test_indexed_heap_pops_the_least_key_with_decrease_key_and_tracks_positions(ops):
    # a plain dict of node -> (f, g) is the reference of the reference (tests/reference.py's
    # IndexedHeap8, which the split heap is compared with slot for slot): pop takes the
    # least (f, -g) (equal keys in any order); push inserts a new node, decrease lowers a key
    h = IndexedHeap8()
    ref = {}
    for op, v, f, g in ops:
        if op == 0 and v not in ref:
            h.push(v, float(f), float(g))
            ref[v] = (f, g)
        elif op == 1 and v in ref and (f, -g) < (ref[v][0], -ref[v][1]):
            assert h.g(v) == ref[v][1]
            h.decrease(v, float(f), float(g))
            ref[v] = (f, g)
        elif op == 2 and ref:
            pf, pg, u = h.pop()
            best = min((rf, -rg) for rf, rg in ref.values())
            assert (pf, -pg) == best and ref.pop(int(u)) == (pf, pg)
        assert len(h.slots) == len(ref)
        for node in ref:  # every position points at its node's entry
            assert h.slots[h.pos[node]] == (*map(float, ref[node]), node)
    out = []
    while h.slots:
        pf, pg, _ = h.pop()
        out.append((pf, -pg))
    assert out == sorted((f, -g) for f, g in ref.values())


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.integers(0, 120), st.integers(0, 6), st.integers(0, 3)),
                min_size=1, max_size=600))
def test_split_heap_is_the_indexed_heap(ops):
    # the split heap must be the reference 8-ary indexed heap slot for slot after every
    # operation (push, decrease, update up or down, pop), ties included (few distinct keys: many equal f, equal (f, g)), so that a
    # search pops exactly the same nodes; it starts tiny and grows as the kernel's caller
    # grows it; positions go into the low halves of the state words, the tag above survives
    from uavfire.planners.heap import _LO, split_heap_clear, split_heap_decrease, split_heap_grow, split_heap_new, \
        split_heap_pop, split_heap_push, split_heap_update

    word = np.zeros(128, np.uint64)
    tag = np.uint64(7) << np.uint64(POS_BITS + 8)
    pb = word.view(np.uint32)
    ref = IndexedHeap8()
    hf, hgv = split_heap_new(1)
    assert hf.ctypes.data % 64 == 56  # hf[1] starts a cache line
    size = 0
    for op, v, f, g in ops:
        if op == 0 and v not in ref.pos:
            hf, hgv = split_heap_grow(hf, hgv, size, 1)
            assert hf.ctypes.data % 64 == 56 and np.isinf(hf[size:]).all()
            word[v] = tag
            ref.push(v, float(f), float(g))
            size = split_heap_push(hf, hgv, pb, size, np.uint64(v), float(f), float(g))
        elif op == 1 and v in ref.pos and (f, -g) < (ref.slots[ref.pos[v]][0], -ref.g(v)):
            # the position store (the word's low half) points at v's slot: its (g, node) pair
            slot = int(pb[2 * v + int(_LO)])
            assert (hgv[2 * slot], int(hgv[2 * slot + 1])) == (ref.g(v), v)
            ref.decrease(v, float(f), float(g))
            split_heap_decrease(hf, hgv, pb, np.uint64(v), float(f), float(g))
        elif op == 3 and v in ref.pos:
            # any new key, before or after the old one (lattice_kernel's improved voxels with eq. 16 as written)
            ref.update(v, float(f), float(g))
            split_heap_update(hf, hgv, pb, size, np.uint64(v), float(f), float(g))
        elif op == 2 and ref.slots:
            rf, rg, rv = ref.pop()
            u, pf, pg, size = split_heap_pop(hf, hgv, pb, size)
            assert (int(u), pf, pg) == (rv, rf, rg)
        assert size == len(ref.slots)
        assert list(hf[:size]) == [e[0] for e in ref.slots] and np.isinf(hf[size:]).all()
        assert list(hgv[0: 2 * size: 2]) == [e[1] for e in ref.slots]
        assert list(hgv[1: 2 * size: 2]) == [float(e[2]) for e in ref.slots]
        for node, at in ref.pos.items():
            assert (word[node] & POS_MASK) == at and word[node] & ~POS_MASK == tag
    split_heap_clear(hf, size)
    assert np.isinf(hf).all()


def test_min8_is_the_least_and_its_lanes():
    from uavfire._numba import min8, njit

    @njit
    def least(a, i):
        return min8(a, i)

    rng = np.random.default_rng(5)
    for _ in range(500):
        a = rng.integers(0, 4, 24).astype(np.float64)
        a[rng.random(24) < 0.2] = np.inf
        i = int(rng.integers(0, 16))
        m, mask = least(a, i)
        w = a[i:i + 8]
        assert m == w.min() and mask == sum(1 << k for k in range(8) if w[k] == w.min())
