"""Weighted A*: exact A*'s length cost with the heuristic inflated by ``w >= 1``.

Until this module existed, the default "improved A*" was in effect weighted A*
(``b = 0``, a constant schedule and heuristic weight 1.15): its savings came from
the weight, not from eq. 16. Weighted A* is a planner of its own so that the report
can show both: ``improved_astar`` as the paper writes eq. 16, and ``weighted_astar``
as the well-known bounded-suboptimal search (its path costs at most ``w`` times the
optimum, Pohl 1970).

It runs the improved A* kernels with ``a = 1, b = 0``, the full neighbourhood and
``heuristic_weight = w`` (grid26 or the pitch-limited lattice, whichever the
problem's motion model names).
"""

from __future__ import annotations



from uavfire.planners.improved_astar import ImprovedAStar, ImprovedAStarConfig
from uavfire.problem import PlanResult, Problem
from uavfire.planners.configs import MAX_EXPANSIONS, MAX_W, WeightedAStarConfig  # noqa: F401 - re-exported


class WeightedAStar:
    """Weighted A* planner (length cost, eq. 6; heuristic x ``w``).

    Parameters
    ----------
    cfg : WeightedAStarConfig, optional
        Keyword arguments build one.
    """

    name = "weighted_astar"

    def __init__(self, cfg: WeightedAStarConfig | None = None, **kw):
        if cfg is not None and kw:
            raise TypeError("pass either a config or keyword arguments, not both")
        self.cfg = cfg if cfg is not None else WeightedAStarConfig(**kw)
        self._search = ImprovedAStar(ImprovedAStarConfig(
            a=1.0, b=0.0, schedule="constant", neighbourhood="full", heuristic_weight=float(self.cfg.w),
            max_expansions=int(self.cfg.max_expansions), fleet_coupled=False))

    @classmethod
    def from_config(cls, cfg: WeightedAStarConfig) -> "WeightedAStar":
        return cls(cfg)

    def plan(self, problem: Problem) -> PlanResult:
        res = self._search.plan(problem)
        res.message = f"weighted A* (w={self.cfg.w:g}); {res.message}"
        return res
