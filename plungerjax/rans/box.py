r"""The box on the grid: cut-cell geometry and the pressure forces on it.

The box fills 0 <= x <= L, Z <= z <= Z + H. Its footprint on the grid is analytic in Z
(a FAVOR-like treatment, docs/design.md, choice 1):

- column fraction  a_i = clip((L - x_i^-) / dx, 0, 1)  (static),
- row fraction     b_j(Z) = |[Z, Z + H] ∩ [z_j^-, z_j^+]| / dz  (piecewise linear in Z),
- open volume      V_ij = 1 - a_i b_j(Z),
- open faces       x-faces at x <= L: 1 - b_j; z-faces strictly inside the box's height
                   (its bottom and top faces included): 1 - a_i; all others 1.

The projection enforces, in every water cell, that the fluid leaves it at the rate the
box takes its volume: sum_f A_f u_f h_f = -dV/dt (so water volume is conserved exactly
while the box moves), and the box's faces are free-slip walls.

Forces per unit width (shear neglected as in the paper; docs/physics.md, "Body dynamics"): F_z by virtual
work from the same dV/dZ as the volume source (`forces`), which is
sum_i a_i dx (p_bottom,i - p_top,i) with p in the cells the faces cross; the front-face
force F_x = sum_j b_j dz p_front,j.

Those cells' pressures sit at their centres z_j, not on the faces: in still water the
virtual-work force is rho g L (h - z_j) for every Z in row j, a staircase with steps of
rho g L dz (4% of the weight of a 600 kg/m^3 box at the coarse grid) and no hydrostatic
stiffness within a row, so a floating box sat on the cell face nearest its draft
(issue #33). `hydrostatic_offset` adds what the hydrostatic pressure gains between
those centres and the faces, rho g (z_j - z_face) per unit area, so the buoyancy is
Archimedes' rho g L (h - Z), linear and continuous in Z; the dynamic part (the added
mass, the impact impulse) keeps the virtual-work form.
"""

from __future__ import annotations

import copy

import jax.numpy as jnp
import numpy as np

V_MIN = 1e-9  # open fractions below this are solid (freesurface.V_MIN)
SNAP = 1e-6  # fractions within this of 0 or 1 are exactly 0 or 1 (round-off of hi - lo)


def snap(f):
    return jnp.where(f < SNAP, 0.0, jnp.where(f > 1.0 - SNAP, 1.0, f))


LENGTH_SNAP = 1e-4  # a box length within this many cells of a face ends on it (float32-safe)


