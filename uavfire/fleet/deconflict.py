"""Prioritised planning with the paper's conflict resolution (section 4.3; docs/fleet.md).

A flight is a :class:`TimedPath`: voxel waypoints plus a wait at each waypoint
(``wait_s[0]`` is a ground hold at the base, the others are hover waits). Given
the reservations of the flights planned before it, :func:`resolve_conflicts`
repeatedly finds the *first* conflicting segment and resolves it by the cheaper
of two moves, "whichever arrives earlier":

- **hover-wait**: wait at the waypoint before the conflict (or, if hovering
  there is itself reserved, at an earlier one, down to a ground hold at the base)
  just long enough that the conflicting segment starts after the reserved window;
- **altitude shift**: move the conflicting stretch ``m = 1 .. max_shift_layers``
  layers up or down, if the shifted voxels are free, every move is a legal move of
  the problem's move set (:mod:`uavfire.motion`) and the stretch is then
  conflict-free. Where the move set allows vertical moves anywhere (``grid26``,
  ``vertical: anywhere``) the ends are joined by vertical connectors; under
  ``pitch_limited`` (vertical moves only in the take-off and goal columns) by
  *ramps*: shortest lattice paths (climbs within ``theta_max``, eq. 13) from a
  waypoint far enough before the stretch to its shifted start, and from its
  shifted end to a waypoint far enough after it, searched in a small box.

Each resolution makes the path conflict-free up to and past the old conflict, so
the first conflict moves strictly later; ``max_rounds`` bounds the work. When
neither move works (e.g. the conflict is with a UAV hovering on station for
ever, or the wait would exceed ``max_wait_s``) the flight is ``infeasible``:
a status, never an exception.
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from uavfire._numba import njit
from uavfire.flight_time import LEVEL_TOL_M, envelope_time_s
from uavfire.grid import FREE, VoxelGrid
from uavfire.motion import MoveSet, move_set
from uavfire.planners.common import KernelCode
from uavfire.planners.lattice import LatticeTables, lattice_buffers, lattice_search
from uavfire.uav import UAVSpec
from uavfire.validity import max_yaw_deg
from uavfire.fleet.reservations import Reservations

#: seconds added past a reserved window so that touching is not overlap in floats
EPS_S = 1e-6


@dataclass
class TimedPath:
    """Voxel waypoints with per-waypoint waits.

    Attributes
    ----------
    vox : ndarray of int64, shape (n, 3)
    wait_s : ndarray of float64, shape (n,)
        Wait before leaving each waypoint; ``wait_s[0]`` is a ground hold (the
        UAV is on its pad, not in the airspace), the last entry is unused.
    ready_s : float
        Earliest take-off (the launch time).
    """

    vox: np.ndarray
    wait_s: np.ndarray
    ready_s: float

    def __post_init__(self):
        self.vox = np.asarray(self.vox, dtype=np.int64).reshape(-1, 3)
        self.wait_s = np.asarray(self.wait_s, dtype=np.float64).reshape(-1)

    def points_m(self, grid: VoxelGrid) -> np.ndarray:
        return grid.voxel_to_world(self.vox)

    def arrival_times_s(self, grid: VoxelGrid, uav: UAVSpec) -> np.ndarray:
        """Arrival time at each waypoint (eq. 8-9 plus waits); ``[0]`` is the take-off."""
        o = grid.origin_m
        return _arrival_kernel(self.vox, self.wait_s, float(self.ready_s), float(o[0]), float(o[1]), float(o[2]),
                               float(grid.cell_m), float(uav.ascent_mps), float(uav.descent_mps),
                               float(uav.cruise_mps))

    def takeoff_s(self) -> float:
        return float(self.ready_s + self.wait_s[0])

    def trajectory(self, grid: VoxelGrid, uav: UAVSpec):
        """``(t_s, points_m)`` with a repeated point for each hover wait (waits at the
        base are ground holds: the trajectory starts at take-off)."""
        pts = self.points_m(grid)
        n = len(pts)
        arr = self.arrival_times_s(grid, uav)
        hover = np.zeros(n, bool)  # an inner waypoint with a wait: twice, the second after it
        hover[1 : n - 1] = self.wait_s[1 : n - 1] > 0
        reps = 1 + hover.astype(np.int64)
        t = np.repeat(arr, reps)
        second = (np.cumsum(reps) - 1)[hover]
        t[second] = arr[hover] + self.wait_s[hover]
        return t, np.repeat(pts, reps, axis=0)

    def expanded(self, grid: VoxelGrid, uav: UAVSpec, hold_s: float = np.inf):
        """The timed voxel sequence the conflict kernel reads.

        Returns ``(padded_vox, t_s, wp)``: one entry at take-off, one per arrival,
        one more at the end of each hover wait, and (``hold_s > 0``) a final entry
        ``hold_s`` after the arrival (``inf``: for good) for the time on station.
        ``wp[e]`` is the waypoint of entry ``e``. One jitted pass (:func:`_expand_kernel`):
        the resolution asks for it several times per candidate, and its dozen numpy
        calls on paths of tens of waypoints cost far more than the arithmetic.
        """
        arr = self.arrival_times_s(grid, uav)
        # the padding of reservations._padded_index (a one-voxel border)
        return _expand_kernel(self.vox, self.wait_s, arr, float(hold_s), int(grid.nx) + 2, int(grid.ny) + 2)

    @property
    def total_wait_s(self) -> float:
        return float(self.wait_s[: max(1, len(self.wait_s) - 1)].sum())


@njit
def _arrival_kernel(vox, wait_s, ready_s, ox, oy, oz, cell_m, ascent_mps, descent_mps, cruise_mps):
    """:meth:`TimedPath.arrival_times_s` (eq. 8-9 plus waits) in one pass, float64[n].

    The same operations in the same order as the numpy version (tests keep it as the
    reference and compare to the bit): waypoint centres ``o + (v + 0.5) cell``, each
    segment's time by the speed envelope of :func:`uavfire.flight_time.envelope_time_s`
    (``max(hypot(dx, dy) / cruise, climb / ascent, drop / descent)``), then
    ``arr[k] = arr[0] + cumsum(seg + wait)[k - 1]`` with the wait of the waypoint each
    segment leaves (none at the base: ``wait_s[0]`` is already in ``arr[0]``).
    """
    n = vox.shape[0]
    arr = np.empty(n)
    arr[0] = ready_s + wait_s[0]
    acc = 0.0
    for k in range(n - 1):
        x0 = ox + (np.float64(vox[k, 0]) + 0.5) * cell_m
        y0 = oy + (np.float64(vox[k, 1]) + 0.5) * cell_m
        z0 = oz + (np.float64(vox[k, 2]) + 0.5) * cell_m
        x1 = ox + (np.float64(vox[k + 1, 0]) + 0.5) * cell_m
        y1 = oy + (np.float64(vox[k + 1, 1]) + 0.5) * cell_m
        z1 = oz + (np.float64(vox[k + 1, 2]) + 0.5) * cell_m
        seg = envelope_time_s(x1 - x0, y1 - y0, z1 - z0, cruise_mps, ascent_mps, descent_mps, LEVEL_TOL_M)
        step = seg + (wait_s[k] if k > 0 else 0.0)
        acc = step if k == 0 else acc + step
        arr[k + 1] = arr[0] + acc
    return arr


@njit
def _expand_kernel(vox, wait_s, arr, hold_s, px, py):
    """:meth:`TimedPath.expanded`'s ``(padded_vox, t_s, wp)`` from the arrivals ``arr``: an entry
    per arrival, a second at the end of each inner waypoint's hover wait, and past
    ``hold_s > 0`` one at ``arr[-1] + hold_s``; padded indices on a grid of ``px`` x ``py``
    padded rows (a one-voxel border)."""
    n = vox.shape[0]
    m = n + (1 if hold_s > 0 else 0)
    for i in range(1, n - 1):
        if wait_s[i] > 0:
            m += 1
    wp = np.empty(m, np.int64)
    t = np.empty(m)
    e = 0
    for i in range(n):
        wp[e] = i
        t[e] = arr[i]
        e += 1
        if 0 < i < n - 1 and wait_s[i] > 0:
            wp[e] = i
            t[e] = arr[i] + wait_s[i]
            e += 1
    if hold_s > 0:
        wp[e] = n - 1
        t[e] = arr[n - 1] + hold_s
    pv = np.empty(m, np.int64)
    for e in range(m):
        i = wp[e]
        pv[e] = (vox[i, 0] + 1) + px * ((vox[i, 1] + 1) + py * (vox[i, 2] + 1))
    return pv, t, wp


@dataclass
class ResolveStats:
    """What conflict resolution did to one flight."""

    n_conflicts: int = 0
    n_waits: int = 0
    wait_s: float = 0.0
    n_shifts: int = 0
    shift_layers: int = 0
    rounds: int = 0
    log: list = field(default_factory=list)


def _first_index(wp: np.ndarray, w: int) -> int:
    """First expanded entry of waypoint ``w``."""
    return int(np.searchsorted(wp, w, side="left"))


def _try_wait(tp: TimedPath, grid, uav, res: Reservations, owner: int, seg: int, wp: np.ndarray,
              conflict, max_wait_s: float, max_iter: int = 64, j_min: int = 0, hold: float = np.inf):
    """Hover-wait candidate for a conflict on expanded segment ``seg``.

    Returns ``(TimedPath, j, d)`` or None. ``j`` is where the wait goes (the
    waypoint before the conflict first, earlier ones if hovering there is
    reserved), ``d`` its length.
    """
    if not np.isfinite(conflict.hi_s):
        return None  # a UAV on station for ever: no wait ends it
    i = int(wp[seg])
    is_wait = wp[seg + 1] == i
    n = len(tp.vox)
    # the wait must clear everything up to the arrival after the conflicting segment
    end_wp = min(i + 1, n - 1)
    j = i - 1 if (is_wait and i > 0) else i
    if i == n - 1:  # the hold on station conflicts: arrive later
        j = n - 2
    budget = max_wait_s - tp.total_wait_s
    while j >= j_min:
        # shift the conflicting segment until each interval it met ends by its voxel's window
        d = conflict.clear_s + EPS_S
        ok_j = False
        for _ in range(max_iter):
            if d > budget + 1e-9:
                return None
            w = tp.wait_s.copy()
            w[j] += d
            cand = TimedPath(tp.vox, w, tp.ready_s)
            pv, t, wp2 = cand.expanded(grid, uav, hold)
            k0 = _first_index(wp2, j)
            k1 = len(pv) - 1 if end_wp == n - 1 else _first_index(wp2, end_wp)
            c = res.first_conflict(pv, t, k0, k1, ignore=(owner, owner))
            if c is None:
                ok_j = True
                break
            if not np.isfinite(c.hi_s):
                break
            if wp2[c.segment] == j and wp2[c.segment + 1] == j:
                break  # hovering at j is reserved: wait earlier
            d += c.clear_s + EPS_S
        if ok_j:
            return cand, j, d
        j -= 1
    return None


@dataclass(frozen=True)
class Motion:
    """What makes a move of one flight legal: the move set and its exempt vertical columns.

    ``base`` / ``goal`` are the flight's first and last voxels; pure vertical moves are
    legal in the base's column up to ``takeoff_top_z`` (None: the whole column) and
    anywhere in the goal's column, unless the set allows them everywhere -- the rule
    of :func:`uavfire.planners.lattice.lattice_kernel`.
    """

    ms: MoveSet
    base: tuple
    goal: tuple
    takeoff_top_z: int | None = None

    @classmethod
    def of(cls, motion: MoveSet | None, path_vox, takeoff_top_z: int | None = None) -> "Motion":
        """The motion of a flight along ``path_vox`` (None: the 26 unit moves)."""
        v = np.asarray(path_vox, dtype=np.int64).reshape(-1, 3)
        ms = motion if motion is not None else move_set("grid26")
        return cls(ms, tuple(int(c) for c in v[0]), tuple(int(c) for c in v[-1]), takeoff_top_z)

    def move_id(self, d) -> int:
        """Index of move ``d`` in the set, -1 when it is not one of its moves."""
        return _move_index(self.ms).get(tuple(int(c) for c in d), -1)

    def legal(self, occ: np.ndarray, v, d) -> bool:
        """Whether move ``d`` from voxel ``v`` is legal: in the set, exempt if vertical, its sweep free."""
        if not any(d):  # hovering in place (a return's first waypoint repeats the station)
            return bool(occ[int(v[2]), int(v[1]), int(v[0])] == 0)
        m = self.move_id(d)
        if m < 0:
            return False
        if self.ms.vertical[m] and not self.ms.vertical_anywhere:
            x, y, z = (int(c) for c in v)
            top = np.inf if self.takeoff_top_z is None else self.takeoff_top_z
            in_goal = (x, y) == self.goal[:2]
            in_start = (x, y) == self.base[:2] and max(z, z + int(d[2])) <= top
            if not (in_goal or in_start):
                return False
        return self.ms.is_legal(occ, v, m)

    def path_legal(self, grid: VoxelGrid, vox: np.ndarray, lo: int = 0, hi: int | None = None) -> bool:
        """Waypoints ``lo..hi`` free and every move into, within and out of them legal (:meth:`legal`).

        One jitted pass (:func:`_path_legal_kernel`) over the set's flat tables
        (:func:`_legal_tables`): per waypoint and swept voxel in Python it was the
        resolution's largest cost after the ramps."""
        n = len(vox)
        hi = n - 1 if hi is None else hi
        lut, vert, sw_start, sw_off = _legal_tables(self.ms)
        top = _NO_TOP if self.takeoff_top_z is None else int(self.takeoff_top_z)
        return bool(_path_legal_kernel(grid.occ, np.ascontiguousarray(vox, np.int64), int(lo), int(hi), lut,
                                       int(self.ms.reach), int(self.ms.reach_z), vert, sw_start, sw_off,
                                       bool(self.ms.vertical_anywhere), int(self.base[0]), int(self.base[1]),
                                       int(self.goal[0]), int(self.goal[1]), top))


