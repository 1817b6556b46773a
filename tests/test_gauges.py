import jax
import jax.numpy as jnp
import numpy as np
import pytest

from plungerjax.gauges import eta_at


def test_gauges_read_still_water_as_zero_and_interpolate_linearly():
    xc = (jnp.arange(140) + 0.5) * 0.01
    h = 0.1
    assert np.allclose(eta_at(xc, jnp.full(140, h), jnp.array([0.40, 0.85]), h), 0.0, atol=1e-15)
    surf = h + 0.02 * xc  # a linear surface is reproduced exactly
    assert np.allclose(eta_at(xc, surf, jnp.array([0.403, 0.8571]), h), 0.02 * np.array([0.403, 0.8571]), atol=1e-14)


def test_gauge_gradient_is_the_interpolation_weight():
    xc = (jnp.arange(10) + 0.5) * 0.1
    g = jax.grad(lambda s: eta_at(xc, s, jnp.array([0.42]), 0.1)[0])(jnp.full(10, 0.1))
    assert np.allclose(np.asarray(g)[3:5], [0.3, 0.7]) and float(g.sum()) == pytest.approx(1.0)  # centres 0.35, 0.45
