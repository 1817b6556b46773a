"""Print the README's benchmark tables (markdown) from benchmarks/results/*.json.

    python benchmarks/table.py            # paste between the README's benchmark markers
    python benchmarks/table.py --write    # replace the block in README.md in place
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- benchmarks:begin -->", "<!-- benchmarks:end -->"


def speed_table(d) -> list[str]:
    m = d["machine"]
    rows = [f"Grid solver speed, Case II at the paper grid ({m['device']}, {m['cpu_count']} cores, "
            f"jax {m['jax']}, {m['date'][:10]}; `benchmarks/grid_speed.py`):", "",
            "| precision | grid | dt [s] | wall s / simulated s | compile [s] | CG its / step (3 solves) "
            "| turbulence | advection | pressure + box | VOF | whole step [ms] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p, r in d["precisions"].items():
        s = r["stage_split_s"]
        rows.append(f"| {p} | {r['grid'][0]} x {r['grid'][1]} | {r['dt']:.2e} | {r['wall_s_per_simulated_s']:.0f} "
                    f"| {r['compile_s']:.1f} | {r['cg_iterations_per_step']['mean']:.1f} "
                    + " ".join(f"| {1e3 * s[k]:.1f} ms" for k in ("turbulence", "momentum_advection",
                                                                 "pressure_and_box", "vof"))
                    + f" | {1e3 * s['whole_step']:.1f} |")
    rows.append("")
    rows.append(f"float64 / float32 wall time: {d['ratio_float64_over_float32']:.2f}.")
    return rows


def validation_table(d) -> list[str]:
    rows = [f"Grid solver validation at the {d['resolution']} grid, float64 (`benchmarks/grid_validation.py`):", "",
            "| case | metric | value | claim | holds |", "|---|---|---|---|---|"]
    for name, case in d["cases"].items():
        for metric, c in case["claims"].items():
            rows.append(f"| {name} | {metric} | {c['value']:.4g} | {c['kind']} {c['bound']} | "
                        f"{'yes' if c['holds'] else '**no**'} |")
    return rows


def tables() -> str:
    out = []
    for name, fn in (("grid_speed", speed_table), ("grid_validation", validation_table)):
        path = HERE / "results" / f"{name}.json"
        if path.exists():
            out += fn(json.loads(path.read_text())) + [""]
    return "\n".join(out).rstrip() + "\n"


def main():
    text = tables()
    if "--write" in sys.argv:
        readme = HERE.parent / "README.md"
        s = readme.read_text()
        i, j = s.index(BEGIN) + len(BEGIN), s.index(END)
        readme.write_text(s[:i] + "\n" + text + s[j:])
    else:
        print(text)


if __name__ == "__main__":
    main()