#: "no take-off top" for :func:`_path_legal_kernel` (any z is below it)
_NO_TOP = 1 << 62
#: :func:`_legal_tables` per move set (identity-keyed)
_LEGAL_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _legal_tables(ms: MoveSet):
    """``(lut, vertical, sweep_start, sweep_offsets)``: the move set as flat arrays for
    :func:`_path_legal_kernel`. ``lut[dz + reach_z, dy + reach, dx + reach]`` is the index of
    move ``(dx, dy, dz)`` (-1: not a move); move ``m`` sweeps ``sweep_offsets[sweep_start[m] :
    sweep_start[m + 1]]``."""
    got = _LEGAL_TABLES.get(ms)
    if got is None:
        r, rz = ms.reach, ms.reach_z
        lut = np.full((2 * rz + 1, 2 * r + 1, 2 * r + 1), -1, np.int64)
        for m, (dx, dy, dz) in enumerate(ms.moves):
            lut[dz + rz, dy + r, dx + r] = m
        sweeps = [np.asarray(sw, np.int64).reshape(-1, 3) for sw in ms.sweep]
        start = np.zeros(len(sweeps) + 1, np.int64)
        start[1:] = np.cumsum([len(sw) for sw in sweeps])
        off = np.ascontiguousarray(np.vstack(sweeps)) if sweeps else np.zeros((0, 3), np.int64)
        got = _LEGAL_TABLES[ms] = (lut, np.ascontiguousarray(ms.vertical, np.bool_), start, off)
    return got


