r"""Differentiable free-surface gauges (docs/physics.md, "Gauges").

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


def leading_wave(time, eta, depth, threshold=0.1):
    """The leading wave in a gauge record (numpy): (crest elevation / depth, crest time,
    arrival time). The leading wave is the first positive excursion above `threshold` x
    the record's largest elevation; its crest is its maximum (crest above the SWL, i.e.
    the amplitude: the paper's "wave height" of a leading solitary-like wave); arrival
    is the first time it passes the threshold. NaN where no wave arrives."""
    import numpy as np

    t, e = np.asarray(time, float), np.asarray(eta, float)
    top = np.nanmax(e)
    if not top > 0:
        return float("nan"), float("nan"), float("nan")
    above = e > threshold * top
    first = int(np.argmax(above))
    after = np.flatnonzero(~above[first:])
    last = first + (int(after[0]) if after.size else len(e) - first)
    k = first + int(np.argmax(e[first:last]))
    return float(e[k] / depth), float(t[k]), float(t[first])
