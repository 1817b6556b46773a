import jax.numpy as jnp
import numpy as np
import pytest
from conftest import read_shared_csv

from plungerjax.waves import solitary_celerity, solitary_surface


@pytest.mark.parametrize("eps,tol", [(0.1, 2.5e-5), (0.2, 3.5e-4), (0.3, 1.5e-3)])
def test_grimshaw_profile_against_the_exact_solution(shared_data, eps, tol):
    t = read_shared_csv(shared_data / "solitary_wave_profiles_exact.csv")
    eta = solitary_surface(jnp.asarray(t["x_over_h"]), eps, 1.0)
    assert np.max(np.abs(np.asarray(eta) - t[f"eta_A{eps}"])) < tol


def test_grimshaw_celerity_against_the_exact_solution(shared_data):
    t = read_shared_csv(shared_data / "solitary_wave_celerity_exact_vs_theories.csv")
    m = t["A_over_h"] <= 0.4
    fr = np.asarray(solitary_celerity(jnp.asarray(t["A_over_h"][m]), 1.0, g=1.0))
    np.testing.assert_allclose(fr, t["Fr_Grimshaw3"][m], rtol=1e-6)
    assert np.max(np.abs(fr / t["Fr_exact"][m] - 1)) < 2e-3
