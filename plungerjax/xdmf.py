"""ParaView's way into a results file: an XDMF 3 sidecar for its field snapshots.

`write_xdmf(path)` writes `<stem>.xdmf` beside a results file: a temporal collection, one
grid per snapshot, whose arrays are hyperslabs of the file's own /fields datasets (no copy).
The grid solver's snapshot is a 2D structured mesh (2DSMesh) of the cell corners
(/fields/corners, x and z per corner, written by io.label_dimensions) carrying F, p, u, w,
k, eps on its cells; the SPH's is a cloud of water particles (Polyvertex) at their x, z
carrying u, w, p. Open the .xdmf in ParaView (Xdmf3 reader) and play the time steps.
"""

from __future__ import annotations

import json
from pathlib import Path
from xml.sax.saxutils import quoteattr

import h5py

GRID_FIELDS = ("F", "p", "u", "w", "k", "eps")
PARTICLE_FIELDS = ("u", "w", "p")


def _slab(h5name: str, dataset: str, full: tuple[int, ...], size: int, index: int) -> str:
    """An XDMF hyperslab: snapshot `index` of the dataset of shape `full` (time first) and
    `size` bytes a value."""
    rest = full[1:]
    n = len(full)
    start = " ".join(["%d" % index] + ["0"] * (n - 1))
    stride = " ".join(["1"] * n)
    count = " ".join(["1"] + [str(d) for d in rest])
    dims = " ".join(str(d) for d in rest)
    return (f'<DataItem ItemType="HyperSlab" Dimensions="{dims}" Type="HyperSlab">'
            f'<DataItem Dimensions="3 {n}" Format="XML">{start} {stride} {count}</DataItem>'
            f'<DataItem Dimensions="{" ".join(str(d) for d in full)}" NumberType="Float" Precision="{size}" '
            f'Format="HDF">{h5name}:{dataset}</DataItem></DataItem>')


def _whole(h5name: str, dataset: str, shape: tuple[int, ...], size: int) -> str:
    return (f'<DataItem Dimensions="{" ".join(str(d) for d in shape)}" NumberType="Float" Precision="{size}" '
            f'Format="HDF">{h5name}:{dataset}</DataItem>')


def write_xdmf(path) -> Path | None:
    """The XDMF sidecar of the results file at `path` (atomically); None when the file
    holds no field snapshots (or is a sweep's)."""
    from .io import atomic_path

    path = Path(path)
    with h5py.File(path, "r") as f:
        if "sweep" in f or "fields" not in f or f["fields/time"].shape[0] == 0:
            return None
        plan = json.loads(f.attrs["plan"])
        times = f["fields/time"][()]
        shapes = {k: (f[f"fields/{k}"].shape, f[f"fields/{k}"].dtype.itemsize) for k in f["fields"]}
    particles = {"x", "z"} <= set(shapes)  # particle positions (a grid's fields sit on "corners")
    if not (particles or "corners" in shapes):  # fields on no mesh (the hydrostatic solver's)
        return None
    name = path.name
    grids = []
    for i, t in enumerate(times):
        body = _particles(name, shapes, i) if particles else _cells(name, shapes, plan, i)
        grids.append(f'<Grid Name="t{i}" GridType="Uniform"><Time Value="{float(t):.9g}"/>{body}</Grid>')
    xml = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain>'
           f'<Grid Name={quoteattr(path.stem)} GridType="Collection" CollectionType="Temporal">'
           + "".join(grids) + "</Grid></Domain></Xdmf>\n")
    out = path.with_suffix(".xdmf")
    with atomic_path(out) as tmp:
        Path(tmp).write_text(xml)
    return out


def _cells(name, shapes, plan, i) -> str:
    nx, nz = plan["nx"], plan["nz"]
    return (f'<Topology TopologyType="2DSMesh" Dimensions="{nx + 1} {nz + 1}"/>'
            f'<Geometry GeometryType="XY">{_whole(name, "/fields/corners", *shapes["corners"])}</Geometry>'
            + _attributes(name, shapes, GRID_FIELDS, "Cell", i))


def _particles(name, shapes, i) -> str:
    n = shapes["x"][0][1]
    return (f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>'
            f'<Geometry GeometryType="X_Y">{_slab(name, "/fields/x", *shapes["x"], i)}'
            f'{_slab(name, "/fields/z", *shapes["z"], i)}</Geometry>'
            + _attributes(name, shapes, PARTICLE_FIELDS, "Node", i))


def _attributes(name, shapes, keys, center: str, i) -> str:
    """Snapshot i of each field of `keys` the file holds, on the mesh's cells or nodes."""
    return "".join(f'<Attribute Name="{k}" AttributeType="Scalar" Center="{center}">'
                   f'{_slab(name, f"/fields/{k}", *shapes[k], i)}</Attribute>' for k in keys if k in shapes)
