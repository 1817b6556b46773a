"""interFoam on the plunger: OpenFOAM's two-phase VOF solver with the box prescribed along
our models' box trajectories, so that the wave-making alone is compared (issue #32).

The case is ours (Case II, L10H10P3, by default): the 2D flume of our grid model, 1.4 m
long, the box (L x 0.10 m) at the left end wall moving only vertically, water at depth h,
free-slip bottom and end walls, laminar, no surface tension, air with its real density
(1 kg/m^3, nu 1.48e-5 m^2/s). The box bottom follows z(t), a table read from one of our
results files (`/body/time`, `/body/z`: the grid's own dynamic box, or the SPH's), linear in
between, as our prescribed mode moves it (`plungerjax.trajectory`).

Why a deforming mesh and not overset. The box's bottom comes to a few millimetres above the
flume bottom (our grid holds it at about one cell, 2.5 mm): an overset body mesh needs
several donor cells between it and the wall and would have none there, and its
interpolation is not conservative, which a VOF free surface feels. Instead the mesh is one
conforming block mesh with the box as a hole, moved by OpenFOAM's
`displacementLayeredMotion` (points interpolated between two face zones per cell zone,
along the mesh lines; no Laplacian solve, no compiled code), every point moving in z only
and by an amount that depends on its starting height alone, over the whole flume:
- below the box bottom's starting height zb0 the rows squash uniformly between the fixed
  bottom and the box bottom (at a 2.5 mm gap from zb0 = 0.13 m each row is 1/52 of its
  height, 0.05 mm, with the 5 mm width: aspect ratio ~100);
- above zb0 every row translates with the box, the top boundary (open, `atmosphere`) too,
  so the domain starts taller than our grid's by the box's travel and its top ends at our
  grid's height; the rows that carry the free surface keep their 2.5 mm, and move down
  through the water at the box's speed (the surface is advected through ~50 rows by the
  end: some extra numerical diffusion of the interface, MULES keeps it sharp).
Every cell stays a rectangle, no cell inverts, no face turns. A motion that leaves the mesh
still far from the box (the displacement falling linearly in x from the box front to 0 at
0.35 m, the cells between sheared) was tried first and dropped, measured: the sheared cells
grew an odd-even (checkerboard) velocity mode, first in the air above the box, that blew up
within 12 ms at every setting tried (Euler or Crank-Nicolson, upwind or linearUpwind
momentum, correctPhi on or off, 1 or 3 PIMPLE outer correctors, the step capped at 1e-4 or
5e-4 s, a water-filled flume); the same runs with a still box, or with this z-only motion,
are smooth. The box walls are moving no-slip walls (`movingWallVelocity`; v1912 has no
moving free-slip wall, and a plain `slip` on a moving wall zeroes the absolute normal
velocity, so water would flow through the moving box); at these cells the no-slip shear on
the box is a fraction of a pascal against the kPa of the pressure on it. The far end
(x = 1.4 m) is a free-slip wall: the reflection of the leading wave reaches no gauge
before t_end = 1.0 s (it would be back at 0.85 m at ~1.5 s).

The box is held where the trajectory holds it: both our models stop their box themselves
(the grid at about one cell above the bottom, the SPH at about one particle), and the squash
under the box is then about 1/60 (grid) or 1/30 (SPH). A gap below MIN_GAP is raised to MIN_GAP (recorded in
the JSON; it did not bind in the runs recorded).

interFoam gets our grid's spacing (dx, dz = the paper's 5 mm, 2.5 mm, times --factor) over
our grid's domain plus the taller top, MULES VOF with the interface compression of
`benchmarks/interfoam_dambreak.py`, PIMPLE with 3 pressure correctors (and 1
non-orthogonal corrector, idle on this orthogonal mesh), an adaptive step at Courant 0.5,
never longer than our grid's step (5e-4 s at the paper spacing, times --factor). The
trajectory is our results file's /body at its 100 Hz records, linear in between (as our
prescribed mode reads it).

Measured per run: gauges at 0.40 and 0.85 m (a column integral of alpha.water over the two
columns beside each gauge, less h: our grid's reading), their leading waves
(`plungerjax.gauges.leading_wave`, our models' reading), the water volume (conservation),
the air below the free surface (`air_volumes`: the air enclosed under each column's topmost
half-full cell, and the air below the still-water level within 0.1 m of the box front) at
every written field (0.02 s) and, read the same way, in our grid's snapshots, the free
surface at 0.32 s overlaid with our grid's (figure), and the wall and CPU seconds per
simulated second (interFoam serial, its children's CPU; ours: the simulate() call, compile
included, float32, this process's CPU with XLA's threads). Our own runs are cached in
results/quick/interfoam_plunger/ (gitignored); `--trajectory FILE` follows another box.

interFoam comes from Debian's `openfoam` package (v1912 here); without it the script says
so and writes nothing.

    python benchmarks/interfoam_plunger.py [--cases II] [--trajectories rans,sph] [--trajectory FILE]
        [--factor 1] [--t-end 1.0] [--turbulence laminar|kOmegaSST] [--keep DIR] [--quick]
        -> results/interfoam_plunger.json, interfoam_plunger-<case>-x<factor>[-<turbulence>].png
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from _common import RESULTS, earlier, save_figure, write
from _openfoam import foam, is_time, openfoam_env, openfoam_version, read_alpha, steps_of, write_dict

import plungerjax as pj
from plungerjax.gauges import leading_wave
from plungerjax.scene import CASES, NU_WATER, G
from plungerjax.trajectory import Trajectory

NU_AIR, RHO_AIR, RHO_WATER = 1.48e-5, 1.0, 1000.0
MAX_CO = 0.5
MIN_GAP = 1e-3  # [m] the box bottom is held at least this far above the flume bottom (see the docstring)
BLEND_END_BEFORE_GAUGE = 0.05  # [m] the mesh is still from this far before the first gauge on
WRITE_DT = 0.02  # [s] fields written (air volumes, the surface at SURFACE_TIME)
SURFACE_TIME = 0.32  # [s] the surface compared with ours (our grid's air pocket closes then)
CAVITY_REACH = 0.1  # [m] in front of the box: where the air below the SWL is counted as the box's air gap
TURBULENCE = ("laminar", "kOmegaSST")


# -- the mesh: blocks, zones and the prescribed point motion ------------------------------
@dataclass(frozen=True)
class Mesh:
    """The block mesh of the flume with the box as a hole; x along the flume, y up
    (OpenFOAM's 2D plane), one cell thick. Breaks in x: 0, L (box front), length; in y: 0,
    zb0 (box bottom at t = 0), zb0 + B (box top), top0 (the top at t = 0)."""

    dx: float
    dz: float
    L: float
    B: float
    zb0: float
    length: float
    top0: float

    @property
    def xs(self):
        return (0.0, self.L, self.length)

    @property
    def ys(self):
        return (0.0, self.zb0, self.zb0 + self.B, self.top0)

    def n(self, edges, d):
        out = []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            k = (b - a) / d
            if abs(k - round(k)) > 1e-6:
                raise ValueError(f"{b - a:g} m is not a whole number of cells of {d:g} m (the box must sit on "
                                 "cell faces: choose --factor so that it does)")
            out.append(round(k))
        return out

    @property
    def blocks(self):
        """(i, j, zone) per block in blockMesh's order, (column band i, row band j); the box
        (0, 1) is the hole. Zone "low" (below the box bottom's starting height) squashes,
        zone "high" translates with the box."""
        return [(0, 0, "low"), (0, 2, "high"), (1, 0, "low"), (1, 1, "high"), (1, 2, "high")]

    def psi(self, y0):
        """A point's displacement per metre of box displacement, at undeformed height y0:
        what displacementLayeredMotion interpolates (linear along the mesh lines)."""
        return np.minimum(np.asarray(y0, float) / self.zb0, 1.0)

    def cells(self):
        """Per cell in OpenFOAM's order (blockMesh numbers the cells block by block, x
        fastest within a block): column index, x of its centre, undeformed bottom and top."""
        nxs, nys = self.n(self.xs, self.dx), self.n(self.ys, self.dz)
        cols, yb, xc = [], [], []
        for bi, bj, _ in self.blocks:
            i0 = sum(nxs[:bi])
            for j in range(nys[bj]):
                for i in range(nxs[bi]):
                    cols.append(i0 + i)
                    xc.append(self.xs[bi] + (i + 0.5) * self.dx)
                    yb.append(self.ys[bj] + j * self.dz)
        yb = np.array(yb)
        return {"col": np.array(cols), "xc": np.array(xc), "yb": yb, "yt": yb + self.dz, "nx": sum(nxs)}

    def geometry(self, cells, D):
        """(area per unit thickness, bottom, top) of every cell at box displacement D [m]:
        cells stay rectangles, their bottom and top at y0 + D psi(y0)."""
        yb, yt = cells["yb"] + D * self.psi(cells["yb"]), cells["yt"] + D * self.psi(cells["yt"])
        return self.dx * (yt - yb), yb, yt


def foam_mesh(scene, factor: float, travel: float, paper_plan) -> Mesh:
    """Our grid's cells (the paper's dx, dz times factor) over our grid's domain, taller by
    the box's travel so that the top, coming down with the box, ends at our grid's height."""
    dx, dz = paper_plan.dx * factor, paper_plan.dz * factor
    top0 = paper_plan.height + math.ceil(travel / dz - 1e-9) * dz
    return Mesh(dx=dx, dz=dz, L=scene.box.length, B=scene.box.height, zb0=scene.box_bottom0(),
                length=paper_plan.length, top0=top0)


# -- the OpenFOAM case --------------------------------------------------------------------
def _hex_faces(c):
    """Outward faces of a hex's corners c[0..7] (blockMesh order): left, right, bottom, top."""
    return {"left": (c[0], c[4], c[7], c[3]), "right": (c[2], c[6], c[5], c[1]),
            "bottom": (c[1], c[5], c[4], c[0]), "top": (c[3], c[7], c[6], c[2])}


