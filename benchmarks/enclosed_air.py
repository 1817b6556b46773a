"""What the air the water closes off does to the grid's wave: each case with the enclosed air
kept at its volume (the default, rans/freesurface.py) and vented (held at the atmosphere's
pressure, as a one-fluid VOF without a bubble model does: the void collapses). Leading-wave
H/h, crest and arrival at every gauge, the enclosed air over time (the `enclosed_air`
diagnostic: the open volume of the air cells not connected to the top), the box's stop and
the wall time of each run. Writes benchmarks/results/enclosed_air_<resolution>.json.

    python benchmarks/enclosed_air.py [--cases I,II,III] [--resolution paper] [--t-end 1.2] [--precision float32]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import comma_list, leading_waves, write

import plungerjax as pj
from plungerjax.scene import CASES
from plungerjax.simulate import simulate

AIR_TIMES = (0.2, 0.32, 0.5, 1.0)  # [s] where the enclosed air is reported


def one(scene, air, resolution, t_end, precision, out: Path) -> dict:
    plan = pj.plan(scene, "rans", resolution=resolution, precision=precision, t_end=t_end, air=air)
    t0 = time.perf_counter()
    result = simulate(scene, "rans", plan=plan, progress=False, out=out)
    wall = time.perf_counter() - t0
    t = np.asarray(result.diagnostics.time)
    enclosed = np.asarray(result.diagnostics.extra["enclosed_air"])
    gauges = leading_waves(scene, result)
    return {"air": air, "gauges": gauges, "H_over_h": [gauges[f"{x:.2f}"]["H_over_h"] for x in scene.gauges.x],
            "enclosed_air_cm2": {f"{a:g}": float(np.interp(a, t, enclosed)) * 1e4 for a in AIR_TIMES if a <= t_end},
            "enclosed_air_max_cm2": float(enclosed.max()) * 1e4,
            "enclosed_air_record": {"time": t.tolist(), "cm2": (enclosed * 1e4).tolist()},
            "t_stop_s": float(result.body.t_stop), "wall_s": wall}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="I,II,III")
    ap.add_argument("--resolution", default="paper")
    ap.add_argument("--t-end", type=float, default=1.2)
    ap.add_argument("--precision", default="float32")
    a = ap.parse_args()
    a.cases = comma_list(ap, "--cases", a.cases, ("I", "II", "III"))
    cases = {}
    with tempfile.TemporaryDirectory() as tmp:
        for case in a.cases:
            scene = pj.from_name(CASES[case])
            cases[scene.name] = {air: one(scene, air, a.resolution, a.t_end, a.precision, Path(tmp) / f"{case}-{air}")
                                 for air in ("kept", "vented")}
            for air, r in cases[scene.name].items():
                print(scene.name, air, r["H_over_h"], f"air max {r['enclosed_air_max_cm2']:.1f} cm^2", flush=True)
    write(f"enclosed_air_{a.resolution}", {"resolution": a.resolution, "t_end": a.t_end, "precision": a.precision,
                                           "cases": cases})


if __name__ == "__main__":
    main()
