"""The `plungerjax` command: cases, show, run, sweep, calibrate, export."""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
from pathlib import Path

from .choices import BoxMotion
from .errors import PlungerError, ResultsExist, SceneError, SolverNotAvailable
from .plan import PRESETS, SOLVERS, SWITCH_CHOICES
from .solver import planning

DEFAULT_CASE = "L10H10P3"


def _scene(spec: str, resolution=None, t_end=None, frames=None):
    from .paper import figure_scene

    return figure_scene(spec, resolution, t_end, frames)


def cmd_cases(args) -> int:
    from .scene import CASES, TABLE1, from_name, valid_names

    label = {v: k for k, v in CASES.items()}
    names = valid_names() if args.all else list(TABLE1)
    print(f"{'test':<11} {'L [m]':>6} {'h [m]':>6} {'start [m]':>10}  {'Table 1':<8} case")
    for name in names:
        s = from_name(name)
        listed = "yes" if name in TABLE1 else "no"
        print(f"{name:<11} {s.box.length:>6.2f} {s.water.depth:>6.2f} {s.box.start:>+10.2f}  {listed:<8} "
              f"{label.get(name, '')}")
    print(f"\n{len(names)} tests; start = initial box bottom above the still-water level. "
          "Any L{5,10,15}H{6,10,18,23}{P3,M3,PM0} is valid (--all lists them).")
    return 0


def cmd_show(args) -> int:
    from .plan import plan
    from .scenefile import scene_to_toml

    scene = _scene(args.case, args.resolution, args.t_end)
    if args.toml:
        sys.stdout.write(scene_to_toml(scene))
        return 0
    print(scene_to_toml(scene))
    print(plan(scene, args.solver).describe())
    return 0


def _switches(args) -> dict:
    """Plan switches given on the command line."""
    sw = {}
    if getattr(args, "kernel", None):
        sw["sph_kernel"] = args.kernel
    if getattr(args, "density_diffusion", None) is not None:
        sw["density_diffusion"] = args.density_diffusion
    if getattr(args, "trajectory", None):
        sw["box_motion"] = "prescribed"
    if getattr(args, "bottom", None):
        sw["bottom"] = args.bottom
    if getattr(args, "air", None):
        sw["air"] = args.air
    if getattr(args, "friction_model", None):
        sw["friction_model"] = args.friction_model
    if getattr(args, "dt_scale", None) is not None:
        sw["dt_scale"] = args.dt_scale
    return sw


def cmd_run(args) -> int:
    from .plan import plan
    from .plots import plot_result, plot_snapshot
    from .simulate import simulate

    if args.from_file:
        from .io import read_run

        scene, p, args.solver, trajectory = read_run(args.from_file)
    else:
        scene = _scene(args.case, args.resolution, args.t_end, frames=args.frames)
        trajectory = None
        table = args.trajectory or scene.run.trajectory  # the flag wins over the scene file's [run]
        if table:
            followers = [n for n in SOLVERS if BoxMotion.PRESCRIBED in planning(n).BOX_MOTIONS]
            if args.solver not in followers:
                raise SceneError("--trajectory", table, f"only with --solver {' or '.join(followers)}")
            from .trajectory import Trajectory

            trajectory = Trajectory.read(table)
        p = plan(scene, args.solver, precision=args.precision, **_switches(args))
    if not args.quiet:
        print(p.describe(), file=sys.stderr)
    out = Path(args.out)
    h5 = out / f"{scene.name}-{args.solver}.h5"
    _refuse_to_lose(h5, scene, p, args)
    result = simulate(scene, args.solver, plan=p, progress=False if args.quiet else None, out=out,
                      checkpoint_every=args.checkpoint_every, resume=args.resume, trajectory=trajectory)
    pngs = [out / f"{scene.name}-{args.solver}.png"]
    plot_result(result, pngs[0])
    if result.fields:
        pngs.append(out / f"{scene.name}-{args.solver}-snapshot.png")
        plot_snapshot(result, pngs[-1], t=0.32)
    print(f"wrote {h5}")
    for png in pngs:
        print(f"wrote {png}")
    return 0


def _refuse_to_lose(h5: Path, scene, p, args) -> None:
    """Stop before a run replaces another run's results file, or resumes from nothing,
    unless --force."""
    from .io import run_differences

    if args.force:
        return
    checkpoint = h5.with_suffix(".checkpoint.h5")
    if args.resume and not checkpoint.is_file():
        raise SceneError("--resume", str(checkpoint), "a run's checkpoint there (none found); "
                         "--force starts from t = 0")
    if h5.is_file():
        differences = run_differences(h5, scene, p, args.solver)
        if differences:
            raise ResultsExist(h5, differences)


