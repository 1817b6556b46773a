"""Write the notebooks of this folder from the cell sources below, and optionally execute them.

    python notebooks/build.py                      # (re)write the .ipynb files, no outputs
    python notebooks/build.py --execute            # and run them in place at the paper preset
    python notebooks/build.py --execute --resolution coarse --t-end 0.45

The committed notebooks carry the outputs of `--execute` at the paper preset. They read
the results files in `results/<resolution>/` when those hold exactly the same runs (for
example from `plungerjax run CASE --solver S --resolution paper --t-end 1.2 --frames 0.04
--out results/paper`) and run what is missing. tests/notebook_runner.py executes every
notebook at the coarse preset with the parameters injected after the `parameters` cell.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

PARAMETERS = '''\
# Parameters (the tests inject their own after this cell: tests/notebook_runner.py)
resolution = "paper"   # spacing preset: "coarse" (a quick look), "paper" (the paper's grid and particle spacing)
t_end = 1.2            # [s] simulated time
frames = 0.04          # [s] animation frame interval (field snapshots)
results_dir = None     # results files are read from here when they hold the same run, else written
figures_dir = None     # figures are written here'''

SETUP = '''\
from pathlib import Path

from IPython.display import Image, Markdown, display

from plungerjax.paper import comparison_rows, markdown_table, run_case
from plungerjax.plots import paper_figures

results_dir = Path(results_dir or f"../results/{resolution}")
figures_dir = Path(figures_dir or f"figures/{resolution}")'''

CASES = {
    "I": dict(name="L10H10M3", depth=0.10, start="3 cm below", figs="2 to 5 and 14(a)",
              what="The box starts partly submerged (its bottom 3 cm under the still-water level) and is "
                   "released from rest: no impact, the wave is made by the box pushing water aside as it sinks."),
    "II": dict(name="L10H10P3", depth=0.10, start="3 cm above", figs="6 to 9 and 14(b)",
               what="The box falls 3 cm through air and hits the water at 0.77 m/s: the default case of "
                    "`plungerjax run`, and the one whose wave heights the paper quotes (H/h about 0.4 at "
                    "x = 0.40 m and 0.3 at 0.85 m)."),
    "III": dict(name="L10H18P3", depth=0.18, start="3 cm above", figs="10 to 13 and 14(c); forces at 0.4 s",
                what="The same drop into deeper water (18 cm): a longer fall through the water, a box that "
                     "is still moving at t = 0.4 s, where the paper tabulates the forces on its faces."),
}


def case_notebook(key: str, discussion: str) -> nbformat.NotebookNode:
    c = CASES[key]
    intro = f"""\
# Case {key}: {c['name']}

Yim et al. (2008), Case {key}: a box 10 cm long and 10 cm high (density 1330 kg/m^3) against the
end wall of a flume with {100 * c['depth']:.0f} cm of still water, its bottom {c['start']} the
still-water level. {c['what']}

