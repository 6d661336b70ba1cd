"""The import graph of ``uavfire/`` has no cycle.

The graph is read from the source with :mod:`ast`, so nothing is imported to build
it. Every ``import`` and ``from ... import`` counts, at module level and inside
functions alike: a function-level import that dodges a cycle at import time is
still a cycle between the two modules' concerns. A lazy package's names
(``__init__.pyi``, read by lazy_loader on first use) count as its ``__init__``'s imports.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = "uavfire"
ROOT = Path(__file__).resolve().parent.parent / PACKAGE


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_modules(root: Path = ROOT) -> dict[str, Path]:
    """``{dotted module name: source file}`` for every ``.py`` file of the package."""
    return {_module_name(p, root): p for p in sorted(root.rglob("*.py"))}


def _resolve_from(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """Absolute name of the module a ``from X import ...`` reads from."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    # a package's own __init__ is its level-1 anchor; a plain module's is its parent
    drop = node.level - 1 if is_package else node.level
    base = base[: len(base) - drop] if drop else base
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Modules of the package that ``module`` imports anywhere in its source.

    ``from P import name`` is an import of ``P.name`` when that is a module of the
    package, else of ``P``; ``import P.Q`` is an import of ``P.Q``.
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.stem == "__init__"
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in modules:
                    out.add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            src = _resolve_from(module, is_package, node)
            for alias in node.names:
                sub = f"{src}.{alias.name}"
                if sub in modules:
                    out.add(sub)
                elif src in modules:
                    out.add(src)
    out.discard(module)
    return out


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    modules = package_modules(root)
    graph = {m: imports_of(m, p, modules) for m, p in modules.items()}
    for m, p in modules.items():  # a lazy package imports what its stub names, on first use
        if p.name == "__init__.py" and p.with_suffix(".pyi").is_file():
            graph[m] |= imports_of(m, p.with_suffix(".pyi"), modules)
    return graph


def tangles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (each lies on a cycle).

    Tarjan's algorithm, iterative; a component of one module is a cycle only if the
    module imports itself (never, since :func:`imports_of` drops that edge).
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        components.append(sorted(comp))
    return components


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (a closed walk ``a -> b -> ... -> a``) per tangle of :func:`tangles`."""
    return [_cycle_in(graph, set(c)) for c in tangles(graph)]


def _cycle_in(graph: dict[str, set[str]], comp: set[str]) -> list[str]:
    """A shortest cycle through the first module of a strongly connected component."""
    start = min(comp)
    prev = {start: None}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & comp):
                if w == start:
                    path = [v]
                    while prev[path[-1]] is not None:
                        path.append(prev[path[-1]])
                    return path[::-1] + [start]
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"no cycle through {start} in {sorted(comp)}")  # pragma: no cover


def test_package_has_no_import_cycle():
    graph = import_graph()
    found = [(comp, _cycle_in(graph, set(comp))) for comp in tangles(graph)]
    assert not found, "import cycles:\n" + "\n".join(
        f"{' -> '.join(cycle)}  (tangle of {len(comp)}: {', '.join(comp)})" for comp, cycle in found)


def test_config_collector_is_never_imported_back():
    """``uavfire.config`` registers the schemas; no module it reaches may import it."""
    graph = import_graph()
    reached, todo = set(), ["uavfire.config"]
    while todo:
        for w in graph[todo.pop()]:
            if w not in reached:
                reached.add(w)
                todo.append(w)
    assert "uavfire.config" not in reached
    back = sorted(m for m in reached if "uavfire.config" in graph[m])
    assert not back, f"imported by modules that uavfire.config collects: {back}"


def test_errors_module_is_the_bottom():
    assert import_graph()["uavfire.errors"] == set()


#: what the path to a run's first plan imports (``python -m uavfire.bench planner=improved_astar
#: city=dual``: bench.run, experiment.run_experiment, the city and fire builders, the mission) ...
FIRST_PLAN_IMPORTS = """
import gc
import sys
import uavfire.bench
assert gc.isenabled(), "importing uavfire.bench stopped the garbage collector (only the command may)"
from uavfire import experiment, mission, results
from uavfire.city import build_city
from uavfire.fire import sample_fires
from uavfire.grid import inflate
from uavfire.io.movingai import MapFormatError
from uavfire.planners import ImprovedAStarConfig, make_planner
make_planner(ImprovedAStarConfig())
print(" ".join(sorted(sys.modules)))
"""
#: ... and the modules it defers, each to the function that needs it, for the cold start
#: (docs/benchmarks.md): the other planners' and SIPP's kernels, projections, the dataset reader, plotting,
#: scipy's heavy subpackages (tests/test_gauge_store.py runs a warm first plan without them)
DEFERRED = ("matplotlib", "pyproj", "pyarrow.dataset", "uavfire.planners.astar", "uavfire.planners.weighted_astar",
            "uavfire.planners.jps", "uavfire.planners.rrt_star", "uavfire.planners.apf", "uavfire.fleet.sipp", "uavfire.report",
            "uavfire.export", "uavfire.view", "uavfire.api", "uavfire.city.osm", "uavfire.city.plot", "tqdm",
            "scipy.special", "scipy.ndimage", "scipy.spatial", "scipy.sparse")


def test_first_plan_path_imports_no_deferred_module():
    p = subprocess.run([sys.executable, "-c", FIRST_PLAN_IMPORTS], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    loaded = set(p.stdout.split())
    assert "uavfire.planners.improved_astar" in loaded and "uavfire.mission" in loaded
    back = sorted(m for m in DEFERRED if m in loaded)
    assert not back, f"imported again on the path to the first plan: {back}"


#: bad values that the config schemas refuse (exit 2) before a run's modules load, one per schema
#: group: the command itself, its composition and the checks need neither numba nor pandas
REFUSED_EARLY = [("uav.max_pitch_deg=95", "uav.max_pitch_deg=95.0 is not allowed"),
                 ("city.cell_m=0.01", "city.cell_m=0.01 is not allowed"),
                 ("fleet.size=1000", "fleet.size=1000 is not allowed"),
                 ("fire.standoff_m=inf", "fire.standoff_m=inf is not allowed"),
                 ("planner=improved_astar planner.heuristic_weight=0.5", "planner.heuristic_weight=0.5 is not allowed"),
                 ("motion.model=nope", "motion.model='nope' is not allowed"),
                 ("planner=bogus", "Could not find 'planner/bogus'")]
HEAVY = ("numba", "pandas", "pyarrow", "scipy", "matplotlib", "llvmlite")


@pytest.mark.parametrize("override, message", REFUSED_EARLY)
def test_a_bad_value_is_refused_before_numba_and_pandas_load(tmp_path, override, message):
    cmd = [sys.executable, "-X", "importtime", "-m", "uavfire.bench", "city=small", *override.split(),
           f"out={tmp_path / 'out'}"]
    p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr[-2000:]
    assert message in p.stderr
    imported = {line.rsplit("|", 1)[-1].strip() for line in p.stderr.splitlines() if line.startswith("import time:")}
    assert "uavfire.config" in imported  # the checks ran (the schemas were imported)
    heavy = sorted(m for m in imported if m.split(".")[0] in HEAVY)
    assert not heavy, f"imported before the refusal: {heavy[:10]}"
    assert not (tmp_path / "out").exists()


def test_lazy_packages_export_what_their_stubs_name():
    """Each name of a lazy package's ``__init__.pyi`` loads, from the module the stub names."""
    import importlib

    for stub in sorted(ROOT.rglob("__init__.pyi")):
        pkg_name = _module_name(stub.with_suffix(".py"), ROOT)
        pkg = importlib.import_module(pkg_name)
        tree = ast.parse(stub.read_text())
        names = [(n.module, a.name) for n in tree.body if isinstance(n, ast.ImportFrom) for a in n.names]
        assert names and sorted(a for _, a in names) == sorted(pkg.__all__)
        for mod, name in names:
            value = getattr(pkg, name)
            assert value is getattr(importlib.import_module(f"{pkg_name}.{mod}"), name)
        assert set(dir(pkg)) >= set(pkg.__all__)