@njit
def _path_legal_kernel(occ, vox, lo, hi, lut, reach, reach_z, vert, sw_start, sw_off, vert_anywhere, bx, by, gx, gy,
                       top):
    """:meth:`Motion.path_legal`: waypoints ``lo .. hi`` inside ``occ`` (z, y, x) and free, and every
    move from ``max(lo - 1, 0)`` to ``min(hi, n - 2)`` legal: a hover in place on a free voxel,
    or a move of the set (``lut``) whose swept voxels are inside and free and, if vertical
    (unless ``vert_anywhere``), in the goal's column ``(gx, gy)`` or the base's ``(bx, by)``
    with both ends at most ``top``."""
    nz, ny, nx = occ.shape
    n = vox.shape[0]
    for i in range(lo, hi + 1):
        x, y, z = vox[i, 0], vox[i, 1], vox[i, 2]
        if not (0 <= x < nx and 0 <= y < ny and 0 <= z < nz) or occ[z, y, x] != 0:
            return False
    for i in range(max(lo - 1, 0), min(hi, n - 2) + 1):
        x, y, z = vox[i, 0], vox[i, 1], vox[i, 2]
        dx, dy, dz = vox[i + 1, 0] - x, vox[i + 1, 1] - y, vox[i + 1, 2] - z
        if dx == 0 and dy == 0 and dz == 0:
            if not (0 <= x < nx and 0 <= y < ny and 0 <= z < nz) or occ[z, y, x] != 0:
                return False
            continue
        if abs(dx) > reach or abs(dy) > reach or abs(dz) > reach_z:
            return False
        m = lut[dz + reach_z, dy + reach, dx + reach]
        if m < 0:
            return False
        if vert[m] and not vert_anywhere:
            in_goal = x == gx and y == gy
            in_start = x == bx and y == by and max(z, z + dz) <= top
            if not (in_goal or in_start):
                return False
        for k in range(sw_start[m], sw_start[m + 1]):
            cx, cy, cz = x + sw_off[k, 0], y + sw_off[k, 1], z + sw_off[k, 2]
            if not (0 <= cx < nx and 0 <= cy < ny and 0 <= cz < nz) or occ[cz, cy, cx] != 0:
                return False
    return True


