"""The grid solver against OpenFOAM's interFoam on one dam break, work-precision, in one
script (issue: benchmarks, item 4).

The case is ours: Martin & Moyce's (1952) square column (n^2 = 1, a = 0.1 m) at the end
wall of a 0.6 m tank, free-slip walls, no surface tension, laminar, to T = 3.4
(`validation.dam_break`). interFoam gets the very cells of our plan at each spacing (the
same nx x nz, dx, dz, so a cell-step is the same cell-step), an open top (`atmosphere`),
MULES VOF, PIMPLE with 3 pressure correctors and a GAMG pressure solver, and its usual
adaptive step at Courant 0.5 (ours: fixed dt planned for a CFL guard of 0.5). interFoam is
two-phase: it runs with the air's real density (1 kg/m^3) and, as a second run, with the
air's inertia removed (1e-3 kg/m^3), which is the one-fluid model ours solves (p = 0 in the
air).

Accuracy, two ways:
- against Martin & Moyce: both fronts read as `validation.dam_break` reads ours (the last
  column holding half a cell of water) and scored by `validation.score_dam_break` (RMS
  relative error over 0.84 <= T <= 3.33 with the best gate-release shift); also with the
  front read at a fixed water depth (`validation.front_at_thickness`, 2.5, 5 and 10 mm);
- against the converged solution of its own model: each code at half the paper's spacing
  (240 x 128 cells), ours, interFoam without air and with it; each run's front at the same
  fixed depths against its own code's reference on its own model (and, in the JSON, every
  reference), RMS relative over 0.84 <= T <= 3.0 (before the thinnest reading reaches the
  far wall). Ours and interFoam without air solve one model: their references agree to
  0.4-0.8%, the check that the converged answer is one. This measures discretisation
  error; the first measures that plus the model's.

Cost: ours is the jitted rollout without snapshots (compile apart, median of repeats;
XLA's CPU threads on every core); interFoam's is a run that writes only its last field
(median of repeats) less the start-up of a one-step run (reported apart, like our compile),
serial and, with `--parallel 2`, on 2 MPI ranks (decomposePar, simple 2 x 1). Reported
per wall-second and per CPU-second (this process's CPU time for ours, the children's for
interFoam), as cell-steps and as wall seconds per simulated second; the ratios are ours
over interFoam's, measured in the same run.

interFoam comes from Debian's `openfoam` package (`apt-get install openfoam`, v1912
here); without it the script says so and writes nothing.

    python benchmarks/interfoam_dambreak.py [--factors 2.83,2,1.41,1] [--precisions float64,float32]
        [--repeats 3] [--parallel 2] [--reference 0.5] [--momentum-scheme linearUpwind|upwind] [--quick]   -> results/interfoam_dambreak.json, .png
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np
from _common import RESULTS, compile_and_time, save_figure, write
from _openfoam import foam, is_time, openfoam_env, openfoam_version, read_alpha, steps_of, write_dict

from plungerjax import validation as v
from plungerjax.plan import PRESETS
from plungerjax.scene import NU_WATER, G
from plungerjax.simulate import rollout
from plungerjax.validation import REFERENCE_DATA

A = 0.1  # [m] the column's width and height (n^2 = 1)
T_END = 3.4 / np.sqrt(G / A)
NU_AIR, RHO_AIR, RHO_WATER = 1.48e-5, 1.0, 1000.0
AIRLESS = 1e-3  # [kg/m^3] interFoam's air with its inertia removed: the one-fluid model
AIRLESS_KEY = f"interFoam 1 rank, air {AIRLESS:g} kg/m^3"
MAX_CO = 0.5
MOMENTUM = {"linearUpwind": "Gauss linearUpwind grad(U)", "upwind": "Gauss upwind"}  # interFoam's div(rhoPhi,U)
THICKNESSES = (0.0025, 0.005, 0.01)  # [m] fixed-depth front readings: 0.025, 0.05, 0.1 a
CONVERGED_WINDOW = (0.84, 3.0)  # T; at 2.5 mm the front reaches the far wall (Z = 6) near T = 3.3
REFERENCE_DT_SCALE = 0.8  # ours at half the paper's spacing: the planned dt trips the CFL guard at
#                           t = 0.33 s (0.53 > 0.5, the splash at the far wall)


@dataclass(frozen=True)
class FoamCase:
    """What varies between our interFoam runs: the air's density and the momentum scheme
    (upwind: first order, to show what numerical dissipation does to the score)."""

    rho_air: float = RHO_AIR
    momentum: str = "linearUpwind"


def spacing(f):
    return (PRESETS["paper"]["dx"] * f, PRESETS["paper"]["dz"] * f)


# -- the OpenFOAM case -------------------------------------------------------------------
def write_case(root: Path, plan, end_time: float, write_interval: float, ranks: int = 1,
               case: FoamCase = FoamCase()) -> None:
    """An interFoam case on the plan's cells: blockMesh, setFields, fields, schemes."""
    L, H, t = plan.length, plan.height, plan.dx  # one cell thick (empty front and back)
    write_dict(root / "system/blockMeshDict", "dictionary", f"""convertToMeters 1;
vertices ((0 0 0) ({L} 0 0) ({L} {H} 0) (0 {H} 0) (0 0 {t}) ({L} 0 {t}) ({L} {H} {t}) (0 {H} {t}));
blocks (hex (0 1 2 3 4 5 6 7) ({plan.nx} {plan.nz} 1) simpleGrading (1 1 1));
boundary (
  walls {{ type wall; faces ((0 4 7 3) (2 6 5 1) (1 5 4 0)); }}
  atmosphere {{ type patch; faces ((3 7 6 2)); }}
  frontAndBack {{ type empty; faces ((0 3 2 1) (4 5 6 7)); }}
);
""")
    write_dict(root / "system/setFieldsDict", "dictionary", f"""defaultFieldValues (volScalarFieldValue alpha.water 0);
regions (boxToCell {{ box (0 0 -1) ({A} {A} 1); fieldValues (volScalarFieldValue alpha.water 1); }});
""")
    write_dict(root / "system/controlDict", "dictionary", f"""application interFoam;
startFrom startTime; startTime 0; stopAt endTime; endTime {end_time:.10g};
deltaT {min(1e-4, end_time):.10g}; writeControl adjustable; writeInterval {write_interval:.10g};
purgeWrite 0; writeFormat ascii; writePrecision 8; writeCompression off;
timeFormat general; timePrecision 8; runTimeModifiable no;
adjustTimeStep yes; maxCo {MAX_CO}; maxAlphaCo {MAX_CO}; maxDeltaT 1;
""")
    write_dict(root / "system/fvSchemes", "dictionary", """ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes { div(rhoPhi,U) MOMENTUM; div(phi,alpha) Gauss vanLeer;
  div(phirb,alpha) Gauss linear; div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""".replace("MOMENTUM", MOMENTUM[case.momentum]))
    write_dict(root / "system/fvSolution", "dictionary", """solvers {
  "alpha.water.*" { nAlphaCorr 2; nAlphaSubCycles 1; cAlpha 1; MULESCorr yes; nLimiterIter 3;
                    solver smoothSolver; smoother symGaussSeidel; tolerance 1e-8; relTol 0; }
  "pcorr.*" { solver PCG; preconditioner DIC; tolerance 1e-5; relTol 0; }
  p_rgh { solver GAMG; smoother DIC; tolerance 1e-7; relTol 0.05; }
  p_rghFinal { solver GAMG; smoother DIC; tolerance 1e-7; relTol 0; }
  "(U|UFinal)" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-6; relTol 0; }
}
PIMPLE { momentumPredictor no; nOuterCorrectors 1; nCorrectors 3; nNonOrthogonalCorrectors 0; }
relaxationFactors { equations { ".*" 1; } }
""")
    write_dict(root / "system/decomposeParDict", "dictionary", f"""numberOfSubdomains {ranks};
method simple; coeffs {{ n ({ranks} 1 1); delta 0.001; }}
""")
    write_dict(root / "constant/g", "uniformDimensionedVectorField", f"dimensions [0 1 -2 0 0 0 0];\nvalue (0 {-G} 0);\n")
    write_dict(root / "constant/transportProperties", "dictionary", f"""phases (water air);
water {{ transportModel Newtonian; nu {NU_WATER}; rho {RHO_WATER}; }}
air {{ transportModel Newtonian; nu {NU_AIR}; rho {case.rho_air}; }}
sigma 0;
""")
    write_dict(root / "constant/turbulenceProperties", "dictionary", "simulationType laminar;\n")
    walls = "walls {{ type {}; }} frontAndBack {{ type empty; }}"
    write_dict(root / "0/U", "volVectorField", "dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 0);\n"
          f"boundaryField {{ {walls.format('slip')}\n"
          "  atmosphere { type pressureInletOutletVelocity; value uniform (0 0 0); } }\n")
    write_dict(root / "0/p_rgh", "volScalarField", "dimensions [1 -1 -2 0 0 0 0]; internalField uniform 0;\n"
          "boundaryField { walls { type fixedFluxPressure; value uniform 0; } frontAndBack { type empty; }\n"
          "  atmosphere { type totalPressure; p0 uniform 0; } }\n")
    write_dict(root / "0/alpha.water", "volScalarField", "dimensions [0 0 0 0 0 0 0]; internalField uniform 0;\n"
          f"boundaryField {{ {walls.format('zeroGradient')}\n"
          "  atmosphere { type inletOutlet; inletValue uniform 0; value uniform 0; } }\n")


