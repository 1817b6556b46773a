r"""Rigid-box dynamic equilibrium, wall friction and the smooth bottom stop (both solvers).

The box slides vertically against the end wall, no rotation, per unit width
(docs/physics.md, "Body dynamics"):

$$ M \frac{dW}{dt} = -M g + F_z - F_f + R, \qquad \frac{dZ}{dt} = W, \qquad M = \rho_b L H $$

with $F_z$ the vertical fluid force, $F_f$ the wall friction and $R$ the bottom contact.

Implicit coupling (docs/design.md, choice 2). The solvers supply the fluid force as an affine
function of the *new* box velocity, $F(W') = F_0 + F_1 W'$ (e.g. from p = p0 + W' p1),
so the added mass sits in $F_1$ and cannot destabilise the step. The step is staggered
(leapfrog, symplectic Euler): W is the box's mean velocity over the last step,
$W^{n+1/2} = (Z^{n+1} - Z^n)/\Delta t$, and

$$ M (W' - W)/\Delta t = -M g + F_z(W') - F_f(W') + R(Z', W'), \qquad Z' = Z + \Delta t\, W' $$

solved for W' by a few scalar Newton steps (nonlinear through friction and contact). The
first step from rest is a half kick ($\Delta t/2$ in the velocity update: `BodyState.kick`),
so free fall is exact: Z = Z_0 - g t^2 / 2 at every step, W = -g (t - dt/2).

Why not the trapezoidal rule, Z' = Z + dt (W + W')/2 (second order in W too): it is
A-stable but not L-stable. At impact the water takes the box's mean velocity over the
step, so the momentum balance M (W' - W) = -M_a (W + W')/2 gives
W' = W (M - M_a/2) / (M + M_a/2): a box lighter than half its added mass *reverses*
(rho_b = 100 kg/m^3, M_a ~ 8 M: W' = -0.6 W, the box bounced off the water). With the
staggered step the fluid's boundary velocity is W' itself and M (W' - W) = -M_a W' gives
the inelastic W' = M W / (M + M_a) for any mass ratio.

Friction. The box is pressed onto the end wall by the normal force N; the friction is
$F_f = \mu N s(W')$ with the smooth sign $s(W) = \tanh(W / w_\epsilon)$, so it always opposes
the motion (friction power $-F_f W' \le 0$) and has gradients. Models of N:

- ``"excess"`` (default): the sub-millimetre gaps around the box hold water at the
  still-water hydrostatic pressure, so only the excess of the front-face pressure force
  over its still-water value presses the box on the wall:
  $N = [F_x - F_x^{hs}]_+$, with $F_x^{hs} = \rho g (d_1^2 - d_2^2)/2$ over the front face
  wetted at still water. The contact grows with the wetted face through both terms.
- ``"coulomb"``: the naive model, $N = [F_x]_+$ (stalls the box; for comparison only).
- ``"sidewall"``: the box spans the flume's width W_f with sub-millimetre gaps at its two
  sides; the gap water, at the still-water hydrostatic pressure (the assumption of
  ``"excess"``), presses each side face (L long, its submerged height wetted) on its side
  wall, and both contacts rub. Per metre of width: $N = (2 L / W_f) F_x^{hs}$, with
  $F_x^{hs} = \rho g (d_1^2 - d_2^2)/2$ the pressure integrated over the submerged height.
  It grows with the box's length (the paper's "larger frictional forces ... for the box
  with larger dimension") and with its submergence, and acts during the fall, where the
  end-wall models see a dry front face.
- ``"none"``: no friction.

$[x]_+$ is a C^1 ramp (exactly 0 for x <= 0). docs/physics.md, "Body dynamics", explains why the default is not
the Coulomb model.

Bottom stop: a smooth clamp over the last ``stop_length`` (one cell height or one
particle spacing) above the flume bottom, which then holds the box, as the paper holds
it once the gap is below one cell. The velocity from the body equation is multiplied by
$s(x) = 3x^2 - 2x^3$, $x = (Z_{min}/\ell_{stop} - 1/2) / (1/2)$ clipped to [0, 1], where
Z_min is the lowest gap reached so far (including this step's prediction Z + dt W). The
box thus slows smoothly inside the last cell, comes to rest between half a cell and
one cell above the bottom (never on it), and stays held against
upward fluid forces too (the water film a grid leaves under a resting box would
otherwise lift it, which the real box, resting on the flume bottom, does not feel).
Everything is continuous in the parameters (Z_min is a running minimum of a continuous
trajectory), so gradients across the stop agree with finite differences. The contact
force R = M (W'_clamped - W'_free) / dt is reported. The stop time is the first time
the gap falls below stop_length.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jax import lax

from .choices import FrictionModel
from .protocol import FluidForce
from .scene import FLUME_WIDTH, RHO_WATER, G

NEWTON_STEPS = 12
W_EPS = 0.01  # [m s^-1] velocity scale of the smooth sign of the friction
N_EPS_FRACTION = 1e-3  # ramp width of the normal force, as a fraction of the box weight
NO_STOP = -1.0  # t_stop before the box has stopped


class BodyState(eqx.Module):
    """z: box bottom above the flume bottom [m]; w: vertical velocity [m s^-1], the mean
    over the last step, (z_n - z_{n-1}) / dt (module docstring);
    held: 1.0 once the gap under the box fell below stop_length, else 0.0;
    t_stop: the time that first happened [s] (NO_STOP = -1 before);
    z_min: the lowest gap reached so far [m] (the stop's clamp);
    kick: the fraction of dt the next velocity update spans (0.5 from rest, then 1)."""

    z: jax.Array
    w: jax.Array
    held: jax.Array
    t_stop: jax.Array
    z_min: jax.Array
    kick: jax.Array


class BodyModel(eqx.Module):
    """Static description of the box and the stop; its mass comes from Params (density,
    length)."""

    height: float = eqx.field(static=True)
    stop_length: float = eqx.field(static=True)
    friction_model: str = eqx.field(static=True, default="excess")
    flume_width: float = eqx.field(static=True, default=FLUME_WIDTH)  # [m] the "sidewall" contact


class BodyForces(eqx.Module):
    """What acted on the box during a step [N m^-1]: fluid (vertical), friction, contact."""

    fluid: jax.Array
    friction: jax.Array
    contact: jax.Array
    normal: jax.Array


def ramp(x, eps):
    """C^1 positive part: 0 for x <= 0, x^2/(2 eps) for 0 < x < eps, x - eps/2 beyond."""
    xc = jnp.clip(x, 0.0, eps)
    return jnp.where(x < eps, xc * xc / (2.0 * eps), x - 0.5 * eps)


def smooth_sign(w, w_eps=W_EPS):
    """s(W) = tanh(W / w_eps): the direction the friction opposes."""
    return jnp.tanh(w / w_eps)


def still_water_forces(z, depth, length, height, rho=RHO_WATER, g=G):
    """Hydrostatic forces of still water of `depth` on a box with bottom at z [N m^-1].

    d1 = submergence of the bottom, d2 = of the top (both clipped at 0):
      vertical (buoyancy):   rho g L (d1 - d2)          (Archimedes)
      front face (toward the wall): rho g (d1^2 - d2^2) / 2
    """
    d1 = jnp.maximum(depth - z, 0.0)
    d2 = jnp.maximum(depth - z - height, 0.0)
    return rho * g * length * (d1 - d2), 0.5 * rho * g * (d1 * d1 - d2 * d2)


def normal_force(fx, fx_hydro, weight, model: str, side_ratio=0.0):
    """Normal force pressing the box on the walls it rubs (module docstring) [N m^-1];
    side_ratio = 2 L / W_f (the "sidewall" contact's area per metre of width)."""
    eps = N_EPS_FRACTION * weight
    if model == FrictionModel.EXCESS:
        return ramp(fx - fx_hydro, eps)
    if model == FrictionModel.COULOMB:
        return ramp(fx, eps)
    if model == FrictionModel.SIDEWALL:
        return side_ratio * fx_hydro  # N = (2 L / W_f) F_x^hs, >= 0 and C^1 in z
    if model == FrictionModel.NONE:
        return jnp.zeros_like(fx)
    raise ValueError(f"friction_model = '{model}': allowed {', '.join(FrictionModel)}")


def side_ratio(params, model: BodyModel):
    """2 L / W_f: both side faces' contact per metre of flume width."""
    return 2.0 * params.length / model.flume_width


STOP_HOLD = 0.5  # the clamp closes fully at this fraction of stop_length above the bottom


def stop_factor(z_min, stop_length):
    """s = 3x^2 - 2x^3 with x = clip((z_min/l - H)/(1 - H), 0, 1), H = STOP_HOLD:
    1 above the last cell, 0 (held) from H l down."""
    x = jnp.clip((z_min / stop_length - STOP_HOLD) / (1.0 - STOP_HOLD), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _balance(w_new, state: BodyState, force: FluidForce, mu, mass, sides, model: BodyModel, dt):
    """Residual of the implicit body equation (without the stop) and the forces in it;
    sides = side_ratio; dt: the span of this velocity update (kick x the step)."""
    fz = force.fz0 + force.fz1 * w_new
    normal = normal_force(force.fx0 + force.fx1 * w_new, force.fx_hydro, mass * G, model.friction_model, sides)
    friction = mu * normal * smooth_sign(w_new)  # F_f = mu N s(W)
    residual = mass * (w_new - state.w) / dt + mass * G - fz + friction  # M dW/dt = -Mg + Fz - Ff
    return residual, BodyForces(fluid=fz, friction=friction, contact=jnp.zeros_like(fz), normal=normal)


def box_mass(params, model: BodyModel):
    """M = rho_b L H per unit width [kg m^-1]."""
    return params.density * params.length * model.height


def solve_velocity(state: BodyState, force: FluidForce, params, model: BodyModel, dt):
    """W' from the implicit body equation by Newton steps; returns (W', forces).
    dt: the span of this velocity update (kick x the step)."""
    mass = box_mass(params, model)
    mu, sides = params.friction, side_ratio(params, model)

    def res(w):
        return _balance(w, state, force, mu, mass, sides, model, dt)[0]

    def newton(_, w):
        r, dr = jax.value_and_grad(res)(w)
        return w - r / dr

    w0 = state.w + dt * (force.fz0 + force.fz1 * state.w - mass * G) / mass  # explicit guess
    w_new = lax.fori_loop(0, NEWTON_STEPS, newton, w0)
    return w_new, _balance(w_new, state, force, mu, mass, sides, model, dt)[1]


def body_step(state: BodyState, force: FluidForce, params, model: BodyModel, dt, t_new):
    """Advance the box one step to time t_new; returns (new state, forces)."""
    dt_kick = state.kick * dt  # half a step from rest (module docstring)
    w_free, forces = solve_velocity(state, force, params, model, dt_kick)
    s = stop_factor(jnp.minimum(state.z_min, state.z + dt * state.w), model.stop_length)
    w_new = s * w_free  # the smooth stop (module docstring)
    mass = box_mass(params, model)
    fluid = force.fz0 + force.fz1 * w_new
    forces = BodyForces(fluid=fluid, friction=forces.friction, contact=mass * (w_new - w_free) / dt_kick,
                        normal=forces.normal)
    z_new = state.z + dt * w_new  # staggered: w_new is the mean velocity over the step
    stopped_now = (z_new < model.stop_length) & (state.held < 0.5)
    held = jnp.where(z_new < model.stop_length, jnp.ones_like(state.held), state.held)
    t_stop = jnp.where(stopped_now, jnp.asarray(t_new, state.t_stop.dtype), state.t_stop)
    return BodyState(z=z_new, w=w_new, held=held, t_stop=t_stop, z_min=jnp.minimum(state.z_min, z_new),
                     kick=jnp.ones_like(state.kick)), forces


def prescribed_state(state: BodyState, z, w, t_new, stop_length) -> BodyState:
    """The box put at z [m] moving at w [m/s] at time t_new (a prescribed trajectory:
    no body equation), with the stop bookkeeping of `body_step` (held once the gap is
    below stop_length, the first such time recorded)."""
    below = z < stop_length
    return BodyState(z=jnp.asarray(z, state.z.dtype), w=jnp.asarray(w, state.w.dtype),
                     held=jnp.where(below, jnp.ones_like(state.held), state.held),
                     t_stop=jnp.where(below & (state.held < 0.5), jnp.asarray(t_new, state.t_stop.dtype), state.t_stop),
                     z_min=jnp.minimum(state.z_min, z), kick=jnp.ones_like(state.kick))


def prescribed_step(state: BodyState, force: FluidForce, params, model: BodyModel, trajectory, dt, t_new):
    """The box along a prescribed trajectory, the one rule of both solvers; returns (new
    state, forces). The box is put at z(t_new) moving at the step's mean velocity
    (z(t_new) - z) / dt, so the volume it sweeps in the step is exact; its forces are the
    fluid force at that velocity, no friction or contact (no body equation), and the
    normal force the fluid would press it on the wall with (a diagnostic)."""
    z_new = trajectory.at(t_new)[0].astype(state.z.dtype)
    w = (z_new - state.z) / dt
    zero = jnp.zeros_like(force.fz0)
    normal = normal_force(force.fx0 + force.fx1 * w, force.fx_hydro, box_mass(params, model) * G, model.friction_model,
                          side_ratio(params, model))
    return (prescribed_state(state, z_new, w, t_new, model.stop_length),
            BodyForces(fluid=force.fz0 + force.fz1 * w, friction=zero, contact=zero, normal=normal))


def body_init(z0, dtype=jnp.float32) -> BodyState:
    """The box at rest at z0, released at t = 0."""
    z0 = jnp.asarray(z0, dtype)
    return BodyState(z=z0, w=jnp.zeros_like(z0), held=jnp.zeros_like(z0), t_stop=jnp.full_like(z0, NO_STOP),
                     z_min=z0, kick=jnp.full_like(z0, 0.5))
