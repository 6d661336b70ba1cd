"""The interactive 3D viewer: one mission of a results directory as one self-contained HTML file.

``python -m uavfire.view RESULTS --city dual --seed 0 --fire 3 [--planner astar ...] --out mission.html``
(console script ``uavfire-view``) draws, with plotly:

- the city's buildings around the mission as boxes coloured by height (one Mesh3d trace),
- the base, the burning voxel and each UAV's stand-off station (eq. 12's D_min from the facade),
- every UAV's flown trajectory per planner (and, with ``grid_path``, the grid path it came from),
- the hover-waits (where a flight stays put) and an altitude-time panel that shows them and the
  altitude shifts of the time-window deconfliction (paper 4.3) as flat stretches and steps,
- a time slider (and play button) that moves every UAV along its trajectory,

on a true vertical scale (``aspectmode="data"``). Everything is read from the results
(:class:`uavfire.results.ResultStore`): the missions, legs and trajectories tables and the
city's buildings table. The burning voxel is not a column of the results; it is the fire of
the stored (city config, seed), which determines it (common random numbers), and it is
checked against the stored stand-off goal before it is drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from omegaconf import OmegaConf
from plotly.subplots import make_subplots

from uavfire.atomic import write_text
from uavfire.city import build_city
from uavfire.city.config import city_config
from uavfire.errors import ConfigError, check, check_int, check_range
from uavfire.fire import sample_fires
from uavfire.fire.config import FireConfig
from uavfire.fleet.returns import outbound_part
from uavfire.results import ResultStore

#: the plot's HTML element id (the browser test looks for it)
DIV_ID = "uavfire-view"
#: Okabe-Ito: distinguishable with every common colour-vision deficiency
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442")
#: a flight that stays within this distance of one point for longer than HOVER_MIN_S hovers
HOVER_TOL_M = 1e-3
HOVER_MIN_S = 0.5


@dataclass
class Flight:
    """One UAV's flight of one planner run: its timed waypoints and its deconfliction bookkeeping."""

    label: str
    planner: str
    uav: int
    role: str
    status: str
    goal_m: np.ndarray
    ready_s: float
    #: flown trajectory, shape (n, 4): t_s, x_m, y_m, z_m (empty when the leg failed)
    flown: np.ndarray
    #: grid path, same layout
    grid: np.ndarray
    waits: int = 0
    wait_s: float = 0.0
    altitude_shifts: int = 0
    hovers: list = field(default_factory=list)


@dataclass
class MissionView:
    """Everything the figure draws, in world metres (x east, y north, z up)."""

    city: str
    seed: int
    fire_id: int
    time_s: float
    launch_s: float
    base_m: np.ndarray
    fire_m: np.ndarray | None
    buildings: pd.DataFrame
    flights: list


def _listing(values) -> str:
    return ", ".join(str(v) for v in sorted(set(values))) or "none"


def hover_intervals(traj: np.ndarray) -> list[tuple[float, float, np.ndarray]]:
    """Stretches ``(t0_s, t1_s, point_m)`` where a timed trajectory stays at one point.

    A hover-wait (paper 4.3) is stored as a repeated point with a later time, so a run
    of consecutive samples within :data:`HOVER_TOL_M` of each other lasting at least
    :data:`HOVER_MIN_S` is one wait.
    """
    out = []
    i, n = 0, len(traj)
    while i < n - 1:
        j = i
        while j + 1 < n and np.linalg.norm(traj[j + 1, 1:] - traj[i, 1:]) <= HOVER_TOL_M:
            j += 1
        if j > i and traj[j, 0] - traj[i, 0] >= HOVER_MIN_S:
            out.append((float(traj[i, 0]), float(traj[j, 0]), traj[i, 1:].copy()))
        i = j + 1 if j > i else i + 1
    return out


def position_at(traj: np.ndarray, t_s: float) -> np.ndarray:
    """Where a flight is at ``t_s``: linear between samples, at its ends before and after."""
    if len(traj) == 0:
        return np.full(3, np.nan)
    return np.array([np.interp(t_s, traj[:, 0], traj[:, k]) for k in (1, 2, 3)])


