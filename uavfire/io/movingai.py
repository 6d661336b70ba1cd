"""MovingAI benchmark formats: 2D octile maps (.map/.scen), 3D voxel maps (.3dmap/.3dscen).

A 2D map becomes a :class:`~uavfire.grid.VoxelGrid` with ``nz = 1``: x is the
column, y the row (top row = 0, as in the file), and the move rule with one layer
is the octile rule without corner cutting. Passable terrain is ``.``, ``G`` and
``S``; ``@``, ``O``, ``T`` and ``W`` are blocked (the usual reading of the
benchmark, under which its optimal lengths are stated).

Every reader raises :class:`MapFormatError` naming the file, the line and what
was expected, and checks a declared size against memory before allocating.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavfire.grid import BUILDING, VoxelGrid
from uavfire.resources import MAX_VOXELS, available_bytes

PASSABLE_2D = set(".GS")
TERRAIN_2D = set(".G@OTSW")
#: Bytes per voxel the grid and exact A*'s buffers need (occupancy, padded copy,
#: g, move, stamp), used to refuse a map that cannot fit before allocating it.
BYTES_PER_VOXEL = 1 + 1 + 8 + 1 + 4


class MapFormatError(ValueError):
    """A malformed or unusable benchmark file; the message names file and line."""


@dataclass(frozen=True)
class Scenario:
    """One benchmark query; coordinates are voxels ``(x, y, z)``."""

    index: int
    start: tuple
    goal: tuple
    optimal: float
    line: int


def check_size(path, line: int, dims: tuple, limit_bytes: int | None = None) -> None:
    """Refuse a declared grid size that is not positive or cannot fit in memory."""
    if any(d <= 0 for d in dims):
        raise MapFormatError(f"{path}:{line}: declared size {dims} must be positive in every dimension")
    voxels = int(np.prod([int(d) for d in dims], dtype=object))
    need = voxels * BYTES_PER_VOXEL
    if voxels > MAX_VOXELS:
        raise MapFormatError(f"{path}:{line}: declared size {dims} is {voxels:,} voxels (about "
                             f"{need / 2**30:,.1f} GiB for the grid and search buffers); the cap is {MAX_VOXELS:,}")
    limit = available_bytes() if limit_bytes is None else limit_bytes
    if need > limit:
        raise MapFormatError(
            f"{path}:{line}: declared size {dims} needs about {need / 2**30:.1f} GiB for the grid and search "
            f"buffers; only {limit / 2**30:.1f} GiB are available"
        )


def _lines(path) -> list[str]:
    p = Path(path)
    if p.is_dir():
        raise MapFormatError(f"{path}: is a directory; give a MovingAI map or scenario file")
    if not p.is_file():
        raise MapFormatError(f"{path}: no such file")
    try:
        return p.read_text().splitlines()
    except UnicodeDecodeError as exc:
        raise MapFormatError(f"{path}: not a text file ({exc})") from None
    except OSError as exc:  # unreadable (permissions, I/O error): still bad input, named
        raise MapFormatError(f"{path}: cannot be read ({exc.strerror})") from None


def _ints(path, lineno: int, fields: list[str], what: str) -> list[int]:
    try:
        return [int(f) for f in fields]
    except ValueError:
        raise MapFormatError(f"{path}:{lineno}: expected integers for {what}; got {' '.join(fields)!r}") from None


def _float(path, lineno: int, field: str, what: str) -> float:
    try:
        v = float(field)
    except ValueError:
        raise MapFormatError(f"{path}:{lineno}: expected a number for {what}; got {field!r}") from None
    if not np.isfinite(v) or v < 0:
        raise MapFormatError(f"{path}:{lineno}: {what} must be a finite non-negative number; got {field!r}")
    return v


# -- 2D ------------------------------------------------------------------------


def read_map(path, limit_bytes: int | None = None) -> VoxelGrid:
    """Read a 2D octile ``.map`` into a one-layer grid (cell 1, so lengths are in cells)."""
    lines = _lines(path)
    header = {}
    k = 0
    for key in ("type", "height", "width"):
        if k >= len(lines):
            raise MapFormatError(f"{path}:{k + 1}: truncated header; expected '{key} ...'")
        parts = lines[k].split()
        # height and width may come in either order
        if len(parts) != 2 or parts[0] not in ("type", "height", "width") or parts[0] in header:
            raise MapFormatError(f"{path}:{k + 1}: expected one of 'type octile', 'height H', 'width W'; got {lines[k]!r}")
        header[parts[0]] = parts[1]
        k += 1
    if header["type"] != "octile":
        raise MapFormatError(f"{path}:1: only 'type octile' maps are supported; got {header['type']!r}")
    h, w = (_ints(path, 2 + i, [header[key]], key)[0] for i, key in enumerate(("height", "width")))
    check_size(path, 2, (w, h, 1), limit_bytes)
    if k >= len(lines) or lines[k].strip() != "map":
        raise MapFormatError(f"{path}:{k + 1}: expected 'map'; got {lines[k] if k < len(lines) else 'end of file'!r}")
    rows = lines[k + 1 :]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != h:
        raise MapFormatError(f"{path}:{k + 2 + len(rows)}: declared height {h} but {len(rows)} map rows follow")
    occ = np.zeros((1, h, w), dtype=np.uint8)
    for y, row in enumerate(rows):
        lineno = k + 2 + y
        if len(row) != w:
            raise MapFormatError(f"{path}:{lineno}: row has {len(row)} cells; declared width is {w}")
        bad = set(row) - TERRAIN_2D
        if bad:
            raise MapFormatError(f"{path}:{lineno}: unknown terrain {sorted(bad)}; allowed {''.join(sorted(TERRAIN_2D))}")
        occ[0, y, :] = [0 if c in PASSABLE_2D else BUILDING for c in row]
    return VoxelGrid(occ, cell_m=1.0)


def read_scen(path, grid: VoxelGrid | None = None) -> list[Scenario]:
    """Read a 2D ``.scen``; coordinates are checked against each line's declared map size."""
    lines = _lines(path)
    if not lines or not lines[0].startswith("version"):
        raise MapFormatError(f"{path}:1: expected 'version 1'; got {lines[0] if lines else 'empty file'!r}")
    out = []
    for lineno, row in enumerate(lines[1:], start=2):
        if not row.strip():
            continue
        f = row.split()
        if len(f) != 9:
            raise MapFormatError(f"{path}:{lineno}: expected 9 fields (bucket map w h sx sy gx gy optimal); got {len(f)}")
        _bucket, _name = f[0], f[1]
        w, h, sx, sy, gx, gy = _ints(path, lineno, f[2:8], "map size and coordinates")
        for name, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
            if not (0 <= x < w and 0 <= y < h):
                raise MapFormatError(f"{path}:{lineno}: {name} ({x}, {y}) is outside the declared map size {w}x{h}")
        if grid is not None and (grid.nx, grid.ny) != (w, h):
            raise MapFormatError(f"{path}:{lineno}: scenario is for a {w}x{h} map; the map is {grid.nx}x{grid.ny}")
        out.append(Scenario(len(out), (sx, sy, 0), (gx, gy, 0), _float(path, lineno, f[8], "optimal length"), lineno))
    return out


