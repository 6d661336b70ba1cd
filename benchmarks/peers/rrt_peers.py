"""RRT* on city problems: uavfire's RRT* against OMPL's RRTstar and InformedRRTstar.

The problems are the first ``n`` fire missions of a generated city (the small city of
seed 0 by default), each from the base to the fire's goal voxel on the planning grid
(inflated by D_min, the take-off shaft kept) with the pitch-limited move set the
missions fly: the problems ``benchmarks/bench_large_grids.py`` builds for the large city.

OMPL sees the same problem through a Python state-validity checker and a Python
motion validator over the same voxel grid, with the same rules as ours, through the
same functions:

- a state is valid when no blocked voxel's closed box touches it;
- a motion is valid when every voxel the segment sweeps is free on the inflated grid
  (the closed-box DDA of ``uavfire.planners.rrt_star``: no corner cutting) and it obeys
  the pitch limit (eq. 13; vertical segments only in the take-off and goal columns);
- the state space is the box ``[0, nx] x [0, ny] x`` our sampling band (the altitude
  band, ``rrt_star.sampling_band``), the start is the top of the take-off shaft (below the
  band only the shaft is free; ours climbs it first too, and its length is added to OMPL's
  cost), the goal the goal voxel's centre (exact, reached by goal-biased sampling);
- the steering range is ours (``step_cells``), the goal bias ours (0.05), the rewire
  factor OMPL's default (1.1, ours is 1.1 too), the objective path length.

Budgets: ours runs first on each (problem, seed) with ``time_budget_s = budget``; its
``plan()`` can overrun that (the clock is read between chunks of 2048 iterations, and the
voxel path is built after the growth), so each OMPL planner then gets
``max(budget, ours' wall time)`` on the same problem and seed: never less time than ours.

What OMPL cannot be given: the yaw limit (eq. 14) depends on the parent edge's heading,
which a motion validator does not see, so OMPL's paths are checked for it afterwards
(``yaw_ok``) and its problem is the easier one. Nor the goal links ours makes: every new
node of ours tries a straight edge to the goal, and on the pitch-limited moves a climb at the
limit into the goal's column (where vertical flight is legal) then down or up it; OMPL reaches
the goal only through goal-biased samples (5 %), and the column only by chance.

Seeds: ours takes ``seed`` (mixed with the start and goal); OMPL's generator is seeded once
per process (``RNG.setSeed``, before any planner exists), so its run ``k`` is the k-th
stream of that generator. Neither side is bit-reproducible under a wall-clock budget.
"""

from __future__ import annotations

import math
import time

import numpy as np

from table import OURS_RRT
from uavfire._numba import njit
from uavfire.planners.rrt_star import _pitch_ok, _segment_free

_NOCHAIN = np.empty(0, np.int64)
#: OMPL's generator seed (one per process; see the module docstring)
OMPL_SEED = 20261218


@njit
def _motion_ok(occ, px, py, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, ax, ay, az, bx, by, bz, nochain):
    """Our RRT*'s edge rule in one call: the pitch rule, then the swept-voxel test."""
    if not _pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, ax, ay, az, bx, by, bz):
        return False
    return _segment_free(occ, px, py, ax, ay, az, bx, by, bz, nochain)


#: the move sets the problems are posed with: the missions' own (eq. 13) and the 26 unit moves
MOTIONS = ("pitch_limited", "grid26")


def city_problems(n: int, city: str = "small", motion: str = "pitch_limited", seed: int = 0, days: int = 7):
    """``[(label, Problem)]``: the first ``n`` missions of the city, as the runs plan them.

    ``motion="grid26"`` poses the same flights with the 26 unit moves (vertical flight
    anywhere, no pitch limit): the rule OMPL's planners need no help with (below).
    """
    if motion not in MOTIONS:
        raise ValueError(f"motion {motion!r}: allowed {list(MOTIONS)}")
    from uavfire.config import compose, resolve
    from uavfire.experiment import airspace, city_scenario
    from uavfire.problem import Problem

    cfg = resolve(compose([f"city={city}", f"seed={seed}", f"days={days}"]))
    sc = city_scenario(cfg, seed)
    air = airspace(cfg, sc)
    moves = air.motion if motion == "pitch_limited" else None
    return [(f"{city} city seed {seed}, fire {m.fire_id}",
             Problem(air.plan_grid, m.start, m.goal, air.uav, motion=moves, takeoff_top_z=air.takeoff_top_z))
            for m in sc.missions[:n]]


def yaw_kept(problem, points_cells) -> bool | None:
    """Whether a polyline (cell units) keeps the UAV's yaw limit (eq. 14), checked as the missions check it.

    None on the 26 unit moves, whose problems have no yaw rule (the planners do not keep one there).
    """
    from uavfire.problem import is_lattice
    from uavfire.validity import max_yaw_deg

    if not is_lattice(problem):
        return None
    pts = np.asarray(problem.grid.origin_m) + np.asarray(points_cells, np.float64) * problem.grid.cell_m
    return max_yaw_deg(pts) <= problem.uav.max_yaw_deg + 1e-6


