"""The grid solver's validation at the paper resolution (issue: the grid solver, item 5).

The same cases as tests/test_rans.py (plungerjax/validation.py), on the paper's grid
(dx = 5 mm, dz = 2.5 mm), each with its claim and whether it holds; plus the grid
convergence of the solitary wave over three grids refined by 2. Float64.

The dam breaks run twice: with the paper's free-slip walls in a 0.1 m column, and with
the bed's law-of-the-wall shear (`bottom="smooth-wall"`) at Martin & Moyce's own scale
(2.25 in). Free slip, the square column's front runs at Ritter's inviscid speed (dZ/dT
1.91 over 1.9 < T < 3, Ritter 2, the data 1.4) as a film a few mm thick; the bed's
friction slows that film (1.71).

    python benchmarks/grid_validation.py [--quick]     # -> benchmarks/results/grid_validation.json

--quick runs the coarse preset instead (a smoke test of this script, minutes).
"""

from __future__ import annotations

import argparse
import time

import jax

jax.config.update("jax_enable_x64", True)

from _common import earlier, holds, now, write  # noqa: E402
from plungerjax.validation import REFERENCE_DATA  # noqa: E402

from plungerjax import validation as v  # noqa: E402

MM_COLUMN = 0.05715  # [m] Martin & Moyce's column width, 2.25 in (the data's; the cases above use 0.1 m)


def claims(res: str) -> list:
    """(name, function, {metric: (bound, kind)}): kind 'abs<' for |x| < bound, '>' or '>='."""
    d = REFERENCE_DATA
    return [
        ("still_water", lambda: v.still_water(res), {"max_speed": (1e-6, "abs<"), "max_eta": (1e-6, "abs<"),
                                                      "hydrostatic_error": (0.005, "abs<")}),
        ("standing_wave", lambda: v.standing_wave(res), {"omega_ratio": (0.01, "abs-1<")}),
        ("sloshing", lambda: v.sloshing(res), {"volume_change": (1e-6, "abs<"), "clipped": (1e-6, "abs<"),
                                                "sharpness": (0.95, ">=")}),
        ("solitary_0.1", lambda: v.solitary(0.1, d, res), {"celerity_error": (0.01, "abs<"),
                                                           "amplitude_loss_per_10_depths": (0.03, "abs<"),
                                                           "volume_change": (1e-6, "abs<")}),
        ("solitary_0.3", lambda: v.solitary(0.3, d, res), {"celerity_error": (0.01, "abs<"),
                                                           "amplitude_loss_per_10_depths": (0.03, "abs<"),
                                                           "volume_change": (1e-6, "abs<")}),
        ("outlet_reflection", lambda: v.outlet_reflection(res), {"reflection": (0.03, "abs<"),
                                                                 "volume_change": (1e-6, "abs<")}),
        ("dam_break_n2-1", lambda: v.dam_break(1, d, res), {"front_rms": (0.05 if res == "paper" else 0.10, "abs<"),
                                                            "shift_dT": (0.3, "abs<="),
                                                            "height_max_error": (0.05, "abs<"),
                                                            "connected_fraction": (0.999, ">")}),
        ("dam_break_n2-2", lambda: v.dam_break(2, d, res), {"front_rms": (0.05 if res == "paper" else 0.10, "abs<"),
                                                            "shift_dT": (0.3, "abs<="),
                                                            "height_max_error": (0.05, "abs<"),
                                                            "connected_fraction": (0.999, ">")}),
        *[(f"dam_break_n2-{n2} smooth-wall bed, a = 2.25 in",
           lambda n2=n2: v.dam_break(n2, d, res, a=MM_COLUMN, bottom="smooth-wall"),
           {"front_rms": (0.05 if res == "paper" else 0.10, "abs<"), "shift_dT": (0.3, "abs<="),
            "height_max_error": (0.05, "abs<"), "connected_fraction": (0.999, ">")}) for n2 in (1, 2)],
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse preset (smoke test)")
    ap.add_argument("--only", default="", help="comma-separated case names")
    args = ap.parse_args()
    res = "coarse" if args.quick else "paper"
    out = {"resolution": res, "precision": "float64", "cases": {}}
    only = set(filter(None, args.only.split(",")))
    if only:  # a partial rerun keeps the other cases (each says when it was measured)
        out["cases"] = earlier("grid_validation" + ("_quick" if args.quick else "")).get("cases", {})
    for name, fn, bounds in claims(res):
        if only and name not in only:
            continue
        t0 = time.perf_counter()
        r = fn()
        checks = {m: {"value": r[m], "bound": b, "kind": k, "holds": holds(r[m], b, k)} for m, (b, k) in bounds.items()}
        out["cases"][name] = {"metrics": r, "claims": checks, "wall_s": time.perf_counter() - t0,
                              "measured": now()}
        print(f"{name}: {r}  ({time.perf_counter() - t0:.0f} s)", flush=True)
        _write(out, args)  # after each case: a long run keeps what it has
    if not only or "convergence" in only:
        base = (0.02, 0.01) if res == "paper" else (0.04, 0.02)
        grids = [(base[0] / 2**i, base[1] / 2**i) for i in range(3)]
        t0 = time.perf_counter()
        r = v.solitary_convergence(REFERENCE_DATA, grids)
        order = min(r["orders_amplitude_rms_error"])
        out["cases"]["solitary_convergence"] = {"metrics": r, "claims": {
            "orders_amplitude_rms_error": {"value": order, "bound": 1.0, "kind": ">=", "holds": order >= 1.0}},
            "wall_s": time.perf_counter() - t0, "measured": now()}
        print(f"convergence: {r}", flush=True)
    _write(out, args)


def _write(out, args):
    out["all_hold"] = all(c["holds"] for case in out["cases"].values() for c in case["claims"].values())
    write("grid_validation" + ("_quick" if args.quick else ""), out)


if __name__ == "__main__":
    main()
