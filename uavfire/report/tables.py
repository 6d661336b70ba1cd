"""Tables of the report, computed from the ``missions`` table only.

Total cost (the paper's Table 2 and Fig. 6; docs/model.md "Report")
-------------------------------------------------------------------
The paper combines a distance cost and a time cost "normalized across experiments"
without saying how. We keep raw C1 (``length_m``, eq. 7) and C2 in every row and
normalise here, so the choice can change without re-running:

- C2 of a mission is its response time ``arrival_s - time_s`` (eq. 10 measured from
  the fire's report, so fires at different times of the week are comparable).
- Within each city type, C1 and C2 are divided by their mean over the ``ok``
  missions of *all* planners of that city: one common scale per city, so planners
  are compared on the same yardstick.
- ``total = w_length * C1 / scale1 + w_time * C2 / scale2`` (defaults 0.5, 0.5).
- A repetition's cost is the mean total over its ``ok`` missions; Table 2 is the
  mean of that over repetitions. Success rates are reported beside it, because a
  planner that fails hard missions would otherwise look cheap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

REFERENCE_PLANNER = "improved_astar"


@dataclass(frozen=True)
class Normalisation:
    """Weights of the normalised total cost."""

    w_length: float = 0.5
    w_time: float = 0.5

    def __post_init__(self):
        for k in ("w_length", "w_time"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"--{k.replace('_', '-')}={v!r} is not allowed; must be >= 0")
        if self.w_length + self.w_time <= 0:
            raise ValueError("--w-length and --w-time are both 0; at least one must be > 0")


def with_total_cost(missions: pd.DataFrame, norm: Normalisation = Normalisation()) -> pd.DataFrame:
    """Add ``response_s``, ``c1_norm``, ``c2_norm`` and ``total_cost`` columns (NaN unless ok)."""
    m = missions.copy()
    ok = m["status"] == "ok"
    m["response_s"] = np.where(ok, m["arrival_s"] - m["time_s"], np.nan)
    m["c1_norm"] = np.nan
    m["c2_norm"] = np.nan
    for _city, idx in m[ok].groupby("city").groups.items():
        s1 = m.loc[idx, "length_m"].mean()
        s2 = m.loc[idx, "response_s"].mean()
        m.loc[idx, "c1_norm"] = m.loc[idx, "length_m"] / s1 if s1 > 0 else 0.0
        m.loc[idx, "c2_norm"] = m.loc[idx, "response_s"] / s2 if s2 > 0 else 0.0
    m["total_cost"] = norm.w_length * m["c1_norm"] + norm.w_time * m["c2_norm"]
    return m


def per_repetition(m: pd.DataFrame) -> pd.DataFrame:
    """Mean total cost and success rate of each (city, planner, seed)."""
    g = m.groupby(["city", "planner", "seed"])
    return pd.DataFrame({
        "total_cost": g["total_cost"].mean(),
        "success_rate": g["status"].apply(lambda s: float((s == "ok").mean())),
        "missions": g.size(),
    }).reset_index()


def table2(m: pd.DataFrame) -> pd.DataFrame:
    """Mean normalised total cost per planner (rows) and city (columns), as the paper's Table 2."""
    rep = per_repetition(m)
    return rep.pivot_table(index="planner", columns="city", values="total_cost", aggfunc="mean")


def success_table(m: pd.DataFrame) -> pd.DataFrame:
    """Share of ok missions per planner and city."""
    return m.assign(ok=m["status"] == "ok").pivot_table(index="planner", columns="city", values="ok", aggfunc="mean")


def fires_per_city(m: pd.DataFrame) -> pd.DataFrame:
    """Fires per repetition of each city (Fig. 4); fires are the same for every planner."""
    fires = m.drop_duplicates(["city", "seed", "fire_id"]).groupby(["city", "seed"]).size().rename("fires")
    return fires.reset_index().groupby("city")["fires"].agg(["mean", "std", "min", "max", "count"])


def convergence_table(m: pd.DataFrame) -> pd.DataFrame:
    """Mean and median iterations to converge per planner and city (Fig. 5)."""
    ok = m[m["status"] == "ok"]
    return ok.groupby(["city", "planner"])["converge_iter"].agg(["mean", "median", "max"]).reset_index()


