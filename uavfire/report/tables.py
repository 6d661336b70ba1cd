"""Tables of the report, computed from the ``missions`` table and the run manifests.

Groups: never pool unlike runs (docs/report.md)
------------------------------------------------
Every row carries ``config_hash``, the hash of its run's config without the seed.
A *planner config* is one hash. Configs that agree on everything but the
``planner.*`` keys form an *experiment group* (one city or map, one fire model,
fleet, UAV and ``days``): planners are compared only inside a group, and fires are
paired by ``(city, seed, fire_id)`` only inside it. A group is labelled by its
city and by the non-planner keys that differ between the groups of the directory;
a planner config by its name and by the ``planner.*`` keys that differ between
configs of that planner (``improved_astar b=0.5``).

Table 2: cost relative to exact A* on the same fire
---------------------------------------------------
The paper's "normalised total cost" cannot be rebuilt (docs/report.md says why).
What is faithful and stable: for each fire, a planner's C1 (eq. 7, summed flown
length, ``smoothed_length_m``) and C2 (eq. 10, the last flown arrival, measured
from the fire's report: ``smoothed_arrival_s - time_s``) divided by exact A*'s on
the same fire in the same group. The ratio of one planner never depends on which
other planners are in the directory. ``total = w_length * length ratio + w_time *
time ratio`` (defaults 0.5, 0.5; A* scores 1). Only ``ok`` missions enter the
cost tables (the status table counts the rest); a fire on which exact A* is not
``ok`` (or did not run) has NaN ratios, and Table 2 counts such fires.
Confidence intervals are 95 % percentile bootstraps of the mean over fires.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from uavfire.fire.config import FIRE_CLASSES
from uavfire.results import experiment_hash

EXACT = "astar"
#: the order planners are listed in (others follow, by name): the reference first
PLANNER_ORDER = ("astar", "improved_astar", "weighted_astar", "rrt_star", "apf", "sipp")
KEY = ["city", "seed", "fire_id"]
#: config keys that never separate experiments (the seed is the repetition)
NOT_CONFIG = {"seed", "reps", "out"}


@dataclass(frozen=True)
class Normalisation:
    """Weights of the total cost: ``w_length * C1 / C1(A*) + w_time * C2 / C2(A*)``."""

    w_length: float = 0.5
    w_time: float = 0.5

    def __post_init__(self):
        for k in ("w_length", "w_time"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"--{k.replace('_', '-')}={v!r} is not allowed; must be >= 0")
        if self.w_length + self.w_time <= 0:
            raise ValueError("--w-length and --w-time are both 0; at least one must be > 0")


def flatten(d: dict, prefix: str = "") -> dict:
    """Nested config as dotted keys (lists as their JSON-ish string, so they compare)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = repr(v) if isinstance(v, list) else v
    return out


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _varying(flats: list[dict]) -> list[str]:
    keys = sorted(set().union(*flats)) if flats else []
    return [k for k in keys if len({repr(f.get(k, "<unset>")) for f in flats}) > 1]


