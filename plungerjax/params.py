"""The parameters a user varies, differentiates or sweeps: a pytree of arrays.

Shapes and code paths never depend on these (that is the plan's job), so `jax.grad`,
`jax.vmap` and `jax.jit` all accept a `Params`.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp


class Params(eqx.Module):
    """Scalars (or, in a sweep, arrays with a leading batch axis).

    friction: dynamic friction coefficient mu of the box against the wall [-].
    alpha:    SPH artificial viscosity alpha (Eq. 16) [-].
    start:    initial box bottom above the still-water level [m].
    density:  box density rho_b [kg m^-3].
    depth:    still-water depth h [m].
    length:   box length L [m] (its mass rho_b L H and, on the grid, its cut cells; SPH
              lays its box particles out from the scene, so an SPH run or sweep changes
              it through the scene or `sweep(length=...)`, which pads the layouts).
    """

    friction: jax.Array
    alpha: jax.Array
    start: jax.Array
    density: jax.Array
    depth: jax.Array
    length: jax.Array

    def astype(self, dtype) -> Params:
        return jax.tree_util.tree_map(lambda a: jnp.asarray(a, dtype), self)

    def replace(self, **changes) -> Params:
        names = list(changes)
        return eqx.tree_at(lambda p: [getattr(p, n) for n in names], self,
                           [jnp.asarray(changes[n]) for n in names])
