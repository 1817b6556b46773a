r"""A floating box: its Archimedes draft, its heave period, and a heave record's analysis.

A box of density rho_b < rho (no friction) floats at the Archimedes draft (docs/physics.md,
"Body dynamics": M g = F_z with F_z = rho g L d in still water)

$$ d = \frac{\rho_b}{\rho} H, \qquad Z_A = h - d . $$

Displaced from Z_A it heaves: the restoring force is rho g L per metre of displacement
(the water plane is the box's length L, per unit width), and the water moving with the
box adds its mass M_a, so small oscillations have the period

$$ T = 2\pi \sqrt{\frac{M + M_a}{\rho g L}}, \qquad M = \rho_b L H . $$

The added-mass estimate used here is the squeeze flow under the box (a long-wave
estimate, derived in `squeeze_added_mass`): the box sits against the end wall over a gap
g = h - d; the water it pushes out leaves through the gap with the depth-mean velocity
u(x) = W x / g (continuity, x from the wall), whose kinetic energy
(rho / 2) int_0^L g (W x / g)^2 dx = (1/2) (rho L^3 / (3 g)) W^2 gives

$$ M_a = \frac{\rho L^3}{3 (h - d)} . $$

It neglects the flow outside the box's footprint (the wave it radiates, which also
damps the heave), and the gap under the paper-sized box is not thin (0.6 L for 600 kg/m^3
in 0.12 m): there the grid's converged period is 16% longer (tests/test_floating.py).
`benchmarks/floating.py` measures the period against it and against the grid's own
pressure-impulse added mass (`RansSolver.added_mass`).

A heave record z(t) is read by its extrema about the mean of its tail: each half-cycle's
extremum and the time between successive up-crossings (`heave_cycles`).
"""

from __future__ import annotations

import math

import numpy as np

from .scene import RHO_WATER, G, Box, Flume, Gauges, RunSettings, Scene, Water


def archimedes_bottom(density, depth, height=0.1, rho=RHO_WATER):
    """Z_A = h - (rho_b / rho) H: the box bottom above the flume bottom at rest [m]."""
    return depth - density / rho * height


def squeeze_added_mass(density, depth, length=0.1, height=0.1, rho=RHO_WATER):
    """M_a = rho L^3 / (3 (h - d)) [kg/m] (module docstring): the gap flow under a box at
    the end wall floating at its draft d in water of depth h."""
    gap = depth - density / rho * height
    if not gap > 0:
        raise ValueError(f"density = {density}: the draft {density / rho * height:.4g} m reaches the bottom "
                         f"(depth {depth} m); allowed density < {rho * depth / height:.4g} kg/m^3")
    return rho * length**3 / (3.0 * gap)


def heave_period(density, added_mass, length=0.1, height=0.1, rho=RHO_WATER, g=G):
    """T = 2 pi sqrt((M + M_a) / (rho g L)) [s], M = rho_b L H."""
    return 2.0 * math.pi * math.sqrt((density * length * height + added_mass) / (rho * g * length))


def floating_scene(density, start, depth=0.12, *, flume_length=12.0, gauge=0.4, flume_height=0.45,
                   resolution="coarse", precision="float64", t_end=10.0) -> Scene:
    """The box of `density` (no friction) with its bottom `start` above the still-water
    level of `depth`, in a flume whose grid ends `gauge` + the outlet buffer from the
    wall (a radiation outlet while shorter than `flume_length`; a closed tank when not)."""
    if not 0 < density < RHO_WATER:
        raise ValueError(f"density = {density}: a floating box needs 0 < density < {RHO_WATER} kg/m^3")
    return Scene(name=f"floating-{density:g}", flume=Flume(length=flume_length, height=flume_height),
                 water=Water(depth=depth), box=Box(length=0.1, height=0.1, density=density, friction=0.0, start=start),
                 gauges=Gauges(x=(gauge,)),
                 run=RunSettings(t_end=t_end, resolution=resolution, precision=precision))


def heave_cycles(t, z, z_mean=None):
    """The cycles of a heave record about z_mean (default: the mean of its last third).

    Returns dict: periods (time between successive up-crossings of z_mean, linearly
    interpolated) [s], amplitudes (the largest |z - z_mean| in each half-cycle between
    crossings k and k + 1) [m], crossing times [s] and whether each is an up-crossing."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    z_mean = float(np.mean(z[2 * len(z) // 3:])) if z_mean is None else float(z_mean)
    y = z - z_mean
    i = np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0]
    crossings = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    up = crossings[y[i + 1] > y[i]]
    amplitudes = [float(np.max(np.abs(y[a + 1:b + 1]))) for a, b in zip(i[:-1], i[1:])]
    return {"periods": np.diff(up), "amplitudes": np.asarray(amplitudes), "crossings": crossings,
            "rising": y[i + 1] > y[i], "z_mean": z_mean}