# per move set (keyed by identity; the set is kept alive beside its entry)
_MOVE_INDEX: dict = {}
_NO_VERTICAL: dict = {}
#: :func:`_ramp`'s answers per grid (identity-keyed), by (move set, yaw limit, ends, margin): the
#: resolution tries the same shifts of a path again after each wait or shift elsewhere (on a dual
#: RRT* run 1,752 distinct ramps of 3,006 searched); emptied past RAMP_MEMO entries
_RAMPS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
RAMP_MEMO = 1 << 14
#: :func:`_ramp_buffers`' pool per (vertical-free) move set, identity-keyed
_RAMP_BUFFERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _move_index(ms: MoveSet) -> dict:
    key = id(ms)
    if key not in _MOVE_INDEX:
        _MOVE_INDEX[key] = (ms, {tuple(int(c) for c in d): m for m, d in enumerate(ms.moves)})
    return _MOVE_INDEX[key][1]


def _no_vertical(ms: MoveSet) -> MoveSet:
    """The set without its pure vertical moves (a ramp must not climb vertically)."""
    key = id(ms)
    if key not in _NO_VERTICAL:
        keep = ~ms.vertical
        sub = dataclasses.replace(ms, moves=ms.moves[keep], cells=ms.cells[keep], vertical=ms.vertical[keep],
                                  sweep=tuple(sw for sw, k in zip(ms.sweep, keep) if k))
        _NO_VERTICAL[key] = (ms, sub)
    return _NO_VERTICAL[key][1]


