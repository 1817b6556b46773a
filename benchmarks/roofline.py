"""Roofline: this machine's measured memory bandwidth and FLOP/s, and the fraction of them
our two hot kernels reach (issue: benchmarks, item 6).

Machine: a STREAM-like triad a = b + s c over arrays far larger than the caches (bytes
moved: three arrays; also over arrays that fit the L2 cache, the second roof), and a
large matmul (2 n^3 FLOP), float32 and float64, median of repeats, compile apart. Kernels, at the paper preset on Case II's initial state:

- the SPH pair loop: the water-water momentum pass (`sph.forces.water_sums`: kernel
  gradients, pressure and artificial-viscosity terms over the padded candidate windows);
- one CG iteration of the pressure solve: the stencil product, one multigrid V-cycle
  (the preconditioner), two dot products and three vector updates
  (`rans.pressure.pcg`'s loop body, jitted alone on the paper grid with the box).

FLOP and bytes of each kernel are XLA's own count for the compiled program
(`compiled.cost_analysis()`), so "achieved" is XLA's work over the measured time; the
roofline bound of a kernel is min(peak FLOP/s, intensity x bandwidth). XLA's bytes are
the operands every fused op reads and writes, not DRAM traffic: a kernel whose working
set stays in cache (the coarse preset's, and the gathers' reuse of a particle's
neighbours) can run above the DRAM roofline, which then says that the kernel is not
bandwidth-bound, and its distance from the FLOP peak is the figure to read.

    python benchmarks/roofline.py [--repeats 7] [--quick] [--precisions float32,float64]
    # -> results/roofline.json, roofline.png
"""

from __future__ import annotations

import argparse
import os
from functools import partial

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp
from _common import RESULTS, comma_list, compile_and_time, save_figure, write

import plungerjax as pj
from plungerjax.rans import freesurface as fs
from plungerjax.rans.pressure import build_hierarchy, v_cycle
from plungerjax.solver import get_solver
from plungerjax.sph.forces import water_sums


def xla_cost(compiled) -> tuple[float, float]:
    """(FLOP, bytes accessed) of a compiled program by XLA's cost analysis."""
    c = compiled.cost_analysis()
    c = c[0] if isinstance(c, (list, tuple)) else c
    return float(c.get("flops", 0.0)), float(c.get("bytes accessed", 0.0))


def timed(fn, *args, repeats):
    timing, _ = compile_and_time(jax.jit(fn), *args, repeats=repeats)
    flops, nbytes = xla_cost(jax.jit(fn).lower(*args).compile())
    return timing, flops, nbytes


N_CACHE_TRIAD = 2**15  # three arrays of 128-256 KiB: the triad in the L2 cache


def triad_bandwidth(dtype, n, repeats) -> dict:
    b = jnp.arange(n, dtype=dtype)
    c = jnp.ones(n, dtype)
    timing, _, _ = timed(lambda b, c: b + 1.5 * c, b, c, repeats=repeats)
    moved = 3 * n * jnp.dtype(dtype).itemsize
    return {"n": n, "bytes": moved, **timing, "GB_per_s": moved / timing["median_s"] / 1e9}


def matmul_flops(dtype, n, repeats) -> dict:
    key = jax.random.PRNGKey(0)
    a = jax.random.normal(key, (n, n), dtype)
    b = jax.random.normal(jax.random.PRNGKey(1), (n, n), dtype)
    timing, _, _ = timed(jnp.matmul, a, b, repeats=repeats)
    return {"n": n, "flop": 2.0 * n**3, **timing, "GFLOP_per_s": 2.0 * n**3 / timing["median_s"] / 1e9}


def kernel_entry(timing, flops, nbytes, peak_flops, bandwidth) -> dict:
    t = timing["median_s"]
    intensity = flops / nbytes if nbytes else float("nan")
    bound = min(peak_flops, intensity * bandwidth)
    achieved = flops / t
    return {**timing, "xla_flop": flops, "xla_bytes": nbytes, "intensity_flop_per_byte": intensity,
            "GFLOP_per_s": achieved / 1e9, "GB_per_s": nbytes / t / 1e9,
            "fraction_of_peak_flops": achieved / peak_flops, "fraction_of_bandwidth": nbytes / t / bandwidth,
            "roofline_bound_GFLOP_per_s": bound / 1e9, "fraction_of_roofline": achieved / bound,
            "limited_by": "memory" if intensity * bandwidth < peak_flops else "compute"}


def sph_pair_loop(precision, resolution, repeats):
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "sph", resolution=resolution, precision=precision)
    solver = get_solver("sph", scene, plan)
    params = scene.params().astype(plan.dtype)
    s = jax.jit(solver.refresh)(solver.init(params))  # the lists fresh
    fn = lambda x, z, u, w, rho, m, idx: water_sums(solver.k, params.alpha, x, z, u, w, rho, m, idx)
    timing, flops, nbytes = timed(fn, s.x, s.z, s.u, s.w, s.rho, s.mass, s.pairs, repeats=repeats)
    return {"particles": solver.n_particles, "pair_list_width": solver.list_width}, timing, flops, nbytes