def paired_comparison(m: pd.DataFrame, reference: str = REFERENCE_PLANNER, n_resamples: int = 2000,
                      seed: int = 0) -> pd.DataFrame:
    """Every planner against ``reference`` on the same fires.

    For each city and planner, the per-mission difference ``total(P) - total(ref)``
    over the missions both solved; the Wilcoxon signed-rank p-value and a bootstrap
    95 % confidence interval of the mean difference (scipy.stats). Positive means
    P costs more than the reference.
    """
    from scipy import stats

    key = ["city", "seed", "fire_id"]
    ref = m[(m["planner"] == reference) & (m["status"] == "ok")].set_index(key)["total_cost"]
    rows = []
    for (city, planner), grp in m[m["planner"] != reference].groupby(["city", "planner"]):
        other = grp[grp["status"] == "ok"].set_index(key)["total_cost"]
        d = (other - ref).dropna()
        row = {"city": city, "planner": planner, "reference": reference, "pairs": len(d),
               "mean_diff": np.nan, "ci_low": np.nan, "ci_high": np.nan, "wilcoxon_p": np.nan}
        if len(d) >= 1:
            row["mean_diff"] = float(d.mean())
        if len(d) >= 2 and np.ptp(d.to_numpy()) > 0:
            ci = stats.bootstrap((d.to_numpy(),), np.mean, n_resamples=n_resamples, confidence_level=0.95,
                                 random_state=np.random.default_rng(seed), method="percentile")
            row["ci_low"], row["ci_high"] = float(ci.confidence_interval.low), float(ci.confidence_interval.high)
        if len(d) >= 1 and (d != 0).any():
            row["wilcoxon_p"] = float(stats.wilcoxon(d.to_numpy(), zero_method="wilcox").pvalue)
        elif len(d) >= 1:
            row["wilcoxon_p"] = 1.0  # identical on every pair
        rows.append(row)
    return pd.DataFrame(rows, columns=["city", "planner", "reference", "pairs", "mean_diff", "ci_low", "ci_high",
                                       "wilcoxon_p"])


def optimality_gap(m: pd.DataFrame, planner: str = REFERENCE_PLANNER, exact: str = "astar") -> pd.DataFrame:
    """Length and response-time gap of ``planner`` to exact A* on the same fires, per city.

    The paper calls improved A* globally optimal; it is not in general: this measures it.
    """
    key = ["city", "seed", "fire_id"]
    a = m[(m["planner"] == planner) & (m["status"] == "ok")].set_index(key)
    b = m[(m["planner"] == exact) & (m["status"] == "ok")].set_index(key)
    cols = ["length_m", "response_s", "iterations"]
    j = a[cols].join(b[cols].add_suffix("_exact"), how="inner")
    if j.empty:
        return pd.DataFrame(columns=["city", "pairs", "length_gap_mean", "length_gap_max", "time_gap_mean",
                                     "expansion_ratio"])
    j["length_gap"] = j["length_m"] / j["length_m_exact"] - 1.0
    j["time_gap"] = j["response_s"] / j["response_s_exact"] - 1.0
    g = j.reset_index().groupby("city")
    return pd.DataFrame({
        "pairs": g.size(),
        "length_gap_mean": g["length_gap"].mean(),
        "length_gap_max": g["length_gap"].max(),
        "time_gap_mean": g["time_gap"].mean(),
        "expansion_ratio": g["iterations_exact"].sum() / g["iterations"].sum(),
    }).reset_index()


VIOLATION_COLUMNS = ("altitude_violations", "clearance_violations", "pitch_violations", "yaw_violations",
                     "separation_violations")


def violation_rates(m: pd.DataFrame) -> pd.DataFrame:
    """Share of ok missions with at least one violation of each kind (columns present in the data)."""
    cols = [c for c in VIOLATION_COLUMNS if c in m.columns]
    ok = m[m["status"] == "ok"]
    if not cols or ok.empty:
        return pd.DataFrame(columns=["city", "planner", *cols])
    return ok.groupby(["city", "planner"])[cols].agg(lambda s: float((s > 0).mean())).reset_index()


def status_counts(m: pd.DataFrame) -> pd.DataFrame:
    """Missions per status, planner and city (failures are counted, never dropped)."""
    return m.pivot_table(index=["city", "planner"], columns="status", values="fire_id", aggfunc="count",
                         fill_value=0).reset_index()
