"""The shared search heaps against Python's heapq and against each other on random push/pop sequences."""

from __future__ import annotations

import heapq

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavfire.planners.heap import (POS_BITS, POS_MASK, entry_heap_grow, entry_heap_new, entry_heap_pop, entry_heap_push,
                                  heap_new, heap_pop, heap_push, heap_reserve, ix_heap_decrease, ix_heap_g, ix_heap_pop,
                                  ix_heap_push)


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
    # a plain dict of node -> (f, g) is the reference: pop takes the least (f, -g)
    # (equal keys in any order); push inserts a new node, decrease lowers a node's key
    word = np.zeros(64, np.uint64)
    pos = word.view(np.uint32)  # the heap writes positions into the words' low halves
    tag = np.uint64(7) << np.uint64(POS_BITS + 8)  # the bits above the position must survive
    h = entry_heap_new(64)
    size = 0
    ref = {}
    for op, v, f, g in ops:
        if op == 0 and v not in ref:
            word[v] = tag
            size = ix_heap_push(h, pos, size, np.uint64(v), float(f), float(g))
            ref[v] = (f, g)
        elif op == 1 and v in ref and (f, -g) < (ref[v][0], -ref[v][1]):
            assert ix_heap_g(h, pos, np.uint64(v)) == ref[v][1]
            ix_heap_decrease(h, pos, np.uint64(v), float(f), float(g))
            ref[v] = (f, g)
        elif op == 2 and ref:
            u, pf, pg, size = ix_heap_pop(h, pos, size)
            best = min((rf, -rg) for rf, rg in ref.values())
            assert (pf, -pg) == best and ref.pop(int(u)) == (pf, pg)
        assert size == len(ref)
        for node in ref:  # every position points at its node's entry, the tag untouched
            at = int(word[node] & POS_MASK)
            assert h[3 * at + 2] == node and tuple(h[3 * at: 3 * at + 2]) == ref[node]
            assert word[node] & ~POS_MASK == tag
    out = []
    while size:
        _, pf, pg, size = ix_heap_pop(h, pos, size)
        out.append((pf, -pg))
    assert out == sorted((f, -g) for f, g in ref.values())


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 120), st.integers(0, 6), st.integers(0, 3)),
                min_size=1, max_size=600))
def test_split_heap_is_the_indexed_heap(ops):
    # the split heap must be the indexed heap slot for slot after every operation, ties
    # included (few distinct keys: many equal f, equal (f, g)), so that a search pops
    # exactly the same nodes; it starts tiny and grows as the kernel's caller grows it
    from uavfire.planners.heap import split_heap_clear, split_heap_decrease, split_heap_g, split_heap_grow, \
        split_heap_new, split_heap_pop, split_heap_push

    word_a, word_b = np.zeros(128, np.uint64), np.zeros(128, np.uint64)
    pa, pb = word_a.view(np.uint32), word_b.view(np.uint32)
    h = entry_heap_new(128)
    hf, hgv = split_heap_new(1)
    assert hf.ctypes.data % 64 == 56  # hf[1] starts a cache line
    size = 0
    inheap = {}
    for op, v, f, g in ops:
        if op == 0 and v not in inheap:
            hf, hgv = split_heap_grow(hf, hgv, size, 1)
            assert hf.ctypes.data % 64 == 56 and np.isinf(hf[size:]).all()
            ix_heap_push(h, pa, size, np.uint64(v), float(f), float(g))
            size = split_heap_push(hf, hgv, pb, size, np.uint64(v), float(f), float(g))
            inheap[v] = (f, g)
        elif op == 1 and v in inheap and (f, -g) < (inheap[v][0], -inheap[v][1]):
            assert split_heap_g(hgv, pb, np.uint64(v)) == ix_heap_g(h, pa, np.uint64(v))
            ix_heap_decrease(h, pa, np.uint64(v), float(f), float(g))
            split_heap_decrease(hf, hgv, pb, np.uint64(v), float(f), float(g))
            inheap[v] = (f, g)
        elif op == 2 and inheap:
            ra = ix_heap_pop(h, pa, size)
            rb = split_heap_pop(hf, hgv, pb, size)
            assert ra == rb
            size = rb[3]
            del inheap[int(rb[0])]
        assert np.array_equal(h[0: 3 * size: 3], hf[:size]) and np.isinf(hf[size:]).all()
        assert np.array_equal(h[1: 3 * size: 3], hgv[0: 2 * size: 2])
        assert np.array_equal(h[2: 3 * size: 3], hgv[1: 2 * size: 2])
        for node in inheap:
            assert (word_a[node] & POS_MASK) == (word_b[node] & POS_MASK)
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