def state_at(f: Flight, t_s: float) -> str:
    """A UAV's state at ``t_s`` for the slider's labels."""
    traj = f.flown
    if len(traj) == 0:
        return f"no flight ({f.status})"
    if t_s < traj[0, 0]:
        return "ground hold" if t_s >= f.ready_s else "on the ground"
    if t_s >= traj[-1, 0]:
        return "on station"
    if any(t0 <= t_s < t1 for t0, t1, _ in f.hovers):
        return "hover-wait"
    k = int(np.searchsorted(traj[:, 0], t_s, side="right"))
    dz = traj[k, 3] - traj[k - 1, 3]
    return "climbing" if dz > 1e-6 else "descending" if dz < -1e-6 else "level"


def _run_configs(store: ResultStore) -> dict[str, dict]:
    return {r["run_id"]: r["config"] for r in store.runs()}


def _fire_voxel(city, config: dict, seed: int, fire_id: int, goal) -> tuple | None:
    """The burning voxel of fire ``fire_id`` of the rebuilt (city, seed), or None if the
    stored config no longer yields the stored stand-off goal (results of other code)."""
    fire_cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(FireConfig), config["fire"]))
    fires = sample_fires(city, fire_cfg, seed, float(config["days"]))
    row = fires[fires["fire_id"] == fire_id]
    if row.empty or tuple(int(row[f"goal_{a}"].iloc[0]) for a in "xyz") != tuple(int(g) for g in goal):
        return None
    return tuple(int(row[f"fire_{a}"].iloc[0]) for a in "xyz")


def _buildings(store: ResultStore, city: str, seed: int) -> pd.DataFrame:
    files = sorted((store.root / "cities" / f"city={city}").glob(f"seed-{seed}-*.parquet"))
    if not files:
        raise ConfigError(f"{store.root}: no buildings table for city {city} seed {seed} "
                          f"(expected cities/city={city}/seed-{seed}-*.parquet)")
    return pd.read_parquet(files[0])


def select(store: ResultStore, city: str, seed: int, fire_id: int, planners=None,
           grid_path: bool = False) -> MissionView:
    """Gather one mission of every requested planner; raises :class:`ConfigError` naming
    what the results hold when the city, seed, fire or a planner is not there."""
    m = store.load("missions")
    root = store.root
    check(city in set(m["city"]), "--city", city, f"{root} holds cities: {_listing(m['city'])}")
    m = m[m["city"] == city]
    check(seed in set(m["seed"]), "--seed", seed, f"{root} holds, for city {city}, seeds: {_listing(m['seed'])}")
    m = m[m["seed"] == seed]
    check(fire_id in set(m["fire_id"]), "--fire", fire_id,
          f"{root} holds, for city {city} seed {seed}, fires: {_listing(m['fire_id'])}")
    m = m[m["fire_id"] == fire_id]
    have = set(m["planner"])
    for p in planners or []:
        check(p in have, "--planner", p,
              f"{root} holds, for city {city} seed {seed} fire {fire_id}, planners: {_listing(have)}")
    if planners:
        m = m[m["planner"].isin(planners)]
    m = m.sort_values(["planner", "run_id"])
    legs = store.load("legs")
    traj = store.load("trajectories")
    configs = _run_configs(store)
    config = configs[m["run_id"].iloc[0]]
    # the city of (stored city config, seed): its grid places voxels in the world, and its
    # fire stream holds the burning voxel, which the results do not store
    city_obj = build_city(city_config(config["city"]), seed)

    def world(v) -> np.ndarray:  # voxel centre
        return city_obj.grid.voxel_to_world(v)

    several = m.groupby("planner")["run_id"].transform("nunique") > 1
    flights = []
    for (_, row), many in zip(m.iterrows(), several):
        name = f"{row['planner']} (run {row['run_id'][:8]})" if many else row["planner"]
        lg = legs[(legs["run_id"] == row["run_id"]) & (legs["fire_id"] == fire_id)].sort_values("uav")
        tr = traj[(traj["run_id"] == row["run_id"]) & (traj["fire_id"] == fire_id)]
        for _, leg in lg.iterrows():
            t = tr[tr["uav"] == leg["uav"]].sort_values("t_s", kind="stable")
            pts = {s: t[t["smoothed"] == s][["t_s", "x_m", "y_m", "z_m"]].to_numpy(np.float64) for s in (True, False)}
            # a sortie saved with its reserved return: show the way out (it ends on station)
            pts = {s: a[: outbound_part(a[:, 0], a[:, 1:])] for s, a in pts.items()}
            f = Flight(label=f"{name} · UAV {leg['uav']} ({leg['role']})", planner=name, uav=int(leg["uav"]),
                       role=str(leg["role"]), status=str(leg["status"]),
                       goal_m=world([leg["goal_x"], leg["goal_y"], leg["goal_z"]]), ready_s=float(leg["ready_s"]),
                       flown=pts[True], grid=pts[False] if grid_path else np.zeros((0, 4)),
                       waits=int(leg["waits"]), wait_s=float(leg["wait_s"]), altitude_shifts=int(leg["altitude_shifts"]))
            f.hovers = hover_intervals(f.flown)
            flights.append(f)
    first = m.iloc[0]
    goal = (first["goal_x"], first["goal_y"], first["goal_z"])
    fire = _fire_voxel(city_obj, configs[first["run_id"]], seed, fire_id, goal)
    return MissionView(city=city, seed=seed, fire_id=fire_id, time_s=float(first["time_s"]),
                       launch_s=float(m["launch_s"].min()),
                       base_m=world([first["start_x"], first["start_y"], first["start_z"]]),
                       fire_m=None if fire is None else world(fire), buildings=_buildings(store, city, seed),
                       flights=flights)