# -- the graph reader itself, on a hand-made package ---------------------------------


def _write(root: Path, files: dict[str, str]) -> Path:
    pkg = root / PACKAGE
    for rel, text in files.items():
        p = pkg / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return pkg


def test_reader_sees_function_level_and_relative_imports(tmp_path):
    pkg = _write(tmp_path, {
        "__init__.py": "",
        "a.py": "from uavfire.b import f\n",
        "b.py": "def f():\n    from . import c\n    return c\n",
        "c.py": "import uavfire.sub.d\n",
        "sub/__init__.py": "from .d import g\n",
        "sub/d.py": "def g():\n    from ..a import x\n",
        "e.py": "import numpy\nfrom uavfire import sub\n",
    })
    graph = import_graph(pkg)
    assert graph["uavfire.a"] == {"uavfire.b"}
    assert graph["uavfire.b"] == {"uavfire.c"}
    assert graph["uavfire.c"] == {"uavfire.sub.d"}
    assert graph["uavfire.sub"] == {"uavfire.sub.d"}
    assert graph["uavfire.sub.d"] == {"uavfire.a"}
    assert graph["uavfire.e"] == {"uavfire.sub"}
    cycles = find_cycles(graph)
    assert cycles == [["uavfire.a", "uavfire.b", "uavfire.c", "uavfire.sub.d", "uavfire.a"]]


@pytest.mark.parametrize("edges, n_cycles", [
    ({"x": {"y"}, "y": set()}, 0),
    ({"x": {"y"}, "y": {"x"}}, 1),
    ({"x": {"y"}, "y": {"x"}, "p": {"q"}, "q": {"p", "x"}}, 2),
    ({"x": {"y"}, "y": {"z"}, "z": {"x", "w"}, "w": set()}, 1),
])
def test_cycle_finder(edges, n_cycles):
    cycles = find_cycles(edges)
    assert len(cycles) == n_cycles
    for c in cycles:
        assert c[0] == c[-1]
        assert all(b in edges[a] for a, b in zip(c, c[1:]))
