r"""Differentiable free-surface gauges (PHYSICS.md, "Gauges").

A solver reduces its state to a free-surface height per column (grid: the column
integral of the volume fraction; SPH: a kernel-weighted column integral of particle
volume); `eta_at` then reads the gauges by linear (hat-function) interpolation between
column centres, which is continuous in both the heights and the column positions:

$$ \eta(x_g) = \sum_i \phi_i(x_g)\, (H_i - h), \qquad \phi_i \text{ the hat on centre } x_i $$
"""

from __future__ import annotations

import jax.numpy as jnp


def hat_weights(x_centres, x_gauges):
    """(n_gauges, n_columns) linear-interpolation weights on uniform column centres."""
    x_centres = jnp.asarray(x_centres)
    dx = x_centres[1] - x_centres[0]
    s = (jnp.asarray(x_gauges)[:, None] - x_centres[None, :]) / dx
    return jnp.maximum(0.0, 1.0 - jnp.abs(s))


def eta_at(x_centres, surface_height, x_gauges, still_water_level):
    """Free-surface elevation above the SWL at each gauge [m], shape (n_gauges,).

    surface_height: water height above the flume bottom in each column [m], (n_columns,).
    Gauges must lie between the first and last column centres (the plan ensures it).
    """
    w = hat_weights(x_centres, x_gauges).astype(surface_height.dtype)
    return w @ surface_height - still_water_level
