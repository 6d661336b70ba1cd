"""City and fire hot paths (pytest-benchmark). Targets from issue 3:

- the ``large`` preset at 5 m (>= 50 M voxels) generated and voxelised in < 2 s;
- 7 days of fire events sampled in < 0.2 s.

Run: ``.venv/bin/python -m pytest benchmarks/bench_city.py --benchmark-only``.
The first (warm-up) round loads or compiles the numba kernels and is not timed.
"""

from __future__ import annotations

import pytest

from uavfire.city import build_city
from uavfire.config import compose, resolve
from uavfire.fire import sample_fires

CITY_TARGET_S = 2.0
FIRE_TARGET_S = 0.2


@pytest.fixture(scope="module")
def large():
    return resolve(compose(["city=large"]))


def test_large_city_generate_and_voxelise(benchmark, large):
    nz, ny, nx = large.city.shape
    assert nz * ny * nx >= 50_000_000
    city = benchmark.pedantic(build_city, args=(large.city, 0), rounds=5, iterations=1, warmup_rounds=1)
    assert city.grid.occ.size == nz * ny * nx
    benchmark.extra_info["voxels"] = int(city.grid.occ.size)
    benchmark.extra_info["buildings"] = len(city.buildings)
    assert benchmark.stats.stats.median < CITY_TARGET_S


def test_large_city_fires_7_days(benchmark, large):
    city = build_city(large.city, 0)
    fires = benchmark.pedantic(sample_fires, args=(city, large.fire, 0, 7.0), rounds=10, iterations=1, warmup_rounds=1)
    benchmark.extra_info["fires"] = len(fires)
    assert len(fires) > 0
    assert benchmark.stats.stats.median < FIRE_TARGET_S