SWEEP_FLAGS = {"drop_height": "start", "mu": "friction", "alpha": "alpha", "density": "density", "depth": "depth",
               "box_length": "length"}


def cmd_sweep(args) -> int:
    from .plots import plot_sweep
    from .scenefile import load
    from .sweep import parse_values, sweep, table1_sweep

    out = Path(args.out)
    progress = False if args.quiet else None
    if args.table1:
        results = table1_sweep(args.solver, resolution=args.resolution or "coarse", precision=args.precision,
                               t_end=args.t_end, progress=progress, out=out, strategy=args.strategy)
        for depth, sw in results.items():
            png = out / f"table1-H{round(100 * depth)}-{args.solver}-sweep.png"
            plot_sweep([sw], png)
            print(f"wrote {png}")
        print(f"wrote {out / f'table1-{args.solver}.csv'}")
        return 0
    axes = {SWEEP_FLAGS[k]: parse_values(getattr(args, k), k.replace("_", "-"))
            for k in SWEEP_FLAGS if getattr(args, k) is not None}
    if not axes:
        raise SceneError("sweep", "no axis", "at least one of --drop-height, --mu, --alpha, --density, --depth, "
                         "--box-length (or --table1)")
    scene = load(args.case)
    sw = sweep(scene, args.solver, mode="zip" if args.zip else "product", resolution=args.resolution,
               precision=args.precision, t_end=args.t_end, batch_size=args.batch_size, progress=progress, out=out,
               on_failure="mark", strategy=args.strategy, switches=_switches(args), **axes)
    h5 = out / f"{scene.name}-{args.solver}-sweep.h5"
    print(f"wrote {h5}")
    plot_sweep([sw], out / f"{scene.name}-{args.solver}-sweep.png")
    print(f"wrote {out / f'{scene.name}-{args.solver}-sweep.png'}")
    for i, why in sw.failed.items():
        print(f"member {i} failed: {why}", file=sys.stderr)
    return 1 if sw.failed else 0


def _parse_pairs(spec: str | None, what: str) -> dict:
    if not spec:
        return {}
    out = {}
    for item in spec.split(","):
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise SceneError(what, item, "name=value pairs separated by commas (e.g. mu=0.2,alpha=0.02)") from None
        if not sep:
            raise SceneError(what, item, "name=value pairs separated by commas")
    return out


def _checkpoint_arg(value: str):
    """--checkpoint: a scheme name or a number of steps between saved states."""
    if value in ("planned", "auto", "outputs", "nested"):
        return value
    try:
        steps = int(value)
    except ValueError:
        raise SceneError("--checkpoint", value, "planned, auto, outputs, nested or a number of steps") from None
    if steps < 1:
        raise SceneError("--checkpoint", value, "a number of steps >= 1")
    return steps


def cmd_calibrate(args) -> int:
    from .calibrate import calibrate, write_calibration
    from .plan import plan
    from .records import read_records
    from .scenefile import load

    scene = load(args.case)
    if args.t_end is not None:
        scene = scene.replace(run=dataclasses.replace(scene.run, t_end=args.t_end))
    if args.records is None and args.body_records is None:
        raise SceneError("--records", None, "gauge records, --body-records, or both")
    records = None if args.records is None else read_records(args.records, scene.gauges.x)
    body = None
    if args.body_records is not None:
        from .trajectory import Trajectory

        body = Trajectory.read(args.body_records)
    window = None
    if args.window:
        try:
            t0, t1 = (float(v) for v in args.window.split(":"))
        except ValueError:
            raise SceneError("--window", args.window, "T0:T1 in seconds") from None
        window = (t0, t1)
    p = plan(scene, args.solver, resolution=args.resolution, precision=args.precision, **_switches(args))
    fit = calibrate(scene, args.solver, records, args.param, start=_parse_pairs(args.start, "--start"), plan=p,
                    optimizer=args.optimizer, max_iter=args.max_iter, window=window,
                    progress=not args.quiet, checkpoint=_checkpoint_arg(args.checkpoint),
                    uncertainty=False if args.noise is None else args.noise, gradient=args.gradient,
                    smoothing=args.smoothing, body_records=body, body_noise=args.body_noise,
                    max_standard_error=_parse_pairs(args.max_standard_error, "--max-standard-error"),
                    force=args.force, dry_run=args.dry_run)
    if args.dry_run:
        print(fit.describe())
        return 0
    path = write_calibration(fit, Path(args.out) / f"{scene.name}-calibration.h5")
    print(f"wrote {path}")
    print(f"stopped: {fit.stopped} after {fit.iterations} iterations, loss {fit.loss:.6g} {fit.loss_units}, "
          f"{fit.wall_s:.1f} s")
    if fit.standard_error is not None:
        noise = ", ".join(f"{k} {v * 1e3:g} mm" for k, v in (("gauges", fit.noise), ("box", fit.body_noise))
                          if v is not None)
        print(f"standard errors for record noise {noise}: "
              + ", ".join(f"{n} +- {e:.3g}" for n, e in fit.standard_error.items()))
    print(" ".join(f"{n}={v:.6g}" for n, v in fit.values.items()))
    return 0


