"""A toy solver for the driver's tests: a damped oscillator x'' = -k x - c x'."""

import equinox as eqx
import jax
import jax.numpy as jnp

import plungerjax as pj
from plungerjax.protocol import Guard, Observation


class ToyParams(eqx.Module):
    damping: jax.Array
    stiffness: jax.Array


class ToyState(eqx.Module):
    t: jax.Array
    x: jax.Array
    v: jax.Array


class Oscillator:
    """Symplectic Euler: v' = v + dt (-k x - c v), x' = x + dt v'."""

    def __init__(self, plan, limit=10.0):
        self.plan, self.limit = plan, limit

    def init(self, params):
        dt = self.plan.dtype
        return ToyState(t=jnp.zeros((), dt), x=jnp.ones((), dt), v=jnp.zeros((), dt))

    def step(self, s, p):
        dt = self.plan.dt
        v = s.v + dt * (-p.stiffness * s.x - p.damping * s.v)
        return ToyState(t=s.t + dt, x=s.x + dt * v, v=v)

    def observe(self, s, p):
        return Observation(eta=s.x[None], z=s.x, w=s.v, forces=jnp.zeros(4, s.x.dtype),
                           water_volume=jnp.zeros_like(s.x), diagnostics={"energy": 0.5 * (s.v**2 + p.stiffness * s.x**2)})

    def guards(self, s, p):
        return {"|x|": Guard(jnp.abs(s.x), self.limit)}

    def fields(self, s):
        return {"x": jnp.full((3, 2), s.x)}


def toy_plan(n_steps=10_000, steps_per_output=100, dt=1e-3, chunk_outputs=10, **kw):
    base = pj.plan(pj.from_name("L10H10P3"), "hydrostatic", resolution="coarse")
    return base.replace(dt=dt, n_steps=n_steps, steps_per_output=steps_per_output,
                        n_outputs=n_steps // steps_per_output, chunk_outputs=chunk_outputs,
                        precision="float64", **kw)


class ChainState(eqx.Module):
    t: jax.Array
    x: jax.Array  # (n,) displacements of a chain of nonlinear springs
    v: jax.Array


class SpringChain:
    """n pendulums coupled by springs (x'' = k (lap x - sin(x) / 2) - c x'), for tests that need a
    state and per-step residuals of some size (checkpoint planning)."""

    def __init__(self, plan, n=2048):
        self.plan, self.n = plan, n

    def init(self, params):
        dt = self.plan.dtype
        x = jnp.sin(jnp.linspace(0.0, 3.0, self.n, dtype=dt))
        return ChainState(t=jnp.zeros((), dt), x=x, v=jnp.zeros_like(x))

    def step(self, s, p):
        dt = self.plan.dt
        lap = jnp.roll(s.x, 1) + jnp.roll(s.x, -1) - 2 * s.x
        v = s.v + dt * (p.stiffness * (lap - 0.5 * jnp.sin(s.x)) - p.damping * s.v)
        return ChainState(t=s.t + dt, x=s.x + dt * v, v=v)

    def observe(self, s, p):
        return Observation(eta=s.x[:1], z=s.x[0], w=s.v[0], forces=jnp.zeros(4, s.x.dtype),
                           water_volume=jnp.sum(s.x), diagnostics={})

    def guards(self, s, p):
        return {"|x|": Guard(jnp.max(jnp.abs(s.x)), 10.0)}

    def fields(self, s):
        return {"x": s.x[:, None]}