class BoxGrid:
    """Footprint data of a box of length L, height H on an (nx, nz) grid. The height and
    the grid are static; L may be traced (a sweep over box length shares one grid), and
    `with_length` gives the footprint of another L."""

    def __init__(self, length, height, nx, nz, dx, dz, dtype):
        self.H, self.dx, self.dz, self.nx, self.dtype = float(height), float(dx), float(dz), int(nx), dtype
        self.z_lo = jnp.asarray(np.arange(nz) * dz, dtype)
        self.z_faces = jnp.asarray(np.arange(nz + 1) * dz, dtype)
        self._set_length(length)

    def with_length(self, length) -> BoxGrid:
        other = copy.copy(self)
        other._set_length(length)
        return other

    def _set_length(self, length):
        """a_i = clip(L / dx - i, 0, 1), the x-faces at x <= L, and the front column, from
        L in cells q = L / dx (snapped to a whole number within LENGTH_SNAP: in float32,
        0.1 / 0.005 is 20 +- 2e-6, and a sliver column of open fraction 2e-6 would be a
        stiff cut cell)."""
        self.L = jnp.asarray(length, self.dtype)
        q = self.L / self.dx
        q = jnp.where(jnp.abs(q - jnp.round(q)) < LENGTH_SNAP, jnp.round(q), q)
        self.a = snap(jnp.clip(q - jnp.arange(self.nx, dtype=self.dtype), 0.0, 1.0))  # (nx,)
        self.x_face_in = (jnp.arange(self.nx + 1, dtype=self.dtype) <= q).astype(self.dtype)  # (nx+1,)
        self.front = jnp.clip(jnp.floor(q).astype(jnp.int32), 0, self.nx - 1)  # first column with water in front

    def rows(self, Z):
        """b_j(Z): fraction of each row's height inside the box, (nz,)."""
        lo = jnp.maximum(Z, self.z_lo)
        hi = jnp.minimum(Z + self.H, self.z_lo + self.dz)
        b = jnp.clip(hi - lo, 0.0, self.dz) / self.dz
        return snap(b)

    def under_middle(self, Z):
        """(1, nz): the rows whose centre lies below the box's mid-height (its bottom's side)."""
        return (self.z_lo + 0.5 * self.dz < Z + 0.5 * self.H)[None, :]

    def open_volume(self, Z):
        return 1.0 - self.a[:, None] * self.rows(Z)[None, :]

    def open_faces(self, Z):
        """(Ax (nx+1, nz), Az (nx, nz+1)) open fractions of the faces."""
        b = self.rows(Z)
        Ax = 1.0 - self.x_face_in[:, None] * b[None, :]
        tol = 1e-9 * self.dz
        inside = (self.z_faces >= Z - tol) & (self.z_faces <= Z + self.H + tol)
        Az = 1.0 - self.a[:, None] * inside.astype(b.dtype)[None, :]
        return Ax, Az

    def faces_over_step(self, Az, Z, Z_end):
        """Az (the start's z-face open fractions, `open_faces(Z)`) for the step's pressure
        solves as the box moves from Z to Z_end: the start's faces, except that a z-face the
        box's leading face sweeps over (open at the start, inside the box at the end: the face
        under a falling bottom, over a rising top) is open for the fraction of the step before
        the box reaches it,
        1 - a_i |[Z, Z_end] ∩ [z_f - H, z_f]| / |Z_end - Z|.

        Through that face the water leaves the sliver of the cell the box is leaving, at the
        box's speed for that part of the step (the sliver's whole volume). Held open over
        the whole step, continuity would make the projection slow the water in the face to
        that fraction of the box's speed within one step: a spurious pressure drop in the
        sliver, of order rho dz W (1 - fraction) / dt, that the force reads at every row
        crossing (docs/physics.md, "The box: cut cells"). A face inside the box at the start
        (one the box leaves) stays closed: the cell behind it has no pressure unknown."""
        return jnp.minimum(Az, self._open_over_step(Az, Z, Z_end))

    def faces_for_flux(self, Az, Z, Z_end):
        """The z-face open fractions through which the step's velocities carry water (the
        VOF): those of `faces_over_step`, and the face a rising bottom leaves, open for the
        part of the step after it left (1 - a_i |[Z, Z_end] ∩ [z_f - H, z_f]| / |Z_end - Z|):
        through it the water follows the bottom into the cell that opens above the face,
        whose volume change the projections give the open cell below (`below_closed`: the
        opening cell has no pressure unknown in this step)."""
        left = self._open_over_step(Az, Z, Z_end)
        bottom_side = (self.z_faces < jnp.minimum(Z, Z_end) + 0.5 * self.H)[None, :]
        return jnp.where(bottom_side, left, jnp.minimum(Az, left))

    def _open_over_step(self, Az, Z, Z_end):
        """Each z-face's open fraction averaged over a linear motion Z -> Z_end (Az, the
        start's, where the box barely moves)."""
        e = 1e-4 * self.dz
        lo, hi = jnp.minimum(Z, Z_end), jnp.maximum(Z, Z_end)
        span = jnp.where(hi - lo > e, hi - lo, 1.0)
        swept = jnp.clip(jnp.minimum(hi, self.z_faces) - jnp.maximum(lo, self.z_faces - self.H), 0.0, None) / span
        return jnp.where(hi - lo > e, 1.0 - self.a[:, None] * snap(swept)[None, :], Az)

    def volume_rate(self, Z, Z_end):
        """dV/dZ (nx, nz): open-fraction change per metre the box rises, as the secant
        from Z to the (predicted) Z_end, so that a step that crosses a face puts the
        volume in the cells the box actually enters; the tangent when Z_end ~ Z."""
        e = 1e-4 * self.dz
        tangent = (self.open_volume(Z + e) - self.open_volume(Z - e)) / (2 * e)
        dZ = Z_end - Z
        safe = jnp.where(jnp.abs(dZ) > e, dZ, e)
        secant = (self.open_volume(Z_end) - self.open_volume(Z)) / safe
        return jnp.where(jnp.abs(dZ) > e, secant, tangent)

    def water_at_rest(self, Z, depth):
        """Water fractions of still water of `depth` outside the box at bottom Z."""
        full = jnp.clip((depth - self.z_lo) / self.dz, 0.0, 1.0)
        lo = jnp.maximum(self.z_lo, Z)
        hi = jnp.minimum(jnp.minimum(self.z_lo + self.dz, Z + self.H), depth)
        in_box = jnp.clip(hi - lo, 0.0, self.dz) / self.dz
        return full[None, :] - self.a[:, None] * in_box[None, :]

    def crossing_rows(self, Z):
        """Row indices of the cells the bottom (z = Z) and top (z = Z + H) faces cross."""
        nz = self.z_lo.shape[0]
        row = lambda z: jnp.clip(jnp.floor(z / self.dz + 1e-9).astype(jnp.int32), 0, nz - 1)
        return row(Z), row(Z + self.H)

    def face_forces(self, p, Z):
        """Normal pressure force [N/m] on the bottom, top and front faces of the box at
        bottom Z (per face, the quantities `forces` sums): sum_i a_i dx p over the cells
        each horizontal face crosses, and sum_j b_j dz p over the front column. Air cells
        hold p = 0, so a dry face reads 0."""
        jb, jt = self.crossing_rows(Z)
        bottom = self.dx * jnp.sum(self.a * p[:, jb])
        top = self.dx * jnp.sum(self.a * p[:, jt])
        front = jnp.sum(self.rows(Z) * self.dz * jnp.take(p, self.front, axis=0))
        return {"bottom": bottom, "top": top, "front": front}

    def forces(self, p, Z, rate):
        """(F_z, F_x) [N/m] of the pressure field p (nx, nz) on the box at bottom Z.

        F_z by virtual work, F_z = sum_cells p dV/dZ dx dz, with the same dV/dZ (`rate`,
        the secant of the step) that puts the box's swept volume into the continuity
        equation: on the bottom face dV/dZ = a_i / dz in the cell it crosses, so this is
        sum_i a_i dx (p_bottom,i - p_top,i), and the work the fluid does on the box equals
        the work of the volume source on the fluid. Taken from the rows of the step's
        start instead, the first step of contact reads p = 0 in the air cell the bottom
        leaves while the source already accelerates the water below: the impact impulse
        (added mass x impact speed) was lost. F_x = sum_j b_j dz p_front,j.
        """
        fz = self.dx * self.dz * jnp.sum(rate * p)
        fx = jnp.sum(self.rows(Z) * self.dz * jnp.take(p, self.front, axis=0))
        return fz, fx

    def read_below_closed(self, rate, V):
        """The rows the pressure force reads: dV/dZ of a bottom row still closed at the
        step's start (V = 0: the bottom sits on its lower face and rises) moved to the
        open row below it, whose pressure the face then feels (the closed row holds no
        unknown: p = 0 there, and a box rising off a face felt no water under it)."""
        return self.below_closed(rate, rate, V)

    @staticmethod
    def below_closed(x, rate, V):
        """x (nx, nz) with its values in bottom rows (rate = dV/dZ > 0) closed at the step's
        start (V = 0) moved to the open row below: the row the bottom rises out of takes the
        opening cell's share (its force reading, its volume source)."""
        moved = jnp.where((rate > 0) & (V <= V_MIN), x, 0.0)
        return x - moved + jnp.pad(moved[:, 1:], ((0, 0), (0, 1)))

    def hydrostatic_offset(self, Z, rate, gradient):
        r"""The vertical force [N/m] of the hydrostatic pressure between the cell centres
        `forces` reads and the box faces themselves (module docstring):

        $\Delta F_z = \Delta x \Delta z \sum_{ij} \frac{dV_{ij}}{dZ} \gamma_{ij} (z_j - z_f)$,

        z_f = Z on the bottom rows (dV/dZ > 0: rising opens them), Z + H on the top rows.
        gradient: gamma = -dp/dz of the still-water pressure in each cell the faces cross
        [Pa/m] (rho g where the cell holds water, 0 in air, less next to weightless
        trapped air), shape (nx, nz). With it, a box in still water of level h feels
        rho g L (h - Z) for every Z, not the staircase rho g L (h - z_j)."""
        z_c = self.z_lo + 0.5 * self.dz
        z_face = jnp.where(rate > 0, Z, Z + self.H)
        return self.dx * self.dz * jnp.sum(rate * gradient * (z_c[None, :] - z_face))
