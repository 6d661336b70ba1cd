"""The shared search heap against Python's heapq on random push/pop sequences."""

from __future__ import annotations

import heapq

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavfire.planners.heap import heap_new, heap_pop, heap_push, heap_reserve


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
