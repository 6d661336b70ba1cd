"""Independent separation check of timed trajectories (eq. 12; docs/fleet.md).

It knows nothing of reservations or voxels beyond the occupancy: each UAV is a
piecewise-linear function of time through its timed points. Before its first
time it is on its pad (not in the airspace); after its last it hovers there (on
station at the fire) until the mission's last time. Time is sampled at steps of
at most ``dt_s`` (0.1 s), plus every waypoint time of every UAV; at every sample
each pair of airborne UAVs must be at least ``D_min`` apart. Because every
waypoint time is a sample, both UAVs move linearly between two samples and the
closest approach inside each step is computed exactly, so a fast crossing
between samples (two UAVs at 23 m/s close 4.6 m in 0.1 s) is not missed. Each trajectory is
also sampled in space (steps of at most ``cell / 10``) and every sample must lie
in a free voxel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavfire.grid import FREE, VoxelGrid

#: distances are compared with this tolerance (metres): float noise, not physics
TOL_M = 1e-6


@dataclass(frozen=True)
class SeparationViolation:
    """One broken check.

    ``kind`` is ``separation`` (two UAVs closer than ``limit_m``: ``uav_b`` the
    other one, ``value_m`` the smallest distance, ``t_s`` when) or ``obstacle``
    (a trajectory sample in a non-free voxel: ``uav_b = -1``, ``value_m`` the
    occupancy code). ``n_samples`` counts the offending samples.
    """

    kind: str
    uav_a: int
    uav_b: int
    t_s: float
    value_m: float
    limit_m: float
    x_m: float
    y_m: float
    z_m: float
    n_samples: int = 1


def _positions(t_s: np.ndarray, pts: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """Position at times ``ts`` (clamped at both ends: pad before, station after)."""
    # np.interp needs strictly usable xp; duplicate times (instant hops) keep the later point
    return np.stack([np.interp(ts, t_s, pts[:, k]) for k in range(3)], axis=1)


def check_separation(trajectories, d_min_m: float, grid: VoxelGrid | None = None, dt_s: float = 0.1,
                     end_s: float | None = None, hold_s: float = np.inf) -> list[SeparationViolation]:
    """Violations of UAV-UAV separation and obstacle contact.

    Parameters
    ----------
    trajectories : sequence of (t_s, points_m)
        One per UAV (index = UAV number): times (n,) non-decreasing, world points (n, 3).
    d_min_m : float
        Required pairwise distance.
    grid : VoxelGrid, optional
        When given, every trajectory must stay in free voxels.
    dt_s : float
        Largest time step (<= 0.1 s).
    end_s : float, optional
        End of the mission (default: the last time of any UAV, plus ``hold_s`` when finite).
    hold_s : float
        How long each UAV stays at its last point (on station) before it leaves the
        airspace; by default it stays for good.

    Returns
    -------
    list of SeparationViolation
        One per offending pair (its closest approach) and per trajectory that
        touches an occupied voxel (its first sample there).
    """
    if not d_min_m > 0:
        raise ValueError(f"d_min_m must be > 0; got {d_min_m!r}")
    if not 0 < dt_s <= 0.1:
        raise ValueError(f"dt_s must be in (0, 0.1]; got {dt_s!r}")
    trajs = []
    for t, p in trajectories:
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        if len(t) != len(p) or len(t) == 0:
            raise ValueError("each trajectory needs as many times as points, at least one")
        if np.any(np.diff(t) < 0):
            raise ValueError("trajectory times must be non-decreasing")
        trajs.append((t, p))
    out: list[SeparationViolation] = []
    if grid is not None:
        for a, (t, p) in enumerate(trajs):
            v = _obstacle_violation(a, t, p, grid)
            if v is not None:
                out.append(v)
    if len(trajs) < 2:
        return out
    t_lo = min(t[0] for t, _ in trajs)
    hold = float(hold_s) if np.isfinite(hold_s) else 0.0
    t_hi = max(t[-1] for t, _ in trajs) + hold if end_s is None else float(end_s)
    n = int(np.ceil((t_hi - t_lo) / dt_s)) + 1
    ts = np.unique(np.concatenate([t_lo + np.arange(n) * dt_s, *[t for t, _ in trajs], [t_hi]]))
    ts = ts[ts <= t_hi]
    pos = [_positions(t, p, ts) for t, p in trajs]
    live = [(ts >= t[0]) & (ts <= t[-1] + hold_s) for t, _ in trajs]
    for a in range(len(trajs)):
        for b in range(a + 1, len(trajs)):
            both = live[a] & live[b]
            if not both.any():
                continue
            # Between consecutive sample times both UAVs move linearly (every
            # waypoint time is a sample), so the closest approach inside each
            # step is exact: minimise |r0 + s (r1 - r0)| over s in [0, 1].
            r = pos[a] - pos[b]
            r0, r1 = r[:-1], r[1:]
            dr = r1 - r0
            dd = (dr**2).sum(axis=1)
            s = np.where(dd > 0, -(r0 * dr).sum(axis=1) / np.where(dd > 0, dd, 1.0), 0.0)
            s = np.clip(s, 0.0, 1.0)
            d = np.sqrt(((r0 + s[:, None] * dr) ** 2).sum(axis=1))
            step_live = both[:-1] & both[1:]
            d_pt = np.sqrt((r**2).sum(axis=1))
            # a step where one end is not yet airborne: only the airborne sample counts
            d = np.where(step_live, d, np.inf)
            d = np.minimum(d, np.where(both[:-1], d_pt[:-1], np.inf))
            d = np.append(d, d_pt[-1] if both[-1] else np.inf)
            bad = d < d_min_m - TOL_M
            if bad.any():
                k = int(np.argmin(d))
                tk = ts[k] + (s[k] * (ts[k + 1] - ts[k]) if k < len(s) and step_live[k] else 0.0)
                x, y, z = _positions(*trajs[a], np.array([tk]))[0]
                out.append(SeparationViolation("separation", a, b, float(tk), float(d[k]), float(d_min_m),
                                               float(x), float(y), float(z), int(bad.sum())))
    return out


def _obstacle_violation(a: int, t: np.ndarray, p: np.ndarray, grid: VoxelGrid):
    step = grid.cell_m / 10.0
    # each segment k sampled at p[k] + (i / m_k) seg_k, i = 1..m_k, m_k = ceil(length / step),
    # all segments at once (a smoothed sortie has thousands of 1 m segments)
    seg = np.diff(p, axis=0)
    m = np.maximum(1, np.ceil(np.sqrt((seg**2).sum(axis=1)) / step)).astype(np.int64)
    k = np.repeat(np.arange(len(seg)), m)
    i = np.arange(len(k)) - np.repeat(np.cumsum(m) - m, m) + 1
    q = np.vstack([p[:1], p[k] + (i / m[k])[:, None] * seg[k]])
    v = grid.world_to_voxel(q)
    inside = (v >= 0).all(axis=1) & (v < np.array([grid.nx, grid.ny, grid.nz])).all(axis=1)
    occ = np.full(len(q), 2, np.int64)
    vi = v[inside]
    occ[inside] = grid.occ[vi[:, 2], vi[:, 1], vi[:, 0]]
    bad = occ != FREE
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    # time of the sample: interpolate along the cumulative arc length
    arc = np.concatenate([[0.0], np.cumsum(np.sqrt((np.diff(q, axis=0) ** 2).sum(axis=1)))])
    arc_wp = np.concatenate([[0.0], np.cumsum(np.sqrt((np.diff(p, axis=0) ** 2).sum(axis=1)))])
    tk = float(np.interp(arc[k], arc_wp, t)) if len(p) > 1 else float(t[0])
    x, y, z = q[k]
    return SeparationViolation("obstacle", a, -1, tk, float(occ[k]), 0.0, float(x), float(y), float(z),
                               int(bad.sum()))