def _polyline_m(points_cells, cell_m: float) -> float:
    d = np.diff(np.asarray(points_cells, np.float64), axis=0)
    return float(np.linalg.norm(d, axis=1).sum() * cell_m)


def exact_astar_m(problem) -> tuple[float, str]:
    """Exact A*'s length (m) on the problem's own move set, the reference cost, and why it is NaN."""
    from uavfire.planners.astar import AStar

    r = AStar().plan(problem)
    if not r.ok:
        return math.nan, f"exact A* found no reference path: {r.status}: {r.message}"
    return float(r.length_m), ""


class OursRRT:
    name = OURS_RRT

    def run(self, problem, budget_s: float, seed: int) -> dict:
        from uavfire.planners.rrt_star import RRTStar

        planner = RRTStar(time_budget_s=budget_s, seed=seed)
        t = time.perf_counter()
        r = planner.plan(problem)
        wall = time.perf_counter() - t
        out = {"iterations": int(r.iterations), "wall_s": wall, "message": r.message}
        if not r.ok:
            return {**out, "status": "no_path", "cost_m": math.nan, "flown_m": math.nan, "yaw_ok": False}
        # the tree's best cost at its stop; the flown path is the shortcut node path
        return {**out, "status": "ok", "cost_m": float(r.trace[-1]), "flown_m": float(r.length_m),
                "yaw_ok": yaw_kept(problem, np.asarray(r.path, np.float64) + 0.5)}


class OmplRRT:
    """OMPL's ``RRTstar`` or ``InformedRRTstar`` with Python validity checking."""

    def __init__(self, cls_name: str):
        import importlib.metadata

        self.cls_name = cls_name
        try:
            version = importlib.metadata.version("ompl")
        except importlib.metadata.PackageNotFoundError:
            version = "not installed"
        self.name = f"OMPL {version} {cls_name}"

    @staticmethod
    def load():
        """``(base, geometric, util)``; raises ``RuntimeError`` saying why when OMPL does not import."""
        try:
            from ompl import base as ob
            from ompl import geometric as og
            from ompl import util as ou
        except Exception as exc:  # noqa: BLE001 - any import failure is reported, not raised
            raise RuntimeError(f"ompl does not import: {exc!r}") from None
        return ob, og, ou

    def run(self, problem, budget_s: float, seed: int) -> dict:
        from uavfire.planners.rrt_star import RRTStar, RRTStarConfig, sampling_band

        ob, og, _ou = self.load()
        grid = problem.grid
        pg = grid.padded
        occ, px, py = pg.occ, pg.px, pg.py
        lat, tan_max, vert_any, scx, scy, top_c, _cos_yaw = RRTStar.rules(problem)
        cfg = RRTStarConfig()
        s = np.asarray(problem.start, np.float64) + 0.5
        gpt = np.asarray(problem.goal, np.float64) + 0.5
        gx, gy = float(gpt[0]), float(gpt[1])
        zlo, zhi = sampling_band(problem)
        start = s.copy()
        if lat and not vert_any and top_c > s[2]:  # the take-off shaft, climbed first as ours does
            start[2] = min(top_c, grid.nz - 0.5)
            if not _segment_free(occ, px, py, *s, *start, _NOCHAIN):
                start = s.copy()
        shaft = float(start[2] - s[2])

        space = ob.RealVectorStateSpace(3)
        bounds = ob.RealVectorBounds(3)
        for k, (lo, hi) in enumerate(((0.0, grid.nx), (0.0, grid.ny), (min(zlo, start[2]), zhi))):
            bounds.setLow(k, lo)
            bounds.setHigh(k, hi)
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)

        def valid(st) -> bool:
            x, y, z = st[0], st[1], st[2]
            return bool(_segment_free(occ, px, py, x, y, z, x, y, z, _NOCHAIN))

        class VoxelMotions(ob.MotionValidator):
            calls = 0  # counted here: OMPL's own motion counters do not see a Python override

            def checkMotion(self, a, b) -> bool:  # noqa: N802 - OMPL's name
                self.calls += 1
                return bool(_motion_ok(occ, px, py, lat, tan_max, vert_any, scx, scy, top_c, gx, gy,
                                       a[0], a[1], a[2], b[0], b[1], b[2], _NOCHAIN))

        si.setStateValidityChecker(valid)
        mv = VoxelMotions(si)
        si.setMotionValidator(mv)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        st, gl = space.allocState(), space.allocState()
        for k in range(3):
            st[k] = float(start[k])
            gl[k] = float(gpt[k])
        pdef.setStartAndGoalStates(st, gl)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = getattr(og, self.cls_name)(si)
        planner.setRange(float(cfg.step_cells))
        planner.setGoalBias(float(cfg.goal_bias))
        planner.setProblemDefinition(pdef)
        planner.setup()
        t = time.perf_counter()
        status = planner.solve(float(budget_s))
        wall = time.perf_counter() - t
        out = {"iterations": int(planner.numIterations()), "wall_s": wall,
               "message": f"{status.asString()}; {mv.calls} motions checked by the Python validator"}
        if not pdef.hasExactSolution():
            return {**out, "status": "no_path", "cost_m": math.nan, "flown_m": math.nan, "yaw_ok": False}
        path = pdef.getSolutionPath()
        pts = [s] if shaft > 0 else []
        pts += [np.array([path.getState(i)[k] for k in range(3)]) for i in range(path.getStateCount())]
        for i in range(len(pts) - 1):  # what OMPL returns is checked again, segment by segment
            if not _motion_ok(occ, px, py, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, *pts[i], *pts[i + 1],
                              _NOCHAIN):
                return {**out, "status": "error", "cost_m": math.nan, "flown_m": math.nan, "yaw_ok": False,
                        "message": f"OMPL's path fails our segment check at segment {i}: {pts[i]} -> {pts[i + 1]}"}
        cost_m = (float(planner.bestCost().value()) + shaft) * grid.cell_m
        return {**out, "status": "ok", "cost_m": cost_m, "flown_m": _polyline_m(pts, grid.cell_m),
                "yaw_ok": yaw_kept(problem, pts)}