def cmd_figures(args) -> int:
    import json

    from .io import atomic_path, read_result
    from .paper import case_numbers, comparison_rows, markdown_table
    from .plots import paper_figures, plot_sweep
    from .sweep import is_sweep_file, read_sweep

    groups: dict[str, list] = {}
    sweeps: dict[str, list] = {}
    for path in args.files:
        if not Path(path).is_file():
            raise SceneError("FILE", path, "an existing results file (.h5)")
        if is_sweep_file(path):
            sw = read_sweep(path)
            sweeps.setdefault(sw.result.scene.name, []).append(sw)
            continue
        r = read_result(path)
        groups.setdefault(r.scene.name, []).append(r)
    out = Path(args.out)
    for name, sws in sweeps.items():  # the solvers' sweeps of one scene, overlaid
        plot_sweep(sws, out / f"{name}-sweep.png")
        print(f"wrote {out / f'{name}-sweep.png'}")
    for name, results in groups.items():
        written = paper_figures(results, out, animation=not args.no_animation)
        table = out / f"{name}-numbers.md"
        with atomic_path(table) as tmp:
            Path(tmp).write_text(markdown_table(comparison_rows(results)) + "\n")
        numbers = out / f"{name}-numbers.json"
        with atomic_path(numbers) as tmp:
            Path(tmp).write_text(json.dumps([case_numbers(r) for r in results], indent=1, default=float) + "\n")
        for p in [*written, table, numbers]:
            print(f"wrote {p}")
    return 0


def cmd_bench(args) -> int:
    """`python -m benchmarks` of the source checkout this package runs from."""
    import subprocess

    root = Path(__file__).resolve().parents[1]
    if not (root / "benchmarks" / "__main__.py").is_file():
        raise SceneError("bench", str(root), "a source checkout with benchmarks/ (pip install -e . from a clone)")
    cmd = [sys.executable, "-m", "benchmarks", *(["--quick"] if args.quick else []),
           *(["--only", args.only] if args.only else [])]
    return subprocess.call(cmd, cwd=root)


