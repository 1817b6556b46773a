"""Provenance of a run: what made it, written into every results file (io.py).

The package's version (its installed metadata), the git commit of the checkout it runs
from (with '+dirty' when tracked files differ from it; absent outside a checkout), the
Python, jax and jaxlib versions, the backend and its devices, the platform and the command
line. `plungerjax run --from FILE.h5` reruns a file's scene and plan (cli.py); these say
with what.
"""

from __future__ import annotations

import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path


def package_version() -> str:
    try:
        return metadata.version("plungerjax")
    except metadata.PackageNotFoundError:  # run from a source tree that was never installed
        from . import __version__

        return __version__


def git_commit(root: Path | None = None) -> str | None:
    """The checkout's HEAD (40 hex digits, '+dirty' with changes to tracked files), or None
    when the package does not run from a git checkout."""
    root = Path(__file__).resolve().parents[1] if root is None else root
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                              check=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty else "")


def provenance() -> dict:
    """What made a run, as plain strings (module docstring)."""
    import jax
    import jaxlib

    return {"plungerjax": package_version(), "commit": git_commit() or "not a git checkout",
            "python": platform.python_version(), "jax": jax.__version__, "jaxlib": jaxlib.__version__,
            "backend": jax.default_backend(), "devices": ", ".join(str(d) for d in jax.devices()),
            "platform": platform.platform(), "command": " ".join(sys.argv)}
