"""uavfire as a library: the wheel carries its configs, the lock matches pyproject.toml,
the console scripts exist, and an install outside the checkout runs from anywhere."""

from __future__ import annotations

import importlib
import os
import re
import subprocess
import sys
import tomllib
import venv
from pathlib import Path

import pytest
from numba.core import config as numba_config
from numba.core.caching import UserProvidedCacheLocator
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
SCRIPTS = PYPROJECT["project"]["scripts"]


def locked_versions() -> dict[str, str]:
    """``name -> version`` from requirements.lock (``name==version [; marker]`` lines)."""
    out = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.\-]+)==([^\s;]+)", line)
        if m:
            out[canonicalize_name(m.group(1))] = m.group(2)
    return out


def test_lock_pins_every_dependency_inside_its_range():
    locked = locked_versions()
    reqs = [Requirement(r) for r in PYPROJECT["project"]["dependencies"]]
    for extra in ("test", "osm", "ray"):  # the extras make install and make install-ray install
        reqs += [Requirement(r) for r in PYPROJECT["project"]["optional-dependencies"][extra]]
    for r in reqs:
        name = canonicalize_name(r.name)
        assert name in locked, f"{r.name} is in pyproject.toml but not in requirements.lock: run `make lock`"
        assert r.specifier.contains(locked[name], prereleases=True), \
            f"requirements.lock pins {r.name}=={locked[name]}, outside pyproject.toml's {r.specifier}: run `make lock`"


def test_hydra_stays_pinned_and_python_is_not_capped():
    deps = {canonicalize_name(Requirement(r).name): Requirement(r) for r in PYPROJECT["project"]["dependencies"]}
    assert str(deps["hydra-core"].specifier) == "==1.3.8"
    assert "<" not in PYPROJECT["project"]["requires-python"]


def test_console_scripts_point_at_callables():
    expected = {"uavfire-bench", "uavfire-report", "uavfire-check", "uavfire-city", "uavfire-movingai",
                "uavfire-view", "uavfire-export"}
    assert expected <= set(SCRIPTS)
    for name, target in SCRIPTS.items():
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), name


def run(cmd, cwd, env, timeout=900):
    p = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{' '.join(map(str, cmd))} exited {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
    return p


def seed_numba_cache(installed_pkg: Path, cache_dir: Path) -> int:
    """Copy this checkout's numba cache files to where numba looks for the installed copy's
    (``NUMBA_CACHE_DIR=cache_dir``); returns the number of files copied.

    A cached kernel's index carries a stamp of its source file (with the locked numba 0.68, the
    hash of the file's content) and numba uses it only where the file it is asked for gives the
    same stamp: a copy under the installed copy's path is therefore used exactly where the
    installed module is byte-identical to the checkout's, and compiled afresh elsewhere (also
    with a numba whose stamp is a modification time). Why: compiling every mission kernel
    again was about 150 s of one CI worker, and compiling is not what this test is about; the
    installed copy still imports, composes and runs its own modules.
    """
    import uavfire

    src_pkg = Path(uavfire.__file__).parent
    n = 0
    for src in sorted(src_pkg.rglob("*.py")):
        dst = installed_pkg / src.relative_to(src_pkg)
        if not dst.is_file() or dst.read_bytes() != src.read_bytes():
            continue
        if numba_config.CACHE_DIR:
            src_cache = Path(numba_config.CACHE_DIR) / UserProvidedCacheLocator.get_suitable_cache_subpath(str(src))
        else:
            src_cache = src.parent / "__pycache__"
        dst_cache = cache_dir / UserProvidedCacheLocator.get_suitable_cache_subpath(str(dst))
        for f in src_cache.glob(f"{src.stem}.*.nb[ic]"):
            dst_cache.mkdir(parents=True, exist_ok=True)
            (dst_cache / f.name).write_bytes(f.read_bytes())
            n += 1
    return n


@pytest.mark.slow
def test_wheel_installed_outside_the_checkout_runs_from_another_directory(tmp_path):
    """Build the wheel, install it (locked versions) into a fresh venv that cannot see the
    checkout, and run a one-day small-city experiment and its report from elsewhere."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba_cache")
    wheels = tmp_path / "wheels"
    run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", wheels, ROOT], cwd=tmp_path, env=env)
    (wheel,) = wheels.glob("uavfire-*.whl")

    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False, system_site_packages=False)
    bin_dir = env_dir / "bin"
    py = bin_dir / "python"
    # uv installs the same locked versions as pip into the venv, from its cache in seconds
    # (pip took a minute of CI unpacking numpy, scipy, pandas, pyarrow, numba, matplotlib again).
    # No --compile-bytecode (uv's default): compiling all of those packages took a minute of CI;
    # instead the venv's processes may write bytecode (PYTHONDONTWRITEBYTECODE may be set here),
    # so the first one compiles what it imports and the later ones reuse it
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    run([sys.executable, "-m", "uv", "pip", "install", "--quiet", "--python", py, "-c",
         ROOT / "requirements.lock", wheel], cwd=tmp_path, env=env)

    work = tmp_path / "elsewhere"
    work.mkdir()
    where = run([py, "-c", "import uavfire, uavfire.config as c; print(uavfire.__file__); print(c.CONF_DIR)"],
                cwd=work, env=env).stdout.split()
    for p in where:  # the installed copy, configs included, not the checkout
        assert Path(p).resolve().is_relative_to(env_dir.resolve()), p
    assert (Path(where[1]) / "config.yaml").is_file() and (Path(where[1]) / "planner" / "astar.yaml").is_file()

    # the kernels this checkout compiled, for the installed copy's identical modules
    seed_numba_cache(Path(where[0]).parent, Path(env["NUMBA_CACHE_DIR"]))
    for name in SCRIPTS:
        run([bin_dir / name, "--help"], cwd=work, env=env)
    run([bin_dir / "uavfire-bench", "city=small", "planner=astar", "days=1", "reps=1", "out=res"], cwd=work, env=env)
    run([bin_dir / "uavfire-report", "res"], cwd=work, env=env)
    report = (work / "res" / "report" / "report.md").read_text()
    assert "small" in report and "astar" in report
    assert len(list((work / "res" / "_runs").glob("*.json"))) == 1
    assert not (ROOT / "res").exists()
