import io as _io

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from toy import Oscillator, ToyParams, toy_plan

import plungerjax as pj
from plungerjax.driver import chunk_lengths
from plungerjax.errors import SimulationDiverged
from plungerjax.progress import ProgressBar
from plungerjax.simulate import rollout, run

P = ToyParams(damping=jnp.asarray(0.3), stiffness=jnp.asarray(4.0))


def loss(params, plan, checkpoint):
    _, obs, _ = rollout(Oscillator(plan), params, plan, checkpoint=checkpoint)
    return jnp.sum(obs.z**2)


def test_gradient_through_10000_steps_matches_forward_sensitivity():
    plan = toy_plan()
    g = jax.grad(loss)(P, plan, True)
    # forward-mode sensitivity of the same discrete scheme
    tangent = ToyParams(damping=jnp.asarray(1.0), stiffness=jnp.asarray(0.0))
    _, fwd = jax.jvp(lambda p: loss(p, plan, True), (P,), (tangent,))
    assert abs(float(g.damping) - float(fwd)) <= 1e-6 * abs(float(fwd))
    h = 1e-6
    fd = (loss(ToyParams(P.damping + h, P.stiffness), plan, True)
          - loss(ToyParams(P.damping - h, P.stiffness), plan, True)) / (2 * h)
    assert abs(float(g.damping) - float(fd)) <= 1e-6 * abs(float(fd))
    assert float(jax.grad(loss)(P, plan, False).damping) == pytest.approx(float(g.damping), rel=1e-12)


def _temp_bytes(plan, checkpoint):
    f = jax.jit(jax.grad(lambda p: loss(p, plan, checkpoint)))
    return f.lower(P).compile().memory_analysis().temp_size_in_bytes


def test_checkpointing_bounds_gradient_memory():
    plan = toy_plan()
    plain, ckpt = _temp_bytes(plan, False), _temp_bytes(plan, "nested")
    print(f"\npeak temp memory of the 10,000-step gradient: plain {plain} B, checkpointed {ckpt} B")
    assert ckpt * 10 < plain
    # sqrt growth: 4x the steps (2x records, 2x steps per record) at most 2x the memory,
    # while plain reverse mode grows 4x
    big = toy_plan(n_steps=40_000, steps_per_output=200)
    assert _temp_bytes(big, "nested") < 2.0 * ckpt
    assert _temp_bytes(big, False) > 3.5 * plain
    # one level: a state per output (and one output's steps), so 4x the steps with 2x the
    # records grow it about 2x, still far under plain reverse mode
    one, one_big = _temp_bytes(plan, "outputs"), _temp_bytes(big, "outputs")
    assert one * 5 < plain and one_big < 2.5 * one


def test_checkpoint_schemes_give_the_same_gradient():
    """Checkpointing changes what is recomputed, not the result: every scheme (saved
    states every 20 or 30 steps within an output of 100, every output, every 3 outputs,
    nested segments) gives the plain gradient; "auto" picks one level for a small state and
    nested segments when the saved states would pass the budget."""
    from plungerjax.simulate import checkpoint_scheme

    plan = toy_plan(n_steps=2000)
    schemes = ("none", "outputs", "nested", True, 20, 30, 300)
    grads = {c: jax.grad(loss)(P, plan, c) for c in schemes}
    for c, g in grads.items():
        assert float(g.damping) == pytest.approx(float(grads["none"].damping), rel=1e-12), c
    state = Oscillator(plan).init(P)
    spo = plan.steps_per_output
    assert checkpoint_scheme(state, plan.n_outputs, True, spo) == spo
    assert checkpoint_scheme(state, 10**12, "auto", spo) == "nested"
    with pytest.raises(ValueError, match="checkpoint"):
        checkpoint_scheme(state, 10, "sometimes", spo)
    with pytest.raises(ValueError, match="or a multiple of it"):
        checkpoint_scheme(state, 10, 150, spo)


def test_step_residual_bytes_is_what_the_compiled_gradient_keeps_per_step():
    """The residuals read from the vjp's shapes (nothing compiled) are the growth of XLA's
    temporaries for the compiled gradient of the step loop from 4 to 8 steps (the
    measurement they replaced; measured equal on this toy, 1.0006x SPH, 1.05x grid)."""
    from toy import SpringChain

    from plungerjax.driver import advance
    from plungerjax.simulate import step_residual_bytes

    solver = SpringChain(toy_plan())
    state = solver.init(P)

    def temp(k):
        def total(s):
            return sum(jnp.sum(x) for x in jax.tree_util.tree_leaves(advance(solver, s, P, k))
                       if jnp.issubdtype(x.dtype, jnp.inexact))

        return jax.jit(jax.grad(total)).lower(state).compile().memory_analysis().temp_size_in_bytes

    xla = (temp(8) - temp(4)) / 4
    assert xla > 0 and step_residual_bytes(solver, P) == pytest.approx(xla, rel=0.05)


