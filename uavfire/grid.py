"""The voxel grid: flat occupancy, neighbour offsets and step costs, the move rule.

Conventions (docs/model.md "Grid and moves"): x east, y north, z up; occupancy of shape
``(nz, ny, nx)``, C-ordered ``uint8``; 0 = free, 1 = building, 2 = no-fly zone or
outside the altitude band. Voxel ``(x, y, z)`` has its centre at
``origin_m + (x + 0.5, y + 0.5, z + 0.5) * cell_m``: the paper (section 2.2) uses
cell centres as waypoints.

Kernels never see a :class:`VoxelGrid`. They receive a :class:`PaddedGrid`'s flat
arrays: the occupancy with a one-voxel blocked border (so a neighbour read never
leaves the array and needs no bounds branch), the 26 flat offsets, step lengths in
cells, and for every move the bit mask of the 3x3x3 block that must be free.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from uavfire._numba import njit

FREE = 0
BUILDING = 1
NO_FLY = 2


#: log2 of the edge (voxels) of a coarse block of :attr:`VoxelGrid.dirty_blocks`
BLOCK_SHIFT = 2
#: bits of :attr:`VoxelGrid.dirty_blocks`: the block holds a non-free voxel / a building voxel
DIRTY_NONFREE = 1
DIRTY_BUILDING = 2


SQRT2 = float(np.sqrt(2.0))
SQRT3 = float(np.sqrt(3.0))


def _moves() -> np.ndarray:
    """The 26 unit moves ``(dx, dy, dz)``, axis moves first, then 2-axis, then 3-axis."""
    d = [(dx, dy, dz) for dz in (-1, 0, 1) for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    d = [m for m in d if m != (0, 0, 0)]
    d.sort(key=lambda m: sum(abs(c) for c in m))
    return np.array(d, dtype=np.int64)


#: The 26 moves of the 3D neighbourhood, shape (26, 3), columns (dx, dy, dz).
MOVES = _moves()
#: Length of each move in cells: 1, sqrt(2) or sqrt(3).
MOVE_CELLS = np.sqrt((MOVES**2).sum(axis=1)).astype(np.float64)


def block_bit(dx: int, dy: int, dz: int) -> int:
    """Bit of voxel ``(dx, dy, dz)`` (each in -1..1) in a 27-bit 3x3x3 block mask."""
    return 1 << ((dx + 1) + 3 * (dy + 1) + 9 * (dz + 1))


def _required_masks() -> np.ndarray:
    """For each move, the block bits that must be free (no corner cutting).

    A move spanning ``k`` axes crosses the axis-aligned box of ``2**k`` voxels
    between source and target; every voxel of that box other than the source must
    be free. This is the rule under which the MovingAI voxel benchmarks state their
    optimal lengths (and the 2D octile rule when ``nz == 1``).
    """
    masks = np.zeros(len(MOVES), dtype=np.int64)
    for m, (dx, dy, dz) in enumerate(MOVES):
        bits = 0
        for ex in {0, dx}:
            for ey in {0, dy}:
                for ez in {0, dz}:
                    if (ex, ey, ez) != (0, 0, 0):
                        bits |= block_bit(ex, ey, ez)
        masks[m] = bits
    return masks


#: Required-free block bits per move, aligned with :data:`MOVES`.
MOVE_REQUIRED = _required_masks()


@dataclass(frozen=True)
class PaddedGrid:
    """Flat arrays a kernel needs, with a one-voxel blocked border.

    Attributes
    ----------
    occ : ndarray of uint8, shape (pz * py * px,)
        Occupancy with border value :data:`NO_FLY`.
    px, py, pz : int
        Padded extents (``nx + 2`` and so on).
    offsets : ndarray of int64, shape (26,)
        Flat index offset of each move in :data:`MOVES`.
    block_offsets : ndarray of int64, shape (27,)
        Flat offset of block bit ``b`` (see :func:`block_bit`), to build a mask.
    offsets_u, block_offsets_u : ndarray of uint64
        The same offsets in two's complement, for kernels that index with
        unsigned integers (no wraparound branch per read).
    """

    occ: np.ndarray
    px: int
    py: int
    pz: int
    offsets: np.ndarray
    block_offsets: np.ndarray
    #: border width (1 for the 26 unit moves; a move set of reach R needs R)
    pad: int = 1

    @property
    def offsets_u(self) -> np.ndarray:
        return self.offsets.view(np.uint64)

    @property
    def block_offsets_u(self) -> np.ndarray:
        return self.block_offsets.view(np.uint64)

    def index(self, v) -> int:
        """Padded flat index of unpadded voxel ``v = (x, y, z)``."""
        x, y, z = (int(c) + self.pad for c in v)
        return x + self.px * (y + self.py * z)

    def unravel(self, idx: np.ndarray) -> np.ndarray:
        """Unpadded ``(n, 3)`` voxel coordinates of padded flat indices."""
        idx = np.asarray(idx, dtype=np.int64)
        x = idx % self.px
        r = idx // self.px
        y = r % self.py
        z = r // self.py
        return np.stack([x - self.pad, y - self.pad, z - self.pad], axis=-1)


@dataclass(frozen=True, eq=False)
class VoxelGrid:
    """A 3D occupancy grid of cubic cells.

    Parameters
    ----------
    occ : ndarray of uint8, shape (nz, ny, nx)
        0 free, 1 building, 2 no-fly / outside the altitude band.
    cell_m : float
        Cell edge in metres (the paper uses 5 m).
    origin_m : tuple of float
        World coordinates of the lower corner of voxel (0, 0, 0).
    """

    occ: np.ndarray
    cell_m: float = 5.0
    origin_m: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        occ = np.asarray(self.occ)
        if occ.ndim != 3:
            raise ValueError(f"occ must have 3 dimensions (nz, ny, nx); got shape {occ.shape}")
        if min(occ.shape) < 1:
            raise ValueError(f"occ must be non-empty in every dimension; got shape {occ.shape}")
        if not (np.isfinite(self.cell_m) and self.cell_m > 0):
            raise ValueError(f"cell_m must be a positive number of metres; got {self.cell_m!r}")
        occ = np.ascontiguousarray(occ, dtype=np.uint8)
        if occ.size and occ.max() > NO_FLY:
            raise ValueError(f"occ values must be 0 (free), 1 (building) or 2 (no-fly); got {int(occ.max())}")
        object.__setattr__(self, "occ", occ)
        object.__setattr__(self, "origin_m", tuple(float(c) for c in self.origin_m))

    # -- shape ---------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int, int]:
        """``(nz, ny, nx)``."""
        return self.occ.shape

    @property
    def nx(self) -> int:
        return self.occ.shape[2]

    @property
    def ny(self) -> int:
        return self.occ.shape[1]

    @property
    def nz(self) -> int:
        return self.occ.shape[0]

    def in_bounds(self, v) -> bool:
        """Whether voxel ``v = (x, y, z)`` lies inside the grid."""
        x, y, z = v
        return 0 <= x < self.nx and 0 <= y < self.ny and 0 <= z < self.nz

    def is_free(self, v) -> bool:
        """Whether voxel ``v`` lies inside the grid and is free."""
        return self.in_bounds(v) and self.occ[v[2], v[1], v[0]] == FREE

    # -- world <-> voxel -------------------------------------------------------
    def voxel_to_world(self, v) -> np.ndarray:
        """World coordinates (metres) of voxel centres; ``v`` is (3,) or (n, 3)."""
        v = np.asarray(v, dtype=np.float64)
        return np.asarray(self.origin_m) + (v + 0.5) * self.cell_m

    def world_to_voxel(self, p) -> np.ndarray:
        """Voxel containing world point(s) ``p`` (metres); (3,) or (n, 3), int64."""
        p = np.asarray(p, dtype=np.float64)
        return np.floor((p - np.asarray(self.origin_m)) / self.cell_m).astype(np.int64)

    # -- kernel view -------------------------------------------------------------
    @cached_property
    def padded(self) -> PaddedGrid:
        """The kernel view with a one-voxel border (built once per grid; the grid is immutable)."""
        return self.padded_by(1)

    def padded_by(self, pad: int) -> PaddedGrid:
        """The kernel view with a ``pad``-voxel blocked border (cached per width)."""
        cache = self.__dict__.setdefault("_padded_views", {})
        if pad not in cache:
            cache[pad] = self._make_padded(int(pad))
        return cache[pad]

    def _make_padded(self, pad: int) -> PaddedGrid:
        nz, ny, nx = self.shape
        pz, py, px = nz + 2 * pad, ny + 2 * pad, nx + 2 * pad
        occ = np.full((pz, py, px), NO_FLY, dtype=np.uint8)
        occ[pad:-pad, pad:-pad, pad:-pad] = self.occ
        offsets = MOVES[:, 0] + px * (MOVES[:, 1] + py * MOVES[:, 2])
        block = np.zeros(27, dtype=np.int64)
        for dz in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    b = (dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)
                    block[b] = dx + px * (dy + py * dz)
        return PaddedGrid(occ.reshape(-1), px, py, pz, offsets.astype(np.int64), block, pad)

    @cached_property
    def dirty_blocks(self) -> np.ndarray:
        """Coarse occupancy: per block of ``2**BLOCK_SHIFT`` voxels a side, the bits
        :data:`DIRTY_NONFREE` (a voxel of it is not free) and :data:`DIRTY_BUILDING` (a voxel
        of it is a building), flat ``bx + bnx (by + bny bz)`` (uint8, ~1/64 of the grid).

        Clearance checks ask it first (:func:`range_clean`): a sampled stretch whose whole
        neighbourhood lies in clean blocks is clear without reading a voxel
        (:func:`uavfire.smoothing._clear_kernel`, :func:`uavfire.validity.clearances_m`).
        """
        b = 1 << BLOCK_SHIFT
        nz, ny, nx = self.shape
        out = np.zeros(-(-nx // b) * -(-ny // b) * -(-nz // b), dtype=np.uint8)
        _dirty_blocks_kernel(self.occ.reshape(-1), nx, ny, nz, BLOCK_SHIFT, out)
        return out

    def __getstate__(self):
        # the padded views and the coarse blocks are derived; do not ship them to worker processes
        state = dict(self.__dict__)
        state.pop("padded", None)
        state.pop("_padded_views", None)
        state.pop("dirty_blocks", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)


def move_allowed(occ: np.ndarray, v, d) -> bool:
    """Whether the unit move ``d`` from voxel ``v`` is legal (plain Python).

    Legal means the target is inside the grid and every voxel of the box spanned
    by the move, other than ``v`` itself, is free (no corner cutting).
    """
    nz, ny, nx = occ.shape
    x, y, z = (int(c) for c in v)
    dx, dy, dz = (int(c) for c in d)
    if max(abs(dx), abs(dy), abs(dz)) != 1:
        return False
    for ex in {0, dx}:
        for ey in {0, dy}:
            for ez in {0, dz}:
                if (ex, ey, ez) == (0, 0, 0):
                    continue
                cx, cy, cz = x + ex, y + ey, z + ez
                if not (0 <= cx < nx and 0 <= cy < ny and 0 <= cz < nz):
                    return False
                if occ[cz, cy, cx] != FREE:
                    return False
    return True


def clearance_offsets(radius_m: float, cell_m: float) -> np.ndarray:
    """Voxel offsets ``(dx, dy, dz)`` whose box is nearer than ``radius_m`` to the box of voxel 0.

    The gap between the boxes of voxels ``v`` and ``v + d`` is
    ``cell_m * sqrt(sum(max(|d_i| - 1, 0)^2))``. Inflating by the box-to-box gap makes
    *every point* of a free voxel at least ``radius_m`` from every building, so a
    segment that sweeps only free voxels keeps the clearance along its whole length
    (not only at voxel centres). With ``radius_m = cell_m`` (the default D_min of 5 m
    on 5 m cells) it blocks the 26 neighbours, as the centre-based rule did.
    """
    r = int(np.ceil(radius_m / cell_m)) + 1
    d = np.stack(np.meshgrid(*(np.arange(-r, r + 1),) * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    gap = np.maximum(np.abs(d) - 1.0, 0.0) * cell_m
    near = np.sqrt((gap**2).sum(axis=1)) < radius_m - 1e-9
    return np.ascontiguousarray(d[near], dtype=np.int64)


@njit
def _dirty_blocks_kernel(occ, nx, ny, nz, shift, out):
    """Or into ``out[block]`` the bits of the voxels of every block (:attr:`VoxelGrid.dirty_blocks`)."""
    b = 1 << shift
    bnx = (nx + b - 1) >> shift
    bny = (ny + b - 1) >> shift
    for z in range(nz):
        for y in range(ny):
            row = nx * (y + ny * z)
            brow = bnx * ((y >> shift) + bny * (z >> shift))
            for x in range(nx):
                o = occ[row + x]
                if o != FREE:
                    out[brow + (x >> shift)] |= DIRTY_NONFREE | (DIRTY_BUILDING if o == BUILDING else 0)


@njit
def range_clean(dirty, nx, ny, nz, shift, bit, x0, x1, y0, y1, z0, z1):
    """True if voxels ``x0..x1, y0..y1, z0..z1`` (inclusive) all lie inside the grid and no
    coarse block holding one of them has ``bit`` set (:attr:`VoxelGrid.dirty_blocks`).

    A range reaching outside the grid is never clean: callers for which the outside is
    blocked must then scan it, callers for which it is free clip the range first.
    """
    if x0 < 0 or y0 < 0 or z0 < 0 or x1 >= nx or y1 >= ny or z1 >= nz:
        return False
    b = 1 << shift
    bnx = (nx + b - 1) >> shift
    bny = (ny + b - 1) >> shift
    for bz in range(z0 >> shift, (z1 >> shift) + 1):
        for by in range(y0 >> shift, (y1 >> shift) + 1):
            row = bnx * (by + bny * bz)
            for bx in range(x0 >> shift, (x1 >> shift) + 1):
                if dirty[row + bx] & bit:
                    return False
    return True


@njit
def _inflate_kernel(occ, nx, ny, nz, buildings, offs):
    """Mark free voxels near any building voxel as NO_FLY (in place)."""
    for k in range(buildings.shape[0]):
        i = buildings[k]
        x = i % nx
        r = i // nx
        y = r % ny
        z = r // ny
        for j in range(offs.shape[0]):
            cx = x + offs[j, 0]
            cy = y + offs[j, 1]
            cz = z + offs[j, 2]
            if 0 <= cx < nx and 0 <= cy < ny and 0 <= cz < nz:
                t = cx + nx * (cy + ny * cz)
                if occ[t] == 0:
                    occ[t] = 2


def inflate(grid: VoxelGrid, clearance_m: float, keep=()) -> VoxelGrid:
    """A copy of ``grid`` in which every free voxel whose box comes closer than ``clearance_m``
    to a building voxel's box is 2.

    Planning on the inflated grid makes every point of a legal segment (one that
    sweeps only free voxels, :mod:`uavfire.motion`) satisfy the obstacle clearance
    of eq. 12 by construction. Building voxels stay 1, so
    validators still see the buildings. ``keep`` lists voxels left as they were
    (the take-off shaft: a vertical climb from the pad, see docs/model.md).

    Notes
    -----
    eq. 12, with D_min = ``clearance_m``.
    """
    if not (np.isfinite(clearance_m) and clearance_m >= 0):
        raise ValueError(f"clearance_m must be >= 0 metres; got {clearance_m!r}")
    occ = grid.occ.copy()
    if clearance_m > 0:
        flat = occ.reshape(-1)
        offs = clearance_offsets(clearance_m, grid.cell_m)
        _inflate_kernel(flat, grid.nx, grid.ny, grid.nz, np.flatnonzero(flat == BUILDING), offs)
        for v in keep:
            x, y, z = (int(c) for c in v)
            occ[z, y, x] = grid.occ[z, y, x]
    return VoxelGrid(occ, grid.cell_m, grid.origin_m)