def _ramp(grid: VoxelGrid, ms: MoveSet, uav: UAVSpec, a, b, margin: int):
    """Shortest legal lattice path from voxel ``a`` to ``b`` without vertical moves, or None.

    Searched on the box around both ends widened by ``margin`` cells (outside it
    counts as blocked, so the result is legal on the whole grid); :func:`_shifted` asks
    only for ends about a ramp's run apart, so it costs little however large the city is.
    """
    a = np.asarray(a, np.int64)
    b = np.asarray(b, np.int64)
    memo = _RAMPS.setdefault(grid, {})
    key = (id(ms), uav.max_yaw_deg, tuple(a.tolist()), tuple(b.tolist()), int(margin))
    if key in memo:
        return memo[key][1]
    if len(memo) >= RAMP_MEMO:
        memo.clear()
    path = _search_ramp(grid, ms, uav, a, b, margin)
    if path is not None:
        path.flags.writeable = False  # shared by the memo; callers stack it into new arrays
    memo[key] = (ms, path)  # the move set held, so its id is not reused while the entry lives
    return path


def _search_ramp(grid: VoxelGrid, ms: MoveSet, uav: UAVSpec, a: np.ndarray, b: np.ndarray, margin: int):
    """:func:`_ramp`'s search (not memoised), on the box's tables (:meth:`LatticeTables.box`)
    with this move set's pooled buffers (:func:`_ramp_buffers`)."""
    # in Python ints: on arrays of three the numpy calls cost more than the arithmetic
    a, b = a.tolist(), b.tolist()
    size = (grid.nx, grid.ny, grid.nz)
    lo = [max(min(a[k], b[k]) - margin, 0) for k in range(3)]
    hi = [min(max(a[k], b[k]) + margin, size[k] - 1) for k in range(3)]
    # both ends inside the box and free (the box grid's is_free: the box holds every end inside the grid)
    for v in (a, b):
        if not all(lo[k] <= v[k] <= hi[k] for k in range(3)) or grid.occ[v[2], v[1], v[0]] != FREE:
            return None
    tables = LatticeTables.box(grid, _no_vertical(ms), lo, hi)
    # the ramp keeps the yaw limit inside itself (eq. 14); its junctions are checked by the caller
    code, _exp, _d, _cost, path = lattice_search(tables, _ramp_buffers(tables), tuple(a[k] - lo[k] for k in range(3)),
                                                 tuple(b[k] - lo[k] for k in range(3)), uav,
                                                 max_yaw_deg=uav.max_yaw_deg)
    if code != KernelCode.OK:
        return None
    path += np.array(lo, np.int64)  # the traced path is this call's own array
    return path


