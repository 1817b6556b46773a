r"""The initial particles: water on a regular lattice, repellent wall and box particles.

Placement (spacing dp; docs/physics.md, "Repellent walls and box": the paper's lattice, dp = 4 mm):

- water particles at ((i + 1/2) dp, (j + 1/2) dz) wherever there is water at t = 0
  (still water of the scene's depth outside the box, or the dam-break column), with
  dz = depth / round(depth / dp) (and, for a column, the width tiled the same way), each
  carrying the area dp dz: the lattice tiles the water exactly, so the column integral of
  particle volume (the gauges) reads the still-water depth with no stand-off bias.
- wall particles (bottom, end wall x = 0, far wall x = length) on lines dp/2 outside the
  walls, spaced dp/2; box particles on its bottom, front face and top, dp/2 inside its
  surface, spaced dp/2. The repellent range is r0 = dp, so a water particle at rest
  sits dp/2 outside the true surface: its own area ends on the surface, and the box
  displaces exactly its true volume (tested by the floating box). Each boundary particle
  carries its wall's normal (forces.py: the force acts along it).

Density starts hydrostatic, $\rho = \rho_0 (1 + \rho_0 g (h - z) / B)^{1/\gamma}$ (the
Tait EOS inverted at $p = \rho_0 g (h - z)$), and the mass is $m = \rho\, dp^2$.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..scene import RHO_WATER, G

FLUID, WALL, BOX = 0, 1, 2
GAMMA = 7.0  # Tait exponent (docs/physics.md, "Tait EOS")


@dataclass(frozen=True)
class Particles:
    """Initial particles (numpy, float64): positions [m], kind (FLUID, WALL, BOX),
    zrel (box particles: height above the box bottom [m], else 0), (nx, nz) (boundary
    particles: the unit normal of their wall into the water, else 0), mass [kg m^-1] and
    density [kg m^-3]."""

    x: np.ndarray
    z: np.ndarray
    kind: np.ndarray
    zrel: np.ndarray
    nx: np.ndarray
    nz: np.ndarray
    mass: np.ndarray
    rho: np.ndarray

    @property
    def n_fluid(self) -> int:
        return int(np.sum(self.kind == FLUID))


def tait_b(c0, rho0=RHO_WATER, gamma=GAMMA):
    """B = c0^2 rho0 / gamma [Pa] (docs/physics.md, "Tait EOS")."""
    return c0 * c0 * rho0 / gamma


def hydrostatic_density(z, level, c0, rho0=RHO_WATER):
    """The Tait density of water at rest under a free surface at `level` [kg m^-3]."""
    p = rho0 * G * np.maximum(level - z, 0.0)
    return rho0 * (1.0 + p / tait_b(c0, rho0)) ** (1.0 / GAMMA)


def _line(a, b, spacing):
    """Points from a to b (both included), spaced as close to `spacing` as fits."""
    if b <= a:
        return np.array([a])
    return np.linspace(a, b, max(1, int(round((b - a) / spacing))) + 1)


def water_lattice(scene, length, dp, box_bottom):
    """Lattice points holding water at t = 0; none within dp/2 of the box (the box
    region, grown by dp/2, is left empty: a volume error below dp/2 times its wetted
    perimeter, which the gauges see as a level change of that over the flume length)."""
    w = scene.water
    width, top = (length, w.depth) if w.column is None else (w.column.width, w.column.height)
    if w.solitary is not None:
        raise SceneError("water.solitary", "given", "still water or a dam break for the SPH solver")
    nx = int(math.floor(width / dp + 1e-9)) if w.column is None else max(1, round(width / dp))
    nz = max(1, round(top / dp))
    sx, sz = (dp if w.column is None else width / nx), top / nz  # rows (and column widths) tile the water
    x, z = np.meshgrid((np.arange(nx) + 0.5) * sx, (np.arange(nz) + 0.5) * sz, indexing="ij")
    x, z = x.ravel(), z.ravel()
    if scene.box is not None:
        # keep water centres at least dp/2 off the box (its particles stand dp/2 inside)
        near = 0.5 * dp - 1e-9
        inside = ((x < scene.box.length + near) & (z > box_bottom - near)
                  & (z < box_bottom + scene.box.height + near))
        x, z = x[~inside], z[~inside]
    return x, z, top, sx * sz


def _normals(counts_and_normals):
    nx = np.concatenate([np.full(n, v[0]) for n, v in counts_and_normals])
    nz = np.concatenate([np.full(n, v[1]) for n, v in counts_and_normals])
    return nx, nz


def wall_particles(length, height, dp):
    """Bottom, end wall and far wall, dp/2 outside the walls, spaced dp/2; with the
    unit normals pointing into the water."""
    s, off = 0.5 * dp, 0.5 * dp
    bx = _line(-off, length + off, s)
    side = _line(-off + s, height, s)
    x = np.concatenate([bx, np.full_like(side, -off), np.full_like(side, length + off)])
    z = np.concatenate([np.full_like(bx, -off), side, side])
    return x, z, *_normals([(len(bx), (0.0, 1.0)), (len(side), (1.0, 0.0)), (len(side), (-1.0, 0.0))])


def box_particles(length, height, dp):
    """(x, height above the box bottom, normals) on the bottom, front face and top,
    dp/2 inside the surface, spaced dp/2; the two front corners get normal 0."""
    s, inset = 0.5 * dp, 0.5 * dp
    along = _line(inset, length - inset, s)
    front = _line(inset + s, height - inset - s, s)
    x = np.concatenate([along, np.full_like(front, length - inset), along])
    zr = np.concatenate([np.full_like(along, inset), front, np.full_like(along, height - inset)])
    nx, nz = _normals([(len(along), (0.0, -1.0)), (len(front), (1.0, 0.0)), (len(along), (0.0, 1.0))])
    corners = np.isclose(x, length - inset) & (np.isclose(zr, inset) | np.isclose(zr, height - inset))
    nx[corners], nz[corners] = 0.0, 0.0  # convex corners: the central law (forces.py)
    return x, zr, nx, nz


def initial_particles(scene, length, height, dp, c0) -> Particles:
    """All particles of `scene` in a domain `length` x `height` at spacing dp."""
    box = scene.box
    zb = scene.box_bottom0() if box is not None else 0.0
    xf, zf, level, area = water_lattice(scene, length, dp, zb)
    xw, zw, nxw, nzw = wall_particles(length, height, dp)
    zero = np.zeros_like(xf)
    parts = [(xf, zf, FLUID, zero, zero, zero), (xw, zw, WALL, np.zeros_like(xw), nxw, nzw)]
    if box is not None:
        xb, zr, nxb, nzb = box_particles(box.length, box.height, dp)
        parts.append((xb, zb + zr, BOX, zr, nxb, nzb))
    x = np.concatenate([p[0] for p in parts])
    z = np.concatenate([p[1] for p in parts])
    kind = np.concatenate([np.full(len(p[0]), p[2], np.int32) for p in parts])
    zrel = np.concatenate([p[3] for p in parts])
    nx, nz = np.concatenate([p[4] for p in parts]), np.concatenate([p[5] for p in parts])
    rho = np.where(kind == FLUID, hydrostatic_density(z, level, c0), RHO_WATER)
    return Particles(x=x, z=z, kind=kind, zrel=zrel, nx=nx, nz=nz, mass=rho * np.where(kind == FLUID, area, dp * dp), rho=rho)
