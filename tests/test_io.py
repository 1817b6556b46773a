import os

import h5py
import numpy as np
import pytest

import plungerjax as pj
from plungerjax.errors import RecordError
from plungerjax.io import atomic_path, read_result, write_gauges_csv, write_result
from plungerjax.records import read_records


@pytest.fixture(scope="module")
def result():
    scene = pj.from_name("L10H10P3", snapshots=(0.1,))
    plan = pj.plan(scene, "hydrostatic", resolution="coarse", precision="float64", t_end=0.3)
    return pj.simulate(scene, "hydrostatic", plan=plan, progress=False)


def test_result_round_trip_and_layout(tmp_path, result):
    path = write_result(result, tmp_path / "r.h5")
    back = read_result(path)
    assert back.scene == result.scene and back.plan == result.plan and back.solver == "hydrostatic"
    for a, b in zip(jax_leaves(result), jax_leaves(back)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    with h5py.File(path) as f:
        assert f["gauges/eta"].shape == (31, 2) and list(f["gauges/eta"].attrs["x"]) == [0.4, 0.85]
        for name in ("gauges/time", "body/time", "body/z", "body/w", "diagnostics/time", "diagnostics/water_volume"):
            assert name in f
        missing = []
        f.visititems(lambda n, o: missing.append(n) if isinstance(o, h5py.Dataset) and "units" not in o.attrs else None)
        assert missing == []
        assert f["body/z"].attrs["units"] == "m" and f.attrs["version"] == pj.__version__


def jax_leaves(r):
    import jax

    return jax.tree_util.tree_leaves(r)


def test_write_is_atomic(tmp_path):
    target = tmp_path / "out.h5"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"partial")
            raise RuntimeError("crash mid-write")
    assert not target.exists() and list(tmp_path.iterdir()) == []
    with atomic_path(target) as tmp:
        tmp.write_bytes(b"whole")
    umask = os.umask(0)
    os.umask(umask)
    assert target.read_bytes() == b"whole" and (target.stat().st_mode & 0o777) == 0o666 & ~umask


def test_export_then_read_records(tmp_path, result):
    csv = write_gauges_csv(result, tmp_path / "g.csv")
    rec = read_records(csv, gauges_x=(0.85, 0.40))
    np.testing.assert_allclose(rec.eta[:, 1], result.gauges.eta[:, 0], atol=1e-9)
    assert np.allclose(rec.x, [0.85, 0.40]) and "declared" in rec.note
    h5 = write_result(result, tmp_path / "r.h5")
    rec = read_records(h5, gauges_x=(0.40, 0.85))
    np.testing.assert_array_equal(rec.time, np.asarray(result.gauges.time))


GOOD = "# gauge record, LIAM\ntime,0.4,0.85\n0.0,0.0,0.0\n0.01,0.001,0.0\n0.02,0.004,0.0005\n"


def test_good_csv(tmp_path):
    p = tmp_path / "ok.csv"
    p.write_text(GOOD)
    rec = read_records(p, gauges_x=(0.4, 0.85))
    assert rec.eta.shape == (3, 2) and float(rec.eta[2, 0]) == 0.004 and "inferred" in rec.note
    p.write_text("# units: cm\ntime,0.4\n0,0\n0.1,3.0\n")
    assert float(read_records(p).eta[1, 0]) == pytest.approx(0.03)