def _ramp_buffers(tables: LatticeTables):
    """Search buffers for a ramp box's ``tables``: one pool per move set, for every box of at most
    its nodes (:func:`~uavfire.planners.lattice.lattice_buffers` with ``n_nodes``), remade twice
    as large when a box needs more, so memory stays that of the largest box. A pool per
    box cost a fresh heap, state words and scratch per ramp (0.57 s of heaps alone in a
    seed's profile); the search is the same on any pool (stale words are another
    generation's, the heap is emptied after each query and a larger one only grows later
    or never)."""
    buf = _RAMP_BUFFERS.get(tables.ms)
    if buf is None or buf.n < tables.n_nodes:
        n = max(tables.n_nodes, 2 * buf.n if buf is not None else 1 << 14)
        buf = _RAMP_BUFFERS[tables.ms] = None  # drop the old pool before allocating the new one
        buf = _RAMP_BUFFERS[tables.ms] = lattice_buffers(tables, n)
    return buf


def _shifted(tp: TimedPath, a: int, b: int, m: int, grid: VoxelGrid | None = None, motion: Motion | None = None,
             uav: UAVSpec | None = None):
    """The path with waypoints ``a..b`` moved ``m`` layers (sign = direction), or None.

    With vertical moves allowed anywhere (or no ``motion``): climb (or descend)
    vertically at ``a - 1``, fly the stretch shifted, return vertically at ``b``.
    Otherwise ramp (module docstring) from the latest waypoint ``p < a`` at least
    ``|m| / tan(steepest climb)`` cells from ``v[a]`` horizontally to the shifted
    ``v[a]``, and from the shifted ``v[b]`` to the first such waypoint ``q > b``;
    the waypoints strictly between ``p`` and ``a`` and between ``b`` and ``q`` are
    replaced (with their waits; the caller re-checks the whole changed part). A
    stretch whose ``p`` or ``q`` lies farther than ``run`` and one move (the end of a
    chord) is not shifted (None): its ramp would be a search across the chord's whole
    box. (A stretch holding a chord the caller does not pass: :func:`_try_shifts`.)
    Returns ``(TimedPath, index of the last changed waypoint)``, None when a ramp
    cannot be found.
    """
    v = tp.vox
    up = np.array([0, 0, 1 if m > 0 else -1], np.int64)
    k = abs(m)
    stretch = v[a : b + 1] + k * up
    if motion is None or motion.ms.vertical_anywhere:
        climb = v[a - 1] + np.arange(1, k + 1)[:, None] * up
        back = v[b] + np.arange(k - 1, -1, -1)[:, None] * up
        vox = np.vstack([v[:a], climb, stretch, back, v[b + 1 :]])
        w = np.concatenate([tp.wait_s[:a], np.zeros(k), tp.wait_s[a : b + 1], np.zeros(k), tp.wait_s[b + 1 :]])
        # the returned waypoint v[b] (last of `back`) keeps no wait: the stretch's waits moved up
        return TimedPath(vox, w, tp.ready_s), a + k + (b - a + 1) + k - 1
    n = len(v)
    run = k / math.tan(math.radians(max(motion.ms.steepest_deg, 1e-6)))  # horizontal cells a k-layer ramp needs
    far = np.flatnonzero(np.hypot(*(v[:a, :2] - v[a, :2]).T) >= run - 1e-9)
    p = int(far[-1]) if len(far) else 0
    far = np.flatnonzero(np.hypot(*(v[b + 1 :, :2] - v[b, :2]).T) >= run - 1e-9)
    q = b + 1 + int(far[0]) if len(far) else n - 1
    # A ramp is local: on a lattice path its far end is less than one move's horizontal part
    # beyond `run` (every later waypoint is nearer than `run`). Farther, the waypoint ends a chord
    # (RRT*'s continuous paths): the ramp would replace the whole chord by a lattice search across
    # its box (12 s on a 1 km return chord into the take-off shaft, which it cannot reach without
    # vertical moves), so such a stretch is not shifted; its conflicts are waited out
    step_h = math.hypot(motion.ms.reach, motion.ms.reach) + 1e-9
    if math.dist(v[p, :2], v[a, :2]) > run + step_h or math.dist(v[q, :2], v[b, :2]) > run + step_h:
        return None
    margin = int(math.ceil(run)) + 2
    r1 = _ramp(grid, motion.ms, uav, v[p], stretch[0], margin)
    r2 = _ramp(grid, motion.ms, uav, stretch[-1], v[q], margin) if r1 is not None else None
    if r2 is None or len(r1) < 2 or len(r2) < 2:
        return None  # no ramp, or the shifted stretch would touch the route it leaves (no shift at all)
    vox = np.vstack([v[: p + 1], r1[1:-1], stretch, r2[1:-1], v[q:]])
    w = np.concatenate([tp.wait_s[: p + 1], np.zeros(len(r1) - 2), tp.wait_s[a : b + 1], np.zeros(len(r2) - 2),
                        tp.wait_s[q:]])
    return TimedPath(vox, w, tp.ready_s), p + (len(r1) - 2) + (b - a + 1) + (len(r2) - 2)


