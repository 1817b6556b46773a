"""PySPH's WCSPH on a case laid out by `pysph_plunger.py`: run with PySPH's Python (its own
venv; this file imports numpy and pysph only, never plungerjax) and it writes one JSON file.

    PYSPH_PYTHON benchmarks/pysph_plunger_case.py CASE.npz OUT.json [--openmp] [--warm]

CASE.npz holds the particles (`fluid_*`, `wall_*` and, with a box, `box_*`: x, z, u, w,
m, rho), the box's prescribed bottom height (`traj_t`, `traj_z` [s, m]; absent: no box),
the gauges (`gauges_x`, `still_level`) and the scalars `dp`, `hdx`, `c0`, `alpha`, `dt`,
`t_end`, `out_dt` [SI].

The scheme is PySPH's `WCSPHScheme` as its 2D dam break (pysph.examples.dam_break_2d) sets
it up: Tait equation of state (gamma = 7), continuity for the density, Monaghan's artificial
viscosity (beta = 0), XSPH (eps = 0.5, part of the scheme), the Wendland quintic kernel,
h/dp = 1.3, the EPEC integrator, and its solid walls: "dynamic" boundary particles (their
density from the continuity equation over fluid neighbours, pressure from the equation of
state, Hughes & Graham's correction: no wall suction), which the fluid feels through the
same momentum equation. Fixed h (Ferrari's variable h of the dam break left out: the gauges
read the same h as ours) and the dam break's adaptive step (PySPH's CFL and force criteria,
cfl = 0.3, from `dt` = 0.25 h / c0 at the start): with a fixed step of 0.25 h / c0 the run
along our grid's box blew up (fluid speeds of 1e21 m/s, hundreds of particles through the
walls by 0.82 s).

The box is a filled block of solid particles. Its motion is prescribed after every
integrator stage (`post_stage`): bottom height z(t) linear in the table, velocity the
table's slope, as plungerjax's Trajectory does (a solid's position is not advanced by
WCSPHStep, whose position update uses the XSPH velocity that only fluids get; its velocity
enters the continuity and viscosity terms, so it must be the body's).

Fluid particles that leave the domain (past a wall's outer row, below the bottom's, higher
than three domain heights, or not finite) are removed after each integrator stage, and counted
with the time they left (`escaped`): before this rule a run along our grid's box trajectory
(the box comes to rest 2 mm above the bottom, less than dp) died in PySPH's neighbour search
("LinkedListNNPS requires too many cells"), presumably a particle far off or not finite;
when and why it started was not recorded (unverified).

The gauges are read as plungerjax reads its own SPH (plungerjax/sph/solver.py,
`surface_height`): the column integral of particle volume, sum_a (m_a / rho_a) w(x - x_a),
w the 1D Wendland C2 kernel of the same h, over the fluid particles, every `out_dt`
(the first stage end at or after each output time: within one step).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

RHO0, GAMMA, G = 1000.0, 7.0, 9.81


def line_kernel(x, h):
    """1D Wendland C2 of distance x [m]: 5/(8h) (1 - s/2)^3 (1.5 s + 1), s = |x|/h <= 2."""
    s = np.minimum(np.abs(x) / h, 2.0)
    return 5.0 / (8.0 * h) * (1.0 - 0.5 * s) ** 3 * (1.5 * s + 1.0)


def table_at(tt, zz, t):
    """(z, w) of a piecewise-linear table at t: held at its ends (w = 0 outside)."""
    z = float(np.interp(t, tt, zz))
    if t < tt[0] or t > tt[-1]:
        return z, 0.0
    k = int(np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 2))
    return z, float((zz[k + 1] - zz[k]) / (tt[k + 1] - tt[k]))


def make_app(case, tf):
    from pysph.base.kernels import WendlandQuintic
    from pysph.base.utils import get_particle_array
    from pysph.solver.application import Application
    from pysph.sph.integrator import EPECIntegrator
    from pysph.sph.scheme import WCSPHScheme

    dp, hdx, c0 = float(case["dp"]), float(case["hdx"]), float(case["c0"])
    h0 = hdx * dp
    names = [n for n in ("fluid", "wall", "box") if f"{n}_x" in case]
    gauges_x, still = np.asarray(case["gauges_x"], float), float(case["still_level"])
    out_dt = float(case["out_dt"])
    margin = float(case["wall_layers"]) * dp
    x_lo, x_hi, y_lo, y_hi = -margin, float(case["length"]) + margin, -margin, 3.0 * float(case["height"])
    traj = (np.asarray(case["traj_t"], float), np.asarray(case["traj_z"], float)) if "box" in names else None

    class Case(Application):
        def create_scheme(self):
            return WCSPHScheme(["fluid"], [n for n in names if n != "fluid"], dim=2, rho0=RHO0, c0=c0, h0=h0,
                               hdx=hdx, gamma=GAMMA, gy=-G, alpha=float(case["alpha"]), beta=0.0,
                               hg_correction=True, update_h=False)

        def configure_scheme(self):
            self.scheme.configure_solver(kernel=WendlandQuintic(dim=2), integrator_cls=EPECIntegrator,
                                         tf=tf, dt=float(case["dt"]), adaptive_timestep=True, pfreq=10**9)

        def create_particles(self):
            arrays = []
            for n in names:
                a = {k: np.asarray(case[f"{n}_{k}"], float) for k in ("x", "z", "u", "w", "m", "rho")}
                arrays.append(get_particle_array(name=n, x=a["x"], y=a["z"], u=a["u"], v=a["w"], m=a["m"],
                                                 rho=a["rho"], h=np.full_like(a["x"], h0)))
            self.scheme.setup_properties(arrays)
            self.arrays = {pa.name: pa for pa in arrays}
            if traj is not None:
                self.box_y0 = self.arrays["box"].y.copy() - traj[1][0]  # each particle's height above the bottom
                self.place_box(0.0)
            self.records_t, self.records_eta, self.next_out, self.escaped = [], [], 0.0, []
            self.records_diag = []  # per record: largest fluid speed [m/s], fluid past a wall line, dt [s]
            self.record(0.0)
            return arrays

        def place_box(self, t):
            z, w = table_at(traj[0], traj[1], t)
            box = self.arrays["box"]
            box.y[:] = self.box_y0 + z
            box.v[:] = w
            box.u[:] = 0.0

        def record(self, t):
            f = self.arrays["fluid"]
            vol = f.m / f.rho
            height = np.array([np.sum(vol * line_kernel(xg - f.x, h0)) for xg in gauges_x])
            self.records_t.append(t)
            self.records_eta.append((height - still).tolist())
            self.records_diag.append([float(np.sqrt(np.max(f.u**2 + f.v**2))), int(np.sum((f.x < 0) | (f.y < 0))),
                                      float(self.solver.dt) if hasattr(self, "solver") and self.solver else 0.0])
            self.next_out = out_dt * (round(t / out_dt) + 1)

        def post_stage(self, current_time, dt, stage):
            if traj is not None:
                self.place_box(current_time)
            f = self.arrays["fluid"]
            gone = ~(np.isfinite(f.x) & np.isfinite(f.y) & (f.x > x_lo) & (f.x < x_hi) & (f.y > y_lo) & (f.y < y_hi))
            if gone.any():
                self.escaped.append([current_time, int(gone.sum())])
                f.remove_particles(np.flatnonzero(gone).astype(np.uint32))
            if stage == 2 and current_time >= self.next_out - 1e-9 * out_dt:
                self.record(current_time)

    return Case


def run(case_path, out_json, openmp, tf=None):
    case = dict(np.load(case_path))
    tf = float(case["t_end"]) if tf is None else tf
    app = make_app(case, tf)(fname="plunger", output_dir=os.path.dirname(os.path.abspath(out_json)))
    args = ["--disable-output", "-q"] + (["--openmp"] if openmp else [])
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        app.run(args)
        error = None
    except Exception as e:  # keep the records up to the failure, and say so
        error = f"{type(e).__name__}: {e}"
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    fl = app.arrays["fluid"]
    n = sum(pa.get_number_of_particles() for pa in app.particles)
    steps = int(app.solver.count)  # steps done (to the failure, if any)
    import pysph

    out = {"error": error, "escaped": app.escaped, "diagnostics": {"columns": ["max_speed_m_s", "fluid_past_wall_lines", "dt_s"],
                                                                "records": app.records_diag}, "pysph": pysph.__version__, "openmp": openmp, "time": app.records_t, "eta": app.records_eta,
           "particles": int(n), "fluid_particles": int(fl.get_number_of_particles()),
           "steps": steps, "dt": float(case["dt"]), "t_end": tf, "wall_s": wall, "cpu_s": cpu,
           "threads": int(os.environ.get("OMP_NUM_THREADS", os.cpu_count())) if openmp else 1,
           "final": {"fluid_volume": float(np.sum(fl.m / fl.rho)),
                     "density_error_max": float(np.max(np.abs(fl.rho / RHO0 - 1.0))),
                     "fluid_below_bottom": int(np.sum(fl.y < 0.0)), "fluid_left_of_wall": int(np.sum(fl.x < 0.0)),
                     "max_speed": float(np.sqrt(np.max(fl.u**2 + fl.v**2)))}}
    if "box" in app.arrays:
        box = app.arrays["box"]
        out["final"]["box_bottom_m"] = float(box.y.min() - 0.5 * float(case["dp"]))
        inside = ((fl.x < box.x.max()) & (fl.y > box.y.min()) & (fl.y < box.y.max()))
        out["final"]["fluid_inside_box"] = int(np.sum(inside))
    with open(out_json, "w") as f:
        json.dump(out, f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("out")
    ap.add_argument("--openmp", action="store_true")
    ap.add_argument("--warm", action="store_true", help="compile in a short child run first (PySPH caches it)")
    ap.add_argument("--tf", type=float, help="stop here instead of the case's t_end")
    a = ap.parse_args()
    if a.warm:  # a second application in one process crashed PySPH 1.0b2 (pysph_dambreak.py): a child
        dt = float(np.load(a.case)["dt"])
        cmd = [sys.executable, __file__, a.case, a.out + ".warm.json", "--tf", str(3 * dt)]
        subprocess.run(cmd + (["--openmp"] if a.openmp else []), check=True, capture_output=True)
        os.remove(a.out + ".warm.json")
    run(a.case, a.out, a.openmp, a.tf)


if __name__ == "__main__":
    main()
