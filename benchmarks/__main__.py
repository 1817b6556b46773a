"""Run the benchmark suite: `python -m benchmarks [--quick] [--only NAME,...]` (or `plungerjax bench`).

Full mode runs every script at its paper-preset defaults, writes benchmarks/results/*.json
and regenerates docs/benchmarks.md and the README's headline block from them (`table.py
--write`). `--quick` runs the same scripts coarse and short, writes
benchmarks/results/quick/*.json and never touches either: a smoke test of the whole suite and a rough look at the numbers in minutes.
Each script runs in its own process (fresh JIT caches, one compile count per script), in
turn, so that no two share the cores.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

# the quick suite's grid validation cases (the outlet, the solitaries, the bed variants and the
# convergence study took most of its time: the solitary 0.3 33-45 s, the standing wave 11 s;
# tests/test_rans.py checks the solitary at the coarse grid in CI)
GRID_VALIDATION_QUICK = "still_water,standing_wave,sloshing,dam_break_n2-1"
SPH_VALIDATION_QUICK = ("still_water,floating_box_500,dam_break_n2-1 [paper],dam_break_n2-1 [delta-SPH 0.1],"
                        "dam_break_n2-1 [wendland]")
# name: (script, full-mode arguments, quick-mode arguments)
SUITE = {
    "grid_speed": ("grid_speed.py", [], ["--window", "0.01", "--repeats", "2", "--resolution", "coarse",
                                         "--precisions", "float32", "--no-split"]),
    "grid_validation": ("grid_validation.py", [], ["--quick", "--only", GRID_VALIDATION_QUICK]),
    "sph_speed": ("sph_speed.py", [], ["--window", "50", "--repeats", "2", "--resolution", "coarse",
                                       "--precisions", "float32", "--no-dam-break-20k"]),
    "sph_validation": ("sph_validation.py", [], ["--quick", "--only", SPH_VALIDATION_QUICK]),
    "sph_cases": ("sph_cases.py", [], ["--resolution", "coarse", "--cases", "II", "--t-end", "0.5"]),
    "sph_bottom_stop": ("sph_bottom_stop.py", [], ["--t-ends", "0.8", "--variants", "delta=0.1"]),
    "motion_swap": ("motion_swap.py", [], ["--resolution", "coarse", "--t-end", "0.5"]),
    "solitary_propagation": ("solitary_propagation.py", [], ["--dp", "0.008", "--grid", "0.01,0.005", "--variants", "paper"]),
    "sweep_speed": ("sweep_speed.py", ["--table1", "--table1-solvers", "rans,sph"],
                    ["--t-end", "0.05", "--repeats", "1"]),
    "stability": ("stability.py", [], ["--quick"]),  # after sweep_speed: reads its Table 1 files
    "physics_switches": ("physics_switches.py", ["--resolution", "paper"],  # quick: to the crest at 0.40 m
                         ["--t-end", "0.45", "--variants", "float32"]),
    "pressure_solve": ("pressure_solve.py", [], ["--resolution", "coarse", "--times", "0.2", "--repeats", "2"]),
    "roofline": ("roofline.py", [], ["--quick", "--repeats", "3", "--precisions", "float32"]),
    # quick: the size part only (its gradient part is gradient_cost's gradient at two lengths, its batch part
    # sweep_speed's vmap at two sizes: 130 and 45 s of compiles)
    "cost_growth": ("cost_growth.py", [], ["--quick", "--repeats", "1", "--parts", "size"]),
    "gradient_cost": ("gradient_cost.py", ["--paper-memory"], ["--t-end", "0.03", "--repeats", "1", "--solvers", "rans",
                                                      "--schemes", "planned"]),
    "work_precision": ("work_precision.py", [], ["--quick", "--problems", "a", "--precisions", "float32"]),
    "floating": ("floating.py", [], ["--quick"]),  # quick: the grid, coarse, 600 kg/m^3, 3 s
    "interfoam_dambreak": ("interfoam_dambreak.py", [], ["--quick"]),  # says so and skips without interFoam
    # quick: Case II along the coarse grid's box, interFoam at 4x the paper spacing, 0.5 s (~1.5 min here)
    # full: 2x the paper spacing (the paper spacing takes ~2 h serial here: run it by hand, --factor 1)
    "interfoam_plunger": ("interfoam_plunger.py", ["--factor", "2"], ["--quick"]),  # says so and skips without interFoam
    # interFoam's own falling box (#40); quick: Case II at 4x the paper spacing to 0.5 s, our grid coarse, no SPH
    # (~6 min here); full: Cases I-III at 4x and 2x (Case II at 2x: ~25 min serial)
    "interfoam_fall": ("interfoam_fall.py", ["--factors", "4,2"], ["--quick"]),  # says so and skips without interFoam
    # #40 item 3: the water's force on interFoam's own Case III box and on our grid's along that fall; full: x4,
    # ours paper, to 0.32 s (~2.5 min here); quick: ours coarse to 0.2 s
    "interfoam_forces": ("interfoam_forces.py", [], ["--resolution", "coarse", "--t-end", "0.2",
                                                     "--output-rate", "1000"]),  # says so and skips without interFoam
    # #40 item 3: the water's force along four prescribed motions (submerged, accelerating, entering, touching),
    # interFoam at 2x and 1x the paper spacing beside our grid (~25 min here); quick: submerged, x2, coarse (~30 s)
    "interfoam_steady": ("interfoam_steady.py", [], ["--quick"]),  # says so and skips without interFoam
    # #33: the small heave of a 600 kg/m^3 box by interFoam's own body beside our grid (~12 min here for 1.6 s at
    # 10 x 5 mm, 15 outer correctors); quick: to 0.9 s, our grid coarse
    "interfoam_heave": ("interfoam_heave.py", [], ["--quick"]),  # says so and skips without interFoam
    "friction_models": ("friction_models.py", [], ["--quick"]),  # quick: coarse, Case III, 0.5 s (~5 min)
    "slow_tests": ("slow_tests.py", [], ["--quick"]),  # the validation CI deselects (`pytest -m slow`)
    "enclosed_air": ("enclosed_air.py", [], ["--cases", "II", "--resolution", "coarse", "--t-end", "0.5"]),
    # on demand only (`--only gpu`): the lent accelerator's one prepared run; its quick form is the CPU check
    "gpu": ("gpu.py", [], ["--resolution", "coarse", "--window", "0.05", "--members", "2", "--repeats", "1"]),
}
ON_DEMAND = {"gpu"}  # left out of a run without --only


def run(names, quick: bool) -> dict:
    env = dict(os.environ)
    if quick:
        env["PLUNGERJAX_BENCH_RESULTS"] = str(HERE / "results" / "quick")
    walls = {}
    for name in names:
        script, full, short = SUITE[name]
        cmd = [sys.executable, str(HERE / script), *(short if quick else full)]
        print(f"benchmarks: {name}: {' '.join(cmd[1:])}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call(cmd, cwd=HERE, env=env)
        walls[name] = time.perf_counter() - t0
        print(f"benchmarks: {name} finished in {walls[name]:.0f} s (exit {rc})", flush=True)
        if rc != 0:
            raise SystemExit(f"benchmarks: {name} failed with exit {rc}")
    return walls


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse and short, into results/quick/ (minutes)")
    ap.add_argument("--only", help=f"comma list of: {', '.join(SUITE)}")
    args = ap.parse_args(argv)
    names = [n for n in SUITE if n not in ON_DEMAND] if not args.only else args.only.split(",")
    unknown = [n for n in names if n not in SUITE]
    if unknown:
        ap.error(f"--only: unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(SUITE)}")
    walls = run(names, args.quick)
    if not args.quick:
        subprocess.check_call([sys.executable, str(HERE / "table.py"), "--write"], cwd=HERE)
    print("benchmarks: " + ", ".join(f"{n} {w:.0f} s" for n, w in walls.items())
          + f"; total {sum(walls.values()) / 60:.1f} min")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