This notebook runs (or reads) the case with both models, the RANS/VOF grid solver and the SPH
particle solver, each coupled to the box by dynamic equilibrium, and draws the paper's figures
{c['figs']} from the results files. Change `resolution` to `"coarse"` for a run of a few minutes."""
    figures = f'''\
results = [run_case("{c['name']}", solver, resolution=resolution, t_end=t_end, frames=frames, out=results_dir)
           for solver in ("rans", "sph")]
for r in results:
    print(f"{{r.solver:5s}} {{r.plan.resolution}}: {{r.plan.n_steps}} steps of {{r.plan.dt:.3g}} s, "
          f"box stop {{float(r.body.t_stop):.3f}} s")
paths = {{p.name.split("-")[-1]: p for p in paper_figures(results, figures_dir)}}'''
    cells = [
        new_markdown_cell(intro),
        new_code_cell(PARAMETERS, metadata={"tags": ["parameters"]}),
        new_code_cell(SETUP),
        new_code_cell(figures),
        new_markdown_cell("## Box displacement (paper Figs. 2b, 6b, 10b)\n\nThe box bottom above the flume "
                          "bottom; dotted verticals mark where each model's box comes to rest on the bottom."),
        new_code_cell('display(Image(filename=paths["displacement.png"]))'),
        new_markdown_cell("## Free-surface elevation at the gauges (paper Figs. 3, 7, 13)\n\nThe legend gives "
                          "each model's leading-wave height over depth (crest above the still-water level)."),
        new_code_cell('display(Image(filename=paths["gauges.png"]))'),
        new_markdown_cell("## Free surface and box at t = 0.32 s (paper Figs. 2a, 6a, 10a)"),
        new_code_cell('display(Image(filename=paths["surface.png"]))'),
        new_markdown_cell("## Pressure and velocity at t = 0.2, 0.4, 0.6, 0.8 s (paper Figs. 4-5, 8-9, 11-12)\n\n"
                          "One colour scale for both models; SPH velocities are averaged on the same 2 cm "
                          "lattice as the grid's arrows."),
        new_code_cell('display(Image(filename=paths["flow.png"]))'),
        new_markdown_cell("## Turbulence intensity of the grid model (paper Fig. 14)\n\n"
                          "sqrt(2k/3): the rms of one velocity component if the turbulence were isotropic."),
        new_code_cell('display(Image(filename=paths["turbulence.png"]))'),
        new_markdown_cell("## Animation of the free surface and box"),
        new_code_cell('if f"{results[0].scene.name}.gif" in paths:\n'
                      '    display(Image(filename=paths[f"{results[0].scene.name}.gif"]))'),
        new_markdown_cell("## The paper's numbers beside ours"),
        new_code_cell("display(Markdown(markdown_table(comparison_rows(results))))"),
        new_markdown_cell(discussion),
    ]
    return _notebook(cells)


COMPARE_INTRO = """\
# The two models side by side, all three cases

