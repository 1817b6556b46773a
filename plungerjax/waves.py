r"""Analytic water waves used for initial conditions and checks.

Solitary wave, Grimshaw (1971) to third order in eps = A/h (as written by Fenton 1972):

$$ \frac{\eta}{h} = \epsilon s^2 - \tfrac34 \epsilon^2 s^2 t^2
   + \epsilon^3\left(\tfrac58 s^2 t^2 - \tfrac{101}{80} s^4 t^2\right), \quad
   s = \mathrm{sech}\,\alpha x,\ t = \tanh\alpha x,\quad
   \alpha h = \sqrt{3\epsilon/4}\left(1 - \tfrac58\epsilon + \tfrac{71}{128}\epsilon^2\right) $$

$$ c / \sqrt{g h} = 1 + \epsilon/2 - 3\epsilon^2/20 + 3\epsilon^3/56 $$

Its profile is within 1.8e-5 h (eps = 0.1) and 1.3e-3 h (eps = 0.3) of the exact Euler
solution (`validation.REFERENCE_DATA`, Clamond & Dutykh), so it sheds almost no tail.

Linear standing waves in a closed tank of length L: omega^2 = g k tanh(k h), k = m pi / L.
"""

from __future__ import annotations

import jax.numpy as jnp

from .scene import G


def solitary_surface(x, amplitude, depth, crest_x=0.0):
    """eta(x) [m] of Grimshaw's third-order solitary wave."""
    eps = amplitude / depth
    alpha = jnp.sqrt(0.75 * eps) * (1 - 0.625 * eps + 71 / 128 * eps**2) / depth
    s = 1 / jnp.cosh(alpha * (x - crest_x))
    t = jnp.tanh(alpha * (x - crest_x))
    s2, t2 = s * s, t * t
    return depth * (eps * s2 - 0.75 * eps**2 * s2 * t2 + eps**3 * (0.625 * s2 * t2 - 101 / 80 * s2 * s2 * t2))


def solitary_celerity(amplitude, depth, g=G):
    """Grimshaw's celerity c [m/s]."""
    eps = amplitude / depth
    return jnp.sqrt(g * depth) * (1 + eps / 2 - 3 * eps**2 / 20 + 3 * eps**3 / 56)


def standing_wave_omega(k, depth, g=G):
    """Linear standing-wave frequency [rad/s]: omega^2 = g k tanh(k h)."""
    return jnp.sqrt(g * k * jnp.tanh(k * depth))
