import jax.numpy as jnp
import numpy as np
import pytest
from conftest import read_reference_table

from plungerjax.waves import solitary_celerity, solitary_surface


@pytest.mark.parametrize("eps,tol", [(0.1, 2.5e-5), (0.2, 3.5e-4), (0.3, 1.5e-3)])
def test_grimshaw_profile_against_the_exact_solution(reference_data, eps, tol):
    t = read_reference_table(reference_data / "solitary_wave_profiles_exact.csv")
    eta = solitary_surface(jnp.asarray(t["x_over_h"]), eps, 1.0)
    assert np.max(np.abs(np.asarray(eta) - t[f"eta_A{eps}"])) < tol


def test_grimshaw_celerity_against_the_exact_solution(reference_data):
    t = read_reference_table(reference_data / "solitary_wave_celerity_exact_vs_theories.csv")
    m = t["A_over_h"] <= 0.4
    fr = np.asarray(solitary_celerity(jnp.asarray(t["A_over_h"][m]), 1.0, g=1.0))
    np.testing.assert_allclose(fr, t["Fr_Grimshaw3"][m], rtol=1e-6)
    assert np.max(np.abs(fr / t["Fr_exact"][m] - 1)) < 2e-3


def test_exact_solitary_interpolant_reproduces_the_table(reference_data):
    """validation.exact_solitary: the table's values at its nodes, symmetric, and its
    exponential tail continuous with the table where it takes over."""
    from plungerjax.validation import exact_solitary, read_reference_csv

    t = read_reference_csv(reference_data / "solitary_wave_profiles_exact.csv")
    eta, c = exact_solitary(0.3, reference_data, depth=1.0)
    x = np.asarray(t["x_over_h"])
    inner = np.abs(x) < x[-1] - 0.1
    assert np.max(np.abs(np.asarray(eta(jnp.asarray(x[inner]))) - t["eta_A0.3"][inner])) < 1e-12
    s = jnp.linspace(-12.0, 12.0, 2401)
    assert np.max(np.abs(np.asarray(eta(s)) - np.asarray(eta(-s)))) < 1e-12
    edge = x[-1] - 0.1
    jump = np.asarray(eta(jnp.asarray([edge - 1e-9, edge + 1e-9])))
    assert abs(jump[1] / jump[0] - 1) < 0.01
    assert 1.13 < c / np.sqrt(9.81) < 1.15  # Fr of A/h = 0.3


def test_amplitude_fit_reads_through_crest_noise(reference_data):
    """validation.amplitude_track on a synthetic VOF surface (the exact wave at 0.97 A,
    crest between columns): exact (1e-6) on a clean surface; with +-0.1 dz of column-to-
    column noise (1.7% of A a column; ~20 columns in the upper half, so ~0.4% expected)
    within 0.5% and the crest within 0.15 cell, where the three-point crest reads 2% high."""
    from types import SimpleNamespace

    from plungerjax.validation import amplitude_track, crest_track, exact_solitary

    depth, A, dx, dz = 0.1, 0.03, 0.01, 0.005
    eta, _ = exact_solitary(0.3, reference_data, depth)
    xc = (np.arange(200) + 0.5) * dx
    zc = (np.arange(40) + 0.5) * dz
    solver, plan = SimpleNamespace(xc=xc), SimpleNamespace(dx=dx, dz=dz, output_dt=0.01)

    def snaps(noise):
        H = depth + 0.97 * np.asarray(eta(jnp.asarray(xc), 0.8123)) + noise
        return {0: {"F": np.clip((H[:, None] - (zc[None, :] - 0.5 * dz)) / dz, 0.0, 1.0)}}

    _, x, a = amplitude_track(solver, plan, snaps(0.0), depth, lambda s: eta(s) / A)
    assert abs(a[0] / (0.97 * A) - 1) < 1e-6 and abs(x[0] - 0.8123) < 1e-6
    noisy = snaps(0.1 * dz * np.random.default_rng(1).choice([-1.0, 1.0], xc.size))
    _, x, a = amplitude_track(solver, plan, noisy, depth, lambda s: eta(s) / A)
    _, _, a3 = crest_track(solver, plan, noisy, depth)
    assert abs(a[0] / (0.97 * A) - 1) < 0.005
    assert abs(x[0] - 0.8123) < 0.15 * dx
    assert abs(a3[0] / (0.97 * A) - 1) > 0.01