def _lattice_steps(motion: Motion, v: np.ndarray, a: int, b: int) -> bool:
    """Whether every step between waypoints ``a .. b`` is a hover in place or a move of ``motion``'s set."""
    for i in range(a, b):
        d = v[i + 1] - v[i]
        if d.any() and motion.move_id(d) < 0:
            return False
    return True


def _try_shifts(tp: TimedPath, grid, uav, res: Reservations, owner: int, seg: int, wp: np.ndarray,
                pv: np.ndarray, t: np.ndarray, max_layers: int, motion: "Motion", max_stretch: int = 64,
                hold: float = np.inf):
    """Altitude-shift candidates for a conflict on expanded segment ``seg``."""
    n = len(tp.vox)
    i = int(wp[seg])
    if i >= n - 1 or max_layers < 1:
        return []  # the goal itself cannot move
    # stretch: the conflicting segment and the conflicting ones right after it
    a, b = i, min(i + 1, n - 2)
    e = seg + 1
    while b < n - 2 and b - a < max_stretch and e < len(pv) - 2:
        c = res.first_conflict(pv, t, e, e + 1, ignore=(owner, owner))
        if c is None:
            break
        b = min(int(wp[e + 1]), n - 2)
        e += 1
    a = max(a, 1)
    if a > b or not _lattice_steps(motion, tp.vox, a, b):
        # a step of the stretch is a chord (an any-angle planner's path, RRT*): shifted by any
        # number of layers it is still no move of the set, so the legality check below refuses
        # every candidate; their ramp searches, across the km-long box of a chord's far end, were
        # the resolution's largest cost on RRT* flights from the grid origin
        return []
    out = []
    for k in range(1, max_layers + 1):
        for sign in (1, -1):
            shifted = _shifted(tp, a, b, sign * k, grid, motion, uav)
            if shifted is None:
                continue
            cand, after = shifted
            first = _first_changed(tp.vox, cand.vox)
            if not motion.path_legal(grid, cand.vox, first, after):
                continue
            if motion.ms.name == "pitch_limited" and not _turns_ok(grid, cand.vox, first, after, uav):
                continue  # a shift whose ramps turn sharper than the yaw limit is not flyable
            pv2, t2, wp2 = cand.expanded(grid, uav, hold)
            k0 = _first_index(wp2, max(first - 1, 0))
            k1 = min(_first_index(wp2, after + 1), len(pv2) - 1)
            if res.first_conflict(pv2, t2, k0, k1, ignore=(owner, owner)) is None:
                out.append((cand, sign * k))
        if out:
            break  # a larger shift than the smallest working one only costs more
    return out


def _turns_ok(grid: VoxelGrid, vox: np.ndarray, first: int, after: int, uav: UAVSpec) -> bool:
    """Whether every turn around the changed waypoints ``first .. after`` keeps the yaw limit (eq. 14)."""
    lo = max(first - 2, 0)
    hi = min(after + 3, len(vox))
    return max_yaw_deg(grid.voxel_to_world(vox[lo:hi])) <= uav.max_yaw_deg + 1e-9


