"""Shared by the benchmark scripts: timing (median of repeats, compile apart), the
machine's description, and atomic JSON output in benchmarks/results/."""

from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import time
from datetime import datetime, timezone
from pathlib import Path

import jax
import numpy as np

from plungerjax.io import atomic_path

# `python -m benchmarks --quick` points this at results/quick/ (never read into docs/benchmarks.md or the README)
RESULTS = Path(os.environ.get("PLUNGERJAX_BENCH_RESULTS", Path(__file__).resolve().parent / "results"))


def commit() -> str:
    """The checkout's commit (short hash), '+dirty' with uncommitted changes to tracked
    files outside benchmarks/results/ (a script that writes its JSON after every point
    would otherwise mark itself dirty from its second write on), 'unknown' outside a git
    checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=root, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                ":(exclude)benchmarks/results"],  # a script's own outputs, rewritten as it runs
                               cwd=root, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def host_reference(repeats: int = 9) -> dict:
    """This host's speed now, from a fixed workload timed in this process (median of
    repeats, compile apart): a float32 matmul of 1024 x 1024 (FLOP-bound, GFLOP/s) and a
    float32 update y = a x + y over 2^24 elements (memory-bound: 3 x 64 MiB moved, GB/s).
    The shared 2-core machine these benchmarks run on has measured the same grid step
    1.9x slower on one day than two days before with every part of the step slower alike;
    timings from different runs compare through the ratio to this reference."""
    import jax.numpy as jnp

    n, m = 1024, 2**24
    a = jnp.ones((n, n), jnp.float32)
    x, y = jnp.ones(m, jnp.float32), jnp.ones(m, jnp.float32)
    matmul = jax.jit(lambda p: p @ p)
    axpy = jax.jit(lambda u, v: 1.0001 * u + v)

    t_mm, t_ax = median_call(matmul, a, repeats=repeats), median_call(axpy, x, y, repeats=repeats)
    return {"matmul_GFLOP_per_s": 2.0 * n**3 / t_mm / 1e9, "axpy_GB_per_s": 3 * 4 * m / t_ax / 1e9}


def comma_list(ap, flag: str, text: str, allowed) -> list[str]:
    """The items of a comma-list option, in the order given, each one of `allowed`; else
    argparse's error naming the flag, the unknown items and the known ones."""
    items = [x for x in text.split(",") if x]
    unknown = [x for x in items if x not in allowed]
    if unknown or not items:
        ap.error(f"{flag}: {text!r}: unknown {', '.join(unknown) or '(empty)'}; known: {', '.join(allowed)}")
    return items


def leading_waves(scene, result) -> dict:
    """Per gauge ("0.40", ...): the leading wave's H/h, crest and arrival times [s] of a Result."""
    from plungerjax.gauges import leading_wave

    t, eta = np.asarray(result.gauges.time), np.asarray(result.gauges.eta)
    out = {}
    for i, x in enumerate(scene.gauges.x):
        hh, tc, ta = leading_wave(t, eta[:, i], scene.water.depth)
        out[f"{x:.2f}"] = {"H_over_h": hh, "crest_time_s": tc, "arrival_s": ta}
    return out


def parse_variant(text: str, allowed=("alpha", "delta")) -> dict:
    """An SPH scheme variant: 'paper' -> {}; 'alpha=0.02,delta=0.1' -> {'alpha': 0.02, 'delta': 0.1};
    'kernel=wendland' (where allowed) -> {'kernel': 'wendland'}. Unknown items stop the script."""
    if text.strip() == "paper":
        return {}
    out = {}
    for item in text.split(","):
        key, _, value = (x.strip() for x in item.partition("="))
        if key not in allowed:
            raise SystemExit(f"--variants: {item!r}: known items are {', '.join(k + '=...' for k in allowed)} (or 'paper')")
        out[key] = value if key == "kernel" else float(value)
    return out


def sph_switches(variant: dict) -> dict:
    """The plan switches of a `parse_variant` result (alpha is a parameter, not a switch)."""
    sw = {"density_diffusion": variant["delta"]} if "delta" in variant else {}
    return sw | ({"sph_kernel": variant["kernel"]} if "kernel" in variant else {})


