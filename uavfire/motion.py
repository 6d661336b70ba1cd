"""The motion model: which straight moves a UAV may fly between voxel centres.

Two move sets, named in config (``motion.model``):

``pitch_limited`` (the default for city missions)
    Generated from the pitch limit of eq. 13 and a reach ``R`` (cells): every
    primitive offset ``(dx, dy, dz)`` (components without a common divisor) with
    ``max(|dx|, |dy|, |dz|) <= R`` whose flight-path angle
    ``atan(|dz| / hypot(dx, dy))`` is within ``uav.max_pitch_deg``. Level moves
    have angle 0 and are all in. At 30 deg and ``R = 2`` that is 16 level moves
    (8 unit, 8 knight-like) and 32 climbs/descents of one layer over two cells,
    (2,0,1), (2,1,1), (2,2,1) and their mirrors (26.6, 24.1, 19.5 deg). Pure vertical
    moves ``(0, 0, +-1)`` are in the set but flagged: by default they are legal only
    in the take-off column above the start and in the final column below or above
    the goal (exempt from eq. 13, reported apart); ``vertical: anywhere`` models a
    multirotor's hover-climb anywhere.
``grid26``
    The 26 unit moves (no corner cutting), the rule under which the MovingAI voxel
    benchmarks state their optimal lengths. Its moves climb at 35-45 deg, so it
    breaks eq. 13 and is kept for validation only.

A move is legal when every voxel its segment sweeps is free: the conservative
supercover of the segment between the two voxel centres, i.e. every voxel whose
closed cube the segment touches, edges and corners included. For a unit move that
is exactly the box of the no-corner-cutting rule. On a grid inflated by ``D_min``
(eq. 12, with the cube-to-cube distance, see :func:`uavfire.grid.inflate`) every
point of a legal segment keeps the clearance, not only its end points.

Kernels get a move set as flat arrays (:meth:`MoveSet.kernel_tables`): for each
move its padded flat offset, length in cells, components, vertical flag, and the
bits it needs free in a ``(2R+1) x (2R+1) x (2Rz+1)`` block around the source,
read once per expansion.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from functools import lru_cache
from math import gcd

import numpy as np

from uavfire.errors import ConfigError, check, check_int, check_range

MODELS = ("pitch_limited", "grid26")
VERTICAL_MODES = ("columns", "anywhere")
#: Largest reach accepted (cells): at 30 deg R = 3 gives 138 moves (R = 4 would give 258).
MAX_REACH = 3
#: Largest move set a kernel accepts: move ids are stored per voxel as uint8 (255 = none).
MAX_MOVES = 254
#: Tolerance on the pitch limit (degrees), so that a move exactly at the limit is in.
PITCH_TOL_DEG = 1e-9


def pitch_deg(d) -> float:
    """Flight-path angle of offset ``d`` in degrees (90 for a pure vertical move)."""
    dx, dy, dz = (float(c) for c in d)
    return math.degrees(math.atan2(abs(dz), math.hypot(dx, dy)))


def supercover(d) -> np.ndarray:
    """Voxels whose closed cube meets the segment from the centre of voxel 0 to that of ``d``.

    Parameters
    ----------
    d : sequence of 3 int
        The move ``(dx, dy, dz)``.

    Returns
    -------
    ndarray of int64, shape (k, 3)
        Offsets of the swept voxels, the source ``(0, 0, 0)`` excluded, the target
        included, in a fixed (lexicographic) order.

    Notes
    -----
    Voxel ``c`` is the closed cube ``[c - 1/2, c + 1/2]`` (cell units, centres on
    integers). The segment ``t d, t in [0, 1]`` meets it when the three slabs'
    parameter intervals overlap; touching counts (conservative: a corner shared by
    four cubes blocks the move if any of them is occupied).
    """
    d = np.asarray(d, dtype=np.int64)
    lo = np.minimum(d, 0) - 1
    hi = np.maximum(d, 0) + 1
    eps = 1e-12
    # every cube of the bounding box at once, in lexicographic (x, y, z) order: the move set
    # sweeps some 50 moves per process, and a loop per cube was 85 ms of the cold start
    axes = [np.arange(lo[k], hi[k] + 1) for k in range(3)]
    c = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    a, b = c - 0.5, c + 0.5
    t0 = np.zeros(len(c))
    t1 = np.ones(len(c))
    hit = np.any(c != 0, axis=1)  # the source is not swept
    for k in range(3):
        if d[k] == 0:  # the segment stays in the plane x_k = 0: the slab must contain it
            hit &= (a[:, k] - eps <= 0.0) & (0.0 <= b[:, k] + eps)
            continue
        u, v = a[:, k] / d[k], b[:, k] / d[k]
        t0 = np.maximum(t0, np.minimum(u, v))
        t1 = np.minimum(t1, np.maximum(u, v))
    hit &= t0 <= t1 + eps
    return np.ascontiguousarray(c[hit], dtype=np.int64).reshape(-1, 3)


def _grid26_moves() -> np.ndarray:
    """The 26 unit moves, axis moves first, then 2-axis, then 3-axis (the A* tie order)."""
    d = [(dx, dy, dz) for dz in (-1, 0, 1) for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    d = [m for m in d if m != (0, 0, 0)]
    d.sort(key=lambda m: sum(abs(c) for c in m))
    return np.array(d, dtype=np.int64)


def _pitch_limited_moves(max_pitch_deg: float, reach: int) -> np.ndarray:
    """Primitive offsets within ``reach`` whose pitch is within the limit, plus (0, 0, +-1).

    Ordered by length, then lexicographically (a fixed tie order for the kernels).
    """
    out = []
    r = range(-reach, reach + 1)
    for dz in r:
        for dy in r:
            for dx in r:
                if (dx, dy, dz) == (0, 0, 0) or gcd(gcd(abs(dx), abs(dy)), abs(dz)) != 1:
                    continue
                if dx == 0 and dy == 0:
                    if abs(dz) == 1:
                        out.append((dx, dy, dz))  # vertical: legal only where exempt
                    continue
                if pitch_deg((dx, dy, dz)) <= max_pitch_deg + PITCH_TOL_DEG:
                    out.append((dx, dy, dz))
    out.sort(key=lambda m: (m[0] ** 2 + m[1] ** 2 + m[2] ** 2, m))
    return np.asarray(out, dtype=np.int64).reshape(-1, 3)


#: :meth:`MoveSet.required_words` per move set (identity-hashed, eq=False)
_REQUIRED_WORDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class MoveSet:
    """A motion model's legal moves and what each one sweeps.

    Attributes
    ----------
    name : str
        ``pitch_limited`` or ``grid26``.
    moves : ndarray of int64, shape (m, 3)
        ``(dx, dy, dz)`` per move.
    cells : ndarray of float64, shape (m,)
        Length of each move in cells (``cell_m`` times this is eq. 6's segment length).
    vertical : ndarray of bool, shape (m,)
        Pure vertical moves (legal only in exempt columns unless ``vertical_anywhere``).
    sweep : list of ndarray
        Per move, the swept voxel offsets (:func:`supercover`).
    reach, reach_z : int
        Largest horizontal and vertical component (the block half-extents).
    max_pitch_deg : float
        The limit the set was built for (90 for ``grid26``, which has no limit).
    steepest_deg : float
        The steepest non-vertical move of the set (the heuristics' slope bound).
    vertical_anywhere : bool
        Hover-climb anywhere (``vertical: anywhere``).
    """

    name: str
    moves: np.ndarray
    cells: np.ndarray
    vertical: np.ndarray
    sweep: tuple
    reach: int
    reach_z: int
    max_pitch_deg: float
    steepest_deg: float
    vertical_anywhere: bool = False

    @property
    def n(self) -> int:
        return len(self.moves)

    @property
    def block_shape(self) -> tuple[int, int, int]:
        """``(bz, by, bx)`` of the block read around a source voxel."""
        return (2 * self.reach_z + 1, 2 * self.reach + 1, 2 * self.reach + 1)

    def block_bit(self, d) -> int:
        """Bit number of block voxel at offset ``d`` from the source."""
        bz, by, bx = self.block_shape
        dx, dy, dz = (int(c) for c in d)
        return (dx + self.reach) + bx * ((dy + self.reach) + by * (dz + self.reach_z))

    @property
    def n_words(self) -> int:
        bz, by, bx = self.block_shape
        return (bz * by * bx + 63) // 64

    def required_words(self) -> np.ndarray:
        """``uint64[m, words]``: the block bits each move needs free (read-only, worked out
        once per move set: altitude-shift ramps build a lattice search per ramp)."""
        req = _REQUIRED_WORDS.get(self)
        if req is None:
            req = np.zeros((self.n, self.n_words), dtype=np.uint64)
            for m, sw in enumerate(self.sweep):
                for d in sw:
                    b = self.block_bit(d)
                    req[m, b // 64] |= np.uint64(1) << np.uint64(b % 64)
            req.flags.writeable = False
            _REQUIRED_WORDS[self] = req
        return req

    def block_offsets(self, px: int, py: int) -> np.ndarray:
        """Padded flat offset of every block bit (int64, bit order)."""
        bz, by, bx = self.block_shape
        out = np.empty(bz * by * bx, dtype=np.int64)
        for z in range(bz):
            for y in range(by):
                for x in range(bx):
                    dx, dy, dz = x - self.reach, y - self.reach, z - self.reach_z
                    out[x + bx * (y + by * z)] = dx + px * (dy + py * dz)
        return out

    def flat_offsets(self, px: int, py: int) -> np.ndarray:
        """Padded flat offset of every move (int64)."""
        m = self.moves
        return (m[:, 0] + px * (m[:, 1] + py * m[:, 2])).astype(np.int64)

    @property
    def pad(self) -> int:
        """Border width a padded grid needs so that no move or block read leaves it."""
        return max(self.reach, self.reach_z)

    def is_legal(self, occ: np.ndarray, v, m: int) -> bool:
        """Plain-Python legality of move ``m`` from voxel ``v`` on ``occ`` (z, y, x).

        Out of the grid counts as blocked. Vertical exemptions are the caller's.
        """
        nz, ny, nx = occ.shape
        x, y, z = (int(c) for c in v)
        for dx, dy, dz in self.sweep[m]:
            cx, cy, cz = x + dx, y + dy, z + dz
            if not (0 <= cx < nx and 0 <= cy < ny and 0 <= cz < nz) or occ[cz, cy, cx] != 0:
                return False
        return True


@lru_cache(maxsize=32)
def move_set(model: str = "pitch_limited", max_pitch_deg: float = 30.0, reach: int = 2,
             vertical: str = "columns") -> MoveSet:
    """The move set of a motion model (cached: it is immutable).

    Parameters
    ----------
    model : {"pitch_limited", "grid26"}
    max_pitch_deg : float
        eq. 13's limit, in (0, 90).
    reach : int
        Largest component of a primitive move, 1 to :data:`MAX_REACH`.
    vertical : {"columns", "anywhere"}
        Where pure vertical moves are legal.

    Raises
    ------
    ConfigError
        Naming ``motion.model``, ``uav.max_pitch_deg``, ``motion.reach`` or
        ``motion.vertical``; also when the set would exceed :data:`MAX_MOVES`.
    """
    check(model in MODELS, "motion.model", model, f"allowed: {', '.join(MODELS)}")
    check(vertical in VERTICAL_MODES, "motion.vertical", vertical, f"allowed: {', '.join(VERTICAL_MODES)}")
    if model == "grid26":
        moves = _grid26_moves()
        limit = 90.0
        anywhere = True
    else:
        check_range("uav.max_pitch_deg", max_pitch_deg, 0.0, 90.0, lo_open=True, hi_open=True)
        check_int("motion.reach", reach, 1, MAX_REACH)
        moves = _pitch_limited_moves(float(max_pitch_deg), int(reach))
        limit = float(max_pitch_deg)
        anywhere = vertical == "anywhere"
    if len(moves) > MAX_MOVES:
        raise ConfigError(f"motion.reach={reach!r} is not allowed; it gives {len(moves)} moves at "
                          f"uav.max_pitch_deg={max_pitch_deg!r}, more than the cap of {MAX_MOVES}")
    vert = (moves[:, 0] == 0) & (moves[:, 1] == 0)
    slopes = [pitch_deg(d) for d, v in zip(moves, vert) if not v]
    return MoveSet(
        name=model,
        moves=moves,
        cells=np.sqrt((moves.astype(np.float64) ** 2).sum(axis=1)),
        vertical=vert if model != "grid26" else np.zeros(len(moves), dtype=bool),
        sweep=tuple(supercover(d) for d in moves),
        reach=int(np.abs(moves[:, :2]).max()),
        reach_z=int(np.abs(moves[:, 2]).max()),
        max_pitch_deg=limit,
        steepest_deg=max(slopes) if slopes else 0.0,
        vertical_anywhere=anywhere,
    )


@dataclass
class MotionConfig:
    """``motion.*``: the motion model of the flights (module docstring).

    ``model: auto`` resolves to ``pitch_limited`` on a city and ``grid26`` on a
    MovingAI map (whose optimal lengths assume the 26 unit moves).
    """

    #: ``auto``, ``pitch_limited`` or ``grid26``
    model: str = "auto"
    #: largest component of a primitive move (cells), 1 to MAX_REACH
    reach: int = 2
    #: ``columns`` (vertical only in the take-off and final columns) or ``anywhere``
    vertical: str = "columns"

    def __post_init__(self):
        check(self.model in ("auto",) + MODELS, "motion.model", self.model, f"allowed: auto, {', '.join(MODELS)}")
        check_int("motion.reach", self.reach, 1, MAX_REACH)
        check(self.vertical in VERTICAL_MODES, "motion.vertical", self.vertical, f"allowed: {', '.join(VERTICAL_MODES)}")

    def move_set(self, max_pitch_deg: float, on_city: bool = True) -> MoveSet:
        """The move set this config names for a UAV with pitch limit ``max_pitch_deg``."""
        model = self.model if self.model != "auto" else ("pitch_limited" if on_city else "grid26")
        return move_set(model, float(max_pitch_deg), int(self.reach), self.vertical)