def config_groups(manifests: list[dict]) -> pd.DataFrame:
    """One row per planner config: its group, labels and swept settings.

    Columns ``config_hash, group, group_label, city, planner, label, swept, runs``;
    ``swept`` is the ``key=value`` list that tells this config from the others.
    """
    by_hash: dict[str, dict] = {}
    runs: dict[str, int] = {}
    city_of: dict[str, str] = {}
    for m in manifests:
        h = m.get("config_hash") or experiment_hash(m["config"])
        by_hash.setdefault(h, {k: v for k, v in flatten(m["config"]).items() if k.split(".")[0] not in NOT_CONFIG})
        runs[h] = runs.get(h, 0) + 1
        city_of[h] = m["city"]
    cols = ["config_hash", "group", "group_label", "city", "planner", "label", "swept", "runs"]
    if not by_hash:
        return pd.DataFrame(columns=cols)
    scen = {h: {k: v for k, v in f.items() if not k.startswith("planner.")} for h, f in by_hash.items()}
    scen_keys = {h: repr(sorted((k, repr(v)) for k, v in s.items())) for h, s in scen.items()}
    # a group's label: its city and the settings that differ between the groups of that city
    group_sweep = {}
    for city in set(city_of.values()):
        of_city = {scen_keys[h]: scen[h] for h in scen if city_of[h] == city}
        group_sweep[city] = _varying(list(of_city.values()))
    order = sorted(set(scen_keys.values()), key=lambda k: (next(city_of[h] for h in scen if scen_keys[h] == k), k))
    gid = {k: i for i, k in enumerate(order)}
    names = {h: str(f.get("planner.name", "?")) for h, f in by_hash.items()}
    rows = []
    for h, f in by_hash.items():
        same_planner = [by_hash[o] for o in by_hash if names[o] == names[h]]
        p_sweep = [k for k in _varying([{k: v for k, v in x.items() if k.startswith("planner.")}
                                        for x in same_planner]) if k != "planner.name"]
        g_set = [f"{k}={_fmt(scen[h].get(k, 'unset'))}" for k in group_sweep[city_of[h]]]
        p_set = [f"{k.removeprefix('planner.')}={_fmt(f.get(k, 'unset'))}" for k in p_sweep]
        rows.append({"config_hash": h, "group": gid[scen_keys[h]],
                     "group_label": " ".join([city_of[h], *g_set]), "city": city_of[h], "planner": names[h],
                     "label": " ".join([names[h], *p_set]), "swept": " ".join(g_set + p_set), "runs": runs[h]})
    df = pd.DataFrame(rows, columns=cols)
    rank = df["planner"].map(lambda p: PLANNER_ORDER.index(p) if p in PLANNER_ORDER else len(PLANNER_ORDER))
    return df.assign(_rank=rank).sort_values(["group", "_rank", "planner", "label"]).drop(columns="_rank") \
        .reset_index(drop=True)


def annotate(missions: pd.DataFrame, groups: pd.DataFrame, norm: Normalisation = Normalisation()) -> pd.DataFrame:
    """Missions with their group and label, C1 / C2 of the flown paths and the ratios to exact A*.

    Adds ``group, group_label, label, c1_m, c2_s, exact_ok, length_ratio, time_ratio,
    total_cost`` (the costs NaN unless ``ok``; the ratios NaN also where exact A*
    has no ``ok`` mission on that fire of that group).
    """
    g = groups.assign(order=np.arange(len(groups)))  # config_groups' order: the reference first
    m = missions.merge(g[["config_hash", "group", "group_label", "label", "order"]], on="config_hash", how="left",
                       validate="many_to_one")
    ok = m["status"] == "ok"
    m["c1_m"] = np.where(ok, m["smoothed_length_m"], np.nan)  # eq. 7 on the flown paths
    m["c2_s"] = np.where(ok, m["smoothed_arrival_s"] - m["time_s"], np.nan)  # eq. 10, from the fire's report
    ref = m[ok & m["config_hash"].isin(reference_hashes(m).values)]
    ref = ref[["group", *KEY, "c1_m", "c2_s"]].rename(columns={"c1_m": "c1_exact", "c2_s": "c2_exact"})
    m = m.merge(ref, on=["group", *KEY], how="left", validate="many_to_one")
    m["exact_ok"] = m["c1_exact"].notna()
    m["length_ratio"] = m["c1_m"] / m["c1_exact"]
    m["time_ratio"] = m["c2_s"] / m["c2_exact"]
    m["total_cost"] = norm.w_length * m["length_ratio"] + norm.w_time * m["time_ratio"]
    return m.drop(columns=["c1_exact", "c2_exact"])


def reference_hashes(m: pd.DataFrame) -> pd.Series:
    """The exact A* config each group is measured against (the first by hash if it has several)."""
    return m[m["planner"] == EXACT].groupby("group")["config_hash"].min()