def _first_changed(old: np.ndarray, new: np.ndarray) -> int:
    """First waypoint index where two paths differ."""
    n = min(len(old), len(new))
    diff = np.flatnonzero(np.any(old[:n] != new[:n], axis=1))
    return int(diff[0]) if len(diff) else n


def resolve_conflicts(grid: VoxelGrid, uav: UAVSpec, res: Reservations, owner: int, path_vox, ready_s: float,
                      max_rounds: int = 200, max_shift_layers: int = 3, max_wait_s: float = 600.0,
                      motion: MoveSet | None = None, takeoff_top_z: int | None = None, hold_s: float = np.inf,
                      airborne: bool = False):
    """Make one flight conflict-free against ``res`` (the paper's section 4.3).

    Parameters
    ----------
    grid, uav : VoxelGrid, UAVSpec
    res : Reservations
        Flights planned before this one (this ``owner``'s own intervals are ignored).
    owner : int
    path_vox : array (n, 3)
        The planner's grid path from the base to the goal.
    ready_s : float
        Launch time.
    max_rounds, max_shift_layers, max_wait_s
        Limits (:class:`~uavfire.fleet.config.FleetConfig`).
    motion : MoveSet, optional
        The legal moves (None: the 26 unit moves); every move of the result is one
        of them (altitude shifts ramp within the pitch limit, eq. 13).
    takeoff_top_z : int, optional
        Top layer of the take-off column (vertical moves above the base end there).
    hold_s : float
        How long the flight stays at its last waypoint (on station) and must be
        conflict-free there: ``inf`` for good, ``fleet.on_station_s`` when its return
        is planned next, 0 for a return (it lands).
    airborne : bool
        A return flight (:mod:`uavfire.fleet.returns`): it starts in the air, so no
        wait goes on its first waypoint (that would be a ground hold, unreserved).

    Returns
    -------
    tp : TimedPath
        The resolved flight (the last attempt if not ok).
    stats : ResolveStats
    ok : bool
    message : str
        Why not, when ``ok`` is False.
    """
    tp = TimedPath(path_vox, np.zeros(len(path_vox)), float(ready_s))
    mo = Motion.of(motion, tp.vox, takeoff_top_z)
    hold = float(hold_s)
    st = ResolveStats()
    for rnd in range(max_rounds):
        st.rounds = rnd + 1
        pv, t, wp = tp.expanded(grid, uav, hold)
        c = res.first_conflict(pv, t, ignore=(owner, owner))
        if c is None:
            st.wait_s = tp.total_wait_s
            return tp, st, True, ""
        wait = _try_wait(tp, grid, uav, res, owner, c.segment, wp, c, max_wait_s, j_min=int(airborne), hold=hold)
        shifts = _try_shifts(tp, grid, uav, res, owner, c.segment, wp, pv, t, max_shift_layers, mo, hold=hold)
        cands = []
        if wait is not None:
            cands.append((wait[0].arrival_times_s(grid, uav)[-1], 0, "wait", wait))
        for cand, m in shifts:
            cands.append((cand.arrival_times_s(grid, uav)[-1], 1, "shift", (cand, m)))
        if not cands:
            st.wait_s = tp.total_wait_s
            where = tuple(int(x) for x in tp.vox[wp[c.segment]])
            reason = "it hovers on station for ever" if not np.isfinite(c.hi_s) else \
                f"its window ends at {c.hi_s:.1f} s and waiting would exceed fleet.max_wait_s={max_wait_s}"
            return tp, st, False, (
                f"unresolvable conflict with flight {c.owner} near voxel {where} at t={t[c.segment]:.1f} s: "
                f"{reason}, and no altitude shift of up to fleet.max_shift_layers={max_shift_layers} layers is free"
            )
        cands.sort(key=lambda x: (x[0], x[1]))
        _, _, kind, payload = cands[0]
        st.n_conflicts += 1
        if kind == "wait":
            tp, j, d = payload
            st.n_waits += 1
            st.log.append(("wait", j, d))
        else:
            tp, m = payload
            st.n_shifts += 1
            st.shift_layers += abs(m)
            st.log.append(("shift", m))
    st.wait_s = tp.total_wait_s
    return tp, st, False, f"conflicts remain after fleet.max_rounds={max_rounds} resolution rounds"