def interfoam_accuracy(env, plan, case: FoamCase = FoamCase()) -> dict:
    """One run writing every output interval: the score against Martin & Moyce, and the
    history (times, column heights, dx) for the converged comparison."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        write_case(root, plan, T_END, plan.output_dt, case=case)
        foam(env, root, "blockMesh")
        foam(env, root, "setFields")
        _, _, log = foam(env, root, "interFoam")
        times = sorted((p for p in root.iterdir() if is_time(p.name)), key=lambda p: float(p.name))
        n = plan.nx * plan.nz
        alpha = np.stack([read_alpha(p / "alpha.water", n) for p in times])
    H = alpha.reshape(len(times), plan.nz, plan.nx).sum(1) * plan.dz  # blockMesh orders cells x fastest
    t = np.array([float(p.name) for p in times])
    vol = alpha[[0, -1]].sum(1) * plan.dx * plan.dz
    return {**accuracy(t, H, plan), "steps": steps_of(log), "volume_change": float(vol[1] / vol[0] - 1)}


def accuracy(t, H, plan) -> dict:
    """Martin & Moyce scores of one run (half-a-cell reading, then each fixed depth) and
    its history for `converged_errors`."""
    score = v.score_dam_break(t, [v.column_front(h, plan.dx, plan.dz) for h in H], H[:, 0], 1, REFERENCE_DATA, A)
    at_depth = {label(d): v.score_dam_break(t, [v.front_at_thickness(h, plan.dx, d) for h in H], H[:, 0], 1,
                                            REFERENCE_DATA, A)["front_rms"] for d in THICKNESSES}
    return {**score, "front_rms_at_depth": at_depth, "history": (t, H, plan.dx)}


def label(depth: float) -> str:
    return f"{depth * 1e3:g} mm"


def converged_errors(history, references: dict) -> dict:
    """{reference: {depth: RMS relative front difference over CONVERGED_WINDOW}}."""
    T = np.linspace(*CONVERGED_WINDOW, 109)

    def fronts(hist, depth):
        t, H, dx = hist
        return np.interp(T, t * np.sqrt(G / A), [v.front_at_thickness(h, dx, depth) for h in H])

    return {name: {label(d): float(np.sqrt(np.mean((fronts(history, d) / fronts(ref, d) - 1) ** 2)))
                   for d in THICKNESSES} for name, ref in references.items()}


def interfoam_cost(env, plan, repeats: int, ranks: int, case: FoamCase = FoamCase()) -> dict:
    """Median wall and CPU seconds of runs that write only the last field, less the
    start-up (a one-step run's wall, reported apart)."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        write_case(root, plan, T_END, T_END, ranks, case)
        foam(env, root, "blockMesh")
        foam(env, root, "setFields")
        if ranks > 1:
            foam(env, root, "decomposePar", "-force")
        runs, log = [], ""
        for _ in range(repeats):
            wall, cpu, log = foam(env, root, "interFoam", ranks=ranks)
            runs.append((wall, cpu))
        write_case(root, plan, 1e-4, 1e-4, ranks, case)  # one step of deltaT: the start-up
        startup, startup_cpu, _ = foam(env, root, "interFoam", ranks=ranks)
    wall = statistics.median(w for w, _ in runs) - startup
    cpu = statistics.median(c for _, c in runs) - startup_cpu
    return {"wall_s": wall, "cpu_s": cpu, "startup_s": startup, "runs_s": [w for w, _ in runs],
            "steps": steps_of(log), "ranks": ranks}


# -- ours --------------------------------------------------------------------------------
def ours(f, precision, repeats) -> dict:
    """Our grid on the dam break at spacing factor f: the scores (a run with snapshots,
    `validation.dam_break_history`) and the cost of the jitted rollout without them
    (compile apart; median wall and process CPU seconds of `repeats` calls)."""
    solver, plan, params = v.setup(v.dam_break_scene(1, A), T_END, spacing(f), precision)
    fn = jax.jit(lambda p: rollout(solver, p, plan, checkpoint=False)[1].water_volume)
    timing, _ = compile_and_time(fn, params, repeats=repeats)
    return {"plan": plan, "wall_s": timing["median_s"], "cpu_s": timing["cpu_median_s"], "runs_s": timing["runs_s"],
            "compile_s": timing["compile_s"], "steps": plan.n_steps, **ours_accuracy(f, precision)}


def ours_accuracy(f, precision, **switches) -> dict:
    t, H, _, vol, plan = v.dam_break_history(1, spacing(f), A, precision, **switches)
    return {**accuracy(t, H, plan), "volume_change": float(vol[-1] / vol[0] - 1)}


def converged_references(env, f, case: FoamCase) -> dict:
    """The converged answers at spacing factor f, scored like the rows: ours (float64),
    interFoam without air's inertia (the same one-fluid model) and interFoam with air (its
    own two-phase model); their histories are the references of `converged_errors`."""
    plan = v.setup(v.dam_break_scene(1, A), T_END, spacing(f))[1]
    runs = {"ours float64": {**ours_accuracy(f, "float64", dt_scale=REFERENCE_DT_SCALE),
                             "dt_scale": REFERENCE_DT_SCALE},
            AIRLESS_KEY: interfoam_accuracy(env, plan, replace(case, rho_air=AIRLESS)),
            "interFoam 1 rank": interfoam_accuracy(env, plan, case)}
    histories = {model_of(k): r.pop("history") for k, r in runs.items()}
    mutual = converged_errors(histories["ours"], {"interFoam without air": histories["interFoam without air"]})
    return {"factor": f, "nx": plan.nx, "nz": plan.nz, "histories": histories, "runs": runs,
            "ours_vs_interfoam_without_air": mutual["interFoam without air"]}


def model_of(key: str) -> str:
    """The model a run's key solves, named as its code's converged reference: the one a
    run is held to in the chart and docs/benchmarks.md (ours and interFoam without air also meet
    the other code's; the two agree to `ours_vs_interfoam_without_air`)."""
    return "ours" if key.startswith("ours") else "interFoam without air" if key == AIRLESS_KEY else "interFoam"


def rates(r, cells, t_end) -> dict:
    cell_steps = cells * r["steps"]
    return {"cell_steps_per_wall_s": cell_steps / r["wall_s"], "cell_steps_per_cpu_s": cell_steps / r["cpu_s"],
            "wall_per_sim_s": r["wall_s"] / t_end, "cpu_per_sim_s": r["cpu_s"] / t_end}


CHART_DEPTH = label(0.005)


def chart(out, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("wall", "front_rms", "front RMS relative error vs Martin & Moyce (n^2 = 1)"),
              ("cpu", "front_rms", "front RMS relative error vs Martin & Moyce (n^2 = 1)")]
    if out.get("reference"):
        xlabel = (f"front ({CHART_DEPTH} deep) vs the converged solution of its own model\n"
                  f"(the same code at x{out['reference']['factor']:g})")
        panels.append(("wall", "converged", xlabel))
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4.4))
    for ax, (per, what, xlabel) in zip(axes, panels, strict=True):
        lines = {}
        for row in out["rows"]:
            for key, r in row["runs"].items():
                err = r["front_rms"] if what == "front_rms" else converged_error(key, r)
                if err is not None:
                    lines.setdefault(key, []).append((err, r[f"{per}_per_sim_s"], row["factor"]))
        for key, pts in lines.items():
            pts.sort(key=lambda p: -p[2])
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-" if "ours" in key else "s--", ms=4, label=key)
            for e, c, f in pts:
                if f == 1.0:
                    ax.loglog(e, c, "*", ms=12, color="k")
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(f"{'wall' if per == 'wall' else 'CPU'} s per simulated s")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Dam break: plungerjax grid against interFoam on the same cells (star: the paper's spacing)",
                 fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def converged_error(key: str, run: dict) -> float | None:
    """A run's front error (CHART_DEPTH) against the converged solution of its own model."""
    return run.get("vs_converged", {}).get(run.get("held_to"), {}).get(CHART_DEPTH)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", default="2.83,2,1.41,1", help="multiples of the paper's grid spacing")
    ap.add_argument("--precisions", default="float64,float32", help="ours")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--parallel", type=int, default=2, help="MPI ranks of the parallel interFoam run (1: none)")
    ap.add_argument("--reference", type=float, default=0.5,
                    help="spacing factor of the converged reference runs (0: none; ~3 min at 0.5)")
    ap.add_argument("--momentum-scheme", choices=sorted(MOMENTUM), default="linearUpwind",
                    help="interFoam's momentum advection (upwind: first order, more numerical dissipation)")
    ap.add_argument("--quick", action="store_true", help="the coarsest spacing, float32, one repeat, no reference")
    a = ap.parse_args()
    env = openfoam_env()
    if env is None:
        print("interFoam is not installed (Debian: apt-get install openfoam): nothing measured, nothing written")
        return
    factors = [2.83] if a.quick else [float(x) for x in a.factors.split(",")]
    precisions = ["float32"] if a.quick else a.precisions.split(",")
    repeats = 1 if a.quick else a.repeats
    version = subprocess.run(["interFoam", "-help"], env=env, capture_output=True, text=True, check=False).stdout
    case = FoamCase(momentum=a.momentum_scheme)
    name = "interfoam_dambreak" + ("" if case.momentum == "linearUpwind" else f"-{case.momentum}")  # the tables': the first
    reference, histories = None, {}
    if a.reference > 0 and not a.quick:
        reference = converged_references(env, a.reference, case)
        histories = reference.pop("histories")
        print(f"x{a.reference:g} references: ours and interFoam without air differ by "
              + ", ".join(f"{100 * e:.2f}% at {k}" for k, e in reference["ours_vs_interfoam_without_air"].items()),
              flush=True)
    rows = []
    for f in factors:
        row = {"factor": f, "runs": {}}
        for prec in precisions:
            r = ours(f, prec, repeats)
            plan = r.pop("plan")
            row.update(nx=plan.nx, nz=plan.nz, dx=plan.dx, dz=plan.dz, cells=plan.nx * plan.nz)
            row["runs"][f"ours {prec}"] = {**r, "dt": plan.dt, **rates(r, row["cells"], T_END)}
        for run_case, ranks_list in ((case, sorted({1, a.parallel})), (replace(case, rho_air=AIRLESS), [1])):
            acc = interfoam_accuracy(env, plan, run_case)
            for ranks in ranks_list:
                c = interfoam_cost(env, plan, repeats, ranks, run_case)
                airless = run_case.rho_air == AIRLESS
                key = AIRLESS_KEY if airless else f"interFoam {ranks} rank{'s' if ranks > 1 else ''}"
                row["runs"][key] = {**acc, **c, "steps_accuracy_run": acc["steps"], **rates(c, row["cells"], T_END)}
        base = row["runs"]["interFoam 1 rank"]
        for key, r in row["runs"].items():
            hist = r.pop("history")
            if histories:
                r["vs_converged"] = converged_errors(hist, histories)
                r["held_to"] = model_of(key)
            r["ratio_cell_steps_per_wall_s"] = r["cell_steps_per_wall_s"] / base["cell_steps_per_wall_s"]
            r["ratio_cell_steps_per_cpu_s"] = r["cell_steps_per_cpu_s"] / base["cell_steps_per_cpu_s"]
            r["ratio_wall_per_sim_s"] = r["wall_per_sim_s"] / base["wall_per_sim_s"]
            conv = converged_error(key, r)
            print(f"x{f:g} {key}: {r['wall_s']:.2f} s ({r['steps']} steps), Martin & Moyce {r['front_rms']:.4f}"
                  + (f", converged ({CHART_DEPTH}) {conv:.4f}" if conv is not None else ""), flush=True)
        rows.append(row)
        out = {"case": "dam break n^2 = 1, a = 0.1 m, 0.6 m tank, free slip, laminar", "t_end": T_END,
               "interfoam": openfoam_version(version), "interfoam_max_courant": MAX_CO, "cpu_count": os.cpu_count(),
               "interfoam_momentum": MOMENTUM[case.momentum],
               "depths_m": list(THICKNESSES), "converged_window_T": list(CONVERGED_WINDOW), "reference": reference,
               "rows": rows, "ratios": "ours / interFoam 1 rank, same run; > 1 in cell_steps_per_*: ours faster"}
        write(name, out)  # after every spacing: a killed run keeps what it finished
    chart(out, RESULTS / f"{name}.png")


if __name__ == "__main__":
    main()