def now() -> str:
    """The UTC time to the second, ISO 8601 (when a result was measured)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


HOST_REFERENCE_MAX_AGE_S = 300.0  # a script writing its JSON after every point measures the host once in 5 min
_host = {"at": -float("inf"), "value": None}


def recent_host_reference() -> dict:
    """`host_reference`, measured again when the last measurement in this process is older
    than HOST_REFERENCE_MAX_AGE_S (each takes ~2.4 s; the quick suite wrote ~35 files),
    with the UTC time it was measured."""
    if time.monotonic() - _host["at"] > HOST_REFERENCE_MAX_AGE_S:
        _host["value"] = {**host_reference(), "measured": now()}
        _host["at"] = time.monotonic()
    return _host["value"]


def machine() -> dict:
    dev = jax.devices()[0]
    return {"jax": jax.__version__, "backend": jax.default_backend(), "device": str(dev.device_kind),
            "cpu_count": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
            "date": now(), "commit": commit(),
            "host_reference": recent_host_reference()}


def block(tree):
    return jax.tree_util.tree_map(lambda x: x.block_until_ready() if hasattr(x, "block_until_ready") else x, tree)


def compile_and_time(fn, *args, repeats: int = 3) -> dict:
    """Compile `fn` (jitted) for args apart, then time `repeats` calls: median and all (wall
    and this process's CPU seconds, every XLA thread counted), and XLA's memory for the
    compiled program (`memory_bytes`)."""
    t0 = time.perf_counter()
    compiled = fn.lower(*args).compile()
    compile_s = time.perf_counter() - t0
    times, cpus, out = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = block(compiled(*args))
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return {"compile_s": compile_s, "median_s": statistics.median(times), "runs_s": times,
            "cpu_median_s": statistics.median(cpus), "memory": memory_bytes(compiled)}, out


def earlier(name: str) -> dict:
    """The last benchmarks/results/<name>.json ({} if none): what a partial rerun keeps."""
    path = RESULTS / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else {}


def write(name: str, data: dict) -> Path:
    """Write benchmarks/results/<name>.json atomically (with the machine's description). The
    machine block is this write's, also where `data` is a partial rerun's `earlier` (whose
    own block would otherwise have been kept, with its date and commit)."""
    path = RESULTS / f"{name}.json"
    data = {"benchmark": name, "machine": machine(),
            **{k: v for k, v in data.items() if k not in ("benchmark", "machine")}}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=1, default=float) + "\n")
    print(f"wrote {path}")
    return path


def memory_bytes(compiled) -> dict:
    """XLA's memory for a compiled program: arguments, outputs, temporaries [bytes]."""
    m = compiled.memory_analysis()
    out = {k: int(getattr(m, f"{k}_size_in_bytes", 0)) for k in ("argument", "output", "temp", "generated_code")}
    out["total"] = out["argument"] + out["output"] + out["temp"]
    return out


def save_figure(fig, path, **savefig_kw) -> Path:
    """Write a matplotlib figure as PNG atomically, close it, and say where."""
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", **{"dpi": 110, **savefig_kw})
    plt.close(fig)
    print(f"wrote {path}")
    return Path(path)


def holds(x, bound, kind) -> bool:
    """Whether a metric x meets its claim: kind 'abs<' (|x| < bound), 'abs<=', 'abs-1<'
    (|x - 1| < bound), '>' or '>='."""
    return bool({"abs<": abs(x) < bound, "abs<=": abs(x) <= bound, "abs-1<": abs(x - 1) < bound,
                 ">": x > bound, ">=": x >= bound}[kind])


def stage_times(solver, state, params, repeats=7) -> dict:
    """Median seconds of each of the solver's stages (`solver.stages`, in order), each jitted
    alone on the work the stages before it hand on from `state`, of the whole step, and the
    stages' sum (`parts_sum`; against `whole_step`, what the fusion across stages saves)."""
    import jax

    work, parts = state, {}
    for stage in solver.stages:
        run = jax.jit(stage.run)
        parts[stage.name] = median_call(run, work, params, repeats=repeats)
        work = run(work, params)
    parts["whole_step"] = median_call(jax.jit(solver.step), state, params, repeats=repeats)
    parts["parts_sum"] = sum(v for k, v in parts.items() if k != "whole_step")
    return parts


def median_call(fn, *args, repeats=7):
    """Median seconds of `repeats` calls of fn(*args), after one call that compiles."""
    block(fn(*args))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        block(fn(*args))
        times.append(time.perf_counter() - t0)
    return statistics.median(times)