def cg_iteration(precision, resolution, repeats):
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "rans", resolution=resolution, precision=precision)
    solver = get_solver("rans", scene, plan)
    params = scene.params().astype(plan.dtype)
    s = solver.init(params)
    geometry = solver.geometry(s.body.z, solver.box_at(params))
    V, Ax, Az = geometry
    liq = solver.pressure_cells(s.F, geometry)
    a = fs.poisson_stencil(s.F, solver.dx, solver.dz, V=V, Ax=Ax, Az=Az, liq=liq)
    hier = build_hierarchy(a)

    def iteration(x, r, q, rz):  # pcg's loop body
        aq = a.apply(q)
        alpha = rz / jnp.sum(q * aq)
        x, r = x + alpha * q, r - alpha * aq
        z = v_cycle(hier, r)
        rz_new = jnp.sum(r * z)
        return x, r, z + (rz_new / rz) * q, rz_new

    r = liq * jnp.sin(jnp.arange(a.d.size, dtype=a.d.dtype).reshape(a.shape))
    z = partial(v_cycle, hier)(r)
    timing, flops, nbytes = timed(iteration, jnp.zeros_like(r), r, z, jnp.sum(r * z), repeats=repeats)
    return {"grid": list(a.shape), "levels": len(hier.levels)}, timing, flops, nbytes


def chart(out, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ai = jnp.logspace(-3, 2, 200)
    for prec, style in (("float32", "-"), ("float64", "--")):
        if prec not in out["machine_peaks"]:  # --precisions
            continue
        m = out["machine_peaks"][prec]
        bw, pk = m["triad"]["GB_per_s"], m["matmul"]["GFLOP_per_s"]
        ax.loglog(ai, jnp.minimum(pk, ai * bw), "k" + style, lw=1, label=f"roofline {prec} (DRAM triad)")
        if "triad_in_cache" in m:
            bwc = m["triad_in_cache"]["GB_per_s"]
            ax.loglog(ai, jnp.minimum(pk, ai * bwc), color="0.6", ls=style, lw=1, label=f"{prec}, in-cache triad")
    for name, marker in (("sph_pair_loop", "o"), ("cg_iteration", "s")):
        for prec, colour in (("float32", "C0"), ("float64", "C3")):
            if prec not in out["kernels"][name]:
                continue
            k = out["kernels"][name][prec]
            ax.loglog(k["intensity_flop_per_byte"], k["GFLOP_per_s"], marker, color=colour,
                      label=f"{name} {prec} ({100 * k['fraction_of_roofline']:.0f}% of bound)")
    ax.set_xlabel("arithmetic intensity [FLOP/byte] (XLA cost analysis)")
    ax.set_ylabel("GFLOP/s")
    ax.set_title(f"Roofline, {out['cores']} cores, {out['resolution']} preset")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, path, dpi=120, bbox_inches="tight")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="coarse preset, smaller machine probes")
    ap.add_argument("--precisions", default="float32,float64", help="comma list")
    a = ap.parse_args()
    res = "coarse" if a.quick else "paper"
    n_triad, n_mm = (2**23, 1024) if a.quick else (2**26, 2048)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    out = {"resolution": res, "cores": cores, "machine_peaks": {}, "kernels": {"sph_pair_loop": {},
                                                                               "cg_iteration": {}}}
    for prec in comma_list(ap, "--precisions", a.precisions, ("float32", "float64")):
        dtype = jnp.dtype(prec)
        peaks = {"triad": triad_bandwidth(dtype, n_triad, a.repeats), "matmul": matmul_flops(dtype, n_mm, a.repeats),
                 "triad_in_cache": triad_bandwidth(dtype, N_CACHE_TRIAD, max(a.repeats, 21))}
        out["machine_peaks"][prec] = peaks
        bw, pk = peaks["triad"]["GB_per_s"] * 1e9, peaks["matmul"]["GFLOP_per_s"] * 1e9
        print(f"{prec}: triad {bw / 1e9:.1f} GB/s (in cache {peaks['triad_in_cache']['GB_per_s']:.1f}), "
              f"matmul {pk / 1e9:.1f} GFLOP/s", flush=True)
        for name, fn in (("sph_pair_loop", sph_pair_loop), ("cg_iteration", cg_iteration)):
            meta, timing, flops, nbytes = fn(prec, res, a.repeats)
            out["kernels"][name][prec] = {**meta, **kernel_entry(timing, flops, nbytes, pk, bw)}
            k = out["kernels"][name][prec]
            print(f"  {name}: {1e3 * k['median_s']:.2f} ms, {k['GFLOP_per_s']:.2f} GFLOP/s, {k['GB_per_s']:.1f} GB/s,"
                  f" intensity {k['intensity_flop_per_byte']:.2f}: {100 * k['fraction_of_roofline']:.0f}% of "
                  f"its {k['limited_by']} bound", flush=True)
    write("roofline", out)
    chart(out, RESULTS / "roofline.png")


if __name__ == "__main__":
    main()