def _table(t, D) -> str:
    return "(\n" + "\n".join(f"({a:.8g} (0 {d:.8g} 0))" for a, d in zip(t, D, strict=True)) + "\n)"


def write_case(root: Path, m: Mesh, scene, t_table, D_table, end_time: float, max_dt: float,
               turbulence: str = "laminar", write_interval: float = WRITE_DT) -> None:
    """blockMesh, topoSet (face zones of the motion, cell zones of the gauges), setFields,
    the prescribed motion, fields, schemes and the function objects that record the gauges
    and the water volume every step."""
    t = m.dx  # one cell thick (empty front and back)
    nvx, nvy = len(m.xs), len(m.ys)
    v = lambda i, j, k: (k * nvy + j) * nvx + i  # noqa: E731  vertex of (x break i, y break j, side k)
    verts = " ".join(f"({x:.10g} {y:.10g} {z:.10g})" for z in (0, t) for y in m.ys for x in m.xs)
    nxs, nys = m.n(m.xs, m.dx), m.n(m.ys, m.dz)
    blocks, faces = [], {"walls": [], "box": [], "atmosphere": []}
    for bi, bj, zone in m.blocks:
        c = [v(bi, bj, 0), v(bi + 1, bj, 0), v(bi + 1, bj + 1, 0), v(bi, bj + 1, 0),
             v(bi, bj, 1), v(bi + 1, bj, 1), v(bi + 1, bj + 1, 1), v(bi, bj + 1, 1)]
        blocks.append(f"hex ({' '.join(map(str, c))}) {zone} ({nxs[bi]} {nys[bj]} 1) simpleGrading (1 1 1)")
        f = _hex_faces(c)
        if bi == 0:
            faces["walls"].append(f["left"])
        if bi == len(m.xs) - 2:
            faces["walls"].append(f["right"])
        if bj == 0:
            faces["walls"].append(f["bottom"])
        if bj == 2:
            faces["atmosphere"].append(f["top"])
        if (bi, bj) == (0, 0):
            faces["box"].append(f["top"])
        if (bi, bj) == (0, 2):
            faces["box"].append(f["bottom"])
        if (bi, bj) == (1, 1):
            faces["box"].append(f["left"])
    patch_type = {"walls": "wall", "box": "wall", "atmosphere": "patch"}
    patches = "\n".join(f"  {name} {{ type {patch_type[name]}; faces ({' '.join('(' + ' '.join(map(str, q)) + ')' for q in fs)}); }}"
                        for name, fs in faces.items())
    write_dict(root / "system/blockMeshDict", "dictionary", f"""convertToMeters 1;
vertices ({verts});
blocks ({' '.join(blocks)});
boundary (
{patches}
);
defaultPatch {{ name frontAndBack; type empty; }}
""")
    ex, ey = m.dx / 4, m.dz / 4
    big = 10 * m.top0
    face_boxes = {  # face zone: a box holding the centres of its faces
        "fzBottom": ((-1, -ey), (big, ey)),
        "fzMid": ((-1, m.zb0 - ey), (big, m.zb0 + ey)),  # the box bottom and the faces beside it
        "fzTop": ((-1, m.top0 - ey), (big, m.top0 + ey)),
    }
    actions = []
    for name, ((x0, y0), (x1, y1)) in face_boxes.items():
        actions.append(f"{{ name {name}Set; type faceSet; action new; source boxToFace; box ({x0:.10g} {y0:.10g} -1) "
                       f"({x1:.10g} {y1:.10g} 1); }}")
        actions.append(f"{{ name {name}; type faceZoneSet; action new; source setToFaceZone; faceSet {name}Set; }}")
    for name, x in gauge_zones(scene).items():
        half = gauge_columns(x, m.dx) * m.dx / 2  # the two columns beside a face, or the one centred on x
        actions.append(f"{{ name {name}Set; type cellSet; action new; source boxToCell; box ({x - half + ex:.10g} -1 -1) "
                       f"({x + half - ex:.10g} {big:.10g} 1); }}")
        actions.append(f"{{ name {name}; type cellZoneSet; action new; source setToCellZone; set {name}Set; }}")
    write_dict(root / "system/topoSetDict", "dictionary", "actions (\n" + "\n".join(actions) + "\n);\n")
    write_dict(root / "system/setFieldsDict", "dictionary", f"""defaultFieldValues (volScalarFieldValue alpha.water 0);
regions (boxToCell {{ box (-1 -1 -1) ({2 * m.length:.10g} {scene.water.depth:.10g} 1);
  fieldValues (volScalarFieldValue alpha.water 1); }});
""")
    (root / "constant").mkdir(parents=True, exist_ok=True)
    (root / "constant/boxDisplacement").write_text(_table(t_table, D_table) + "\n")
    moving = 'type timeVaryingUniformFixedValue; file "$FOAM_CASE/constant/boxDisplacement"; outOfBounds clamp;'
    write_dict(root / "constant/dynamicMeshDict", "dictionary", f"""dynamicFvMesh dynamicMotionSolverFvMesh;
motionSolverLibs ("libfvMotionSolvers.so");
solver displacementLayeredMotion;
displacementLayeredMotionCoeffs {{ regions {{
  low {{ interpolationScheme linear; boundaryField {{
    fzBottom {{ type fixedValue; value uniform (0 0 0); }} fzMid {{ {moving} }} }} }}
  high {{ interpolationScheme linear; boundaryField {{ fzMid {{ {moving} }} fzTop {{ {moving} }} }} }}
}} }}
""")
    functions = [f"""{name} {{ type volFieldValue; libs ("libfieldFunctionObjects.so"); writeControl timeStep;
    writeInterval 1; log false; writeFields false; regionType cellZone; name {name}; operation volIntegrate;
    fields (alpha.water); }}""" for name in gauge_zones(scene)]
    functions.append("""water { type volFieldValue; libs ("libfieldFunctionObjects.so"); writeControl timeStep;
    writeInterval 1; log false; writeFields false; regionType all; operation volIntegrate; fields (alpha.water); }""")
    write_dict(root / "system/controlDict", "dictionary", f"""application interFoam;
startFrom startTime; startTime 0; stopAt endTime; endTime {end_time:.10g};
deltaT 1e-4; writeControl adjustable; writeInterval {write_interval:.10g};
purgeWrite 0; writeFormat ascii; writePrecision 8; writeCompression off;
timeFormat general; timePrecision 8; runTimeModifiable no;
adjustTimeStep yes; maxCo {MAX_CO}; maxAlphaCo {MAX_CO}; maxDeltaT {max_dt:.10g};
functions {{
{chr(10).join(functions)}
}}
""")
    write_dict(root / "system/fvSchemes", "dictionary", """ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes { div(rhoPhi,U) Gauss linearUpwind grad(U); div(phi,alpha) Gauss vanLeer;
  div(phirb,alpha) Gauss linear; div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;
  div(phi,k) Gauss upwind; div(phi,omega) Gauss upwind; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
wallDist { method meshWave; }
""")
    write_dict(root / "system/fvSolution", "dictionary", """solvers {
  "alpha.water.*" { nAlphaCorr 2; nAlphaSubCycles 1; cAlpha 1; MULESCorr yes; nLimiterIter 3;
                    solver smoothSolver; smoother symGaussSeidel; tolerance 1e-8; relTol 0; }
  "pcorr.*" { solver PCG; preconditioner DIC; tolerance 1e-5; relTol 0; }
  p_rgh { solver GAMG; smoother DIC; tolerance 1e-7; relTol 0.05; }
  p_rghFinal { solver GAMG; smoother DIC; tolerance 1e-7; relTol 0; }
  "(U|k|omega)(Final)?" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-6; relTol 0; }
}
PIMPLE { momentumPredictor no; nOuterCorrectors 1; nCorrectors 3; nNonOrthogonalCorrectors 1;
  correctPhi yes; moveMeshOuterCorrectors no; }
relaxationFactors { equations { ".*" 1; } }
""")
    write_dict(root / "constant/g", "uniformDimensionedVectorField", f"dimensions [0 1 -2 0 0 0 0];\nvalue (0 {-G} 0);\n")
    write_dict(root / "constant/transportProperties", "dictionary", f"""phases (water air);
water {{ transportModel Newtonian; nu {NU_WATER}; rho {RHO_WATER}; }}
air {{ transportModel Newtonian; nu {NU_AIR}; rho {RHO_AIR}; }}
sigma 0;
""")
    if turbulence == "laminar":
        write_dict(root / "constant/turbulenceProperties", "dictionary", "simulationType laminar;\n")
    else:
        write_dict(root / "constant/turbulenceProperties", "dictionary",
                   f"simulationType RAS;\nRAS {{ RASModel {turbulence}; turbulence on; printCoeffs on; }}\n")
        write_turbulence_fields(root)
    write_dict(root / "0/pointDisplacement", "pointVectorField", f"""dimensions [0 1 0 0 0 0 0];
internalField uniform (0 0 0);
boundaryField {{
  walls {{ type zeroGradient; }} atmosphere {{ type zeroGradient; }} frontAndBack {{ type empty; }}
  box {{ type uniformFixedValue; uniformValue table {_table(t_table, D_table)}; value uniform (0 0 0); }}
}}
""")
    write_dict(root / "0/U", "volVectorField", """dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 0);
boundaryField { walls { type slip; } box { type movingWallVelocity; value uniform (0 0 0); }
  frontAndBack { type empty; } atmosphere { type pressureInletOutletVelocity; value uniform (0 0 0); } }
""")
    write_dict(root / "0/p_rgh", "volScalarField", """dimensions [1 -1 -2 0 0 0 0]; internalField uniform 0;
boundaryField { "(walls|box)" { type fixedFluxPressure; value uniform 0; } frontAndBack { type empty; }
  atmosphere { type totalPressure; p0 uniform 0; } }
""")
    write_dict(root / "0/alpha.water", "volScalarField", """dimensions [0 0 0 0 0 0 0]; internalField uniform 0;
boundaryField { "(walls|box)" { type zeroGradient; } frontAndBack { type empty; }
  atmosphere { type inletOutlet; inletValue uniform 0; value uniform 0; } }
""")