Both models are run (or read) for the paper's three cases; the figure puts their gauge
records on one page and the table lines up the leading-wave heights, arrival times and
stop times against what the paper reports."""

COMPARE_CASES = '''
cases = ("I", "II", "III")  # the paper's cases to compare'''

COMPARE_RUNS = '''\
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

from plungerjax.paper import PAPER, case_numbers
from plungerjax.scene import CASES

runs = {key: [run_case(name, solver, resolution=resolution, t_end=t_end, frames=frames, out=results_dir)
              for solver in ("rans", "sph")] for key, name in CASES.items() if key in cases}'''

COMPARE_FIGURE = '''\
fig, axs = plt.subplots(2, len(runs), figsize=(13 * len(runs) / 3, 5.5), sharex=True, constrained_layout=True,
                        squeeze=False)
for j, (key, results) in enumerate(runs.items()):
    for g in range(2):
        ax = axs[g, j]
        for r, style in zip(results, ({"color": "tab:blue"}, {"color": "tab:orange", "ls": "--"})):
            ax.plot(np.asarray(r.gauges.time), 100 * np.asarray(r.gauges.eta[:, g]), label=r.solver, **style)
        ax.set_title(f"Case {key} ({results[0].scene.name}), x = {float(results[0].gauges.x[g]):.2f} m", fontsize=9)
        ax.grid(alpha=0.3)
    axs[1, j].set_xlabel("time since release [s]")
axs[0, 0].set_ylabel("eta [cm]"); axs[1, 0].set_ylabel("eta [cm]"); axs[0, 0].legend()
figures_dir.mkdir(parents=True, exist_ok=True)
fig.savefig(figures_dir / "compare-gauges.png", dpi=110)
plt.close(fig)
display(Image(filename=figures_dir / "compare-gauges.png"))'''

COMPARE_TABLE = '''\
rows = ["| case | model | H/h at 0.40 m | H/h at 0.85 m | decay 0.40 -> 0.85 | crest at 0.40 m [s] | "
        "crest at 0.85 m [s] | bottom stop [s] | Re | Fr |", "|---|---|---|---|---|---|---|---|---|---|"]
for key, results in runs.items():
    ref = PAPER.get(results[0].scene.name, {}).get("H_over_h")
    if ref:
        rows.append(f"| {key} | paper | {ref[0.40]:.2f} | {ref[0.85]:.2f} | {ref[0.85] / ref[0.40]:.2f} | | | | | |")
    for r in results:
        n = case_numbers(r)
        g1, g2 = n["gauges"][0.4], n["gauges"][0.85]
        stop = f"{n['t_stop']:.3f}" if np.isfinite(n["t_stop"]) else f"rests at {n['t_rest']:.2f}"
        rows.append(f"| {key} | {r.solver} | {g1['H_over_h']:.3f} | {g2['H_over_h']:.3f} | "
                    f"{g2['H_over_h'] / g1['H_over_h']:.2f} | {g1['crest_time']:.2f} | {g2['crest_time']:.2f} | "
                    f"{stop} | {n['flow']['reynolds']:.2g} | {n['flow']['froude']:.2f} |")
summary = "\\n".join(rows)
display(Markdown(summary))
per_case = "\\n\\n".join(f"Case {key} ({results[0].scene.name}):\\n\\n" + markdown_table(comparison_rows(results))
                         for key, results in runs.items())
(figures_dir / "numbers.md").write_text(summary + "\\n\\n" + per_case + "\\n")'''


def compare_notebook(discussion: str) -> nbformat.NotebookNode:
    return _notebook([
        new_markdown_cell(COMPARE_INTRO),
        new_code_cell(PARAMETERS + COMPARE_CASES, metadata={"tags": ["parameters"]}),
        new_code_cell(SETUP),
        new_code_cell(COMPARE_RUNS),
        new_markdown_cell("## Gauge records, grid (solid) and SPH (dashed)"),
        new_code_cell(COMPARE_FIGURE),
        new_markdown_cell("## Leading waves and the box, both models, all cases\n\n"
                          "Re = V L / nu and Fr = V / sqrt(g h) with V the box's mean speed through the water "
                          "(`plungerjax.paper`: the reading that reproduces the paper's ranges)."),
        new_code_cell(COMPARE_TABLE),
        new_markdown_cell("## Each case in full: the paper's numbers beside ours\n\n"
                          "Face forces at 0.4 s from the grid model only (the SPH solver records the total "
                          "force on the box, `plungerjax.paper.face_forces` says why)."),
        new_code_cell('display(Markdown(per_case))'),
        new_markdown_cell(discussion),
    ])


WALK_PARAMETERS = '''\
# Parameters (the tests inject their own after this cell: tests/notebook_runner.py)
resolution = "paper"   # spacing preset of the sweep
t_end = 1.0            # [s] simulated time of the sweep (the crest passes 0.85 m by ~0.9 s)
frames = 0.04          # (unused here: the case notebooks' parameter)
results_dir = None
figures_dir = None
n_drops = 4            # drop heights in the sweep (-3 to +3 cm)
calib_t_end = 0.2      # [s] window of the twin calibration (coarse, float64)
calib_iterations = 5   # L-BFGS iterations at most'''

WALK_INTRO = """\
# A sweep and a calibration, step by step

**Sweep.** How does the leading wave depend on the drop height? `plungerjax.sweep.sweep`
runs Case II for several initial box positions with one shared plan (the envelope of the
members: the highest start sets the time step and the domain) and returns one result with
a leading sweep axis. On a few CPU cores `strategy="loop"` (members in turn through one
compiled chunk) is 1.2x faster than one vmapped batch (`benchmarks/sweep_speed.py`); on an
accelerator the batch wins. The command line does the same: `plungerjax sweep L10H10P3
--drop-height -0.03:0.06:5 --strategy loop`.

