"""The planners' config schemas (``conf/planner/*.yaml``) and the limits they check.

Apart from the planner modules, which hold the kernels, so that composing and checking a
config imports no numba kernel: a run imports only the module of the planner it runs
(:data:`uavfire.planners.PLANNERS` loads it on first use; the cold start to the first plan,
docs/benchmarks.md). Each planner module re-exports its config and constants.
"""

from __future__ import annotations

from dataclasses import dataclass

from uavfire.errors import check, check_int, check_range

#: The wall-clock budget per query (s) that every anytime planner (RRT*, APF) gets by
#: default (``planner.time_budget_s``; docs/planners.md "Budgets of the anytime planners").
ANYTIME_TIME_BUDGET_S = 0.2

#: the largest expansion budget (docs/planners.md "Allowed values"): beyond every voxel
#: of the largest grid uavfire builds, so it never cuts a search that could finish
MAX_EXPANSIONS = 10**12

SCHEDULES = ("constant", "linear")
HEURISTIC_WEIGHTS = ("current", "smallest")
NEIGHBOURHOODS = ("reduced", "full")

#: upper end of the eq. 16 weights (docs/planners.md "Allowed values")
MAX_WEIGHT = 1e6

#: Largest heuristic weight accepted (beyond it the search is plain greedy best-first).
MAX_W = 100.0

#: the motion model JPS is defined for (docs/planners.md "jps")
MOTION_MODEL = "grid26"

#: the default slack (cells): measured in docs/planners.md "jps"
JUMP_SLACK_CELLS = 1e6
DIAGONAL_SLACK_CELLS = 0.0
MAX_SLACK_CELLS = 1e9

#: upper ends of the documented ranges (docs/planners.md "Allowed values")
MAX_ITERATIONS = 10_000_000
MAX_BUDGET_S = 3600.0


@dataclass
class AStarConfig:
    """``conf/planner/astar.yaml``."""

    name: str = "astar"
    #: expansion budget; exhausting it ends the query with status ``timeout``
    max_expansions: int = 200_000_000

    def __post_init__(self):
        check_int("planner.max_expansions", self.max_expansions, 1, MAX_EXPANSIONS)


@dataclass
class ImprovedAStarConfig:
    """``conf/planner/improved_astar.yaml`` (eq. 16; see ``docs/planners.md``)."""

    name: str = "improved_astar"
    #: distance weight a (per metre) at the start of the flight
    a: float = 1.0
    #: time weight b (per second) at the start of the flight
    b: float = 0.0
    #: ``constant`` (a, b throughout) or ``linear`` (a -> a_end, b -> b_end with progress):
    #: the paper's a falls and b rises in proportion to the flight's progress
    schedule: str = "linear"
    #: distance weight at the goal (``linear`` schedule only)
    a_end: float = 0.5
    #: time weight at the goal (``linear`` schedule only): with a_end = 0.5 and the M300's
    #: cruise at 23 m/s, 11.5 keeps a level move's cost equal to its length all the way,
    #: so the schedule shifts weight only onto slow climbs and descents late in the flight
    b_end: float = 11.5
    #: ``reduced`` (heading + altitude hold, rest deferred) or ``full`` (all 26 moves)
    neighbourhood: str = "reduced"
    #: half-angle of the horizontal heading cone of the reduced neighbourhood, degrees
    cone_deg: float = 135.0
    #: heuristic weight w >= 1 on C1n and C2n (1, as eq. 16 has none; ``weighted_astar`` is w > 1)
    heuristic_weight: float = 1.0
    #: ``current``: C1n, C2n weighted with the a, b in force at the voxel (eq. 16 as written);
    #: ``smallest``: with the schedule's smallest a, b (an admissible bound of the scheduled cost)
    heuristic_weights: str = "current"
    #: key increment of a deferred expansion, in level cells of cost at the heuristic weights
    restore_penalty_cells: float = 50.0
    #: expansion budget; exhausting it ends the query with status ``timeout``
    max_expansions: int = 200_000_000
    #: measure the time term against the fleet's last arrival so far (eq. 10, 16)
    fleet_coupled: bool = True

    def __post_init__(self):
        for key in ("a", "b", "a_end", "b_end"):
            check_range(f"planner.{key}", getattr(self, key), 0.0, MAX_WEIGHT)
        check(self.a > 0 or self.b > 0, "planner.a", self.a, f"a and b must not both be 0 (b={self.b!r})")
        check(self.schedule in SCHEDULES, "planner.schedule", self.schedule, f"allowed: {', '.join(SCHEDULES)}")
        if self.schedule == "linear":
            check(self.a_end > 0 or self.b_end > 0, "planner.a_end", self.a_end,
                  f"a_end and b_end must not both be 0 (b_end={self.b_end!r})")
        check(self.neighbourhood in NEIGHBOURHOODS, "planner.neighbourhood", self.neighbourhood,
              f"allowed: {', '.join(NEIGHBOURHOODS)}")
        check_range("planner.cone_deg", self.cone_deg, 45.0, 180.0)
        check_range("planner.heuristic_weight", self.heuristic_weight, 1.0, 100.0)
        check(self.heuristic_weights in HEURISTIC_WEIGHTS, "planner.heuristic_weights", self.heuristic_weights,
              f"allowed: {', '.join(HEURISTIC_WEIGHTS)}")
        check_range("planner.restore_penalty_cells", self.restore_penalty_cells, 0.0, 1e6)
        check_int("planner.max_expansions", self.max_expansions, 1, MAX_EXPANSIONS)