def write_turbulence_fields(root: Path) -> None:
    """k, omega and nut of a RAS run: a quiet start (turbulence intensity ~1% of 0.1 m/s,
    length scale ~1 cm), wall functions on the walls and the box, inletOutlet at the top."""
    k0, omega0 = 1.5e-6, 1.5e-6 ** 0.5 / (0.09 ** 0.25 * 0.01)
    for name, value, wall in (("k", k0, "kqRWallFunction"), ("omega", omega0, "omegaWallFunction"),
                              ("nut", 0.0, "nutkWallFunction")):
        dim = {"k": "[0 2 -2 0 0 0 0]", "omega": "[0 0 -1 0 0 0 0]", "nut": "[0 2 -1 0 0 0 0]"}[name]
        top = ("calculated; value uniform 0" if name == "nut"
               else f"inletOutlet; inletValue uniform {value:.6g}; value uniform {value:.6g}")
        write_dict(root / f"0/{name}", "volScalarField", f"""dimensions {dim}; internalField uniform {value:.6g};
boundaryField {{ "(walls|box)" {{ type {wall}; value uniform {value:.6g}; }} frontAndBack {{ type empty; }}
  atmosphere {{ type {top}; }} }}
""")


def gauge_zones(scene) -> dict:
    return {f"gauge{round(x * 100):03d}": x for x in scene.gauges.x}


