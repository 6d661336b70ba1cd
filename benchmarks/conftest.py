"""Shared fixtures of the benchmarks, and the calibration bracket of the gate.

Every benchmark is bracketed by the calibration workloads (``calibration.py``):
they run ``REPEATS`` times right before and right after it, with the benchmark's
own timer, and their times go into the benchmark's ``extra_info["calibration_s"]``
in the pytest-benchmark JSON. ``gate.py`` divides the benchmark's median by them,
so load that slows the benchmark slows its calibration too.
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
    before = cal.sample(timer)
    yield
    after = cal.sample(timer)
    bench.extra_info["calibration_s"] = {k: before[k] + after[k] for k in before}
