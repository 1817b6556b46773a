"""The benchmark tables (markdown) from benchmarks/results/*.json: all of them on
docs/benchmarks.md, a few headline numbers in the README.

    python benchmarks/table.py            # print the tables of docs/benchmarks.md
    python benchmarks/table.py --write    # write docs/benchmarks.md, and the headline block
                                          # between the README's benchmark markers
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- benchmarks:begin -->", "<!-- benchmarks:end -->"
DOCS_PAGE = HERE.parent / "docs" / "benchmarks.md"
DOCS_HEADER = ("# Benchmarks\n\nThe tables of `benchmarks/results/*.json`, written by `python benchmarks/table.py "
               "--write` (with the README's headline block): edit the scripts or rerun them, not this page. What each "
               "benchmark holds the code to: [validation.md](validation.md).\n\n")


GRID_STAGES = {"geometry": "geometry", "turbulence": "turbulence", "connectivity": "connectivity",
               "momentum": "momentum", "pressure": "pressure + box", "vof": "VOF"}  # RansSolver.stages: column
SPH_STAGES = {"pair_sums": "pair sums", "body": "body", "integrate": "integrate"}  # SphSolver.stages but neighbours
SPH_STAGES_BEFORE = {"water_momentum": "water momentum", "boundary": "boundary", "continuity": "continuity"}


def speed_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Grid solver speed, Case II at the {d.get('resolution', 'paper')} grid ({m['device']}, {m['cpu_count']} cores, "
            f"jax {m['jax']}, {m['date'][:10]}; `benchmarks/grid_speed.py`):", "",
            "| precision | grid | dt [s] | wall s / simulated s | compile [s] | CG its / step (3 solves) "
            "| " + " | ".join(GRID_STAGES.values()) + " | whole step [ms] |",
            "|---|---|---|---|---|---|" + "---|" * (len(GRID_STAGES) + 1)]
    for p, r in d["precisions"].items():
        s = dict(r.get("stage_split_s", {}))  # absent: grid_speed.py --no-split
        for old, new in (("momentum_advection", "momentum"), ("pressure_and_box", "pressure")):
            if old in s:  # results measured before the split timed the whole predictor / the solver's stages
                s[new] = s.pop(old)
        rows.append(f"| {p} | {r['grid'][0]} x {r['grid'][1]} | {r['dt']:.2e} | {r['wall_s_per_simulated_s']:.0f} "
                    f"| {r['compile_s']:.1f} | {r['cg_iterations_per_step']['mean']:.1f} "
                    + " ".join(f"| {1e3 * s[k]:.1f} ms" if k in s else "| -" for k in GRID_STAGES)
                    + (f" | {1e3 * s['whole_step']:.1f} |" if s else " | - |"))
    rows.append("")
    ratio = d.get("ratio_float64_over_float32")
    rows.append((f"float64 / float32 wall time: {ratio:.2f}." if ratio else "") + host_speed(d))
    return rows


def host_speed(d) -> str:
    """The host's speed during a benchmark (`_common.host_reference`: start and end where
    both were measured), as a sentence; '' for results measured before it was recorded."""
    refs = [r for r in (d.get("host_reference_start"), d["machine"].get("host_reference")) if r]
    if not refs:
        return ""
    mm = " to ".join(f"{r['matmul_GFLOP_per_s']:.0f}" for r in refs)
    bw = " to ".join(f"{r['axpy_GB_per_s']:.1f}" for r in refs)
    return (f" The host meanwhile (`_common.host_reference`, start to end): float32 matmul {mm} GFLOP/s, "
            f"vector update {bw} GB/s.")


def validation_table(d, title="Grid solver validation at the {res} grid, float64 (`benchmarks/grid_validation.py`):"
                     ) -> list[str]:
    rows = [title.format(res=d["resolution"]), "",
            "| case | metric | value | claim | holds |", "|---|---|---|---|---|"]
    for name, case in d["cases"].items():
        for metric, c in case["claims"].items():
            rows.append(f"| {name} | {metric} | {c['value']:.4g} | {c['kind']} {c['bound']} | "
                        f"{'yes' if c['holds'] else '**no**'} |")
    return rows


def sph_speed_table(d) -> list[str]:
    m = d["machine"]
    dp = {"coarse": 8, "paper": 4, "fine": 2}.get(d.get("resolution", "paper"), "?")
    stages = SPH_STAGES if "pair_sums" in d["float32"]["split_s"] else SPH_STAGES_BEFORE  # measured before the stages
    rows = [f"SPH speed, Case II at dp = {dp} mm ({m['device']}, {m['cpu_count']} cores, jax {m['jax']}, "
            f"{m['date'][:10]}; `benchmarks/sph_speed.py`):", "",
            "| precision | particles | dt [s] | particle-steps / s | per CPU-second | wall s / simulated s | compile [s] "
            "| list build (share of steps) | " + " | ".join(stages.values()) + " | list width (longest) |",
            "|---|---|---|---|---|---|---|---|---|" + "---|" * len(stages)]
    for p in (p for p in ("float32", "float64") if p in d):  # sph_speed.py --precisions
        r = d[p]
        s = r["split_s"]
        rows.append(f"| {p} | {r['particles']} | {r['dt']:.2e} | {r['particle_steps_per_s']:.3g} "
                    f"| {r['particle_steps_per_cpu_s']:.3g} | {r['wall_s_per_sim_s']:.0f} | {r['compile_s']:.1f} "
                    f"| {1e3 * s['list_build']:.1f} ms ({100 * r['build_fraction']:.1f}%) "
                    + " ".join(f"| {1e3 * s[k]:.2f} ms" for k in stages)
                    + f" | {r['pair_list_width'][0]} ({r['longest_lists'][0]}) |")
    q = d["ratios"]
    ratio = f"float64 / float32 time: {q['float64_over_float32_time']:.2f}. " if "float64_over_float32_time" in q else ""
    rows += ["", ratio + "Per CPU-second (float32) against the "
             f"issue's reference points: {q['ours_over_pysph']:.2f}x PySPH (2.0e5), {q['ours_over_jax_sph']:.2f}x "
             f"jax-sph (1e5), {q['ours_over_dualsphysics_cpu']:.2f}x DualSPHysics 5.4 CPU (1.3e6)." + host_speed(d)]
    if "dam_break_20k" in d:
        b = d["dam_break_20k"]
        rows += ["", f"On the DualSPHysics point's own kind of case, a dam break of {b['water_particles']} water "
                 f"particles ({b['particles']} with the walls; PySPH's column at dp = {100 * b['dp']:g} cm, float32, "
                 f"{b['window_steps']} steps from t = {b['from_s']:g} s, lists "
                 f"rebuilt on {100 * b['build_fraction']:.1f}% of them): {b['particle_steps_per_s']:.3g} "
                 "particle-steps/s, "
                 f"{b['particle_steps_per_cpu_s']:.3g} per CPU-second of this process: "
                 f"{q['ours_dam_break_20k_over_dualsphysics_cpu']:.2f}x DualSPHysics 5.4 CPU's 1.3e6."]
    if "pysph_dam_break" in d:
        o, p = d["dam_break_like_pysph"], d["pysph_dam_break"]
        rows += ["", f"Measured here on PySPH's own 2D dam break (1 m x 2 m column, 4 m tank): ours {o['particles']} "
                 f"particles, dt {o['dt']:.2e} s, {o['particle_steps_per_s']:.3g} particle-steps/s (float32, 2 cores); "
                 f"PySPH {p['serial']['pysph']} WCSPH, {p['serial']['particles']} particles (its predictor-corrector "
                 f"evaluates forces twice a step): {p['serial']['particle_steps_per_s']:.3g} serial, "
                 f"{p['openmp']['particle_steps_per_s']:.3g} with OpenMP on 2 cores. Ours / PySPH: "
                 f"{d['ratios_measured']['ours_over_pysph_serial']:.2f} (serial), "
                 f"{d['ratios_measured']['ours_over_pysph_openmp']:.2f} (OpenMP)."]
    return rows


def sph_cases_table(d) -> list[str]:
    rows = ["SPH, the paper's cases (`benchmarks/sph_cases.py`; leading crest above the SWL over h):", "",
            "| case | resolution | precision | t_end [s] | particles | H/h at 0.40 m | arrival / crest [s] "
            "| H/h at 0.85 m | arrival / crest [s] | stop [s] | wall [s] | claim holds |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["cases"].values():
        g = r["gauges"]
        ok = ", ".join(f"{k}: {'yes' if c['holds'] else '**no**'}" for k, c in r.get("claims", {}).items()) or "-"
        stop = f"{r['t_stop_s']:.3f}" if r["t_stop_s"] >= 0 else "not held"
        rows.append(f"| {r['case']} | {r['resolution']} | {r['precision']} | {r['t_end']} | {r.get('particles') or '-'} "
                    + "".join(f"| {g[x]['H_over_h']:.3f} | {g[x]['arrival_s']:.2f} / {g[x]['crest_time_s']:.2f} "
                              for x in ("0.40", "0.85"))
                    + f"| {stop} | {r['wall_s']:.0f} | {ok} |")
    return rows


def motion_swap_table(d) -> list[str]:
    m = d["machine"]
    gauges = list(next(iter(d["runs"].values()))["gauges"])
    times = list(next(iter(d["runs"].values()))["box_z_mm"])
    rows = [f"Each model with its own box and along the other's box trajectory: {d['case']}, {d['resolution']}, "
            f"{d['precision']}, {d['t_end']} s ({m['cpu_count']} cores, {m['date'][:10]}; `benchmarks/motion_swap.py`):",
            "", "| model | box | " + " | ".join(f"H/h at {g} m" for g in gauges) + " | box bottom at "
            + ", ".join(times) + " s [mm] | stop [s] | wall [s] |",
            "|---|---|" + "---|" * len(gauges) + "---|---|---|"]
    for r in d["runs"].values():
        stop = f"{r['t_stop_s']:.3f}" if r["t_stop_s"] >= 0 else "not held"
        rows.append(f"| {r['solver']} | {r['box']} | " + " | ".join(f"{r['gauges'][g]['H_over_h']:.3f}" for g in gauges)
                    + " | " + ", ".join(f"{r['box_z_mm'][t]:.1f}" for t in times) + f" | {stop} | {r['wall_s']:.0f} |")
    return rows


def solitary_propagation_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"A solitary wave of A/h = {d['amplitude_over_h']:g} in {100 * d['depth_m']:.0f} cm of water, the same start in "
            f"both models (the grid's potential flow), crest over A at gauges as it travels ({d['precision']}; grid "
            f"dx, dz = {1e3 * d['grid_m'][0]:g}, {1e3 * d['grid_m'][1]:g} mm, SPH dp = {1e3 * d['dp_m']:g} mm; "
            f"{m['cpu_count']} cores, {m['date'][:10]}; `benchmarks/solitary_propagation.py`):", "",
            "| model | " + " | ".join(f"x = {x:g} m" for x in d["gauges_m"]) + " | wall [s] |",
            "|---|" + "---|" * len(d["gauges_m"]) + "---|"]
    for name, r in d["runs"].items():
        rows.append(f"| {name} | " + " | ".join(f"{c:.3f}" for c in r["crest_over_A"]) + f" | {r['wall_s']:.0f} |")
    return rows


def sph_bottom_stop_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Does the SPH box reach the bottom? {d['case']}, dynamic box, {d['resolution']} (dp = "
            f"{1e3 * d['dp_m']:.0f} mm), {d['precision']}, an ensemble per variant whose members differ only in t_end "
            f"(domain length, so round-off) ({m['cpu_count']} cores, {m['date'][:10]}; `benchmarks/sph_bottom_stop.py`):",
            "", "| variant | reached a gap < dp | stop times [s] | jammed at gap [mm] |", "|---|---|---|---|"]
    for name, r in d["variants"].items():
        stops = ", ".join(f"{x['t_stop_s']:.3f}" for x in r["runs"] if x["held"]) or "-"
        jams = ", ".join(f"{g:.1f}" for g in r["jammed_gaps_mm"]) or "-"
        rows.append(f"| {name} | {r['reached']} of {r['members']} | {stops} | {jams} |")
    return rows


def sweep_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Sweeps, a vmapped batch of 8 drop heights against 8 single runs, Case II, {d['resolution']}, "
            f"{d['precision']} ({m['backend']}, {m['cpu_count']} cores, jax {m['jax']}, {m['date'][:10]}; "
            "`benchmarks/sweep_speed.py`):", "",
            "| solver | t_end [s] | one run [s] | batch of 8 [s] | batch / (8 x one) | compile one / batch [s] "
            "| memory per member [MiB] |", "|---|---|---|---|---|---|---|"]
    for c in d["cases"]:
        rows.append(f"| {c['solver']} | {c['t_end']} | {c['single']['median_s']:.2f} | {c['batch8']['median_s']:.2f} "
                    f"| {c['ratio_batch8_over_8_single']:.2f} | {c['single']['compile_s']:.0f} / "
                    f"{c['batch8']['compile_s']:.0f} | {c['bytes_per_member'] / 2**20:.1f} |")
    for name, t in d.get("table1", {}).items():
        if isinstance(t, dict) and "wall_s" in t:
            n_failed = sum(len(v) for v in t["failed"].values())
            rows += ["", f"Table 1 as a sweep ({SOLVER_NAMES.get(name, name)}, coarse, {t['t_end']} s, {t['members']} tests, "
                         f"one {t['strategy']} sweep per depth): {t['wall_s'] / 60:.1f} min wall, {n_failed} failed"
                         + (f" ({', '.join(t['failed_tests'])})." if t.get("failed_tests") else ".")]
    return rows


SOLVER_NAMES = {"rans": "grid", "sph": "SPH"}


def physics_switches_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Physics switches, Case II, grid, {d['resolution']}, {d['t_end']} s ({m['cpu_count']} cores, "
            f"{m['date'][:10]}; `benchmarks/physics_switches.py`): time and error against the float64 k-epsilon "
            "run with the default domain:", "",
            "| variant | cells | run [s] | x reference | compile [s] | gauge RMS / max | box z RMS [um] |",
            "|---|---|---|---|---|---|---|"]
    for name, r in d["variants"].items():
        rows.append(f"| {name} | {r['cells']} | {r['timing']['median_s']:.1f} | {r['time_over_reference']:.2f} "
                    f"| {r['timing']['compile_s']:.0f} | {100 * r['gauge_rms_over_max']:.2f}% "
                    f"| {1e6 * r['box_z_rms_m']:.2f} |")
    return rows


def stability_table(d) -> list[str]:
    """The stability map's outcome per (solver, resolution, dt multiple) and the Table 1
    margins (benchmarks/stability.py)."""
    m = d["machine"]
    starts = sorted({x["start"] for mp in d["maps"] for x in mp["members"]})
    densities = sorted({x["density"] for mp in d["maps"] for x in mp["members"]})
    rows = [f"Stability map, Case II with drop heights {', '.join(f'{100 * s:+.0f}' for s in starts)} cm x box "
            f"densities {', '.join(f'{v:g}' for v in densities)} kg/m^3 (a map may run a subset; {m['cpu_count']} cores, "
            f"{m['date'][:10]}; `benchmarks/stability.py`): runs complete / run, and the guards that stopped the "
            "others:", "", "| solver | resolution | t_end [s] | dt x planned | complete | stopped by |",
            "|---|---|---|---|---|---|"]
    for mp in d["maps"]:
        for s in sorted({x["dt_scale"] for x in mp["members"]}):  # each map its own multiples
            r = [x for x in mp["members"] if x["dt_scale"] == s]
            causes: dict = {}
            for x in r:
                if not x["ok"]:
                    key = f"{x['cause']} ({100 * x['start']:+.0f} cm, {x['density']:g})"
                    causes[key] = causes.get(key, 0) + 1
            rows.append(f"| {SOLVER_NAMES.get(mp['solver'], mp['solver'])} | {mp['resolution']} | {mp['t_end']} "
                        f"| {s:g} | {sum(x['ok'] for x in r)}/{len(r)} | {'; '.join(causes) or '-'} |")
    margins = d.get("table1_margins", {})
    if "rans" in margins:
        vals = {k: v["dt_margin_cfl"] for k, v in margins["rans"].items() if v.get("failed") is None}
        worst = min(vals, key=vals.get)
        rows += ["", f"Table 1 at the coarse preset (2 s, grid): the CFL guard admits dt x {min(vals.values()):.2f} "
                     f"(worst test {worst}) to x {max(vals.values()):.2f} of the planned step; "
                     f"{len(margins['rans']) - len(vals)} tests failed."]
    if "sph" in margins:
        vals = {k: v["mach_headroom"] for k, v in margins["sph"].items() if v.get("failed") is None}
        worst = min(vals, key=vals.get)
        rows += ["", f"Table 1 at the coarse preset (2 s, SPH): Mach headroom 0.3 / max(|v| / c0) from "
                     f"{min(vals.values()):.2f} (worst test {worst}) to {max(vals.values()):.2f}."]
    return rows


def roofline_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Roofline ({d['cores']} cores, {m['date'][:10]}; `benchmarks/roofline.py`): the machine's triad "
            "bandwidth and matmul rate, and our kernels at the "
            f"{d['resolution']} preset (FLOP and bytes: XLA's cost analysis of the compiled kernel):", "",
            "| precision | triad [GB/s] (in cache) | matmul [GFLOP/s] | kernel | time [ms] | GFLOP/s "
            "| GB/s (XLA bytes) | FLOP/byte | % of peak FLOP/s | % of DRAM roofline bound |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for prec, peaks in d["machine_peaks"].items():
        cache = peaks.get("triad_in_cache", {}).get("GB_per_s", float("nan"))
        for name, per in d["kernels"].items():
            k = per[prec]
            rows.append(f"| {prec} | {peaks['triad']['GB_per_s']:.1f} ({cache:.1f}) "
                        f"| {peaks['matmul']['GFLOP_per_s']:.1f} | {name} "
                        f"| {1e3 * k['median_s']:.2f} | {k['GFLOP_per_s']:.2f} | {k['GB_per_s']:.1f} "
                        f"| {k['intensity_flop_per_byte']:.2f} | {100 * k['fraction_of_peak_flops']:.1f} "
                        f"| {100 * k['fraction_of_roofline']:.0f} |")
    return rows


def pressure_solve_table(d) -> list[str]:
    m = d["machine"]
    names = {"multigrid": "multigrid V-cycle (ours)", "transform": "full-tank cosine transforms",
             "jacobi": "Jacobi", "none": "none"}
    s = d["case_ii_summary"]
    times = ", ".join(d["case_ii"])
    rows = [f"Pressure solve, Case II at the {d['resolution']} grid ({d['grid'][0]} x {d['grid'][1]}), "
            f"the step's solves at t = {times} s ({m['device']}, {m['cpu_count']} cores, jax {m['jax']}, "
            f"{m['date'][:10]}; `benchmarks/pressure_solve.py`): CG to a relative residual of "
            f"{d['tolerance']:g}, float64, from zero and warm-started from the last step's phi:", "",
            "| preconditioner | iterations mean (max) | warm-started mean (max) | ms per solve | "
            "ms per iteration | time / multigrid | full tank 280 x 160: iterations, ms |",
            "|---|---|---|---|---|---|---|"]
    tank = d["full_tank_280x160"]
    for pc, name in names.items():
        r = s[pc]
        conv = "" if r["all_converged"] else " (not all converged)"
        rows.append(f"| {name} | {r['iterations_mean']:.1f} ({r['iterations_max']}){conv} "
                    f"| {r['warm_iterations_mean']:.1f} ({r['warm_iterations_max']}) "
                    f"| {1e3 * r['solve_s_median']:.1f} | {1e3 * r['per_iteration_s_median']:.3f} "
                    f"| {r['time_over_multigrid']:.1f} | {tank[pc]['iterations']}, {1e3 * tank[pc]['solve_s']:.1f} |")
    f32 = s["float32_multigrid"]
    rows += ["", f"float32 (multigrid, to {d['float32_tolerance']:g}): at most {f32['iterations_max']} iterations, "
                 f"solution within {f32['relative_error_max']:.1e} (relative) of a float64 solve to 1e-12."]
    return rows


def slow_tests_table(d) -> list[str]:
    m, c = d["machine"], d["counts"]
    rows = [f"Slow validation beyond CI (`pytest -m slow`, `benchmarks/slow_tests.py`; {m['cpu_count']} cores, "
            f"{m['date'][:10]}, {d['wall_s'] / 60:.0f} min): "
            + ", ".join(f"{n} {k}" for k, n in c.items() if n) + "."]
    bad = [t for t in d["tests"] if t["outcome"] in ("failed", "error")]
    if bad:
        rows += ["", "| test | outcome | seconds | message |", "|---|---|---|---|"]
        for t in bad:
            msg = t["message"].splitlines()[0].replace("|", "/") if t["message"] else ""
            rows.append(f"| {t['test']} | {t['outcome']} | {t['seconds']:.0f} | {msg} |")
    return rows


def cost_growth_table(d) -> list[str]:
    m = d["machine"]

    def when(entry) -> str:  # parts kept from an earlier run (cost_growth.py --parts) say when they were measured
        date = entry.get("date", m["date"])[:10]
        return "" if date == m["date"][:10] else f" (measured {date})"
    rows = [f"Cost growth, Case II ({m['cpu_count']} cores, {m['date'][:10]}; `benchmarks/cost_growth.py`):", "",
            "| what | sizes | time per step | memory (XLA) | exponents (time, memory) |", "|---|---|---|---|---|"]
    for name, r in d["size"].items():
        pts = r["points"]
        rows.append(f"| {SOLVER_NAMES.get(name, name)}, float32, {pts[0]['unit']}{when(r)} | "
                    + ", ".join(str(p["size"]) for p in pts) + " | "
                    + ", ".join(f"{1e3 * p['s_per_step']:.2f} ms" for p in pts) + " | "
                    + ", ".join(f"{p['memory']['total'] / 2**20:.1f} MiB" for p in pts)
                    + f" | N^{r['time_exponent']:.2f}, N^{r['memory_exponent']:.2f} |")
    g = d["gradient"]
    rows.append(f"| grid gradient d/d(mu), coarse, float64, steps{when(g)} | " + ", ".join(str(p["steps"]) for p in g["points"])
                + " | " + ", ".join(f"{p['gradient']['median_s']:.2f} s ({p['gradient_over_forward']:.1f}x fwd)"
                                    for p in g["points"])
                + " | " + ", ".join(f"{p['gradient']['memory']['total'] / 2**20:.1f} MiB" for p in g["points"])
                + f" | n^{g['time_exponent']:.2f}, n^{g['memory_exponent']:.2f} |")
    for name, b in d["batch"].items():
        pts = b["points"]
        rows.append(f"| {SOLVER_NAMES.get(name, name)} vmap batch, coarse, float32{when(b)} | "
                    + ", ".join(str(p["batch"]) for p in pts) + " | "
                    + ", ".join(f"{p['s_per_member']:.3f} s/member" for p in pts) + " | "
                    + ", ".join(f"{p['bytes_per_member'] / 2**20:.1f} MiB/member" for p in pts)
                    + f" | per member, largest / single: {b['per_member_ratio_largest_over_single']:.2f} |")
    return rows


def gradient_cost_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Gradient against forward run, Case II from release ({m['cpu_count']} cores, {m['date'][:10]}; "
            "`benchmarks/gradient_cost.py`): wall time of one gradient (compile apart) over the forward rollout "
            "in the same process, per checkpointing scheme (`simulate.checkpoint_scheme`), and XLA's memory for "
            "the compiled gradient:", "",
            "| solver, d/d(param), spacing, precision, steps | state / residuals per step | every output | "
            "nested (sqrt segments) | planned interval |", "|---|---|---|---|---|"]
    for name, r in d["solvers"].items():
        cells = []
        for scheme in ("outputs", "nested", "planned"):
            x = r["schemes"].get(scheme)
            if x is None:  # not run (gradient_cost.py --schemes)
                cells.append("-")
                continue
            label = f" (every {x['checkpoint']} steps)" if scheme == "planned" else ""
            cells.append(f"{x['over_forward']:.2f}x, {x['memory']['total'] / 2**20:.0f} MiB{label}")
        rows.append(f"| {SOLVER_NAMES.get(name, name)}, d/d({r['param']}), {r['resolution']}, {r['precision']}, "
                    f"{r['steps']} ({r['steps_per_output']} per output) | {r['state_bytes'] / 2**20:.2f} / "
                    f"{r['step_residual_bytes'] / 2**20:.1f} MiB | " + " | ".join(cells) + " |")
    for name, r in d.get("paper_2s", {}).items():
        est = r.get("estimated_bytes")
        rows += ["", f"{SOLVER_NAMES.get(name, name)}, 2 s at the paper preset, float32 ({r['steps']} steps, "
                     f"{r['steps_per_output']} per output): planned every {r['planned_interval']} steps, compiled "
                     f"gradient {r['memory']['total'] / 2**30:.2f} GiB"
                     + (f" (plan's estimate {est / 2**30:.2f} GiB)" if est else "") + "."]
    return rows


def gradient_paper_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Gradient against forward run at the paper preset, float32, Case II from release ({m['cpu_count']} "
            f"cores, {m['date'][:10]}; `benchmarks/gradient_cost.py --paper-ratio`), planned checkpoint interval, "
            "one run each, compile apart:", "",
            "| solver, d/d(param), window | steps | forward | gradient | gradient / forward | XLA memory |",
            "|---|---|---|---|---|---|"]
    for name, r in d["paper_ratio"].items():
        rows.append(f"| {SOLVER_NAMES.get(name, name)}, d/d({r['param']}), {r['t_end']:.2f} s | {r['steps']} "
                    f"(every {r['planned_interval']}) | {r['forward']['median_s']:.1f} s | "
                    f"{r['gradient']['median_s']:.1f} s | {r['over_forward']:.2f}x | "
                    f"{r['memory']['total'] / 2**20:.0f} MiB |")
    return rows


def openfoam_version(text: str) -> str:
    """'OpenFOAM v1912' from a stored version or banner line (the first runs stored the banner)."""
    import re

    m = re.search(r"\((\d+)\)|v(\d+)", text)
    return f"OpenFOAM v{m.group(1) or m.group(2)}" if m else text


def interfoam_table(d) -> list[str]:
    m = d["machine"]
    ref = d.get("reference")
    rows = [f"Grid peer: {openfoam_version(d['interfoam'])} interFoam on our dam break ({d['case']}), the same cells at each spacing, "
            f"its adaptive step at Courant {d['interfoam_max_courant']} ({m['cpu_count']} cores, {m['date'][:10]}; "
            "`benchmarks/interfoam_dambreak.py`, chart `benchmarks/results/interfoam_dambreak.png`). Front RMS error "
            "against Martin & Moyce read at half a cell of water (the tests' reading) and at 5 mm of water"
            + (", and against the converged solution of the run's own model (fronts at 2.5 / 5 / 10 mm of water, "
               f"0.84 <= T <= {d['converged_window_T'][1]:g}, against the same code at half the paper's spacing"
               ")" if ref else "")
            + "; cost without compile / start-up (median of repeats); ratios are ours over interFoam serial, "
            "measured in the same run:", ""]
    if ref:
        mutual = " / ".join(f"{100 * e:.2f}" for e in ref["ours_vs_interfoam_without_air"].values())
        scores = "; ".join(f"{k} {r['front_rms']:.4f} ({r['front_rms_at_depth']['5 mm']:.4f} at 5 mm)"
                           for k, r in ref["runs"].items())
        rows += [f"References at {ref['factor']:g} x the paper's spacing ({ref['nx']} x {ref['nz']} cells): ours and "
                 f"interFoam without air differ by {mutual}% (2.5 / 5 / 10 mm); against Martin & Moyce {scores}.", ""]
    rows += ["| spacing x paper | cells | run | vs M&M | vs M&M, 5 mm | vs converged, % | steps | wall s / sim s "
             "| CPU s / sim s | cell-steps / wall s | cell-steps / CPU s | ratio per wall s | ratio per CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in d["rows"]:
        for key, r in row["runs"].items():
            conv = r.get("vs_converged", {}).get(r.get("held_to"))
            conv = " / ".join(f"{100 * e:.2f}" for e in conv.values()) if conv else "-"
            at5 = r.get("front_rms_at_depth", {}).get("5 mm")
            rows.append(f"| {row['factor']:.3g} | {row['nx']} x {row['nz']} | {key} | {r['front_rms']:.4f} "
                        f"| {'-' if at5 is None else f'{at5:.4f}'} | {conv} "
                        f"| {r['steps']} | {r['wall_per_sim_s']:.3g} | {r['cpu_per_sim_s']:.3g} "
                        f"| {r['cell_steps_per_wall_s']:.3g} | {r['cell_steps_per_cpu_s']:.3g} "
                        f"| {r['ratio_cell_steps_per_wall_s']:.2f} | {r['ratio_cell_steps_per_cpu_s']:.2f} |")
    return rows + ["", host_speed(d).strip()]


WP_LABELS = {"dam_break": "(a) dam break, front RMS error", "solitary": "(b) solitary A/h = 0.3, celerity error",
             "case_ii": "(c) Case II, gauge RMS / max eta", "still": "(d) still water, speed / sqrt(gh)"}


def work_precision_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Work-precision ({m['cpu_count']} cores, {m['date'][:10]}; `benchmarks/work_precision.py`, chart "
            "`benchmarks/results/work_precision.png`): per line, error and wall seconds per simulated second at each "
            "spacing (x the paper's; x1 is the paper's setting):", "",
            "| problem | solver, variant, precision | spacing x paper: error (wall s / simulated s) |", "|---|---|---|"]
    for name, lines in d["problems"].items():
        for key, pts in sorted(lines.items()):
            pts = sorted(pts, key=lambda p: -p["factor"])
            rows.append(f"| {WP_LABELS.get(name, name)} | {key} | "
                        + "; ".join(f"x{p['factor']:.3g}: {p['error']:.3g} ({p['wall_per_sim_s']:.3g})" for p in pts)
                        + " |")
    for level, best in d.get("cheapest_case_ii", {}).items():
        if best:
            rows += ["", f"Cheapest for {level} Case II gauge error: {best['line']} at x{best['factor']:.3g} of the paper "
                         f"spacing ({best['wall_per_sim_s']:.3g} wall s per simulated s, error {best['error']:.3g})."]
        else:
            rows += ["", f"Cheapest for {level} Case II gauge error: none of the runs reached it."]
    return rows


def tables() -> str:
    out = []
    sph_validation = lambda d: validation_table(  # noqa: E731
        d, "SPH validation at {res} spacing, float64 (`benchmarks/sph_validation.py`):")
    for name, fn in (("grid_speed", speed_table), ("grid_validation", validation_table), ("sph_speed", sph_speed_table),
                     ("sph_cases_paper", sph_cases_table), ("sph_cases_coarse", sph_cases_table),
                     ("sph_validation", sph_validation), ("sph_validation_quick", sph_validation),
                     ("sph_bottom_stop_coarse", sph_bottom_stop_table), ("sph_bottom_stop_paper", sph_bottom_stop_table),
                     ("motion_swap_paper", motion_swap_table),
                     ("solitary_propagation", solitary_propagation_table),
                     ("sweep_speed", sweep_table), ("stability", stability_table),
                     ("physics_switches", physics_switches_table), ("pressure_solve", pressure_solve_table),
                     ("roofline", roofline_table),
                     ("cost_growth", cost_growth_table), ("gradient_cost", gradient_cost_table),
                     ("gradient_cost_paper", gradient_paper_table),
                     ("work_precision", work_precision_table), ("interfoam_dambreak", interfoam_table),
                     ("slow_tests", slow_tests_table)):
        path = HERE / "results" / f"{name}.json"
        if path.exists():
            out += fn(json.loads(path.read_text())) + [""]
    return "\n".join(out).rstrip() + "\n"


def _load(name: str):
    path = HERE / "results" / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def headline() -> str:
    """The README's block: Case II's speed per model and precision, and a pointer to the rest."""
    rows = ["Case II, wall seconds per simulated second (the whole set, with dates, hosts and the "
            "validation tables: [docs/benchmarks.md](docs/benchmarks.md)):", "",
            "| model, spacing | float32 | float64 | measured |", "|---|---|---|---|"]
    grid, sph = _load("grid_speed"), _load("sph_speed")
    if grid:
        p = grid["precisions"]
        rows.append(f"| grid, {grid.get('resolution', 'paper')} grid | "
                    + " | ".join(f"{p[k]['wall_s_per_simulated_s']:.0f}" if k in p else "-" for k in ("float32", "float64"))
                    + f" | {grid['machine']['cpu_count']} cores, {grid['machine']['date'][:10]} |")
    if sph:
        dp = {"coarse": 8, "paper": 4, "fine": 2}.get(sph.get("resolution", "paper"), "?")
        rows.append(f"| SPH, dp = {dp} mm | "
                    + " | ".join(f"{sph[k]['wall_s_per_sim_s']:.0f}" if k in sph else "-" for k in ("float32", "float64"))
                    + f" | {sph['machine']['cpu_count']} cores, {sph['machine']['date'][:10]} |")
    return "\n".join(rows) + "\n"


def write(readme: Path = HERE.parent / "README.md", page: Path = DOCS_PAGE) -> None:
    """docs/benchmarks.md gets every table; the README's block between its markers, the headline."""
    s = readme.read_text()
    i, j = s.index(BEGIN) + len(BEGIN), s.index(END)
    readme.write_text(s[:i] + "\n" + headline() + s[j:])
    page.write_text(DOCS_HEADER + tables())


def main():
    if "--write" in sys.argv:
        write()
    else:
        print(tables())


if __name__ == "__main__":
    main()
