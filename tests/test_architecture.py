"""The package's structure (issue #35): one solver contract, and no import cycle."""

import ast
from pathlib import Path

import pytest

import plungerjax as pj
from plungerjax.choices import SOLVERS
from plungerjax.protocol import Solver
from plungerjax.solver import get_solver

PACKAGE = Path(pj.__file__).resolve().parent


def import_graph() -> dict[str, set[str]]:
    """module -> the package modules it imports (top-level and inside functions)."""
    mods = {}
    for p in PACKAGE.rglob("*.py"):
        rel = p.relative_to(PACKAGE.parent).with_suffix("")
        mods[".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)] = p
    graph = {m: set() for m in mods}
    for m, p in mods.items():
        pkg = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = pkg.split(".")
                    target = ".".join(parts[: len(parts) - node.level + 1] + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                names = [target] + [f"{target}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            graph[m] |= {n for n in names if n in mods and n != m and n != "plungerjax"}
    return graph


def cycles(graph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_package_has_no_import_cycle():
    graph = import_graph()
    assert {"plungerjax.solver", "plungerjax.rans.solver", "plungerjax.scene", "plungerjax.plan"} <= set(graph)
    assert "plungerjax.protocol" in graph["plungerjax.rans.solver"]  # the graph sees the imports
    assert cycles(graph) == []
    toy = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(toy) == [["a", "b", "c"]]  # the check can fail


def test_the_protocol_imports_nothing_of_the_package():
    assert import_graph()["plungerjax.protocol"] == set()


@pytest.mark.parametrize("name", SOLVERS)
def test_every_registered_solver_has_the_protocols_methods(name):
    scene = pj.from_name("L10H10P3", resolution="coarse", t_end=0.05)
    solver = get_solver(name, scene, pj.plan(scene, name))
    assert isinstance(solver, Solver)


def test_one_chunk_loop_serves_every_host_driven_run():
    """A compiled chunk program is built and run in driver.py's loop alone: `simulate.run`
    and `sweep`'s batches go through `driver.chunks` (no second copy of the loop); the
    driver imports of the package only its errors, the progress bar and the protocol."""
    calls = {}
    for p in PACKAGE.rglob("*.py"):
        tree = ast.parse(p.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in (
                    "chunk", "chunks", "chunk_program"):
                calls.setdefault(node.func.id, set()).add(p.relative_to(PACKAGE).as_posix())
    assert calls["chunk"] == {"driver.py"}  # the compiled chunk is called inside the loop only
    assert calls["chunks"] == {"simulate.py", "sweep.py"}
    assert calls["chunk_program"] == {"simulate.py", "sweep.py"}
    assert not import_graph()["plungerjax.driver"] - {"plungerjax.errors", "plungerjax.progress", "plungerjax.protocol"}


def test_benchmarks_time_the_solvers_own_code():
    """No benchmark or calibration study imports a private name of the package (grid_speed
    copied the step's predictor and imported rans.solver._advect; it now times the solver's
    own stage methods, as sph_speed does): a change to a step changes what they time."""
    root = PACKAGE.parent
    private = []
    for p in sorted((root / "benchmarks").glob("*.py")) + sorted((root / "calibrate").glob("*.py")):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("plungerjax"):
                private += [f"{p.name}: {node.module}.{a.name}" for a in node.names if a.name.startswith("_")]
    assert not private


@pytest.mark.parametrize("name", SOLVERS)
def test_each_solver_plans_its_own_discretisation(name):
    """plan.py keeps the speed bound, the time step and the outputs, and branches on no
    solver's name; each solver's domain, spacing, dt bounds and switch checks are its own
    (rans/plan.py, sph/plan.py; the hydrostatic reference plans as the grid), reached
    through the registry."""
    from plungerjax.solver import planning

    how = planning(name)
    assert all(callable(getattr(how, f, None)) for f in ("domain_length", "discretise", "check_switches", "describe"))
    tree = ast.parse((PACKAGE / "plan.py").read_text())
    names = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and n.value in SOLVERS}
    assert names <= {"rans"}, names  # "rans" only as plan()'s default solver


def _compares(tree):
    """(left, [comparators]) of every comparison in a module's syntax tree."""
    return [(n.left, n.comparators) for n in ast.walk(tree) if isinstance(n, ast.Compare)]


def _strings(node) -> set:
    """The string constants a comparison side holds (itself, or a tuple/list/set of them)."""
    items = node.elts if isinstance(node, (ast.Tuple, ast.List, ast.Set)) else [node]
    return {e.value for e in items if isinstance(e, ast.Constant) and isinstance(e.value, str)}


def package_modules(*, but=()):
    return [(p.relative_to(PACKAGE).as_posix(), ast.parse(p.read_text())) for p in sorted(PACKAGE.rglob("*.py"))
            if p.relative_to(PACKAGE).as_posix() not in but]


def test_no_module_but_the_registry_branches_on_a_solvers_name():
    """What differs between solvers is asked of the solver or its planning (member inputs,
    the parameters it fits, the box motions it honours, its figure title), never decided by
    comparing its name: the registry (solver.py) alone maps names to classes."""
    found = []
    for rel, tree in package_modules(but=("solver.py", "choices.py")):
        for left, rights in _compares(tree):
            if (_strings(left) | set().union(*map(_strings, rights))) & set(SOLVERS):
                found.append(f"{rel}:{left.lineno}")
    assert not found, found
    toy = ast.parse("if solver == 'sph':\n    pass\nif p.solver in ('rans', 'x'):\n    pass")
    assert len([c for c in _compares(toy) if set().union(*map(_strings, c[1])) & set(SOLVERS)]) == 2  # can fail


def test_switches_are_compared_as_their_enumerations():
    """A plan's switches are members of choices.py's enumerations, whatever wrote the plan
    (a scene, a file's strings), and the package compares them with the members, never
    with a string literal."""
    from plungerjax.choices import SWITCHES, SolverName
    from plungerjax.plan import Plan

    attrs = set(SWITCHES) | {"motion", "solver"}
    found = []
    for rel, tree in package_modules(but=("choices.py",)):
        for left, rights in _compares(tree):
            sides = [left, *rights]
            if any(isinstance(s, ast.Attribute) and s.attr in attrs for s in sides) and set().union(
                    *map(_strings, sides)):
                found.append(f"{rel}:{left.lineno}")
    assert not found, found
    scene = pj.from_name("L10H10P3", resolution="coarse", t_end=0.05)
    plan = pj.plan(scene, "rans", bottom="smooth-wall")
    again = Plan.from_dict(json_round_trip(plan.to_dict()))
    for p in (plan, again):
        assert type(p.solver) is SolverName
        for key, enum in SWITCHES.items():
            if enum is not None:
                assert type(getattr(p, key)) is enum, key
    assert again == plan and again.bottom == "smooth-wall" and f"{again.bottom}" == "smooth-wall"


def json_round_trip(d):
    import json

    return json.loads(json.dumps(d))


@pytest.mark.parametrize("name", SOLVERS)
def test_a_step_is_its_named_stages(name):
    """`step` runs the solver's `stages` through protocol.run_stages, each under its named
    scope: the stages run one by one give the step's state bit for bit, and the lowered
    step names each stage (profiles and benchmarks/grid_speed.py, sph_speed.py read them)."""
    import jax
    import numpy as np

    from plungerjax.protocol import Stage

    scene = pj.from_name("L10H10P3", resolution="coarse", t_end=0.05)
    plan = pj.plan(scene, name)
    solver = get_solver(name, scene, plan)
    params = scene.params().astype(plan.dtype)
    state = solver.init(params)
    assert solver.stages and all(isinstance(s, Stage) for s in solver.stages)
    assert len({s.name for s in solver.stages}) == len(solver.stages)
    work = state
    for stage in solver.stages:
        work = jax.jit(stage.run)(work, params)
    lowered = jax.jit(solver.step).lower(state, params)  # one compile serves both checks
    whole = lowered.compile()(state, params)
    for a, b in zip(jax.tree_util.tree_leaves(work), jax.tree_util.tree_leaves(whole), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    text = lowered.as_text(debug_info=True)
    for stage in solver.stages:
        assert f"/{stage.name}/" in text, stage.name