def cmd_export(args) -> int:
    from .io import read_result, write_body_csv, write_forces_csv, write_gauges_csv

    writers = [(args.gauges_csv, write_gauges_csv), (args.body_csv, write_body_csv), (args.forces_csv, write_forces_csv)]
    if not any(out for out, _ in writers):
        print("nothing to export: give --gauges-csv, --body-csv or --forces-csv OUT.csv", file=sys.stderr)
        return 2
    result = read_result(args.file)
    for out, write in writers:
        if out:
            print(f"wrote {write(result, out, member=args.member)}")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="plungerjax", description="Simulate the waves made by a box falling into a 2D flume (Yim et al. 2008).")
    from . import __version__

    ap.add_argument("--version", action="version", version=f"plungerjax {__version__}")
    ap.add_argument("--log-level", choices=("DEBUG", "INFO", "WARNING", "ERROR"), default="WARNING",
                    help="the plungerjax logger's level on stderr (INFO: the plan; DEBUG: chunk times, guard "
                         "margins, progress)")
    sub = ap.add_subparsers(dest="command", required=True)
    case_help = "a test name (e.g. L10H18P3), a case (I, II, III) or a scene file (.toml)"

    c = sub.add_parser("cases", help="list the Table 1 tests")
    c.add_argument("--all", action="store_true", help="list every valid name, not just Table 1")
    c.set_defaults(func=cmd_cases)

    s = sub.add_parser("show", help="print a scene and its plan")
    s.add_argument("case", nargs="?", default=DEFAULT_CASE, help=case_help)
    s.add_argument("--resolution", choices=sorted(PRESETS), help="spacing preset (default: the scene's)")
    s.add_argument("--solver", choices=SOLVERS, default="rans")
    s.add_argument("--t-end", type=float, help="duration [s]")
    s.add_argument("--toml", action="store_true", help="print the scene as a scene file")
    s.set_defaults(func=cmd_show)

    r = sub.add_parser("run", help="run a case and write DIR/<case>-<solver>.h5 and a figure")
    r.add_argument("case", nargs="?", default=DEFAULT_CASE, help=case_help)
    r.add_argument("--solver", choices=SOLVERS, default="rans")
    r.add_argument("--resolution", choices=sorted(PRESETS))
    r.add_argument("--t-end", type=float, help="duration [s] (default: the scene's, 2 s)")
    r.add_argument("--precision", choices=("float32", "float64"))
    r.add_argument("--dt-scale", type=float, metavar="S", help="multiply the planned time step by S (default 1)")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--frames", type=float, metavar="DT",
                   help="also snapshot the fields every DT seconds (frames for `plungerjax figures --animate`)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--checkpoint-every", type=int, default=10, metavar="N",
                   help="write a state checkpoint every N chunks (0: never; default 10)")
    r.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")
    r.add_argument("--force", action="store_true",
                   help="replace a results file of a different run; --resume without a checkpoint starts from 0")
    r.add_argument("--from", dest="from_file", metavar="FILE.h5",
                   help="rerun a results file's run exactly: its scene, plan, solver and prescribed box "
                        "(the case and the physics flags are then ignored)")
    r.add_argument("--trajectory", metavar="FILE",
                   help="prescribe the box motion (sph, rans) from a time,z CSV or a results file's /body")
    r.add_argument("--bottom", choices=("free-slip", "smooth-wall"),
                   help="grid: the bed free-slip (default, the paper's) or with the law of the wall's shear")
    r.add_argument("--air", choices=("kept", "vented"),
                   help="grid: enclosed air keeps its volume (default) or is held at the atmosphere's pressure")
    r.add_argument("--friction-model", choices=SWITCH_CHOICES["friction_model"],
                   help="the box's wall friction (body.py): excess (default), coulomb, sidewall, none")
    r.add_argument("--kernel", choices=("johnson", "wendland"), help="SPH kernel (default: the paper's johnson)")
    r.add_argument("--density-diffusion", type=float, metavar="DELTA",
                   help="SPH: delta-SPH coefficient (default 0, the paper's scheme; 0.1 typical)")
    r.set_defaults(func=cmd_run)

    w = sub.add_parser("sweep", help="run a sweep of one case as one vmapped computation")
    w.add_argument("case", nargs="?", default=DEFAULT_CASE, help=case_help)
    w.add_argument("--solver", choices=SOLVERS, default="rans")
    w.add_argument("--drop-height", metavar="SPEC", help="initial box bottom above the SWL [m]: START:STOP:COUNT or a,b,c")
    w.add_argument("--mu", metavar="SPEC", help="box friction coefficient values")
    w.add_argument("--alpha", metavar="SPEC", help="SPH artificial viscosity values")
    w.add_argument("--density", metavar="SPEC", help="box density values [kg/m^3]")
    w.add_argument("--depth", metavar="SPEC", help="still-water depth values [m]")
    w.add_argument("--box-length", metavar="SPEC", help="box length values [m]")
    w.add_argument("--zip", action="store_true", help="pair the axes element by element (default: their product)")
    w.add_argument("--table1", action="store_true", help="all 19 Table 1 tests (coarse by default)")
    w.add_argument("--resolution", choices=sorted(PRESETS))
    w.add_argument("--precision", choices=("float32", "float64"))
    w.add_argument("--t-end", type=float, help="duration [s]")
    w.add_argument("--dt-scale", type=float, metavar="S", help="multiply the planned time step by S (default 1)")
    w.add_argument("--air", choices=("kept", "vented"),
                   help="grid: enclosed air keeps its volume (default) or is held at the atmosphere's pressure")
    w.add_argument("--friction-model", choices=SWITCH_CHOICES["friction_model"],
                   help="the box's wall friction (body.py): excess (default), coulomb, sidewall, none")
    w.add_argument("--batch-size", type=int, help="members per vmapped batch (default: what fits 4 GiB)")
    w.add_argument("--strategy", choices=("vmap", "loop"), default="vmap",
                   help="vmap: one batched computation; loop: members in turn through one compiled chunk "
                        "(faster for the grid on a few CPU cores: benchmarks/sweep_speed.py)")
    w.add_argument("--out", default="results", help="output folder (default: results)")
    w.add_argument("--quiet", action="store_true")
    w.set_defaults(func=cmd_sweep)

    k = sub.add_parser("calibrate", help="fit mu and/or alpha to gauge records by gradient descent")
    k.add_argument("case", help=case_help)
    k.add_argument("--solver", choices=SOLVERS, default="rans")
    k.add_argument("--param", required=True, help="parameters to fit: mu, alpha, offset (comma list)")
    k.add_argument("--records", metavar="FILE", help="gauge records (CSV time,x1,x2,... or results .h5)")
    k.add_argument("--body-records", metavar="FILE",
                   help="a record of the box bottom: time,z CSV [s, m] or a results .h5 (its /body)")
    k.add_argument("--body-noise", type=float, metavar="SIGMA", help="the box record's noise [m] (with --body-records)")
    k.add_argument("--dry-run", action="store_true",
                   help="print each parameter's standard error from these records and noise; fit nothing")
    k.add_argument("--max-standard-error", metavar="PAIRS",
                   help="refuse a fit whose standard error at the start exceeds these, e.g. mu=0.1 "
                        "(default: half the start value; offset 0.01 s)")
    k.add_argument("--force", action="store_true", help="fit even a parameter the records cannot pin")
    k.add_argument("--start", metavar="PAIRS", help="initial values, e.g. mu=0.2,alpha=0.02")
    k.add_argument("--window", metavar="T0:T1", help="time window of the misfit [s]")
    k.add_argument("--optimizer", choices=("lbfgs", "adam"), default="lbfgs")
    k.add_argument("--max-iter", type=int, default=30)
    k.add_argument("--resolution", choices=sorted(PRESETS))
    k.add_argument("--precision", choices=("float32", "float64"), default="float64")
    k.add_argument("--t-end", type=float, help="duration [s]")
    k.add_argument("--checkpoint", default="planned",
                   help="reverse mode's checkpointing: planned (default: the interval planned from measured "
                        "memory, two extra compiles), auto, outputs, nested, or a number of steps")
    k.add_argument("--noise", type=float, metavar="SIGMA",
                   help="also the fitted values' standard errors for records with SIGMA m of noise (one more compile)")
    k.add_argument("--gradient", choices=("reverse", "central"), default="reverse",
                   help="reverse: the exact derivative (default); central: of the misfit box-filtered over "
                        "+-SMOOTHING (2 forward runs a parameter; for windows where SPH is chaotic)")
    k.add_argument("--smoothing", type=float, default=0.1, help="relative half-width of --gradient central")
    k.add_argument("--friction-model", choices=SWITCH_CHOICES["friction_model"],
                   help="the box's wall friction (body.py): excess (default), coulomb, sidewall, none")
    k.add_argument("--out", default="results", help="output folder (default: results)")
    k.add_argument("--quiet", action="store_true")
    k.set_defaults(func=cmd_calibrate)

    f = sub.add_parser("figures", help="the paper's figures and numbers from results files (grid and SPH overlaid)")
    f.add_argument("files", nargs="+", metavar="FILE",
                   help="results files (.h5), any cases and solvers; sweep files of one scene are overlaid")
    f.add_argument("--out", default="results/figures", help="output folder (default: results/figures)")
    f.add_argument("--no-animation", action="store_true", help="skip the GIF")
    f.set_defaults(func=cmd_figures)

    b = sub.add_parser("bench", help="run the benchmark suite (python -m benchmarks) of a source checkout")
    b.add_argument("--quick", action="store_true", help="coarse and short, into benchmarks/results/quick/")
    b.add_argument("--only", help="comma list of benchmark names")
    b.set_defaults(func=cmd_bench)

    e = sub.add_parser("export", help="export a results file")
    e.add_argument("file", help="a results file (.h5)")
    e.add_argument("--gauges-csv", metavar="OUT.csv", help="write the gauges in the record format")
    e.add_argument("--body-csv", metavar="OUT.csv", help="write the box's record, time,z,w (a --trajectory file)")
    e.add_argument("--forces-csv", metavar="OUT.csv", help="write the forces on the box, time,fluid,friction,contact,normal")
    e.add_argument("--member", type=int, metavar="N", help="a sweep's file: the member to export (0-based)")
    e.set_defaults(func=cmd_export)
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(format="%(asctime)s %(name)s %(levelname)s: %(message)s")
    logging.getLogger("plungerjax").setLevel(args.log_level)
    try:
        return args.func(args)
    except SolverNotAvailable as e:
        print(f"plungerjax: {e}", file=sys.stderr)
        return 2
    except (PlungerError, OSError) as e:
        print(f"plungerjax: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("plungerjax: interrupted (use --resume to continue from the last checkpoint)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