def test_checkpoint_interval_trades_saved_states_against_residuals():
    """The planned interval sits near sqrt(n S / (R + S)) and the compiled gradient's
    memory is within 1.5x of the plan's estimate (measured over intervals of 5 to 1000
    steps: 1.0-1.4x); a budget nothing fits falls back to nested segments."""
    from toy import SpringChain

    from plungerjax.simulate import checkpoint_interval, gradient_memory, state_bytes, step_residual_bytes

    plan = toy_plan(n_steps=4000, steps_per_output=40)
    solver = SpringChain(plan)
    S, R = state_bytes(solver.init(P)), step_residual_bytes(solver, P)
    assert R > 0
    b = checkpoint_interval(solver, P, plan, budget=10**9)
    assert b <= plan.steps_per_output or b % plan.steps_per_output == 0
    best = (plan.n_steps * S / (R + S)) ** 0.5
    assert best / 3 <= b <= best * 3

    def chain_loss(p, c):
        return jnp.sum(rollout(solver, p, plan, checkpoint=c)[1].z ** 2)

    def temp(c):
        return jax.jit(jax.grad(lambda p: chain_loss(p, c))).lower(P).compile().memory_analysis().temp_size_in_bytes

    estimate = gradient_memory(plan.n_steps, b, S, R)
    print(f"\nchain: S {S} B, R {R} B, interval {b} (optimum {best:.1f}); gradient temp {temp(b)} B, "
          f"estimate {estimate} B; every output {temp('outputs')} B, none {temp('none')} B")
    assert estimate / 1.5 <= temp(b) <= 1.5 * estimate and temp(b) < temp("none") / 5
    assert float(jax.grad(chain_loss)(P, b).damping) == pytest.approx(float(jax.grad(chain_loss)(P, "none").damping),
                                                                      rel=1e-10)
    assert checkpoint_interval(solver, P, plan, budget=1) == "nested"


def test_rollout_equals_host_run():
    plan = toy_plan(n_steps=2000)
    _, obs_h, _ = run(Oscillator(plan), P, plan, progress=False)
    _, obs_r, _ = rollout(Oscillator(plan), P, plan)
    assert obs_h.z.shape == (plan.n_outputs + 1,)
    np.testing.assert_array_equal(obs_h.z, np.asarray(obs_r.z))


def test_divergence_stops_with_step_time_quantity_and_limit():
    plan = toy_plan(n_steps=5000)
    unstable = ToyParams(damping=jnp.asarray(-2.0), stiffness=jnp.asarray(4.0))
    with pytest.raises(SimulationDiverged) as e:
        run(Oscillator(plan), unstable, plan, progress=False)
    err = e.value
    assert err.quantity == "|x|" and err.value > 10.0 and err.limit == "<= 10"
    # the first record past the limit, from the closed form envelope exp(t) (c = -2)
    assert 2.0 < err.time < 3.0 and err.step == round(err.time / plan.dt)
    with pytest.raises(SimulationDiverged, match="NaN"):
        run(Oscillator(plan, limit=float("inf")), ToyParams(jnp.asarray(float("nan")), P.stiffness), plan,
            progress=False)


def test_traced_divergence_is_not_silent():
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "hydrostatic", resolution="coarse", precision="float64", t_end=0.3)
    bad = scene.params().replace(start=jnp.asarray(float("nan")))
    with pytest.raises(Exception, match="diverged"):
        jax.jit(lambda p: pj.simulate(scene, "hydrostatic", params=p, plan=plan).body.z)(bad)


def test_resume_gives_identical_results(tmp_path):
    plan = toy_plan(n_steps=3000, chunk_outputs=5)
    ck = tmp_path / "toy.checkpoint.h5"
    _, full, _ = run(Oscillator(plan), P, plan, progress=False)
    with pytest.raises(KeyboardInterrupt):
        run(Oscillator(plan), P, plan, progress=False, checkpoint_path=ck, checkpoint_every=2, stop_after_chunks=3)
    assert ck.exists()
    _, resumed, _ = run(Oscillator(plan), P, plan, progress=False, checkpoint_path=ck, resume=True)
    for a, b in zip(jax.tree_util.tree_leaves(full), jax.tree_util.tree_leaves(resumed)):
        np.testing.assert_array_equal(a, b)


def test_chunks_end_at_snapshots_and_snapshots_are_taken():
    plan = toy_plan(n_steps=3000, chunk_outputs=10, snapshot_outputs=(0, 7, 25))
    lengths = chunk_lengths(plan)
    ends = np.cumsum(lengths)
    assert ends[-1] == plan.n_outputs and 7 in ends and 25 in ends
    _, obs, snaps = run(Oscillator(plan), P, plan, progress=False)
    assert sorted(snaps) == [0, 7, 25]
    assert float(snaps[7]["x"][0, 0]) == pytest.approx(float(obs.z[7]))


def test_progress_bar_draws_on_a_terminal():
    class Tty(_io.StringIO):
        def isatty(self):
            return True

    out = Tty()
    bar = ProgressBar(2.0, stream=out)
    bar.update(1.0)
    bar.close()
    assert "50.0%" in out.getvalue() and "t = 1.000/2.000 s" in out.getvalue()
    quiet = _io.StringIO()
    ProgressBar(2.0, stream=quiet, enabled=False).update(1.0)
    assert quiet.getvalue() == ""