def _crop(buildings: pd.DataFrame, points: np.ndarray, margin_m: float) -> pd.DataFrame:
    lo, hi = points[:, :2].min(axis=0) - margin_m, points[:, :2].max(axis=0) + margin_m
    b = buildings
    return b[(b["x_m"] + b["width_m"] / 2 >= lo[0]) & (b["x_m"] - b["width_m"] / 2 <= hi[0])
             & (b["y_m"] + b["depth_m"] / 2 >= lo[1]) & (b["y_m"] - b["depth_m"] / 2 <= hi[1])]


def buildings_mesh(b: pd.DataFrame) -> go.Mesh3d:
    """All buildings as one Mesh3d: 8 corners and 12 triangles per box, coloured by its height."""
    n = len(b)
    x, y, h = (b[c].to_numpy(np.float64) for c in ("x_m", "y_m", "height_m"))
    hw, hd = b["width_m"].to_numpy(np.float64) / 2, b["depth_m"].to_numpy(np.float64) / 2
    sx = np.array([-1, 1, 1, -1, -1, 1, 1, -1])
    sy = np.array([-1, -1, 1, 1, -1, -1, 1, 1])
    top = np.array([0, 0, 0, 0, 1, 1, 1, 1])
    vx = (x[:, None] + sx * hw[:, None]).ravel()
    vy = (y[:, None] + sy * hd[:, None]).ravel()
    vz = (top * h[:, None]).ravel()
    # two triangles per face: bottom, top, and the four sides
    faces = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                      [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    tri = (faces[None, :, :] + 8 * np.arange(n)[:, None, None]).reshape(-1, 3)
    return go.Mesh3d(x=vx, y=vy, z=vz, i=tri[:, 0], j=tri[:, 1], k=tri[:, 2],
                     intensity=np.repeat(h, 8), intensitymode="vertex", colorscale="Cividis",
                     colorbar=dict(title="building height (m)", len=0.5, y=0.74, x=-0.02, xanchor="right"),
                     flatshading=True, opacity=0.45,  # see-through: a flight behind a tower stays in sight
                     lighting=dict(ambient=0.6, diffuse=0.6), name="buildings", hoverinfo="skip", showlegend=True)


def mission_figure(v: MissionView, frames: int = 120, margin_m: float = 100.0) -> go.Figure:
    """The figure of one mission: 3D scene above, altitude against time below, a time slider."""
    check_int("--frames", frames, 2, 2000)
    check_range("--margin-m", margin_m, 0.0, 100_000.0)
    pts = [v.base_m[None, :]] + [f.flown[:, 1:] for f in v.flights if len(f.flown)] + [f.goal_m[None, :] for f in v.flights]
    if v.fire_m is not None:
        pts.append(v.fire_m[None, :])
    pts = np.concatenate(pts)
    fig = make_subplots(rows=2, cols=1, specs=[[{"type": "scene"}], [{"type": "xy"}]], row_heights=[0.74, 0.26],
                        vertical_spacing=0.06)
    fig.add_trace(buildings_mesh(_crop(v.buildings, pts, margin_m)), row=1, col=1)
    fig.add_trace(go.Scatter3d(x=[v.base_m[0]], y=[v.base_m[1]], z=[v.base_m[2]], mode="markers", name="base",
                               marker=dict(symbol="square", size=7, color="#000000")), row=1, col=1)
    if v.fire_m is not None:
        fig.add_trace(go.Scatter3d(x=[v.fire_m[0]], y=[v.fire_m[1]], z=[v.fire_m[2]], mode="markers", name="fire",
                                   marker=dict(symbol="diamond", size=9, color="#E8112D")), row=1, col=1)
    goals = np.array([f.goal_m for f in v.flights]).reshape(-1, 3)
    fig.add_trace(go.Scatter3d(x=goals[:, 0], y=goals[:, 1], z=goals[:, 2], mode="markers", name="stand-off goal",
                               text=[f.label for f in v.flights], hovertemplate="%{text}<extra>stand-off goal</extra>",
                               marker=dict(symbol="circle-open", size=8, color="#E8112D", line=dict(width=3))),
                  row=1, col=1)
    t0 = v.launch_s
    t_end = max([f.flown[-1, 0] for f in v.flights if len(f.flown)], default=t0 + 1.0)
    colour = {f.label: PALETTE[k % len(PALETTE)] for k, f in enumerate(v.flights)}
    hover_pts = []
    for f in v.flights:
        c = colour[f.label]
        name = f"{f.label}: {f.waits} wait(s) {f.wait_s:.1f} s, {f.altitude_shifts} altitude shift(s)"
        if f.status != "ok":
            name = f"{f.label}: {f.status}"
        if len(f.flown):
            fig.add_trace(go.Scatter3d(x=f.flown[:, 1], y=f.flown[:, 2], z=f.flown[:, 3], mode="lines", name=name,
                                       legendgroup=f.label, line=dict(color=c, width=6),
                                       customdata=f.flown[:, 0] - t0,
                                       hovertemplate="t = %{customdata:.1f} s, z = %{z:.1f} m<extra>" + f.label + "</extra>"),
                          row=1, col=1)
            fig.add_trace(go.Scatter(x=f.flown[:, 0] - t0, y=f.flown[:, 3], mode="lines", name=f.label,
                                     legendgroup=f.label, showlegend=False, line=dict(color=c, width=2)), row=2, col=1)
        if len(f.grid):
            fig.add_trace(go.Scatter3d(x=f.grid[:, 1], y=f.grid[:, 2], z=f.grid[:, 3], mode="lines",
                                       name=f"{f.label}: grid path", legendgroup=f.label,
                                       line=dict(color=c, width=2, dash="dot")), row=1, col=1)
        for h0, h1, p in f.hovers:
            hover_pts.append((f, h0, h1, p))
        if len(f.flown) and f.flown[0, 0] - f.ready_s >= HOVER_MIN_S:  # a ground hold at the base
            hover_pts.append((f, f.ready_s, f.flown[0, 0], f.flown[0, 1:]))
    if hover_pts:
        hp = np.array([p for _, _, _, p in hover_pts])
        text = [f"{f.label}: waits {h1 - h0:.1f} s from t = {h0 - t0:.1f} s" for f, h0, h1, _ in hover_pts]
        fig.add_trace(go.Scatter3d(x=hp[:, 0], y=hp[:, 1], z=hp[:, 2], mode="markers", name="hover-wait", text=text,
                                   hovertemplate="%{text}<extra></extra>",
                                   marker=dict(symbol="x", size=6, color=[colour[f.label] for f, *_ in hover_pts])),
                      row=1, col=1)
        for f, h0, h1, p in hover_pts:  # a wait is a flat stretch of the altitude profile
            fig.add_trace(go.Scatter(x=[h0 - t0, h1 - t0], y=[p[2], p[2]], mode="lines", showlegend=False,
                                     legendgroup=f.label, line=dict(color=colour[f.label], width=7),
                                     hovertemplate=f"{f.label}: hover-wait {h1 - h0:.1f} s<extra></extra>"),
                          row=2, col=1)

    times = np.linspace(t0, t_end, frames)

    def markers(t_s):
        pos = np.array([position_at(f.flown, t_s) if len(f.flown) else f.goal_m * np.nan for f in v.flights])
        text = [f"{f.label}: {state_at(f, t_s)}, z = {p[2]:.0f} m" for f, p in zip(v.flights, pos)]
        return pos, text

    def marker_traces(t_s):
        pos, text = markers(t_s)
        cols = [colour[f.label] for f in v.flights]
        pos = pos.round(2).tolist()  # plain numbers in the page: frames stay readable JSON
        x, y, z = ([p[k] for p in pos] for k in range(3))
        return [go.Scatter3d(x=x, y=y, z=z, mode="markers", name="UAVs", text=text,
                             hovertemplate="%{text}<extra></extra>",
                             marker=dict(size=7, color=cols, line=dict(color="#ffffff", width=1))),
                go.Scatter(x=[round(t_s - t0, 2)] * len(pos), y=z, mode="markers", name="UAVs (altitude)",
                           text=text, hovertemplate="%{text}<extra></extra>", showlegend=False,
                           marker=dict(size=9, color=cols, line=dict(color="#ffffff", width=1)))]

    uav3d, uav2d = marker_traces(times[0])
    fig.add_trace(uav3d, row=1, col=1)
    fig.add_trace(uav2d, row=2, col=1)
    moving = [len(fig.data) - 2, len(fig.data) - 1]
    fig.frames = [go.Frame(name=f"{t - t0:.1f}", data=marker_traces(t), traces=moving) for t in times]
    steps = [dict(method="animate", label=f"{t - t0:.0f} s",
                  args=[[f"{t - t0:.1f}"], dict(mode="immediate", frame=dict(duration=0, redraw=True),
                                                transition=dict(duration=0))]) for t in times]
    play = dict(frame=dict(duration=80, redraw=True), transition=dict(duration=0), fromcurrent=True, mode="immediate")
    pause = dict(frame=dict(duration=0, redraw=False), mode="immediate")
    planners = ", ".join(dict.fromkeys(f.planner for f in v.flights))
    fire_note = "" if v.fire_m is not None else " (burning voxel not reproducible from the stored config)"
    fig.update_layout(
        title=dict(text=f"{v.city} city, seed {v.seed}, fire {v.fire_id} (reported at {v.time_s:.0f} s): "
                        f"{planners}{fire_note}", x=0.01),
        scene=dict(aspectmode="data", xaxis_title="x east (m)", yaxis_title="y north (m)", zaxis_title="z up (m)",
                   camera=dict(eye=dict(x=-0.9, y=-1.3, z=1.2))),
        xaxis=dict(title="time after dispatch (s)", range=[0, t_end - t0]), yaxis=dict(title="altitude z (m)"),
        legend=dict(x=1.0, y=0.99, xanchor="right", bgcolor="rgba(255,255,255,0.8)"), height=1000,
        margin=dict(l=90, r=10, t=50, b=10),
        sliders=[dict(active=0, steps=steps, currentvalue=dict(prefix="t = "), pad=dict(t=40), x=0.08, len=0.92)],
        updatemenus=[dict(type="buttons", showactive=False, x=0.0, y=0.0, xanchor="left", yanchor="top",
                          pad=dict(t=40), buttons=[dict(label="play", method="animate", args=[None, play]),
                                                   dict(label="pause", method="animate", args=[[None], pause])])],
    )
    return fig


def write_html(fig: go.Figure, path) -> None:
    """One self-contained HTML file (plotly.js inlined: it opens offline), written atomically."""
    write_text(fig.to_html(include_plotlyjs=True, full_html=True, div_id=DIV_ID, auto_play=False), path)
