"""A floating box must float (issue #33): buoyancy, rest, settling, heave, both solvers.

The cause of #33 on the grid: F_z read the pressure at the centre of the cell a box face
crosses, so in still water it was rho g L (h - z_j), constant within a row, a staircase
with steps of rho g L dz, and a box sat on the cell face nearest its draft. The drafts
h - Z_A used here are off the faces (depth 0.1215 m: Z_A 1.5 mm above a face at the
coarse dz = 5 mm) where a draft on a face would hide it.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import plungerjax as pj
from plungerjax.heave import archimedes_bottom, floating_scene, heave_cycles
from plungerjax.scene import RHO_WATER, G
from plungerjax.simulate import run
from plungerjax.solver import get_solver

OFF_FACE_DEPTH = 0.1215  # [m] every Z_A of densities 300, 600, 900 is 0.3 of a coarse row above a face
SMALL_TANK = 0.32  # [m] a closed tank of 32 coarse columns, wall to wall (the box still water needs no outlet)


def grid(scene, **switches):
    plan = pj.plan(scene, "rans", friction_model="none", **switches)
    return get_solver("rans", scene, plan), plan, scene.params().astype(jnp.float64)


def test_issue33_buoyancy_in_still_water_is_archimedes_at_every_height():
    """The force the grid step applies to a box held at rest in still water is rho g L
    (h - Z) at every height: inside rows, on faces, predicted up or down. Before the fix:
    rho g L (h - z_j) (the crossing cell's centre), a staircase 4.2% of this box's weight
    high, and 0 for a box rising off a face (the row it opens held no pressure)."""
    depth = 0.12
    scene = floating_scene(600.0, -0.06, depth, flume_length=SMALL_TANK, gauge=0.2, flume_height=0.25)
    solver, plan, params = grid(scene, t_end=0.01)

    @jax.jit
    def force(Z, W):
        p = params.replace(start=Z - depth)
        s = solver.init(p)
        return solver.force_at_rest(eqx.tree_at(lambda q: q.body.w, s, W), p)

    errors = []
    for Z in (0.0540, 0.0551, 0.0575, 0.0590, 0.0599, 0.0600, 0.0612):
        exact = RHO_WATER * G * 0.1 * (depth - Z)
        for W in (0.0, 0.05):  # predicted bottom below / above Z
            errors.append(float(force(jnp.asarray(Z), jnp.asarray(W))) / exact - 1)
    print(f"\nbuoyancy / Archimedes - 1: largest {np.max(np.abs(errors)):.2e}")
    assert np.max(np.abs(errors)) < 1e-8


def test_issue33_a_box_at_rest_at_its_draft_stays_there():
    """Densities 300, 600, 900 placed at rest at their drafts (off the faces) in a closed
    tank stay within 0.2 mm for 10 s (coarse, float64; the members run one after another
    through one compiled chunk). Before the fix the 600 box sank to the face 1.5 mm below
    within 0.3 s (-1.46 mm at 2 s); measured after: 0 to round-off."""
    from plungerjax.sweep import sweep

    densities = [300.0, 600.0, 900.0]
    scene = floating_scene(600.0, 0.0, OFF_FACE_DEPTH, flume_length=SMALL_TANK, gauge=0.2, flume_height=0.25,
                           t_end=10.0)
    starts = [archimedes_bottom(d, OFF_FACE_DEPTH) - OFF_FACE_DEPTH for d in densities]
    sw = sweep(scene, "rans", mode="zip", strategy="loop", switches={"friction_model": "none"},
               density=densities, start=starts, progress=False)
    z = np.asarray(sw.result.body.z)
    for d, zi in zip(densities, z):
        drift = np.max(np.abs(zi - archimedes_bottom(d, OFF_FACE_DEPTH)))
        print(f"\nrho_b = {d:g}: largest |Z - Z_A| over 10 s {drift * 1e3:.4f} mm")
        assert drift < 2e-4