def test_progress_where_there_is_no_terminal_is_a_line_every_few_seconds(monkeypatch):
    """A notebook cell or a batch log (no TTY) gets a line at most every `line_every`
    seconds and at the end; "compiling" until the first chunk is done; the ETA is the
    rate after it (the compile left out). The clock is driven by hand."""
    import plungerjax.progress as progress

    clock = iter([0.0, 0.0, 30.0, 31.0, 32.0, 40.0, 50.0])  # construction, then one reading per update
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(clock))
    log = _io.StringIO()
    bar = ProgressBar(4.0, stream=log, line_every=5.0)
    for t in (0.0, 1.0, 1.1, 1.2, 2.0, 4.0):  # start; first chunk (30 s: compiling); ...
        bar.update(t)
    lines = log.getvalue().splitlines()
    assert len(lines) == 4  # t = 0, 1 (30 s), 2 (40 s), 4 (the end); 1.1 and 1.2 within 5 s of a line
    assert "compiling" in lines[0] and "compiling" not in lines[1]
    assert "eta after the next output" in lines[1] and "nan" not in log.getvalue()  # no rate yet: said, not NaN
    assert "eta   20.0 s" in lines[2]  # after the compile: 1 simulated s in 10 s, 2 s left
    assert lines[-1].startswith("100.0%")


def test_both_solvers_read_a_dam_breaks_gauges_from_the_flume_bottom():
    """One gauge datum (io.py): eta above the still-water level, and for a dam break, which
    has none, above the flume bottom. A gauge inside the column reads its height at t = 0 in
    both solvers (the SPH read it from the column's top, 0, before the rule was one)."""
    from plungerjax import validation as v
    from plungerjax.scene import Column

    scene = v.tank(0.6, 0.0, height=0.4, gauges=(0.05,), column=Column(0.1, 0.2))
    for solver, plan, params in (v.setup(scene, 0.01), v.sph_setup(scene, 0.01)):
        eta = float(solver.observe(solver.init(params), params).eta[0])
        assert abs(eta - 0.2) < plan.dz + plan.dp, (plan.solver, eta)


def test_both_solvers_move_a_prescribed_box_by_one_rule():
    """A prescribed box (body.prescribed_step), one rule in both solvers: at z(t) of the
    table, moving at the step's mean velocity (z(t) - z(t - dt)) / dt, with no friction or
    contact. The table here bends every 0.37 ms, so the slope at t (what the SPH took before)
    differs from the step's mean by ~A omega^2 dt ~ 4 mm/s."""
    import numpy as np

    from plungerjax import validation as v
    from plungerjax.scene import from_name
    from plungerjax.trajectory import Trajectory

    scene = from_name("L10H10P3")
    z0 = scene.box_bottom0()
    t_table = np.arange(0, 0.05, 3.7e-4)
    table = Trajectory.from_arrays(t_table, z0 - 0.01 * np.sin(30 * t_table))
    from plungerjax.solver import get_solver

    plan = pj.plan(scene, "rans", resolution="coarse", precision="float64", t_end=0.03, box_motion="prescribed")
    grid = get_solver("rans", scene, plan, trajectory=table), plan, scene.params().astype(plan.dtype)
    sph = v.sph_setup(scene, 0.03, trajectory=table, box_motion="prescribed")
    for solver, plan, params in (grid, sph):
        _, obs, _ = run(solver, params, plan, progress=False)
        t = np.arange(1, plan.n_outputs + 1) * plan.output_dt
        z_table = lambda s: np.interp(s, t_table, z0 - 0.01 * np.sin(30 * t_table))  # noqa: E731
        assert np.allclose(np.asarray(obs.z)[1:], z_table(t), atol=1e-12), plan.solver
        mean = (z_table(t) - z_table(t - plan.dt)) / plan.dt
        assert np.allclose(np.asarray(obs.w)[1:], mean, atol=1e-9), plan.solver
        forces = np.asarray(obs.forces)[1:]
        assert np.all(forces[:, 1:3] == 0), plan.solver  # friction, contact


def test_progress_in_a_notebook_is_one_bar_updated_in_place(monkeypatch):
    """In a notebook kernel the bar is one display output updated in place (at most every
    NOTEBOOK_EVERY seconds and at the end): HTML <progress> with the text bar as its plain
    form; nothing goes to the stream. Outside a kernel no notebook display is found."""
    import plungerjax.progress as progress

    shown = []

    class Stub:
        def show(self, frac, text):
            shown.append((frac, text))

    clock = iter([0.0, 0.0, 0.1, 1.0, 1.2, 3.0])
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(clock))
    bar = ProgressBar(2.0, notebook=Stub())
    for t in (0.0, 0.5, 1.0, 1.5, 2.0):  # 0.5 s comes 0.1 s after the first update: not shown
        bar.update(t)
    assert [f for f, _ in shown] == [0.0, 0.5, 1.0] and "100.0%" in shown[-1][1]
    assert progress.NotebookDisplay.running() is None  # pytest is no kernel
    assert progress.bar_text(0.5, 10) == "[#####.....]"