@dataclass
class WeightedAStarConfig:
    """``conf/planner/weighted_astar.yaml``."""

    name: str = "weighted_astar"
    #: heuristic weight w in [1, 100]; the path costs at most w x the optimum
    w: float = 1.15
    #: expansion budget; exhausting it ends the query with status ``timeout``
    max_expansions: int = 200_000_000

    def __post_init__(self):
        check_range("planner.w", self.w, 1.0, MAX_W)
        check_int("planner.max_expansions", self.max_expansions, 1, MAX_EXPANSIONS)


@dataclass
class JPSConfig:
    """``conf/planner/jps.yaml``."""

    name: str = "jps"
    #: expansion budget (pops that expand a jump point); exhausting it ends the query with status ``timeout``
    max_expansions: int = 200_000_000
    #: a scan pushes the voxel it stands on once its f exceeds the expanded voxel's by more (cells)
    jump_slack_cells: float = JUMP_SLACK_CELLS
    #: the same for a diagonal scan's own steps (the straight scans it runs at each step have the cap above)
    diagonal_slack_cells: float = DIAGONAL_SLACK_CELLS

    def __post_init__(self):
        check_int("planner.max_expansions", self.max_expansions, 1, MAX_EXPANSIONS)
        check_range("planner.jump_slack_cells", self.jump_slack_cells, 0.0, MAX_SLACK_CELLS)
        check_range("planner.diagonal_slack_cells", self.diagonal_slack_cells, 0.0, MAX_SLACK_CELLS)

    def check_motion(self, model: str) -> None:
        """Refuse a run whose move set is not ``grid26`` (JPS is defined for the 26 unit moves)."""
        check(model == MOTION_MODEL, "motion.model", model,
              f"planner=jps is defined for motion.model={MOTION_MODEL} only (the 26 unit moves; motion.model=auto "
              f"is pitch_limited on a city): give motion.model={MOTION_MODEL}, or planner=astar for the "
              f"pitch-limited lattice")


@dataclass
class RRTStarConfig:
    """``conf/planner/rrt_star.yaml`` (see ``docs/planners.md``)."""

    name: str = "rrt_star"
    #: iteration cap (samples drawn); when it binds before the clock, runs are deterministic
    max_iterations: int = 1_000_000
    #: wall-clock budget per query (s), read between kernel chunks; the anytime planners' shared default
    time_budget_s: float = ANYTIME_TIME_BUDGET_S
    #: early stop: the best cost fell by at most converge_rtol (relative) over this many iterations (0: never)
    converge_window: int = 10_000
    #: early stop: relative improvement over converge_window iterations below which the search stops
    converge_rtol: float = 1e-3
    #: sample the informed set (Gammell et al. 2014) once a solution exists
    informed: bool = True
    #: find the first solution with RRT-Connect (two trees, greedy connection), then refine it with RRT*
    connect: bool = True
    #: steering step eta in cells (also the spatial-hash bucket edge and the radius cap)
    step_cells: float = 12.0
    #: probability of sampling the goal
    goal_bias: float = 0.05
    #: gamma as a multiple of Karaman & Frazzoli's lower bound gamma* (> 1 for their guarantee)
    gamma_factor: float = 1.1
    #: RNG seed, mixed with the start and goal voxels (deterministic per problem)
    seed: int = 0

    def __post_init__(self):
        # the tree's arrays hold max_iterations + 2 nodes (about 150 B each, touched only
        # as the tree grows): 10^7 is 1.5 GB
        check_int("planner.max_iterations", self.max_iterations, 1, MAX_ITERATIONS)
        check_range("planner.time_budget_s", self.time_budget_s, 0.0, MAX_BUDGET_S, lo_open=True)
        check_int("planner.converge_window", self.converge_window, 0, MAX_ITERATIONS)
        check_range("planner.converge_rtol", self.converge_rtol, 0.0, 1.0)
        check(isinstance(self.informed, bool), "planner.informed", self.informed, "must be true or false")
        check(isinstance(self.connect, bool), "planner.connect", self.connect, "must be true or false")
        check_range("planner.step_cells", self.step_cells, 0.5, 1000.0)
        check_range("planner.goal_bias", self.goal_bias, 0.0, 1.0, hi_open=True)
        check_range("planner.gamma_factor", self.gamma_factor, 0.0, 100.0, lo_open=True)
        check_int("planner.seed", self.seed, 0, 2**64 - 1)


@dataclass
class APFConfig:
    """``conf/planner/apf.yaml`` (see ``docs/planners.md``)."""

    name: str = "apf"
    #: attraction gain k_att (potential per metre of distance to the goal)
    attract_gain: float = 1.0
    #: repulsion gain k_rep (potential x m^2)
    repulse_gain: float = 500.0
    #: repulsion influence distance rho0 (m)
    influence_m: float = 10.0
    #: raise of a local minimum above its lowest neighbour, in cells of attraction
    raise_cells: float = 1.0
    #: iteration (step) budget
    max_iterations: int = 1_000_000
    #: local-minimum escape budget
    max_escapes: int = 200_000
    #: wall-clock budget per query (s), read between kernel chunks; the anytime planners' shared default
    time_budget_s: float = ANYTIME_TIME_BUDGET_S

    def __post_init__(self):
        check_range("planner.attract_gain", self.attract_gain, 0.0, 1e6, lo_open=True)
        check_range("planner.repulse_gain", self.repulse_gain, 0.0, 1e9)
        check_range("planner.influence_m", self.influence_m, 0.0, 1000.0, lo_open=True)
        check_range("planner.raise_cells", self.raise_cells, 0.0, 1e6, lo_open=True)
        check_range("planner.time_budget_s", self.time_budget_s, 0.0, 3600.0, lo_open=True)
        check_int("planner.max_iterations", self.max_iterations, 1, 10**9)
        check_int("planner.max_escapes", self.max_escapes, 0, 10**9)