**Calibration.** Gauge records in, friction coefficient out: `plungerjax.calibrate.calibrate`
differentiates the gauge misfit through the whole simulation (a checkpointed `lax.scan`) and
fits mu with L-BFGS. Here a twin experiment: records made with mu = 0.66, exported to CSV as a
user would bring them, and the fit started from mu = 0.2."""

WALK_SWEEP = '''\
import numpy as np

from plungerjax import from_name
from plungerjax.sweep import leading_waves, sweep, write_sweep
from plungerjax.plots import plot_sweep

scene = from_name("L10H10P3")
drops = np.linspace(-0.03, 0.03, n_drops)  # [m] initial box bottom above the still water (Table 1's range)
sw = sweep(scene, "rans", resolution=resolution, t_end=t_end, strategy="loop", start=drops)  # a bar in the notebook
results_dir.mkdir(parents=True, exist_ok=True)
write_sweep(sw, results_dir / "L10H10P3-rans-sweep.h5")
lw = leading_waves(sw)
rows = ["| drop height [cm] | H/h at 0.40 m | H/h at 0.85 m | arrival at 0.85 m [s] |", "|---|---|---|---|"]
rows += [f"| {100 * d:+.1f} | {lw['height'][i, 0]:.3f} | {lw['height'][i, 1]:.3f} | {lw['arrival'][i, 1]:.2f} |"
         for i, d in enumerate(drops)]
display(Markdown("\\n".join(rows)))
figures_dir.mkdir(parents=True, exist_ok=True)
plot_sweep([sw], figures_dir / "sweep-drop-height.png")
display(Image(filename=figures_dir / "sweep-drop-height.png"))'''

WALK_RECORDS = '''\
import jax

jax.config.update("jax_enable_x64", True)
import plungerjax as pj
from plungerjax.calibrate import calibrate, plot_history, write_calibration
from plungerjax.io import write_gauges_csv

# a short flume (0.5 m) so that the twin runs in minutes; box 3 cm under the water, gauge at 0.25 m
twin = pj.Scene(name="twin", flume=pj.Flume(length=0.5, height=0.45), water=pj.Water(depth=0.1),
                box=pj.Box(length=0.1, start=-0.03), gauges=pj.Gauges((0.25,)),
                run=pj.RunSettings(t_end=calib_t_end, resolution="coarse", precision="float64"))
plan = pj.plan(twin, "rans")
truth = pj.simulate(twin, "rans", twin.params().replace(friction=0.66), plan)
csv = write_gauges_csv(truth, results_dir / "twin-records.csv")
print(open(csv).read()[:300])
records = pj.read_records(csv)'''

WALK_FIT = '''\
fit = calibrate(twin, "rans", records, "mu", start={"mu": 0.2}, plan=plan, max_iter=calib_iterations,
                progress=False)
print(f"fitted mu = {fit.values['friction']:.4f} (truth 0.66, start 0.2) in {fit.iterations} iterations, "
      f"{fit.wall_s:.0f} s; loss {fit.history['loss'][0]:.3g} -> {fit.loss:.3g} cm^2; stopped: {fit.stopped}")
write_calibration(fit, results_dir / "twin-calibration.h5")
plot_history(fit, figures_dir / "twin-calibration.png", truth={"friction": 0.66})
display(Image(filename=figures_dir / "twin-calibration.png"))
# the twin's claims (the slow suite runs this cell: tests/test_notebook_walkthrough.py)
assert fit.loss <= 0.1 * fit.history["loss"][0], "the misfit did not fall by an order of magnitude"
assert abs(fit.values["friction"] - 0.66) <= 0.2 * abs(0.2 - 0.66), "mu did not move most of the way to 0.66"'''

WALK_END = """\
The same from the command line: `plungerjax export results/twin.h5 --gauges-csv records.csv`
turns any results file into records, and `plungerjax calibrate TWIN.toml --param mu --records
records.csv --start mu=0.2` fits them; its last line is `friction=...`. Over 0.2 s the friction
barely moves the wave (the misfit at the start is a fraction of a millimetre RMS), which is
why the fit needs float64 and a gradient rather than a parameter scan."""


def walkthrough_notebook() -> nbformat.NotebookNode:
    return _notebook([
        new_markdown_cell(WALK_INTRO),
        new_code_cell(WALK_PARAMETERS, metadata={"tags": ["parameters"]}),
        new_code_cell(SETUP),
        new_markdown_cell("## A sweep of drop heights (Case II, grid solver)\n\n"
                          "Over Table 1's range, -3 to +3 cm. Higher drops fail at the paper grid: a +6 cm "
                          "member stops with `SweepMemberFailed: sweep member 3 (start = 0.06): simulation "
                          "diverged at step 924 (t = 0.42 s): CFL (per VOF sweep) = 0.52, limit <= 0.5`, and "
                          "with a 0.8x shorter step (`dt_scale=0.8`) at t = 0.43 s with CFL 0.53: the water "
                          "squeezed from under the box as the gap closes runs faster the finer the step "
                          "(2.9 then 3.7 m/s), a squeeze-film jet that grows as the gap shrinks to the one cell "
                          "of the bottom stop, not a time-step error. The run stops with the cause rather than "
                          "returning a wrong answer; resolving it needs sub-stepped VOF advection (open)."),
        new_code_cell(WALK_SWEEP),
        new_markdown_cell("## Records: a twin run with mu = 0.66, written and read back as CSV"),
        new_code_cell(WALK_RECORDS),
        new_markdown_cell("## The fit: L-BFGS on the transformed friction coefficient"),
        new_code_cell(WALK_FIT),
        new_markdown_cell(WALK_END),
    ])


def _notebook(cells) -> nbformat.NotebookNode:
    for i, c in enumerate(cells):
        c.id = f"cell-{i:02d}"  # stable ids: rebuilding changes no line that did not change
    nb = new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    return nb


DISCUSSION_FILE = HERE / "discussion.md"


def discussions() -> dict[str, str]:
    """The discussion cells (what agrees with the paper, what does not, why we think so),
    kept in discussion.md under `## <notebook>` headings so that they can be edited as text."""
    text = DISCUSSION_FILE.read_text()
    out, key = {}, None
    for line in text.splitlines():
        if line.startswith("## "):
            key = line[3:].strip()
            out[key] = []
        elif key is not None:
            out[key].append(line)
    return {k: "## Discussion\n\n" + "\n".join(v).strip() for k, v in out.items()}


NOTEBOOKS = ("case_I", "case_II", "case_III", "compare_models", "calibration_and_sweep")


def build() -> dict[str, nbformat.NotebookNode]:
    d = discussions()
    nbs = {f"case_{k}": case_notebook(k, d[f"case_{k}"]) for k in CASES}
    nbs["compare_models"] = compare_notebook(d["compare_models"])
    nbs["calibration_and_sweep"] = walkthrough_notebook()
    return nbs


def inject(nb, **params) -> nbformat.NotebookNode:
    """A copy of nb with a cell setting `params` right after its `parameters` cell."""
    nb = nbformat.from_dict(nb)
    k = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
    src = "# Injected parameters\n" + "\n".join(f"{n} = {v!r}" for n, v in params.items())
    nb.cells.insert(k + 1, new_code_cell(src, metadata={"tags": ["injected-parameters"]}))
    return nb


def execute(nb, cwd: Path = HERE, timeout: int = 3600) -> nbformat.NotebookNode:
    """Run every cell (raising nbclient's CellExecutionError on the first error)."""
    from nbclient import NotebookClient

    NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}).execute()
    return nb