# -- 3D ------------------------------------------------------------------------


def read_3dmap(path, limit_bytes: int | None = None) -> VoxelGrid:
    """Read a ``.3dmap``: ``voxel X Y Z``, then one blocked voxel ``x y z`` per line."""
    lines = _lines(path)
    if not lines:
        raise MapFormatError(f"{path}:1: empty file; expected 'voxel X Y Z'")
    head = lines[0].split()
    if len(head) != 4 or head[0] != "voxel":
        raise MapFormatError(f"{path}:1: expected 'voxel X Y Z'; got {lines[0]!r}")
    nx, ny, nz = _ints(path, 1, head[1:], "the map size")
    check_size(path, 1, (nx, ny, nz), limit_bytes)
    body = [(i, row) for i, row in enumerate(lines[1:], start=2) if row.strip()]
    coords = np.empty((len(body), 3), dtype=np.int64)
    for k, (lineno, row) in enumerate(body):
        f = row.split()
        if len(f) != 3:
            raise MapFormatError(f"{path}:{lineno}: expected 3 integers 'x y z'; got {row!r}")
        x, y, z = _ints(path, lineno, f, "a voxel")
        if not (0 <= x < nx and 0 <= y < ny and 0 <= z < nz):
            raise MapFormatError(f"{path}:{lineno}: voxel ({x}, {y}, {z}) is outside the declared size {nx}x{ny}x{nz}")
        coords[k] = (x, y, z)
    occ = np.zeros((nz, ny, nx), dtype=np.uint8)
    occ[coords[:, 2], coords[:, 1], coords[:, 0]] = BUILDING
    return VoxelGrid(occ, cell_m=1.0)


def read_3dscen(path, grid: VoxelGrid | None = None) -> list[Scenario]:
    """Read a ``.3dscen``: ``version 1``, a map name, then ``sx sy sz gx gy gz optimal ratio``."""
    lines = _lines(path)
    if not lines or not lines[0].startswith("version"):
        raise MapFormatError(f"{path}:1: expected 'version 1'; got {lines[0] if lines else 'empty file'!r}")
    out = []
    for lineno, row in enumerate(lines[1:], start=2):
        f = row.split()
        if not f:
            continue
        if len(f) == 1 and lineno == 2:  # the map's file name
            continue
        if len(f) not in (7, 8):
            raise MapFormatError(f"{path}:{lineno}: expected 'sx sy sz gx gy gz optimal [ratio]'; got {row!r}")
        c = _ints(path, lineno, f[:6], "coordinates")
        if grid is not None:
            for name, v in (("start", tuple(c[:3])), ("goal", tuple(c[3:]))):
                if not grid.in_bounds(v):
                    raise MapFormatError(
                        f"{path}:{lineno}: {name} {v} is outside the map size {grid.nx}x{grid.ny}x{grid.nz}"
                    )
        out.append(Scenario(len(out), tuple(c[:3]), tuple(c[3:]), _float(path, lineno, f[6], "optimal length"), lineno))
    return out


def read_benchmark(map_path, scen_path, limit_bytes: int | None = None):
    """Read a map and its scenarios by extension; returns ``(grid, scenarios)``.

    Raises :class:`MapFormatError` when a scenario's start or goal is blocked.
    """
    map_path = os.fspath(map_path)
    if map_path.endswith(".3dmap"):
        grid = read_3dmap(map_path, limit_bytes)
        scen = read_3dscen(scen_path, grid)
    elif map_path.endswith(".map"):
        grid = read_map(map_path, limit_bytes)
        scen = read_scen(scen_path, grid)
    else:
        raise MapFormatError(f"{map_path}: unknown map extension; allowed .map (2D octile) or .3dmap (3D voxel)")
    for s in scen:
        for name, v in (("start", s.start), ("goal", s.goal)):
            if not grid.is_free(v):
                raise MapFormatError(f"{scen_path}:{s.line}: {name} {v} is inside an obstacle")
    return grid, scen
