"""Neighbours by sorting (docs/design.md, choice 4).

Particles are binned into square cells of side 2h / reach (2h the kernel support), cell
index c = cx * ncz + cz (x-major), and sorted by it. The (2 reach + 1)^2 cells around a
particle then form 2 reach + 1 contiguous runs of the sorted order, one per cell column
cx - reach .. cx + reach, each spanning the rows cz - reach .. cz + reach. Each run is
read through a static window of `width` candidates (padded, masked); pairs at r >= 2h
are masked later by the kernel. Reach 1 (cells of 2h, 3 runs) is the default. Reach 2
(cells of h, 5 runs) was predicted to read a third fewer candidates; measured, it reads
as many (5 x 24 against 3 x 40 at Case II, paper spacing: a cell of h = 1.3 dp holds up
to two lattice columns) and a step cost 20.9 ms against 18.2 ms.

Overflow: a run longer than the window would silently drop pairs. `Neighbours.occupancy`
is the longest run (max over particles and columns); the solver records its running
maximum and the driver stops the run when it exceeds `width`, naming both numbers.

Particles outside the cell grid are clamped into its edge cells: still found by their
true neighbours (the distance decides), never lost; the solver's guards report them.

Pair lists (Verlet lists). The windows hold ~120 candidates per particle for ~20 real
neighbours; summing over them was 85% of a step. `pair_list` keeps, per query, the
candidates within a radius (the support plus a skin), packed into a static width by a
scatter to each candidate's rank (measured at 10,664 particles x 120 candidates: 6.6 ms,
against 9.4 for `lax.top_k`, 70-83 for a row argsort or a one-hot selection). The
solver rebuilds the lists only when some particle has moved half the skin since the
last build, and sums over them in between (solver.py); a list longer than its width is
an overflow reported like a window's, never silently cut.

Inactive particles (`active` False: the padding that gives the members of a sweep one
static particle count) get the key n_cells, one past the last cell: they sort to the end,
are counted in no cell, so no window reaches them, and as queries they have no candidates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


@dataclass(frozen=True)
class CellGrid:
    """Static cell layout: origin (x0, z0) [m], cell side [m], counts, window width, and
    reach: the support spans `reach` cells (cell side = support / reach), so the
    neighbourhood is 2 reach + 1 columns of 2 reach + 1 cells."""

    x0: float
    z0: float
    size: float
    ncx: int
    ncz: int
    width: int
    reach: int = 1

    @classmethod
    def covering(cls, x_min, x_max, z_min, z_max, support, width, reach=1) -> CellGrid:
        """Cells of side support / reach covering the box [x_min, x_max] x [z_min, z_max]."""
        size = support / reach
        ncx = max(2 * reach + 1, math.ceil((x_max - x_min) / size) + 1)
        ncz = max(2 * reach + 1, math.ceil((z_max - z_min) / size) + 1)
        return cls(x0=x_min, z0=z_min, size=size, ncx=ncx, ncz=ncz, width=int(width), reach=int(reach))

    @property
    def n_cells(self) -> int:
        return self.ncx * self.ncz

    def cell_xz(self, x, z):
        """Integer cell coordinates, clamped into the grid."""
        cx = jnp.clip(jnp.floor((x - self.x0) / self.size).astype(jnp.int32), 0, self.ncx - 1)
        cz = jnp.clip(jnp.floor((z - self.z0) / self.size).astype(jnp.int32), 0, self.ncz - 1)
        return cx, cz


class Neighbours(eqx.Module):
    """Candidates (n, 3 width) of each particle in the *sorted* order (-1: none) and the
    longest run met (compare with the window width)."""

    index: jax.Array
    occupancy: jax.Array


def cell_key(grid: CellGrid, x, z, active=None):
    """c = cx * ncz + cz, and n_cells for inactive particles."""
    cx, cz = grid.cell_xz(jax.lax.stop_gradient(x), jax.lax.stop_gradient(z))
    key = cx * grid.ncz + cz
    return key if active is None else jnp.where(active, key, grid.n_cells)


def sort_order(grid: CellGrid, x, z, active=None):
    """The permutation that sorts particles by cell (stable: ties keep their order),
    inactive ones last."""
    return jnp.argsort(cell_key(grid, x, z, active), stable=True)


def candidates(grid: CellGrid, x, z, xq=None, zq=None, active=None, q_active=None) -> Neighbours:
    """Neighbour candidates among particles (x, z) already sorted by `sort_order`, for
    the query points (xq, zq) (default: the same particles; then a particle is not its
    own candidate). Indices refer to the sorted order; -1 pads. active / q_active: masks
    of the particles and the queries (default all; q_active defaults to active for the
    same particles)."""
    same = xq is None
    xq, zq = (x, z) if same else (xq, zq)
    q_active = active if same and q_active is None else q_active
    key = cell_key(grid, x, z, active)
    counts = jnp.zeros(grid.n_cells + 1, jnp.int32).at[key].add(1)[: grid.n_cells]
    ends = jnp.cumsum(counts)
    starts = ends - counts
    qx, qz = grid.cell_xz(jax.lax.stop_gradient(xq), jax.lax.stop_gradient(zq))
    r = grid.reach
    lo_z, hi_z = jnp.maximum(qz - r, 0), jnp.minimum(qz + r, grid.ncz - 1)
    window = jnp.arange(grid.width, dtype=jnp.int32)
    blocks, longest = [], jnp.zeros((), jnp.int32)
    for d in range(-r, r + 1):
        col = qx + d
        inside = (col >= 0) & (col < grid.ncx)
        if q_active is not None:
            inside = inside & q_active
        colc = jnp.clip(col, 0, grid.ncx - 1)
        first = starts[colc * grid.ncz + lo_z]
        last = ends[colc * grid.ncz + hi_z]
        run = jnp.where(inside, last - first, 0)
        longest = jnp.maximum(longest, jnp.max(run))
        idx = first[:, None] + window[None, :]
        ok = inside[:, None] & (idx < last[:, None])
        blocks.append(jnp.where(ok, idx, -1))
    index = jnp.concatenate(blocks, axis=1)
    if same:
        index = jnp.where(index == jnp.arange(x.shape[0], dtype=jnp.int32)[:, None], -1, index)
    return Neighbours(index=index, occupancy=longest)


def brute_force_pairs(x, z, support) -> set:
    """All pairs (i, j), i != j, with r < support, by an O(n^2) search (numpy; tests)."""
    x, z = np.asarray(x, np.float64), np.asarray(z, np.float64)
    r2 = (x[:, None] - x[None, :]) ** 2 + (z[:, None] - z[None, :]) ** 2
    i, j = np.nonzero((r2 < support * support) & ~np.eye(len(x), dtype=bool))
    return set(zip(i.tolist(), j.tolist()))


def candidate_pairs(nb: Neighbours, x, z, support) -> set:
    """The pairs (i, j) the candidates hold with r < support (numpy; tests)."""
    idx = np.asarray(nb.index)
    x, z = np.asarray(x, np.float64), np.asarray(z, np.float64)
    i = np.repeat(np.arange(idx.shape[0]), idx.shape[1])
    j = idx.ravel()
    keep = j >= 0
    i, j = i[keep], j[keep]
    r2 = (x[i] - x[j]) ** 2 + (z[i] - z[j]) ** 2
    keep = (r2 < support * support) & (i != j)
    return set(zip(i[keep].tolist(), j[keep].tolist()))


class PairList(eqx.Module):
    """Each query's neighbours within a radius, packed: index (n, width) into the sorted
    order (-1 pads); count, the longest list met (compare with the width); occupancy, the
    longest window run met while building it (compare with the grid's width)."""

    index: jax.Array
    count: jax.Array
    occupancy: jax.Array


def pack(index, keep, width: int):
    """The entries of `index` flagged `keep`, each row packed into `width` slots in their
    order (-1 pads; entries past the width dropped, the caller compares the count)."""
    n = index.shape[0]
    rank = jnp.cumsum(keep.astype(jnp.int32), axis=1) - 1
    slot = jnp.where(keep, jnp.minimum(rank, width), width)
    rows = jnp.broadcast_to(jnp.arange(n, dtype=jnp.int32)[:, None], index.shape)
    packed = jnp.full((n, width + 1), -1, jnp.int32).at[rows, slot].set(index, mode="drop")
    return packed[:, :width], jnp.max(jnp.sum(keep, axis=1)).astype(jnp.int32)


def pair_list(grid: CellGrid, x, z, radius: float, width: int, xq=None, zq=None, active=None,
              q_active=None) -> PairList:
    """The particles (x, z) (sorted by `sort_order`) within `radius` of each query point
    (default: of each particle, itself excluded), packed into `width` slots. The grid's
    cells must be at least `radius` wide, so that the windows hold every such pair."""
    if radius > grid.size * grid.reach * (1.0 + 1e-6):
        raise ValueError(f"pair radius {radius:.4g} m exceeds the cells' reach {grid.size * grid.reach:.4g} m")
    nb = candidates(grid, x, z, xq, zq, active, q_active)
    xq, zq = (x, z) if xq is None else (xq, zq)
    xs, zs, xqs, zqs = (jax.lax.stop_gradient(a) for a in (x, z, xq, zq))
    j = jnp.maximum(nb.index, 0)
    dx, dz = xqs[:, None] - xs[j], zqs[:, None] - zs[j]
    keep = (nb.index >= 0) & (dx * dx + dz * dz < radius * radius)
    index, count = pack(nb.index, keep, width)
    return PairList(index=index, count=count, occupancy=nb.occupancy)


def listed_pairs(pl: PairList) -> set:
    """The (query, particle) pairs a pair list holds (numpy; tests)."""
    idx = np.asarray(pl.index)
    i = np.repeat(np.arange(idx.shape[0]), idx.shape[1])
    j = idx.ravel()
    return set(zip(i[j >= 0].tolist(), j[j >= 0].tolist()))
