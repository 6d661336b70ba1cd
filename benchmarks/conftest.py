"""Shared fixtures of the benchmarks, and the calibration bracket of the gate.

Every benchmark is bracketed by the calibration workloads (``calibration.py``):
they run ``REPEATS`` times right before and right after it and once more before
each of its rounds (interleaved: ``benchmark.pedantic`` gets a ``setup`` that
samples them, untimed by pytest-benchmark), all with the benchmark's own timer.
Their times, in the order taken, go into the benchmark's
``extra_info["calibration_s"]`` in the pytest-benchmark JSON. ``gate.py`` divides
the benchmark's lower quartile by theirs, so load that slows the benchmark while it
runs slows its calibration too, and a load that changes half-way through shows as
a drift between the first and second half of the samples. A benchmark marked
``memory_bound`` says so in ``extra_info["memory_bound"]`` (the gate gives it a
wider bound: ``gate.py``'s docstring says why).
"""

import os
from pathlib import Path

import pytest
from pytest_benchmark.utils import load_timer

from calibration import Calibration

SHARED = Path(os.environ.get("UAVFIRE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
MOVINGAI = SHARED / "data" / "movingai"


def pytest_configure(config):
    config.addinivalue_line("markers", "gate: in the CI performance gate (make bench-check; docs/benchmarks.md)")
    config.addinivalue_line("markers", "memory_bound: the gate holds it to --memory-tolerance (docs/benchmarks.md)")


@pytest.fixture(scope="session")
def movingai_dir() -> Path:
    if not (MOVINGAI / "Simple.3dmap").is_file():
        pytest.fail(f"MovingAI benchmark files not found in {MOVINGAI}; set UAVFIRE_SHARED")
    return MOVINGAI


@pytest.fixture(scope="session")
def calibration() -> Calibration:
    return Calibration()


@pytest.fixture(autouse=True)
def _calibration_bracket(request):
    """Calibration samples right before and right after each benchmark (see the module docstring)."""
    if "benchmark" not in request.fixturenames:
        yield
        return
    cal = request.getfixturevalue("calibration")
    bench = request.getfixturevalue("benchmark")
    timer = load_timer(request.config.getoption("benchmark_timer")).target
    samples = cal.sample(timer)
    pedantic = bench.pedantic

    def interleaved(target, *args, setup=None, **kwargs):
        if kwargs.get("iterations", 1) != 1:  # pytest-benchmark allows a setup only with one iteration a round
            return pedantic(target, *args, setup=setup, **kwargs)

        def sample_then_setup():
            for k, v in cal.sample(timer, repeats=1).items():
                samples[k] += v
            return setup() if setup is not None else None

        return pedantic(target, *args, setup=sample_then_setup, **kwargs)

    bench.pedantic = interleaved
    if request.node.get_closest_marker("memory_bound"):
        bench.extra_info["memory_bound"] = True
    yield
    for k, v in cal.sample(timer).items():
        samples[k] += v
    bench.extra_info["calibration_s"] = samples
