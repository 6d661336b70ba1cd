"""What a planner receives (:class:`Problem`) and returns (:class:`PlanResult`).

A planner's own parameters (the eq. 16 weights of improved A*, RRT*'s budgets)
are its config, not part of the problem: the same problem goes to every planner.

A planner is any object with a ``name`` and a ``plan(problem) -> PlanResult``
method. It receives the problem; it never owns or mutates the
grid: the roles of space, problem and planner stay apart.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from uavfire.uav import UAVSpec

if TYPE_CHECKING:  # an annotation only: the planners' config checks import this module without numba
    from uavfire.grid import VoxelGrid


class Status(str, enum.Enum):
    """Outcome of one planning query (or of one flight, for ``infeasible``)."""

    OK = "ok"
    UNREACHABLE = "unreachable"
    TIMEOUT = "timeout"
    INVALID_INPUT = "invalid_input"
    INFEASIBLE = "infeasible"
    #: the flown trajectory breaks eq. 11, 12, 13 or the yaw limit (eq. 14); the message
    #: names the UAV, the segment, the value and the limit
    CONSTRAINT_VIOLATION = "constraint_violation"
    #: the planner raised; the message holds the exception (a bug, recorded, not a crash)
    ERROR = "error"

    def __str__(self) -> str:  # rows store the plain value
        return self.value


@dataclass(frozen=True)
class Problem:
    """One planning query: a grid, a start and goal voxel, the UAV and its context.

    Parameters
    ----------
    grid : VoxelGrid
    start, goal : tuple of int
        Voxel coordinates ``(x, y, z)``.
    uav : UAVSpec
    reservations : object or None
        Space-time reservations of earlier flights (dynamic obstacles), or None.
    t0_s : float
        Launch time of the flight; waypoint times start here.
    motion : MoveSet or None
        The legal moves (:mod:`uavfire.motion`); None means the 26 unit moves
        (``grid26``, the MovingAI rule).
    takeoff_top_z : int or None
        Highest layer of the take-off column above ``start`` in which a vertical
        climb is legal (the shaft up to the altitude band); None: the whole column.
    fleet_last_arrival_s : float
        When the last UAV of this flight's fleet planned so far arrives (absolute
        seconds; -inf for the first). eq. 16's time term counts only what this
        flight adds past it (eq. 10: C2 is the last UAV's arrival).
    """

    grid: VoxelGrid
    start: tuple
    goal: tuple
    uav: UAVSpec = field(default_factory=UAVSpec)
    reservations: Any = None
    t0_s: float = 0.0
    motion: Any = None
    takeoff_top_z: int | None = None
    fleet_last_arrival_s: float = float("-inf")

    def __post_init__(self):
        object.__setattr__(self, "start", tuple(int(c) for c in self.start))
        object.__setattr__(self, "goal", tuple(int(c) for c in self.goal))

    def input_error(self) -> str | None:
        """Why this problem cannot be planned, or None when start and goal are usable."""
        g = self.grid
        for name, v in (("start", self.start), ("goal", self.goal)):
            if len(v) != 3:
                return f"{name} must be a voxel (x, y, z); got {v}"
            if not g.in_bounds(v):
                return (
                    f"{name} {v} is outside the grid; allowed 0 <= x < {g.nx}, "
                    f"0 <= y < {g.ny}, 0 <= z < {g.nz}"
                )
            if not g.is_free(v):
                return f"{name} {v} is inside an obstacle (occupancy {int(g.occ[v[2], v[1], v[0]])})"
        return None


@dataclass
class PlanResult:
    """Outcome of one planning query.

    Attributes
    ----------
    status : Status
    path : ndarray of int64, shape (n, 3)
        Voxel waypoints from start to goal (empty unless ``status`` is OK).
    times_s : ndarray of float64, shape (n,)
        Arrival time at each waypoint (eq. 8-9, from ``Problem.t0_s``).
    length_m : float
        Path length (eq. 6); NaN without a path.
    duration_s : float
        Flight time (eq. 8) without delays; NaN without a path.
    iterations : int
        Expansions for A* variants, iterations for sampling / field planners.
    converge_iter : int
        Iteration after which the cost settled (for A* variants: ``iterations``).
    trace : ndarray of float64
        Best cost after each iteration for anytime planners; empty for A*.
    trace_s : ndarray of float64
        Wall time since the query began after each ``trace`` entry (same length), for
        planners that time their trace (RRT*); empty otherwise.
    runtime_s : float
        Wall time of the query.
    message : str
        Human-readable detail, notably for failures.
    """

    status: Status
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    length_m: float = float("nan")
    duration_s: float = float("nan")
    iterations: int = 0
    converge_iter: int = 0
    trace: np.ndarray = field(default_factory=lambda: np.zeros(0))
    trace_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    runtime_s: float = 0.0
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status is Status.OK


def is_lattice(problem: "Problem") -> bool:
    """Whether the problem's motion model is a generated move set (not the 26 unit moves)."""
    return problem.motion is not None and problem.motion.name != "grid26"


def finish_path(problem: Problem, path: np.ndarray, **kw) -> PlanResult:
    """Wrap a voxel path into an OK :class:`PlanResult` with length and times (eq. 6, 8)."""
    from uavfire.metrics import path_length_m

    pts = problem.grid.voxel_to_world(path)
    times = problem.uav.waypoint_times_s(pts, problem.t0_s)
    return PlanResult(
        status=Status.OK,
        path=np.asarray(path, dtype=np.int64),
        times_s=times,
        length_m=path_length_m(pts),
        duration_s=float(times[-1] - times[0]),
        **kw,
    )
