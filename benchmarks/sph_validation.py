"""The SPH solver's validation at the paper spacing (issue: the SPH solver, item 4).

The same cases as tests/test_sph.py (plungerjax/validation.py) at dp = 4 mm, each with
its claim and whether it holds; the density-diffusion and Wendland options measured on
the same cases beside the paper's scheme. Float64.

    python benchmarks/sph_validation.py [--quick] [--only a,b]   # -> results/sph_validation.json

--quick runs the coarse preset (dp = 8 mm) instead.
"""

from __future__ import annotations

import argparse
import time

import jax

jax.config.update("jax_enable_x64", True)

from _common import holds, write
from plungerjax.validation import REFERENCE_DATA

from plungerjax import validation as v

OPTIONS = {"paper": {}, "delta-SPH 0.1": {"density_diffusion": 0.1}, "wendland": {"sph_kernel": "wendland"}}


def claims(res: str) -> list:
    d = REFERENCE_DATA
    front = 0.05 if res == "paper" else 0.10
    out = [
        ("still_water", lambda: v.sph_still_water(res), {"mean_speed": (0.01, "abs<"),
                                                          "bottom_load_error": (0.05, "abs<"),
                                                          "mean_pressure_error": (0.05, "abs<"),
                                                          "max_eta": (1e-3, "abs<"), "escaped": (0.5, "abs<")}),
        ("floating_box_500", lambda: v.sph_floating_box(500.0, res, t_end=1.0), {"error": (0.05, "abs<")}),
    ]
    for label, sw in OPTIONS.items():
        for n2 in (1, 2):
            out.append((f"dam_break_n2-{n2} [{label}]", lambda n2=n2, sw=sw: v.sph_dam_break(n2, d, res, **sw),
                        {"front_rms": (front, "abs<"), "shift_dT": (0.3, "abs<="), "height_max_error": (0.05, "abs<")}))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse preset")
    ap.add_argument("--only", default="", help="comma-separated case names")
    args = ap.parse_args()
    res = "coarse" if args.quick else "paper"
    out = {"resolution": res, "precision": "float64", "cases": {}}
    only = set(filter(None, args.only.split(",")))
    for name, fn, bounds in claims(res):
        if only and name not in only:
            continue
        t0 = time.perf_counter()
        r = fn()
        checks = {m: {"value": r[m], "bound": b, "kind": k, "holds": holds(r[m], b, k)} for m, (b, k) in bounds.items()}
        out["cases"][name] = {"metrics": r, "claims": checks, "wall_s": time.perf_counter() - t0}
        print(f"{name}: {r}  ({time.perf_counter() - t0:.0f} s)", flush=True)
        out["all_hold"] = all(c["holds"] for case in out["cases"].values() for c in case["claims"].values())
        write("sph_validation" + ("_quick" if args.quick else ""), out)


if __name__ == "__main__":
    main()
