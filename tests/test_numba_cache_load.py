"""Kernels loaded from numba's cache by ``uavfire._numba``'s lighter load (no registry imports).

The load skips ``target_context.refresh()`` (docs/benchmarks.md, "The cold start, tenth
sitting"). What could go wrong: a cached kernel that needs a symbol one of the skipped
imports would have added, or a later compile in the same process that finds the registries
missing. Each case runs in fresh interpreters on a private numba cache: the first compiles
and writes the cache, the second loads it and must give the same values without importing
numba's lowering registries, and must still compile a kernel that is not cached.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

#: kernels that use what the skipped registries provide: numpy's random generator, a typed
#: dict keyed by strings (the hash secret), sorting and reductions (arraymath), an exception
#: raised in compiled code, a matrix product (BLAS, looked up at run time)
KERNELS = textwrap.dedent('''
    import numpy as np
    from uavfire._numba import njit

    @njit
    def draw(seed):
        np.random.seed(seed)
        return np.random.random(5)

    @njit
    def words(n):
        d = dict()
        for i in range(n):
            d["k" + str(i % 7)] = i
        return len(d), d["k3"]

    @njit
    def order(a):
        return np.argsort(a), np.median(a), np.cumsum(a)

    @njit
    def checked(x):
        if x < 0:
            raise ValueError("negative")
        return x * 2.0

    @njit
    def product(a, b):
        return np.dot(a, b)
''')

RUN = textwrap.dedent('''
    import json, sys
    import numpy as np
    import kernels as k
    a = np.array([3.0, 1.0, 2.0, 5.0, 4.0])
    m = np.arange(6.0).reshape(2, 3)
    out = {"draw": k.draw(7).tolist(), "checked": k.checked(1.5)}
    try:
        k.checked(-1.0)
    except ValueError as e:
        out["raised"] = str(e)
    # kernels like uavfire's (loops, scalars, numpy's random, exceptions) need no registry
    out["registries_loaded"] = "numba.np.arraymath" in sys.modules
    out["scipy_linalg"] = "scipy.linalg" in sys.modules
    if sys.argv[1] == "compile-after":
        # a cache miss right after the light loads, nothing else loaded yet: the compiler loads the registries itself
        from uavfire._numba import njit
        @njit(cache=False)
        def fresh(a):
            return np.sort(a)[::-1].copy()
        out["fresh"] = fresh(a).tolist()
    # a kernel that calls an implementation written in Python (np.median, np.dot, a dict)
    # imports that implementation's module when its environment is rebuilt: numba does that
    out["words"] = list(k.words(50))
    out["order"] = [x.tolist() if hasattr(x, "tolist") else x for x in k.order(a)]
    out["product"] = k.product(m, m.T).tolist()
    out["loaded"] = {n: sum(getattr(k, n).stats.cache_hits.values()) for n in ("draw", "words", "order", "checked", "product")}
    print(json.dumps(out))
''')


def _run(tmp_path: Path, mode: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": os.pathsep.join([str(tmp_path), str(Path(__file__).resolve().parents[1])])}
    p = subprocess.run([sys.executable, str(tmp_path / "run.py"), mode], env=env, cwd=tmp_path,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_cached_kernels_load_without_registries_and_compile_after(tmp_path):
    (tmp_path / "kernels.py").write_text(KERNELS)
    (tmp_path / "run.py").write_text(RUN)
    cold = _run(tmp_path, "plain")
    assert cold["registries_loaded"]  # it compiled: the compiler loaded them
    assert not any(cold["loaded"].values())
    assert list((tmp_path / "cache").rglob("*.nbi"))

    warm = _run(tmp_path, "plain")
    assert all(v == 1 for v in warm["loaded"].values()), warm["loaded"]  # every kernel came from the cache
    assert not warm["registries_loaded"] and not warm["scipy_linalg"]
    for key in ("draw", "words", "order", "checked", "product", "raised"):
        assert warm[key] == cold[key], key
    assert cold["draw"] == np_draw(7)
    assert cold["words"] == [7, 45] and cold["raised"] == "negative"

    after = _run(tmp_path, "compile-after")
    assert all(v == 1 for v in after["loaded"].values())
    assert after["fresh"] == [5.0, 4.0, 3.0, 2.0, 1.0]
    assert after["draw"] == cold["draw"]


def np_draw(seed: int) -> list:
    """numba's ``np.random`` inside a kernel follows numpy's legacy Mersenne Twister."""
    import numpy as np

    return np.random.RandomState(seed).random_sample(5).tolist()