def gauge_columns(x: float, dx: float) -> int:
    """Columns a gauge reads: 2 where x is on a face (our grid's interpolation in x between
    the two centres), 1 where it is on a cell centre."""
    q = x / dx
    if abs(q - round(q)) < 1e-6:
        return 2
    if abs(q - 0.5 - round(q - 0.5)) < 1e-6:
        return 1
    raise ValueError(f"gauge at {x} m is neither on a face nor on a centre of cells {dx} m wide: choose another --factor")


# -- the trajectory -----------------------------------------------------------------------
def box_table(trajectory: Trajectory, zb0: float, t_end: float):
    """(t, D): the box's displacement from its start, D = z - zb0 (negative going down), at
    the trajectory's own samples to t_end, the gap held at MIN_GAP or more; and the
    smallest gap before the hold."""
    t, z = np.asarray(trajectory.time, float), np.asarray(trajectory.z, float)
    keep = t <= t_end + 1e-9
    t, z = t[keep], z[keep]
    if t[0] > 0:
        t, z = np.concatenate([[0.0], t]), np.concatenate([[z[0]], z])
    return t, np.maximum(z, MIN_GAP) - zb0, float(z.min())


# -- one interFoam run --------------------------------------------------------------------
def interfoam_run(env, scene, mesh: Mesh, t_tab, D_tab, t_end: float, max_dt: float, turbulence: str,
                  keep: Path | None = None) -> dict:
    """Build and run one case; return the gauges (every step), the water volume, the fields
    at every WRITE_DT, and the costs (interFoam's wall and children's CPU seconds; mesh and
    set-up utilities apart)."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d) if keep is None else keep
        write_case(root, mesh, scene, t_tab, D_tab, t_end, max_dt, turbulence)
        setup = prepare(env, root)
        wall, cpu, log = foam(env, root, "interFoam")
        (root / "log.interFoam").write_text(log)
        return {**read_outputs(root, scene, mesh), "wall_s": wall, "cpu_s": cpu, "setup_s": setup,
                "steps": steps_of(log)}


def prepare(env, root: Path) -> float:
    """Mesh, zones and the initial water: the utilities' wall seconds."""
    return sum(foam(env, root, tool)[0] for tool in ("blockMesh", "topoSet", "setFields"))