def _mean_ci(x: np.ndarray, n_resamples: int = 2000, seed: int = 0) -> tuple[float, float, float]:
    """Mean and 95 % percentile-bootstrap CI (NaN when fewer than 2 values)."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return np.nan, np.nan, np.nan
    mean = float(x.mean())
    if len(x) < 2 or np.ptp(x) == 0:
        return mean, (mean if len(x) >= 2 else np.nan), (mean if len(x) >= 2 else np.nan)
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(n_resamples, len(x)))].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return mean, float(lo), float(hi)


TABLE2_COLUMNS = ["group", "city", "label", "planner", "config_hash", "fires", "ok", "fires_without_exact",
                  "length_ratio", "length_ratio_lo", "length_ratio_hi", "time_ratio", "time_ratio_lo",
                  "time_ratio_hi", "total_cost", "total_cost_lo", "total_cost_hi", "c1_m", "c1_m_lo", "c1_m_hi",
                  "c2_s", "c2_s_lo", "c2_s_hi"]


def table2(m: pd.DataFrame) -> pd.DataFrame:
    """Table 2: per planner config, the mean ratios to exact A* and raw C1 / C2, with 95 % CIs.

    ``fires`` are the config's missions, ``ok`` those that entered the costs,
    ``fires_without_exact`` the ok ones whose fire has no ok exact A* mission (NaN ratio).
    """
    rows = []
    for (_g, _order, h), d in m.groupby(["group", "order", "config_hash"], sort=True):  # the reference first
        ok = d[d["status"] == "ok"]
        row = {"group": d["group_label"].iloc[0], "city": d["city"].iloc[0], "label": d["label"].iloc[0],
               "planner": d["planner"].iloc[0], "config_hash": h, "fires": len(d), "ok": len(ok),
               "fires_without_exact": int((~ok["exact_ok"]).sum())}
        for c in ("length_ratio", "time_ratio", "total_cost", "c1_m", "c2_s"):
            row[c], row[f"{c}_lo"], row[f"{c}_hi"] = _mean_ci(ok[c].to_numpy())
        rows.append(row)
    return pd.DataFrame(rows, columns=TABLE2_COLUMNS)


def groups_table(groups: pd.DataFrame, m: pd.DataFrame) -> pd.DataFrame:
    """The experiment groups found: city, swept settings, planner configs, runs and missions."""
    n = m.groupby("group").size()
    rows = []
    for g, d in groups.groupby("group", sort=True):
        rows.append({"group": d["group_label"].iloc[0], "city": d["city"].iloc[0],
                     "planner_configs": ", ".join(d["label"]), "runs": int(d["runs"].sum()),
                     "missions": int(n.get(g, 0)), "exact_astar": bool((d["planner"] == EXACT).any())})
    return pd.DataFrame(rows, columns=["group", "city", "planner_configs", "runs", "missions", "exact_astar"])


def per_repetition(m: pd.DataFrame) -> pd.DataFrame:
    """Mean total cost (ratio to exact A*) and success rate of each (group, config, seed)."""
    keys = ["group", "group_label", "city", "label", "planner", "config_hash", "seed"]
    g = m.groupby(keys)
    return pd.DataFrame({
        "total_cost": g["total_cost"].mean(),
        # the mean of 0/1 per group (exact sums): the same floats as a Python lambda per group, without the lambdas
        "success_rate": (m["status"] == "ok").groupby([m[k] for k in keys]).mean(),
        "missions": g.size(),
    }).reset_index()


def status_counts(m: pd.DataFrame) -> pd.DataFrame:
    """Missions per status and planner config (failures and violations counted, never dropped)."""
    t = m.pivot_table(index=["group_label", "label"], columns="status", values="fire_id", aggfunc="count",
                      fill_value=0)
    t.columns.name = None
    t = t.reset_index().rename(columns={"group_label": "group"})
    statuses = [c for c in t.columns if c not in ("group", "label")]
    t.insert(2, "missions", t[statuses].sum(axis=1))
    t.insert(3, "ok_share", t["ok"] / t["missions"] if "ok" in t else 0.0)
    return t


def run_seeds(manifests: list[dict], groups: pd.DataFrame) -> pd.DataFrame:
    """``(group_label, seed)`` of every intact run: the repetitions, also those without a fire."""
    label = dict(zip(groups["config_hash"], groups["group_label"]))
    rows = [(label[m.get("config_hash") or experiment_hash(m["config"])], int(m["config"].get("seed", 0)))
            for m in manifests]
    return pd.DataFrame(rows, columns=["group_label", "seed"]).drop_duplicates()


def resources(manifests: list[dict], groups: pd.DataFrame) -> pd.DataFrame:
    """Peak resident memory per planner config (the manifests' ``peak_rss_mb``, MiB).

    Columns ``group_label, label, runs, peak_rss_mb_median, peak_rss_mb_max,
    start_rss_mb_median, scope``: ``start_rss_mb`` is what the process held when the run
    began (interpreter, libraries, loaded kernels; in a sweep worker also what its earlier
    runs left), so ``peak - start`` is the run's own growth. Runs written before a field
    existed are left out of it (``runs`` counts those with a peak; a start missing is NaN).
    """
    label = dict(zip(groups["config_hash"], zip(groups["group_label"], groups["label"])))
    rows = []
    for m in manifests:
        mb = m.get("peak_rss_mb")
        if mb is None:
            continue
        g, lab = label[m.get("config_hash") or experiment_hash(m["config"])]
        start = m.get("start_rss_mb")
        rows.append((g, lab, float(mb), float("nan") if start is None else float(start),
                     m.get("peak_rss_scope", "process")))
    cols = ["group_label", "label", "runs", "peak_rss_mb_median", "peak_rss_mb_max", "start_rss_mb_median", "scope"]
    if not rows:
        return pd.DataFrame(columns=cols)
    df = pd.DataFrame(rows, columns=["group_label", "label", "mb", "start", "scope"])
    out = df.groupby(["group_label", "label"], sort=False).agg(
        runs=("mb", "size"), peak_rss_mb_median=("mb", "median"), peak_rss_mb_max=("mb", "max"),
        start_rss_mb_median=("start", "median"), scope=("scope", lambda s: "/".join(sorted(set(s)))))
    return out.reset_index()[cols]


#: the fire class of a row without one (a MovingAI scenario, or results written before the classes)
NO_CLASS = "unclassified"


def fires_per_city(m: pd.DataFrame, seeds: pd.DataFrame | None = None) -> pd.DataFrame:
    """Fires per repetition of each group (Fig. 4); fires are the same for every planner of a group.

    ``seeds`` (:func:`run_seeds`) adds the repetitions that saw no fire, as zeros.
    Columns ``mean, std, min, max, count`` (repetitions), then ``mean_<class>`` per fire
    class (section 3.1), the mean fires of that class per repetition.
    """
    fires_u = m.drop_duplicates(["group", *KEY])
    fires = fires_u.groupby(["group_label", "seed"]).size().rename("fires").reset_index()
    if seeds is not None:
        fires = seeds.merge(fires, on=["group_label", "seed"], how="left").fillna({"fires": 0})
    out = fires.groupby("group_label")["fires"].agg(["mean", "std", "min", "max", "count"])
    out.index.name = "group"
    cls = fires_u["fire_class"] if "fire_class" in fires_u else pd.Series(NO_CLASS, index=fires_u.index)
    cls = cls.astype(object).where(cls.notna() & (cls.astype(str) != ""), NO_CLASS)
    per = fires_u.assign(fire_class=cls).groupby(["group_label", "fire_class"]).size().unstack(fill_value=0)
    for c in ordered_classes(per.columns):
        out[f"mean_{c}"] = per[c].reindex(out.index, fill_value=0).to_numpy() / out["count"].to_numpy()
    return out


def ordered_classes(names) -> list[str]:
    """Fire classes in the order of :data:`uavfire.fire.config.FIRE_CLASSES`, the others after."""
    names = list(names)
    return [c for c in FIRE_CLASSES if c in names] + sorted(c for c in names if c not in FIRE_CLASSES)


def convergence_table(m: pd.DataFrame) -> pd.DataFrame:
    """Iterations to converge per planner config (Fig. 5), ok missions only."""
    ok = m[m["status"] == "ok"]
    t = ok.groupby(["group_label", "label"])["converge_iter"].agg(["mean", "median", "max"]).reset_index()
    return t.rename(columns={"group_label": "group"})


PAIRED_COLUMNS = ["group", "label", "reference", "pairs", "c1_diff_m", "c1_diff_lo", "c1_diff_hi", "c1_wilcoxon_p",
                  "c2_diff_s", "c2_diff_lo", "c2_diff_hi", "c2_wilcoxon_p"]


def paired_comparison(m: pd.DataFrame, n_resamples: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Every planner config against exact A* of its group, fire by fire.

    Per-fire differences ``C1(P) - C1(A*)`` (m) and ``C2(P) - C2(A*)`` (s) over the
    fires both solved (paired by ``(city, seed, fire_id)`` within the group): the
    mean with a 95 % bootstrap CI and the Wilcoxon signed-rank p-value (scipy).
    Positive means P costs more than exact A*.
    """
    from scipy import stats

    ok = m[m["status"] == "ok"]
    refs = reference_hashes(m)
    rows = []
    for g, d in ok.groupby("group", sort=True):
        if g not in refs.index:
            continue
        ref_hash = refs[g]
        exact = d[d["config_hash"] == ref_hash]
        ref = exact.set_index(KEY)[["c1_m", "c2_s"]]
        for (_order, h), p in d[d["config_hash"] != ref_hash].groupby(["order", "config_hash"], sort=True):
            j = p.set_index(KEY)[["c1_m", "c2_s"]].join(ref.add_suffix("_ref"), how="inner").dropna()
            row = {"group": p["group_label"].iloc[0], "label": p["label"].iloc[0],
                   "reference": m.loc[m["config_hash"] == ref_hash, "label"].iloc[0], "pairs": len(j)}
            for c, col in (("c1", "c1_m"), ("c2", "c2_s")):
                diff = (j[col] - j[f"{col}_ref"]).to_numpy()
                unit = "m" if c == "c1" else "s"
                row[f"{c}_diff_{unit}"], row[f"{c}_diff_lo"], row[f"{c}_diff_hi"] = _mean_ci(diff, n_resamples, seed)
                if len(diff) and (diff != 0).any():
                    row[f"{c}_wilcoxon_p"] = float(stats.wilcoxon(diff, zero_method="wilcox").pvalue)
                else:
                    row[f"{c}_wilcoxon_p"] = 1.0 if len(diff) else np.nan  # identical on every pair
            rows.append(row)
    return pd.DataFrame(rows, columns=PAIRED_COLUMNS)


VIOLATION_COLUMNS = ("altitude_violations", "clearance_violations", "pitch_violations", "yaw_violations",
                     "separation_violations")


def violation_rates(m: pd.DataFrame) -> pd.DataFrame:
    """Share of ok missions with at least one violation of each kind, per planner config."""
    cols = [c for c in VIOLATION_COLUMNS if c in m.columns]
    ok = m[m["status"] == "ok"]
    if not cols or ok.empty:
        return pd.DataFrame(columns=["group", "label", *cols])
    t = ok.groupby(["group_label", "label"])[cols].agg(lambda s: float((s > 0).mean())).reset_index()
    return t.rename(columns={"group_label": "group"})


AIRSPACE_COLUMNS = ["group", "label", "fleet_method", "missions", "ok", "overlapping", "conflicts", "waits", "wait_s",
                    "altitude_shifts", "dispatch_wait_s", "separation_violations"]


def mission_windows(legs: pd.DataFrame) -> pd.DataFrame:
    """``run_id, fire_id, start_s, end_s`` of every mission: first take-off to last landing of its legs
    (the ok legs' ``takeoff_s`` and ``back_s``; a mission without an ok leg has no window)."""
    ok = legs[(legs["status"] == "ok") & np.isfinite(legs["takeoff_s"]) & np.isfinite(legs["back_s"])]
    w = ok.groupby(["run_id", "fire_id"]).agg(start_s=("takeoff_s", "min"), end_s=("back_s", "max"))
    return w.reset_index()


def overlapping(windows: pd.DataFrame) -> pd.Series:
    """Per ``(run_id, fire_id)``: whether the mission's window overlaps another mission's of the same run."""
    out = {}
    start, end, fire_id = (windows[c].to_numpy() for c in ("start_s", "end_s", "fire_id"))
    for run, i in windows.groupby("run_id").indices.items():  # a run's rows by position, no frame per run
        i = i[np.argsort(start[i], kind="quicksort")]  # as sort_values("start_s") orders them (no NaN here)
        s, e, f = start[i], end[i], fire_id[i]
        # a mission overlaps another when one that started earlier is still out, or the next starts before it ends
        prev_end = np.maximum.accumulate(np.concatenate([[-np.inf], e[:-1]]))
        nxt = np.concatenate([s[1:], [np.inf]])
        for fire, hit in zip(f, (prev_end > s) | (nxt < e)):
            out[(run, int(fire))] = bool(hit)
    return pd.Series(out, dtype=bool)


def airspace_table(m: pd.DataFrame, legs: pd.DataFrame | None = None) -> pd.DataFrame:
    """Conflicts, waits and altitude shifts per mission of each planner config and fleet method.

    Means per mission over every mission (a failed one counts what was resolved before it
    failed): ``conflicts`` resolved, hover / ground ``waits`` and their seconds
    (``wait_s``), ``altitude_shifts``; ``dispatch_wait_s`` is the mean wait for free pool
    UAVs; ``separation_violations`` the total the missions' own checks found when they were
    planned (0 expected; ``python -m uavfire.check`` checks the stored sorties independently). ``overlapping`` is the share of the missions whose window
    (first take-off to last landing, from ``legs``) overlaps another mission's of the same
    run (NaN without ``legs``).
    """
    if m.empty:
        return pd.DataFrame(columns=AIRSPACE_COLUMNS)
    if "fleet_method" not in m:
        m = m.assign(fleet_method="")
    over = None
    if legs is not None and len(legs):
        over = overlapping(mission_windows(legs)).to_dict()  # a dict: 8,560 Series.get on a MultiIndex took 1 s
    rows = []
    for (_g, _order, _h, method), d in m.groupby(["group", "order", "config_hash", "fleet_method"], sort=True):
        if over is not None:
            hit = [over.get((r, int(f)), False) for r, f in zip(d["run_id"], d["fire_id"])]
            share = float(np.mean(hit))
        else:
            share = np.nan
        rows.append({"group": d["group_label"].iloc[0], "label": d["label"].iloc[0], "fleet_method": method,
                     "missions": len(d), "ok": int((d["status"] == "ok").sum()), "overlapping": share,
                     "conflicts": float(d["conflicts"].mean()), "waits": float(d["waits"].mean()),
                     "wait_s": float(d["wait_s"].mean()), "altitude_shifts": float(d["altitude_shifts"].mean()),
                     "dispatch_wait_s": float(d["dispatch_wait_s"].mean()),
                     "separation_violations": int(d["separation_violations"].sum())})
    return pd.DataFrame(rows, columns=AIRSPACE_COLUMNS)