@pytest.mark.parametrize("text,match", [
    ("", "empty"),
    ("# only comments\n", "empty file"),
    ("t,0.4\n0,0\n", "expected `time`"),
    ("time\n0\n", "missing gauge columns"),
    ("time,gaugeA\n0,0\n", "named by their x"),
    ("time,0.4\n", "no data rows"),
    ("time,0.4\n0,0\n0.02,0\n0.01,0\n", "not increasing"),
    ("time,0.4\n0,0\n0.01,0\n0.01,0\n", "duplicated"),
    ("time,0.4\n0,0\n0.01,nan\n", "NaN"),
    ("time,0.4\n0,0\n0.01,inf\n", "NaN/Inf"),
    ("time,0.4\n0,0,1\n", "values"),
    ("time,0.4\n0,abc\n", "not a number"),
    ("time,0.4\n0,0\n0.1,4.2\n", "centimetres"),
    ("time,0.4\n0,0\n0.1,420\n", "millimetres"),
    ("# units: furlongs\ntime,0.4\n0,0\n", "unknown units"),
    ("time,0.4,0.4\n0,0,0\n", "duplicated gauge"),
])
def test_bad_csv_is_rejected_with_the_reason(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(RecordError, match=match) as e:
        read_records(p)
    assert str(p) in str(e.value)


def test_unknown_and_missing_gauges(tmp_path):
    p = tmp_path / "g.csv"
    p.write_text(GOOD)
    with pytest.raises(RecordError, match="unknown gauge position x = 0.85"):
        read_records(p, gauges_x=(0.4,))
    with pytest.raises(RecordError, match="missing column for gauge x = 1.2"):
        read_records(p, gauges_x=(0.4, 0.85, 1.2))
    with pytest.raises(RecordError, match="no such file"):
        read_records(tmp_path / "nope.csv")


def test_hdf5_that_is_not_a_results_file(tmp_path):
    p = tmp_path / "x.h5"
    with h5py.File(p, "w") as f:
        f["a"] = np.zeros(3)
    with pytest.raises(RecordError, match="not a results file"):
        read_records(p)


def test_results_files_open_as_labelled_datasets_in_xarray(tmp_path):
    """Dimension scales (io.label_dimensions): xarray (h5netcdf) reads each group with its
    coordinates, no phony dimensions; gauge x is a coordinate; units and long names ride
    along; a sweep's series carry a `member` dimension."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    import plungerjax as pj
    from plungerjax.sweep import sweep

    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "hydrostatic", resolution="coarse", t_end=0.2)
    path = pj.write_result(pj.simulate(scene, "hydrostatic", plan=plan), tmp_path / "one.h5")
    gauges = xr.open_dataset(path, engine="h5netcdf", group="gauges")
    assert gauges["eta"].dims == ("time", "x") and np.allclose(gauges["x"], [0.40, 0.85])
    assert gauges["eta"].attrs["units"] == "m" and "elevation" in gauges["eta"].attrs["long_name"]
    body = xr.open_dataset(path, engine="h5netcdf", group="body")
    assert body["forces"].dims == ("time", "force") and list(body["force"].values) == ["fluid", "friction",
                                                                                        "contact", "normal"]
    for group in ("diagnostics", "fields"):
        assert not [d for d in xr.open_dataset(path, engine="h5netcdf", group=group).sizes if "phony" in d]
    sw = sweep(scene, "hydrostatic", resolution="coarse", t_end=0.2, start=[0.01, 0.03], progress=False,
               out=tmp_path)
    many = xr.open_dataset(tmp_path / "L10H10P3-hydrostatic-sweep.h5", engine="h5netcdf", group="body")
    assert many["z"].dims == ("member", "time") and sw.n == 2
    # Result.to_xarray: the same records, without a file
    ds = pj.read_result(path).to_xarray()
    assert ds["eta"].dims == ("time", "x") and np.allclose(ds["x"], [0.40, 0.85])
    np.testing.assert_array_equal(ds["z"].values, body_one := xr.open_dataset(path, engine="h5netcdf",
                                                                           group="body")["z"].values)
    assert ds["z"].attrs["units"] == "m" and ds["forces"].dims == ("time", "force") and body_one.size == ds.sizes["time"]
    assert ds.attrs["solver"] == "hydrostatic" and '"dx"' in ds.attrs["plan"]
    assert sw.result.to_xarray()["z"].dims == ("member", "time")


@pytest.mark.parametrize("solver", ["rans", "sph"])
def test_the_xdmf_sidecar_names_arrays_that_exist_with_the_shapes_it_declares(tmp_path, solver):
    """ParaView's reader takes the .xdmf beside a results file (xdmf.py): it must parse, each
    HDF reference must exist with the dimensions declared, each hyperslab must select one
    snapshot inside its dataset with the declared shape, the mesh must have as many cells
    (grid) or points (SPH) as each attribute has values, and the times must be the file's."""
    import xml.etree.ElementTree as ET

    import plungerjax as pj
    from plungerjax.simulate import simulate

    scene = pj.from_name("L10H10P3").replace(
        run=pj.RunSettings(t_end=0.04, resolution="coarse", snapshots=(0.02, 0.04), precision="float32"))
    simulate(scene, solver, progress=False, out=tmp_path)
    h5 = tmp_path / f"L10H10P3-{solver}.h5"
    with h5py.File(h5) as f:  # the coordinates written for the snapshots carry units too
        missing = []
        f.visititems(lambda n, o: missing.append(n) if isinstance(o, h5py.Dataset) and "units" not in o.attrs else None)
        assert missing == []
    root = ET.parse(h5.with_suffix(".xdmf")).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    with h5py.File(h5) as f:
        assert [float(g.find("Time").get("Value")) for g in grids] == pytest.approx(list(f["fields/time"][()]))
        for g in grids:
            topo = g.find("Topology")
            if solver == "rans":
                n1, n2 = (int(d) for d in topo.get("Dimensions").split())
                size = (n1 - 1) * (n2 - 1)
            else:
                size = int(topo.get("NumberOfElements"))
            for item in g.iter("DataItem"):
                if item.get("Format") == "HDF":
                    file, dataset = item.text.split(":")
                    assert file == h5.name and dataset in f
                    assert tuple(int(d) for d in item.get("Dimensions").split()) == f[dataset].shape
                    assert int(item.get("Precision")) == f[dataset].dtype.itemsize
            for slab in g.iter("DataItem"):
                if slab.get("ItemType") != "HyperSlab":
                    continue
                select, data = list(slab)
                start, stride, count = np.array(select.text.split(), int).reshape(3, -1)
                full = f[data.text.split(":")[1]].shape
                assert np.all(start + (count - 1) * stride < full) and count[0] == 1
                assert tuple(count[1:]) == tuple(int(d) for d in slab.get("Dimensions").split())
            for attribute in g.findall("Attribute"):
                declared = [int(d) for d in attribute.find("DataItem").get("Dimensions").split()]
                assert int(np.prod(declared)) == size, attribute.get("Name")
            assert {a.get("Name") for a in g.findall("Attribute")} >= ({"F", "p", "u", "w"} if solver == "rans"
                                                                     else {"u", "w", "p"})


def test_vtk_reads_the_xdmf_sidecar_as_paraview_would(tmp_path):
    """VTK's XDMF reader (ParaView's; the `vtk` wheel, not a test dependency: skipped
    without it) reads the grid's snapshots as a structured grid of the domain with F on its
    cells, at the file's times."""
    vtk = pytest.importorskip("vtkmodules.all")
    import plungerjax as pj
    from plungerjax.simulate import simulate

    scene = pj.from_name("L10H10P3").replace(run=pj.RunSettings(t_end=0.02, resolution="coarse", snapshots=(0.02,)))
    simulate(scene, "rans", progress=False, out=tmp_path)
    reader = vtk.vtkXdmfReader()
    reader.SetFileName(str(tmp_path / "L10H10P3-rans.xdmf"))
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    assert times == pytest.approx((0.02,))
    reader.UpdateTimeStep(times[-1])
    grid = reader.GetOutputDataObject(0)
    plan = read_result(tmp_path / "L10H10P3-rans.h5").plan
    assert grid.GetNumberOfCells() == plan.nx * plan.nz
    assert grid.GetBounds()[:4] == pytest.approx((0, plan.length, 0, plan.height))
    assert grid.GetCellData().GetArray("F").GetRange() == pytest.approx((0.0, 1.0))