def read_series(path: Path) -> np.ndarray:
    """A function object's .dat file: (n, 2) time and value."""
    rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    return np.array([[float(r[0]), float(r[1])] for r in rows])


def read_restarted_series(folder: Path) -> np.ndarray:
    """A function object's records over every (re)start folder (postProcessing/<name>/<start>/):
    each restart's rows replace the earlier rows after its start."""
    starts = sorted((p for p in folder.iterdir() if is_time(p.name)), key=lambda p: float(p.name))
    rows = np.zeros((0, 2))
    for p in starts:
        rows = np.concatenate([rows[rows[:, 0] <= float(p.name) + 1e-12], read_series(p / "volFieldValue.dat")])
    return rows


def read_outputs(root: Path, scene, mesh: Mesh, every: float | None = WRITE_DT) -> dict:
    """The gauges and the water volume (every step) and alpha at every written time that is
    a multiple of `every` (none when `every` is None)."""
    pp = root / "postProcessing"
    gauges = {x: read_restarted_series(pp / name) for name, x in gauge_zones(scene).items()}
    water = read_restarted_series(pp / "water")
    cells = mesh.cells()
    n = len(cells["col"])
    times = sorted((p for p in root.iterdir() if is_time(p.name) and float(p.name) > 0), key=lambda p: float(p.name))
    on_grid = lambda s: abs(s / every - round(s / every)) < 1e-6  # noqa: E731
    fields = {float(p.name): read_alpha(p / "alpha.water", n) for p in times
              if every is not None and (p / "alpha.water").exists() and on_grid(float(p.name))}
    return {"gauges": gauges, "water": water, "fields": fields, "cells": cells}


