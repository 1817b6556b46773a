"""Scene files: a user's own experiment as TOML (read and written).

The schema (every key optional unless said; SI units; unknown keys are errors):

    name = "my-test"            # used in output file names (default: the file's stem)
    [flume]   length, height, width             # computational extent and width, m
    [water]   depth                             # still water, m
              column = { width, height }        # dam break instead of still water
              solitary = { amplitude, crest_x } # adds a solitary wave to still water
    [box]     length, height, density, friction, start   # no [box] table: no box
    [gauges]  x = [...]                         # m from the end wall
    [run]     t_end, resolution ("coarse"|"paper"|"fine"), dx, dz, dp, precision,
              output_rate (Hz), snapshots = [...] (s), frames (s: a snapshot every frames),
              dt_scale, trajectory (a time,z CSV or results file, relative to the scene
              file: the box prescribed along it); the CLI's flags override them
    [physics] friction_model, turbulence, bottom, air, sph_kernel, density_diffusion
              # model switches (plan.SWITCH_CHOICES); the CLI's flags override them
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Any

from .errors import SceneError, readable_file
from .scene import Box, Column, Flume, Gauges, Physics, RunSettings, Scene, Solitary, Water, from_name

_TABLES = {"flume": Flume, "water": Water, "box": Box, "gauges": Gauges, "run": RunSettings, "physics": Physics}
_NESTED = {("water", "column"): Column, ("water", "solitary"): Solitary}


def _build(cls, table: dict, where: str):
    if not isinstance(table, dict):
        raise SceneError(where, table, "a table")
    known = {f.name for f in dataclasses.fields(cls)}
    for key in table:
        if key not in known:
            raise SceneError(f"{where}.{key}", table[key], f"a known key of [{where}]: {', '.join(sorted(known))}")
    kwargs = {}
    for key, value in table.items():
        sub = _NESTED.get((where, key))
        kwargs[key] = _build(sub, value, f"{where}.{key}") if sub else value
    if cls is RunSettings and any(k in kwargs for k in ("dx", "dz", "dp")) and "resolution" not in kwargs:
        kwargs["resolution"] = "custom"
    if cls is Water and "column" in kwargs and "depth" not in kwargs:
        kwargs["depth"] = 0.0
    try:
        return cls(**kwargs)
    except TypeError as e:  # a wrong type reaching a comparison
        raise SceneError(where, table, f"values of the documented types ({e})") from None


def scene_from_dict(doc: dict[str, Any], default_name: str = "scene") -> Scene:
    for key in doc:
        if key != "name" and key not in _TABLES:
            raise SceneError(key, doc[key], f"a known table: name, {', '.join(_TABLES)}")
    parts = {k: _build(cls, doc[k], k) for k, cls in _TABLES.items() if k in doc}
    if "box" not in doc:
        parts["box"] = None
    return Scene(name=str(doc.get("name", default_name)), **parts)


def read_scene_file(path: str | Path, **run: Any) -> Scene:
    """Read a TOML scene; `run` overrides keys of its [run] table."""
    path = Path(path)
    if path.exists():
        readable_file(path)  # a folder, unreadable, empty: say which
    else:
        raise SceneError("scene file", str(path), "an existing .toml file")
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise SceneError("scene file", str(path), f"valid TOML ({e})") from None
    if run:
        doc.setdefault("run", {}).update(run)
    table = doc.get("run", {}).get("trajectory")
    if isinstance(table, str) and not Path(table).is_absolute():  # beside the scene file, as written
        doc["run"]["trajectory"] = str(path.parent / table)
    return scene_from_dict(doc, default_name=path.stem)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    return repr(float(v)) if isinstance(v, float) else str(v)


def scene_to_toml(scene: Scene) -> str:
    """The scene as a scene file that `read_scene_file` reads back to an equal scene."""
    lines = [f"name = {_value(scene.name)}"]
    for key in _TABLES:
        obj = getattr(scene, key)
        if obj is None or (key == "physics" and not obj.switches()):
            continue
        lines.append(f"\n[{key}]")
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if v is None or (key == "run" and f.name == "snapshots" and not v):
                continue
            if dataclasses.is_dataclass(v):
                v = dataclasses.asdict(v)
            lines.append(f"{f.name} = {_value(v)}")
    return "\n".join(lines) + "\n"


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """JSON-able dict of the scene (same layout as the TOML)."""
    return tomllib.loads(scene_to_toml(scene))


def load(spec: str, **run: Any) -> Scene:
    """A test name, a case number (I, II, III) or a path to a scene file (`.toml`)."""
    if spec.endswith(".toml"):
        return read_scene_file(spec, **run)
    return from_name(spec, **run)
