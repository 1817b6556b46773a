"""OpenFOAM helpers shared by the interFoam benchmarks: find the installation, write a
dictionary, run a utility (wall and children's CPU seconds), read an ASCII field."""

from __future__ import annotations

import os
import re
import resource
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

HEADER = "FoamFile {{ version 2.0; format ascii; class {cls}; object {obj}; }}\n"


def openfoam_env() -> dict | None:
    """The environment interFoam needs (WM_PROJECT_DIR: Debian's binaries find their etc/
    through it), or None where interFoam is not installed."""
    exe = shutil.which("interFoam")
    if exe is None:
        return None
    env = dict(os.environ)
    if "WM_PROJECT_DIR" not in env:  # Debian: <prefix>/bin/interFoam, <prefix>/share/openfoam/etc
        env["WM_PROJECT_DIR"] = str(Path(exe).resolve().parents[1] / "share" / "openfoam")
    return env


def write_dict(path: Path, cls: str, body: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER.format(cls=cls, obj=path.name) + body)


def foam(env, root: Path, *cmd, ranks: int = 1) -> tuple[float, float, str]:
    """Run an OpenFOAM utility on the case: (wall s, children's CPU s, its log)."""
    args = list(cmd) + ["-case", str(root)]
    if ranks > 1:
        args = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), *args, "-parallel"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed (exit {p.returncode}):\n{(p.stdout + p.stderr)[-3000:]}")
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime), p.stdout


def read_alpha(path: Path, n_cells: int) -> np.ndarray:
    """alpha.water's internal field from an ASCII field file, (n_cells,)."""
    text = path.read_text()
    body = text[text.index("internalField"):]
    head = body.split("\n", 1)[0]
    if "nonuniform" not in head:
        return np.full(n_cells, float(head.split("uniform")[1].strip(" ;")))
    start = body.index("(") + 1
    values = np.array(body[start:body.index(")", start)].split(), float)
    if values.size != n_cells:
        raise ValueError(f"{path}: {values.size} values, expected {n_cells}")
    return values


def openfoam_version(help_text: str) -> str:
    """'OpenFOAM v1912' from interFoam's banner ('Using: OpenFOAM-<ver> (1912) ...')."""
    m = re.search(r"OpenFOAM-?(\S*) \((\d+)\)", help_text)
    return f"OpenFOAM v{m.group(2)}" if m else "OpenFOAM (version not read)"


def steps_of(log: str) -> int:
    return sum(1 for line in log.splitlines() if line.startswith("Time = "))


def is_time(name: str) -> bool:
    try:
        float(name)
    except ValueError:
        return False
    return True
