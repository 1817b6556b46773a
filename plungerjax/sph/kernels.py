r"""Smoothing kernels in 2D, s = r / h, support s in [0, 2] (docs/physics.md, "Kernels").

Each kernel gives W(r) and dW/dr; the pair gradient is grad_a W_ab = dW/dr r_ab / r.

- ``"johnson"`` (the paper's, Johnson, Stryk & Beissel 1996; Eqs. 17-18):
  $W = \frac{1}{\pi h^2}(\frac38 s^2 - \frac32 s + \frac32)$,
  $dW/dr = \frac{1}{\pi h^3}(\frac34 s - \frac32)$. Its slope never vanishes inside the
  support, so it has no pairing instability, but it has a cusp at r = 0.
- ``"wendland"`` (Wendland C2, an option): $W = \frac{7}{4\pi h^2}(1 - s/2)^4 (2 s + 1)$,
  $dW/dr = -\frac{35}{4 \pi h^3} s (1 - s/2)^3$.

`line_kernel` is the 1D Wendland C2, $w = \frac{5}{8h}(1 - s/2)^3 (\frac32 s + 1)$, used by
the gauges to spread particle volume along x (it integrates to 1 over [-2h, 2h]).
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from ..choices import Kernel


def _support(s):
    return jnp.clip(s, 0.0, 2.0)


def johnson(r, h):
    """(W, dW/dr) of the Johnson quadratic kernel (Eqs. 17-18); 0 beyond r = 2h."""
    s = _support(r / h)
    c = 1.0 / (math.pi * h * h)
    w = c * (0.375 * s * s - 1.5 * s + 1.5)  # Eq. 18 (the paper numbers W 18 and dW/dr 17)
    dw = c / h * (0.75 * s - 1.5)  # Eq. 17
    return w, dw


def wendland(r, h):
    """(W, dW/dr) of the 2D Wendland C2 kernel; 0 beyond r = 2h."""
    s = _support(r / h)
    q = 1.0 - 0.5 * s
    c = 7.0 / (4.0 * math.pi * h * h)
    return c * q**4 * (2.0 * s + 1.0), -5.0 * c / h * s * q**3


def line_kernel(x, h):
    """1D Wendland C2 of the distance x [m] (either sign); integrates to 1."""
    s = _support(jnp.abs(x) / h)
    q = 1.0 - 0.5 * s
    return 5.0 / (8.0 * h) * q**3 * (1.5 * s + 1.0)


def kernel(name: str):
    """The kernel function called `name`."""
    if name == Kernel.JOHNSON:
        return johnson
    if name == Kernel.WENDLAND:
        return wendland
    raise ValueError(f"sph_kernel = '{name}': allowed {', '.join(Kernel)}")
