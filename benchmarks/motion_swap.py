"""Where the two models' waves differ: each model with its own dynamic box, and each driven
along the other's box trajectory (the prescribed mode, `--trajectory`). Same box motion,
different fluid model; same fluid model, different box motion. Leading-wave H/h, crest and
arrival at every gauge, the box bottom at a few times, wall time of each run.
Writes benchmarks/results/motion_swap_<resolution>.json.

    python benchmarks/motion_swap.py [--case II] [--resolution paper] [--t-end 1.2] [--precision float32]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import leading_waves, write

import plungerjax as pj
from plungerjax.scene import CASES
from plungerjax.simulate import simulate
from plungerjax.trajectory import Trajectory

BOX_TIMES = (0.1, 0.15, 0.2, 0.25, 0.3)  # [s] where the box bottom is reported


def one(scene, solver, resolution, t_end, precision, out: Path, trajectory_file=None) -> dict:
    """One run; the box dynamic, or along the trajectory in `trajectory_file` (a results file)."""
    switches = {"box_motion": "prescribed"} if trajectory_file else {}
    plan = pj.plan(scene, solver, resolution=resolution, precision=precision, t_end=t_end, **switches)
    trajectory = Trajectory.read(trajectory_file) if trajectory_file else None
    t0 = time.perf_counter()
    result = simulate(scene, solver, plan=plan, progress=False, out=out, trajectory=trajectory)
    wall = time.perf_counter() - t0
    gauges = leading_waves(scene, result)
    bt, bz = np.asarray(result.body.time), np.asarray(result.body.z)
    return {"solver": solver, "box": "dynamic" if trajectory_file is None else f"prescribed ({Path(trajectory_file).name})",
            "gauges": gauges, "box_z_mm": {f"{a:g}": float(np.interp(a, bt, bz)) * 1e3 for a in BOX_TIMES},
            "t_stop_s": float(result.body.t_stop), "wall_s": wall}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="II", help="I, II, III or a test name")
    ap.add_argument("--resolution", default="paper")
    ap.add_argument("--t-end", type=float, default=1.2)
    ap.add_argument("--precision", default="float32")
    a = ap.parse_args()
    scene = pj.from_name(CASES.get(a.case, a.case))
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        own = {}
        for solver in ("rans", "sph"):
            out = Path(tmp) / f"{solver}-own"
            runs[f"{solver}, own box"] = one(scene, solver, a.resolution, a.t_end, a.precision, out)
            own[solver] = out / f"{scene.name}-{solver}.h5"
            print(solver, "own:", runs[f"{solver}, own box"], flush=True)
        for solver, other in (("rans", "sph"), ("sph", "rans")):
            key = f"{solver}, {other}'s box"
            runs[key] = one(scene, solver, a.resolution, a.t_end, a.precision, Path(tmp) / key.replace(" ", "_"),
                            trajectory_file=own[other])
            print(key, runs[key], flush=True)
    write(f"motion_swap_{a.resolution}", {"case": scene.name, "resolution": a.resolution, "t_end": a.t_end,
                                          "precision": a.precision, "runs": runs})


if __name__ == "__main__":
    main()