def planners() -> list:
    return [OursRRT(), OmplRRT("RRTstar"), OmplRRT("InformedRRTstar")]


_SEEDED = []


def ompl_status() -> str | None:
    """None when OMPL imports and its generator is seeded (once per process), else why it cannot run."""
    try:
        _ob, _og, ou = OmplRRT.load()
    except RuntimeError as exc:
        return str(exc)
    if not _SEEDED:  # OMPL refuses a second seed once its generator has started
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        ou.RNG.setSeed(OMPL_SEED)
        _SEEDED.append(OMPL_SEED)
    return None


def run_problems(problems, budgets, seeds: int, motion: str, log=print) -> list[dict]:
    """Rows (``table.RRT_KEYS``) of every planner on every problem, budget and seed.

    The planners alternate within each (budget, problem, seed), so load on the machine
    falls on all of them alike.
    """
    ompl_why = ompl_status()
    if ompl_why:
        log(f"  OMPL: {ompl_why}")
    ps = planners()
    # warm-up: compile / load every kernel (ours, the validators) outside the timed runs
    _label, p0 = problems[0]
    OursRRT().run(p0, 0.05, 0)
    if not ompl_why:
        OmplRRT("RRTstar").run(p0, 0.05, 0)
    refs = {label: exact_astar_m(p) for label, p in problems}
    rows = []
    for b in budgets:
        for p in ps:
            if ompl_why and isinstance(p, OmplRRT):
                rows.append({"motion": motion, "budget_s": b, "planner": p.name, "problem": "-", "seed": -1,
                             "status": "unavailable", "message": ompl_why, "cost_m": math.nan, "flown_m": math.nan,
                             "astar_m": math.nan, "iterations": 0, "wall_s": 0.0, "yaw_ok": False})
        for label, prob in problems:
            added = []
            for seed in range(seeds):
                ours_wall = b
                for p in ps:
                    if ompl_why and isinstance(p, OmplRRT):
                        continue
                    base = {"motion": motion, "budget_s": b, "planner": p.name, "problem": label, "seed": seed,
                            "astar_m": refs[label][0]}
                    if refs[label][1]:  # no reference cost: a row saying so, not a silent drop
                        added.append({**base, "status": "error", "message": refs[label][1], "cost_m": math.nan,
                                      "flown_m": math.nan, "iterations": 0, "wall_s": math.nan, "yaw_ok": False})
                        continue
                    # ours runs first; its plan() may overrun the budget (its clock is read between
                    # chunks, and the path is built after it): OMPL gets as long as ours took
                    give = b if isinstance(p, OursRRT) else max(b, ours_wall)
                    try:
                        added.append({**base, **p.run(prob, give, seed)})
                        if isinstance(p, OursRRT):
                            ours_wall = added[-1]["wall_s"]
                    except Exception as exc:  # noqa: BLE001 - recorded as a row, never a crash
                        added.append({**base, "status": "error", "message": repr(exc), "cost_m": math.nan,
                                      "flown_m": math.nan, "iterations": 0, "wall_s": math.nan, "yaw_ok": False})
            rows += added
            log(f"  {motion}, budget {b:g} s, {label}: "
                + ", ".join(f"{r['planner']} {r['cost_m'] / r['astar_m']:.3f}" if r["status"] == "ok"
                            else f"{r['planner']} {r['status']}" for r in added))
    return rows