PAPER_PAGE = HERE.parent / "docs" / "paper.md"  # its table of the paper's numbers beside ours
MARKERS = ("<!-- paper:begin -->", "<!-- paper:end -->")


def update_paper_page(numbers: Path, page: Path = PAPER_PAGE) -> None:
    """Put numbers.md (written by compare_models at the paper preset) between the markers of
    docs/paper.md (the README quotes Case II's headline numbers from it)."""
    text = page.read_text()
    a, b = text.index(MARKERS[0]) + len(MARKERS[0]), text.index(MARKERS[1])
    page.write_text(text[:a] + "\n" + numbers.read_text() + text[b:])
    print(f"updated {page} from {numbers}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--execute", action="store_true", help="run the notebooks in place (outputs kept)")
    ap.add_argument("--only", help="comma list of notebook names")
    ap.add_argument("--resolution", help="inject a resolution (default: the notebooks' paper preset)")
    ap.add_argument("--t-end", type=float, help="inject a t_end [s]")
    args = ap.parse_args(argv)
    only = set(args.only.split(",")) if args.only else set(NOTEBOOKS)
    for name, nb in build().items():
        if name not in only:
            continue
        params = {k: v for k, v in (("resolution", args.resolution), ("t_end", args.t_end)) if v is not None}
        if params:
            nb = inject(nb, **params)
        if args.execute:
            print(f"executing {name} ...", file=sys.stderr, flush=True)
            execute(nb)
        nbformat.validate(nb)
        nbformat.write(nb, HERE / f"{name}.ipynb")
        print(f"wrote {HERE / f'{name}.ipynb'}")
    numbers = HERE / "figures" / "paper" / "numbers.md"
    if args.execute and "compare_models" in only and args.resolution in (None, "paper") and numbers.exists():
        update_paper_page(numbers)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