def gauge_eta(run: dict, scene, mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(t, eta (n, n_gauges)): each gauge's column integral of alpha over its two columns
    (volIntegrate / (2 dx * thickness)) less the depth; the mesh there only translates in y."""
    t = run["gauges"][scene.gauges.x[0]][:, 0]
    eta = np.stack([np.interp(t, run["gauges"][x][:, 0], run["gauges"][x][:, 1])
                    / (gauge_columns(x, mesh.dx) * mesh.dx * mesh.dx) - scene.water.depth for x in scene.gauges.x], axis=1)
    return t, eta


def air_volumes(run: dict, mesh: Mesh, scene, D_of_t) -> dict:
    """At each written field: (a) the air enclosed below the free surface [m^2 per metre]:
    in every column, the air in the cells under its topmost cell at least half full of
    water (a pocket, a bubble, the air under the box); (b) the air below the still-water
    level within CAVITY_REACH of the box front (x from L to L + CAVITY_REACH): the gap along
    the face and its pocket, and any trough there."""
    cells = run["cells"]
    out = {"time": [], "enclosed": [], "enclosed_front_of_box": [], "front_below_swl": []}
    for t, alpha in sorted(run["fields"].items()):
        area, yb, yt = mesh.geometry(cells, D_of_t(t))
        air = (1.0 - alpha) * area
        enclosed = np.zeros(cells["nx"])
        for col in range(cells["nx"]):
            k = np.flatnonzero(cells["col"] == col)
            k = k[np.argsort(yb[k])]
            wet = np.flatnonzero(alpha[k] >= 0.5)
            if wet.size:
                enclosed[col] = float(air[k[: wet[-1]]].sum())
        x_col = (np.arange(cells["nx"]) + 0.5) * mesh.dx
        front = (cells["xc"] > mesh.L) & (cells["xc"] < mesh.L + CAVITY_REACH)
        below = np.clip((scene.water.depth - yb) / (yt - yb), 0.0, 1.0)  # the part of each cell under the SWL
        out["time"].append(t)
        out["enclosed"].append(float(enclosed.sum()))
        out["enclosed_front_of_box"].append(float(enclosed[x_col > mesh.L].sum()))
        out["front_below_swl"].append(float(((1.0 - alpha) * area * below)[front].sum()))
    return out


def surface_profile(alpha, mesh: Mesh, cells, D, depth) -> tuple[np.ndarray, np.ndarray]:
    """(x, eta): every column's water height (column integral of alpha) less the depth."""
    area = mesh.geometry(cells, D)[0]
    height = np.bincount(cells["col"], weights=alpha * area, minlength=cells["nx"]) / mesh.dx
    return (np.arange(cells["nx"]) + 0.5) * mesh.dx, height - depth


# -- ours ---------------------------------------------------------------------------------
CACHE = Path(__file__).resolve().parent / "results" / "quick" / "interfoam_plunger"  # gitignored


def ours(case: str, solver: str, resolution: str, t_end: float) -> dict:
    """Our model's own run (dynamic box; the paper's snapshots, 0.32 s among them), cached
    under CACHE: its results file (the trajectory interFoam follows), gauges and leading
    waves, the surface and the air at the snapshots, and its wall and process CPU seconds
    (the simulate() call, compile included)."""
    from plungerjax.paper import figure_scene
    from plungerjax.simulate import simulate

    scene = figure_scene(CASES.get(case, case), resolution, t_end, None)
    out = CACHE / f"{scene.name}-{solver}-{resolution}-{t_end:g}"
    h5, meta = out / f"{scene.name}-{solver}.h5", out / "timing.json"
    if not (h5.exists() and meta.exists()):
        plan = pj.plan(scene, solver, precision="float32")
        t0, c0 = time.perf_counter(), time.process_time()
        simulate(scene, solver, plan=plan, progress=False, out=out)
        meta.write_text(json.dumps({"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                                    "cells": plan.nx * plan.nz, "steps": plan.n_steps}))
        print(f"ours: {solver} {scene.name} {resolution} to {t_end:g} s in {json.loads(meta.read_text())['wall_s']:.0f} s",
              flush=True)
    return {"h5": h5, **json.loads(meta.read_text()), **read_ours(h5, scene)}


def ours_prescribed(case: str, resolution: str, traj_name: str, traj_file: Path, t_end: float) -> dict:
    """Our grid along the same trajectory at interFoam's spacing (same cells, same box
    motion, another code), cached under CACHE like `ours`."""
    from plungerjax.paper import figure_scene
    from plungerjax.simulate import simulate

    scene = figure_scene(CASES.get(case, case), resolution, t_end, None)
    out = CACHE / f"{scene.name}-rans-{resolution}-{t_end:g}-along-{traj_name}-{traj_file.parent.name}"
    h5, meta = out / f"{scene.name}-rans.h5", out / "timing.json"
    if not (h5.exists() and meta.exists()):
        plan = pj.plan(scene, "rans", precision="float32", box_motion="prescribed")
        t0, c0 = time.perf_counter(), time.process_time()
        simulate(scene, "rans", plan=plan, progress=False, out=out, trajectory=Trajectory.read(traj_file))
        meta.write_text(json.dumps({"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                                    "cells": plan.nx * plan.nz, "steps": plan.n_steps}))
    return {"h5": h5, **json.loads(meta.read_text()), **read_ours(h5, scene)}


def read_ours(h5: Path, scene) -> dict:
    """Gauges, leading waves and (the grid's) snapshot fields of one of our results files."""
    import h5py

    with h5py.File(h5, "r") as f:
        t, eta = f["gauges/time"][()].astype(float), f["gauges/eta"][()].astype(float)
        fields = {"time": f["fields/time"][()].astype(float), "F": f["fields/F"][()].astype(float)} \
            if "fields/F" in f else None
        plan = json.loads(f.attrs["plan"]) if "plan" in f.attrs else {}
    return {"t": t, "eta": eta, "waves": waves(t, eta, scene), "fields": fields, "plan": plan}


def waves(t, eta, scene) -> dict:
    """Per gauge ("0.40", ...): leading-wave H/h, crest and arrival times, as our models read them."""
    out = {}
    for i, x in enumerate(scene.gauges.x):
        hh, tc, ta = leading_wave(t, eta[:, i], scene.water.depth)
        out[f"{x:.2f}"] = {"H_over_h": hh, "crest_time_s": tc, "arrival_s": ta}
    return out


def ours_air(F, plan: dict, scene) -> dict:
    """Our grid's air at one snapshot, read as `air_volumes` reads interFoam's, over the
    columns in front of the box (F is the water fraction of the whole cell; the box's cells
    are at x < L)."""
    dx, dz = plan["dx"], plan["dz"]
    nx, nz = F.shape
    xc = (np.arange(nx) + 0.5) * dx
    zb = np.arange(nz) * dz
    enclosed = 0.0
    for i in np.flatnonzero(xc > scene.box.length):
        wet = np.flatnonzero(F[i] >= 0.5)
        if wet.size:
            enclosed += float((1.0 - F[i, : wet[-1]]).sum() * dx * dz)
    front = (xc > scene.box.length) & (xc < scene.box.length + CAVITY_REACH)
    below = np.clip((scene.water.depth - zb) / dz, 0.0, 1.0)
    return {"enclosed_front_of_box": enclosed,
            "front_below_swl": float(((1.0 - F[front]) * below[None, :]).sum() * dx * dz)}


# -- the comparison -----------------------------------------------------------------------
def pair(w: dict, scene) -> list:
    return [w[f"{x:.2f}"]["H_over_h"] for x in scene.gauges.x]


def records(t, eta, scene, dt=0.01) -> dict:
    """Gauge records at every dt (our models' output interval), for the JSON."""
    grid = np.arange(0.0, float(t[-1]) + 1e-9, dt)
    return {"time": grid.round(6).tolist(),
            **{f"{x:.2f}": np.interp(grid, t, eta[:, i]).round(6).tolist() for i, x in enumerate(scene.gauges.x)}}


def foam_one(env, scene, case: str, traj_name: str, traj_file: Path, factor: float, t_end: float,
             turbulence: str, paper_plan, keep: Path | None) -> tuple[dict, dict]:
    """interFoam along one trajectory: (the JSON entry, what the figure needs)."""
    trajectory = Trajectory.read(traj_file)
    zb0 = scene.box_bottom0()
    t_tab, D_tab, min_gap = box_table(trajectory, zb0, t_end)
    mesh = foam_mesh(scene, factor, zb0 - max(min_gap, MIN_GAP), paper_plan)
    max_dt = paper_plan.dt * factor
    print(f"interFoam {case} along {traj_name}'s box ({traj_file.name}), x{factor:g} "
          f"({mesh.dx * 1e3:g} x {mesh.dz * 1e3:g} mm), {turbulence}, to {t_end:g} s ...", flush=True)
    run = interfoam_run(env, scene, mesh, t_tab, D_tab, t_end, max_dt, turbulence, keep)
    D_of_t = lambda t: float(np.interp(t, t_tab, D_tab))  # noqa: E731
    t, eta = gauge_eta(run, scene, mesh)
    w = waves(t, eta, scene)
    for g in w.values():  # a crest at the record's end is a wave still rising: no reading
        if not g["crest_time_s"] < t_end - 0.02:
            g.update(H_over_h=None, crest_time_s=None, note=f"the record ends at {t_end:g} s before the crest")
    air = air_volumes(run, mesh, scene, D_of_t)
    vol = run["water"][:, 1]
    t_surf = min(run["fields"], key=lambda s: abs(s - SURFACE_TIME))
    xs, es = surface_profile(run["fields"][t_surf], mesh, run["cells"], D_of_t(t_surf), scene.water.depth)
    cells = len(run["cells"]["col"])
    entry = {
        "trajectory": f"{traj_name} ({traj_file.name})", "factor": factor, "dx": mesh.dx, "dz": mesh.dz,
        "cells": cells, "domain_top_at_start_m": mesh.top0, "turbulence": turbulence, "t_end": t_end,
        "min_gap_in_trajectory_m": min_gap, "gap_held_at_m": MIN_GAP, "gap_hold_binds": bool(min_gap < MIN_GAP),
        "max_dt": max_dt, "H_over_h": pair(w, scene), "gauges": w, "records": records(t, eta, scene),
        "water_volume_change": float(vol[-1] / vol[0] - 1), "air_m2_per_m": air,
        "surface_at": {"time": t_surf, "x": xs.round(5).tolist(), "eta": es.round(6).tolist()},
        "wall_s": run["wall_s"], "cpu_s": run["cpu_s"], "setup_s": run["setup_s"], "steps": run["steps"],
        "wall_per_sim_s": run["wall_s"] / t_end, "cpu_per_sim_s": run["cpu_s"] / t_end,
        "cell_steps_per_cpu_s": cells * run["steps"] / run["cpu_s"],
    }
    print(f"  H/h {entry['H_over_h']}, {run['steps']} steps, "
          f"{run['wall_s']:.0f} s wall, {run['cpu_s']:.0f} s CPU, volume change {entry['water_volume_change']:.2e}",
          flush=True)
    alpha = run["fields"][t_surf]
    area, yb, yt = mesh.geometry(run["cells"], D_of_t(t_surf))
    fig = {"t": t, "eta": eta, "air": air, "surface": (xs, es),
           "alpha": (run["cells"]["xc"], 0.5 * (yb + yt), alpha), "box_z": D_of_t(t_surf) + zb0}
    return entry, fig


def ours_entry(o: dict, scene) -> dict:
    """Our model's entry: H/h pair, leading waves, records, cost (and the grid's air)."""
    t_end = float(o["t"][-1])
    entry = {"H_over_h": pair(o["waves"], scene), "gauges": o["waves"], "records": records(o["t"], o["eta"], scene),
             "wall_s": o["wall_s"], "cpu_s": o["cpu_s"], "wall_per_sim_s": o["wall_s"] / t_end,
             "cpu_per_sim_s": o["cpu_s"] / t_end, "cells": o["cells"], "steps": o["steps"],
             "cost_note": "simulate() with compile, float32, XLA's threads on every core"}
    if o["fields"] is not None:
        entry["air_m2_per_m"] = {f"{s:g}": ours_air(F, o["plan"], scene) for s, F in zip(o["fields"]["time"],
                                                                                       o["fields"]["F"], strict=True)}
        k = int(np.argmin(np.abs(o["fields"]["time"] - SURFACE_TIME)))
        F = o["fields"]["F"][k]
        entry["surface_at"] = {"time": float(o["fields"]["time"][k]),
                               "x": ((np.arange(F.shape[0]) + 0.5) * o["plan"]["dx"]).round(5).tolist(),
                               "eta": (F.sum(1) * o["plan"]["dz"] - scene.water.depth).round(6).tolist()}
    return entry


def chart(case_name: str, scene, grid: dict, sph: dict | None, foams: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    for i, x in enumerate(scene.gauges.x):
        ax = axes[0, i]
        ax.plot(grid["t"], grid["eta"][:, i] * 1e3, "k-", lw=1.5, label="our grid (own box)")
        if sph is not None:
            ax.plot(sph["t"], sph["eta"][:, i] * 1e3, "k:", lw=1.5, label="our SPH (own box)")
        for key, f in foams.items():
            ax.plot(f["t"], f["eta"][:, i] * 1e3, lw=1, label=f"interFoam, {key}")
        ax.set_title(f"gauge x = {x:.2f} m")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("eta [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    ax = axes[1, 0]
    F = grid["fields"]["F"][int(np.argmin(np.abs(grid["fields"]["time"] - SURFACE_TIME)))]
    dx, dz = grid["plan"]["dx"], grid["plan"]["dz"]
    xg, zg = (np.arange(F.shape[0]) + 0.5) * dx, (np.arange(F.shape[1]) + 0.5) * dz
    ax.contour(xg, zg, F.T, levels=[0.5], colors="k", linewidths=1.5)
    ax.plot([], [], "k-", label="our grid, F = 0.5")
    for n, (key, f) in enumerate(foams.items()):
        xc, yc, alpha = f["alpha"]
        color = f"C{n}"
        ax.tricontour(xc, yc, alpha, levels=[0.5], colors=color, linewidths=1)
        ax.plot([], [], "-", color=color, label=f"interFoam, {key}, alpha = 0.5")
        ax.add_patch(plt.Rectangle((0, f["box_z"]), scene.box.length, scene.box.height, fill=False, ec=color, ls="--"))
    ax.set_xlim(0, 0.6)
    ax.set_ylim(0, 0.25)
    ax.set_aspect("equal")
    ax.set_title(f"free surface at t = {SURFACE_TIME} s")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    for n, (key, f) in enumerate(foams.items()):
        a = f["air"]
        ax.plot(a["time"], np.array(a["front_below_swl"]) * 1e4, "-", color=f"C{n}",
                label=f"interFoam {key}: air below SWL, L < x < L + {CAVITY_REACH:g} m")
        ax.plot(a["time"], np.array(a["enclosed_front_of_box"]) * 1e4, "--", color=f"C{n}",
                label=f"interFoam {key}: enclosed air, x > L")
    if grid.get("air"):
        ts = sorted(grid["air"], key=float)
        ax.plot([float(s) for s in ts], [grid["air"][s]["front_below_swl"] * 1e4 for s in ts], "ko",
                label="our grid: air below SWL in front (snapshots)")
        ax.plot([float(s) for s in ts], [grid["air"][s]["enclosed_front_of_box"] * 1e4 for s in ts], "kx",
                label="our grid: enclosed air (snapshots)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("air [cm^2 per cm of width]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    fig.suptitle(f"{case_name} ({scene.name}): interFoam with the box prescribed along our models' trajectories",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="II", help="comma list of I, II, III or test names")
    ap.add_argument("--trajectories", default="rans,sph", help="whose box interFoam follows: rans (our grid), sph")
    ap.add_argument("--trajectory", help="a results file or time,z CSV to follow instead (one case, one trajectory)")
    ap.add_argument("--factor", type=float, default=1.0, help="interFoam's spacing over the paper's (5 mm x 2.5 mm)")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--resolution", default="paper", help="our models' preset (the trajectories and the comparison)")
    ap.add_argument("--ours-t-end", type=float, help="our runs' length when longer than --t-end (reuses cached runs)")
    ap.add_argument("--turbulence", choices=TURBULENCE, default="laminar")
    ap.add_argument("--keep", help="keep the OpenFOAM case in this folder (one run)")
    ap.add_argument("--quick", action="store_true",
                    help="Case II along our coarse grid's box only, interFoam at 4x the paper spacing, to 0.5 s")
    a = ap.parse_args()
    env = openfoam_env()
    if env is None:
        print("interFoam is not installed (Debian: apt-get install openfoam): nothing measured, nothing written")
        return
    if a.quick:
        a.cases, a.trajectories, a.factor, a.t_end, a.resolution = "II", "rans", 4.0, 0.5, "coarse"
    version = subprocess.run(["interFoam", "-help"], env=env, capture_output=True, text=True, check=False).stdout
    name = "interfoam_plunger"
    out = earlier(name) if not a.quick else {}
    out.setdefault("cases", {})
    for case in a.cases.split(","):
        scene = pj.from_name(CASES.get(case, case))
        paper_plan = pj.plan(scene, "rans", resolution="paper", t_end=a.t_end)
        ours_t_end = max(a.t_end, a.ours_t_end or 0.0)
        grid = ours(case, "rans", a.resolution, ours_t_end)
        entry = out["cases"].setdefault(scene.name, {"runs": {}})
        entry.setdefault("ours", {})[f"grid ({a.resolution}, own box)"] = ours_entry(grid, scene)
        grid["air"] = entry["ours"][f"grid ({a.resolution}, own box)"].get("air_m2_per_m")
        foams, sph = {}, None
        todo = ["file"] if a.trajectory else a.trajectories.split(",")
        for traj_name in todo:
            if traj_name == "sph":  # run (or read) only when its box is needed
                sph = ours(case, "sph", a.resolution, ours_t_end)
                entry["ours"][f"SPH ({a.resolution}, own box)"] = ours_entry(sph, scene)
            traj_file = Path(a.trajectory) if traj_name == "file" else (grid if traj_name == "rans" else sph)["h5"]
            key = f"{traj_name}'s box, x{a.factor:g}, {a.turbulence}"
            run, fig = foam_one(env, scene, case, traj_name, traj_file, a.factor, a.t_end, a.turbulence, paper_plan,
                                Path(a.keep) if a.keep else None)
            run["ours_ratio_wall_per_sim_s"] = entry["ours"][f"grid ({a.resolution}, own box)"]["wall_per_sim_s"] \
                / run["wall_per_sim_s"]
            spacing = {1.0: "paper", 2.0: "coarse"}.get(a.factor)
            if spacing is not None:  # our grid on interFoam's very cells along the very same box
                same = grid if (spacing, traj_name) == (a.resolution, "rans") else \
                    ours_prescribed(case, spacing, traj_name, traj_file, ours_t_end)
                run["our_grid_same_cells_same_box"] = {"resolution": spacing, **ours_entry(same, scene)}
                for per in ("wall", "cpu"):  # > 1: interFoam costs more per simulated second on the same cells
                    run[f"interfoam_over_our_grid_same_cells_{per}_per_sim_s"] = \
                        run[f"{per}_per_sim_s"] / run["our_grid_same_cells_same_box"][f"{per}_per_sim_s"]
            entry["runs"][key] = run
            foams[key] = fig
            out.update({"interfoam": openfoam_version(version), "interfoam_max_courant": MAX_CO,
                        "cpu_count": os.cpu_count(), "gauge_reading": "column integral of alpha, less h; "
                        "leading_wave as our models",
                        "ours_ratio_wall_per_sim_s": "our grid at --resolution (own box) over this run",
                        "mesh_motion": "displacementLayeredMotion, z only: "
                        "squash below the box bottom's start height, translation above (module docstring)"})
            write(name, out)  # after every run: a killed run keeps what it finished
        tail = "" if a.turbulence == "laminar" else f"-{a.turbulence}"
        chart(case, scene, grid, sph, foams, RESULTS / f"{name}-{scene.name}-x{a.factor:g}{tail}.png")


if __name__ == "__main__":
    main()
