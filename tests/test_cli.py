import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from plungerjax.cli import main
from plungerjax.io import read_result
from plungerjax.records import read_records
from plungerjax.scenefile import read_scene_file


def test_cases_lists_table1(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out
    assert "L10H10P3" in out and "19 tests" in out and "II" in out


def test_show_toml_reads_back(tmp_path, capsys):
    assert main(["show", "L10H18P3", "--toml"]) == 0
    p = tmp_path / "s.toml"
    p.write_text(capsys.readouterr().out)
    s = read_scene_file(p)
    assert s.name == "L10H18P3" and s.water.depth == 0.18
    assert main(["show", str(p), "--resolution", "coarse"]) == 0
    assert "dx = 10 mm" in capsys.readouterr().out


def test_sph_run_from_the_command_line_writes_the_same_results(tmp_path, capsys):
    """`--solver sph`: the results file and figures of the grid solver, then the same
    case with the box prescribed from that file's /body (`--trajectory`)."""
    out = tmp_path / "out"
    args = ["run", "L10H10P3", "--solver", "sph", "--resolution", "coarse", "--t-end", "0.2", "--out", str(out),
            "--quiet"]
    assert main(args) == 0
    h5 = out / "L10H10P3-sph.h5"
    r = read_result(h5)
    assert r.solver == "sph" and r.gauges.eta.shape == (21, 2) and "x" in r.fields
    assert (out / "L10H10P3-sph.png").exists() and (out / "L10H10P3-sph-snapshot.png").exists()
    again = tmp_path / "again"
    assert main(args[:-3] + ["--out", str(again), "--quiet", "--trajectory", str(h5)]) == 0
    r2 = read_result(again / "L10H10P3-sph.h5")
    assert abs(r2.body.z - r.body.z).max() < 1e-6 and r2.plan.box_motion == "prescribed"
    assert main(["run", "L10H10P3", "--solver", "hydrostatic", "--trajectory", str(h5), "--out", str(tmp_path / "x")]) == 1
    assert "--trajectory" in capsys.readouterr().err


def test_bad_name_exits_nonzero_with_suggestion(capsys):
    assert main(["show", "L10H10P4"]) == 1
    assert "did you mean" in capsys.readouterr().err


def test_run_writes_results_and_figure_then_export(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "L10H10P3", "--solver", "hydrostatic", "--resolution", "coarse", "--t-end", "0.3",
                 "--out", str(out), "--quiet"]) == 0
    h5, png = out / "L10H10P3-hydrostatic.h5", out / "L10H10P3-hydrostatic.png"
    assert h5.exists() and png.stat().st_size > 10_000
    assert not (out / "L10H10P3-hydrostatic.checkpoint.h5").exists()
    r = read_result(h5)
    assert r.gauges.eta.shape == (31, 2) and float(r.body.z[0]) == pytest.approx(0.13)
    csv = tmp_path / "g.csv"
    assert main(["export", str(h5), "--gauges-csv", str(csv)]) == 0
    assert csv.read_text().splitlines()[2] == "time,0.4,0.85"
    body, forces = tmp_path / "body.csv", tmp_path / "forces.csv"
    assert main(["export", str(h5), "--body-csv", str(body), "--forces-csv", str(forces)]) == 0
    from plungerjax.trajectory import Trajectory

    table = Trajectory.read(body)  # the box's record drives another run as it is
    assert np.allclose(np.asarray(table.z), np.asarray(r.body.z), rtol=0, atol=1e-9)
    assert forces.read_text().splitlines()[2] == "time,fluid,friction,contact,normal"
    assert np.allclose(np.loadtxt(forces, delimiter=",", comments="#", skiprows=3)[:, 1:], np.asarray(r.body.forces),
                       rtol=1e-6, atol=1e-6)
    assert main(["export", str(h5)]) == 2  # nothing asked


def test_a_run_never_silently_replaces_another_runs_results(tmp_path, capsys):
    """The same run again replaces its own file; a different one (here a longer t_end) stops
    with both values named, unless --force; --resume with no checkpoint says so."""
    out = tmp_path / "out"
    run = ["run", "L10H10P3", "--solver", "hydrostatic", "--resolution", "coarse", "--out", str(out), "--quiet"]
    assert main([*run, "--t-end", "0.2"]) == 0
    assert main([*run, "--t-end", "0.2"]) == 0
    capsys.readouterr()
    assert main([*run, "--t-end", "0.3"]) == 1
    err = capsys.readouterr().err
    assert "holds a different run" in err and "scene.run.t_end: 0.2 -> 0.3" in err and "--force" in err
    assert read_result(out / "L10H10P3-hydrostatic.h5").gauges.eta.shape[0] == 21  # untouched
    assert main([*run, "--t-end", "0.3", "--force"]) == 0
    assert read_result(out / "L10H10P3-hydrostatic.h5").gauges.eta.shape[0] == 31
    capsys.readouterr()
    assert main([*run, "--t-end", "0.3", "--resume"]) == 1
    err = capsys.readouterr().err
    assert "--resume" in err and "none found" in err


@pytest.mark.parametrize("t_end", ["inf", "nan", "1e9", "0"])
def test_an_impossible_duration_is_a_clear_error(t_end, capsys):
    assert main(["run", "L10H10P3", "--resolution", "coarse", "--t-end", t_end, "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "t_end" in err and "(0, 1000] s" in err


def test_export_refuses_files_that_are_not_results(tmp_path, capsys):
    csv = tmp_path / "records.csv"
    csv.write_text("time,0.4\n0,0\n")
    assert main(["export", str(csv), "--gauges-csv", str(tmp_path / "g.csv")]) == 1
    assert "not a readable HDF5 results file" in capsys.readouterr().err


def test_console_script_help():
    r = subprocess.run([sys.executable, "-m", "plungerjax.cli", "run", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--solver" in r.stdout and "--resume" in r.stdout


def test_sweep_and_calibrate_commands_refuse_bad_input(tmp_path, capsys):
    """No run starts: a negative box length, malformed value specs, records without the
    scene's gauges, alpha on the grid."""
    from plungerjax.cli import main

    assert main(["sweep", "L10H10P3", "--solver", "sph", "--box-length", "0.10,-0.05", "--out", str(tmp_path)]) == 1
    assert "sweep.length = -0.05" in capsys.readouterr().err
    assert main(["sweep", "L10H10P3", "--drop-height", "0:0.03", "--out", str(tmp_path)]) == 1
    assert "START:STOP:COUNT" in capsys.readouterr().err
    rec = tmp_path / "rec.csv"
    rec.write_text("time,0.4\n0,0\n0.1,0.001\n")
    assert main(["calibrate", "L10H10P3", "--param", "mu", "--records", str(rec), "--out", str(tmp_path)]) == 1
    assert "missing column for gauge x = 0.85" in capsys.readouterr().err
    rec.write_text("time,0.4,0.85\n0,0,0\n0.1,0.001,0\n")
    assert main(["calibrate", "L10H10P3", "--param", "alpha", "--records", str(rec), "--out", str(tmp_path)]) == 1
    assert "sph solver" in capsys.readouterr().err
    assert main(["calibrate", "L10H10P3", "--param", "mu", "--records", str(rec), "--checkpoint", "often",
                 "--out", str(tmp_path)]) == 1
    assert "--checkpoint = 'often'" in capsys.readouterr().err
    assert main(["calibrate", "L10H10P3", "--param", "mu", "--records", str(rec), "--gradient", "central",
                 "--smoothing", "0.7", "--out", str(tmp_path)]) == 1
    assert "smoothing = 0.7" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.h5"))


SHORT_FLUME = """
name = "short"
[flume]
length = 0.5
height = 0.3
[water]
depth = 0.1
[box]
length = 0.1
start = 0.01
[gauges]
x = [0.2]
"""


def test_sweeps_of_both_solvers_overlaid_from_the_command_line(tmp_path, capsys):
    """`plungerjax sweep` over box length and depth for the grid and SPH (SPH pads the
    smaller members' particles), then `plungerjax figures` overlays the two sweep files."""
    scene = tmp_path / "short.toml"
    scene.write_text(SHORT_FLUME)
    out = tmp_path / "out"
    for solver, strategy in (("rans", "loop"), ("sph", "vmap")):  # the grid's vmapped chunk: test_sweep.py
        assert main(["sweep", str(scene), "--solver", solver, "--box-length", "0.05,0.10", "--depth", "0.08,0.10",
                     "--zip", "--resolution", "coarse", "--t-end", "0.06", "--out", str(out), "--quiet",
                     "--strategy", strategy]) == 0
    files = [str(out / f"short-{s}-sweep.h5") for s in ("rans", "sph")]
    capsys.readouterr()
    assert main(["export", files[0], "--gauges-csv", str(tmp_path / "m.csv")]) == 1  # which member?
    assert "--member" in capsys.readouterr().err
    assert main(["export", files[0], "--gauges-csv", str(tmp_path / "m.csv"), "--member", "1"]) == 0
    member = np.asarray(read_result(files[0]).gauges.eta)[1]
    assert np.allclose(read_records(tmp_path / "m.csv").eta, member, rtol=1e-6, atol=1e-9)
    assert main(["figures", *files, "--out", str(out)]) == 0
    assert "short-sweep.png" in capsys.readouterr().out
    assert (out / "short-sweep.png").stat().st_size > 10_000


def test_a_results_file_says_what_made_it_and_reruns_itself(tmp_path, capsys):
    """Provenance (provenance.py) in every results file; `run --from` reruns a file's run
    exactly (same scene, plan, solver and prescribed table: the same records); the table a
    prescribed box followed is kept in the file."""
    import json

    import h5py

    table = tmp_path / "fall.csv"
    table.write_text("time,z\n0,0.13\n0.1,0.10\n0.3,0.05\n")
    out, again = tmp_path / "out", tmp_path / "again"
    assert main(["run", "L10H10P3", "--solver", "rans", "--resolution", "coarse", "--t-end", "0.05",
                 "--trajectory", str(table), "--precision", "float64", "--out", str(out), "--quiet"]) == 0
    h5 = out / "L10H10P3-rans.h5"
    with h5py.File(h5) as f:
        made = json.loads(f.attrs["provenance"])
        assert np.allclose(f["body/trajectory/z"][()], [0.13, 0.10, 0.05])
    assert {"plungerjax", "commit", "jax", "jaxlib", "backend", "devices", "command"} <= set(made)
    assert made["backend"] == "cpu" and made["command"]
    assert main(["run", "--from", str(h5), "--out", str(again), "--quiet"]) == 0
    first, second = read_result(h5), read_result(again / "L10H10P3-rans.h5")
    assert second.plan == first.plan and second.plan.box_motion == "prescribed"
    assert np.array_equal(np.asarray(second.gauges.eta), np.asarray(first.gauges.eta))
    assert np.array_equal(np.asarray(second.body.z), np.asarray(first.body.z))


def test_the_commit_is_read_from_the_checkout_with_its_dirty_flag(tmp_path):
    from plungerjax.provenance import git_commit

    def git(*a):
        subprocess.run(["git", "-C", str(tmp_path), *a], check=True, capture_output=True)

    assert git_commit(tmp_path) is None  # not a checkout (e.g. an installed package)
    git("init", "-q")
    (tmp_path / "f.txt").write_text("one")
    git("add", "f.txt")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    head = git_commit(tmp_path)
    assert len(head) == 40 and all(c in "0123456789abcdef" for c in head)
    (tmp_path / "f.txt").write_text("two")
    assert git_commit(tmp_path) == head + "+dirty"


def test_the_friction_model_is_chosen_on_the_command_line(tmp_path, capsys):
    """--friction-model reaches the plan and the box: in still water only the side walls'
    friction acts (excess: N = 0), and it slows the Case III box; a name not offered is a
    one-line error naming the choices."""
    runs = {}
    for model in ("excess", "sidewall"):
        out = tmp_path / model
        assert main(["run", "L10H18P3", "--solver", "hydrostatic", "--resolution", "coarse", "--t-end", "0.4",
                     "--friction-model", model, "--out", str(out), "--quiet"]) == 0
        runs[model] = read_result(out / "L10H18P3-hydrostatic.h5")
        assert runs[model].plan.friction_model == model
    excess, side = runs["excess"], runs["sidewall"]
    assert float(np.abs(np.asarray(excess.body.forces)[:, 1]).max()) == 0.0
    assert float(np.abs(np.asarray(side.body.forces)[:, 1]).max()) > 5.0  # N/m
    z_at = lambda r, t: float(np.interp(t, np.asarray(r.body.time), np.asarray(r.body.z)))  # noqa: E731
    assert z_at(side, 0.2) > z_at(excess, 0.2) + 0.002  # braked: higher at 0.2 s
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(["run", "L10H18P3", "--solver", "hydrostatic", "--friction-model", "glue"])
    assert e.value.code == 2 and "sidewall" in capsys.readouterr().err


DEEP_SCENE = """name = "deep"
[flume]
length = 1.0
height = 0.5
[water]
depth = 0.3
[box]
length = 0.1
start = 0.03
[gauges]
x = [0.4]
[run]
t_end = 0.6
resolution = "coarse"
precision = "float64"
"""


def test_calibrate_from_a_box_record_checks_identifiability_first(tmp_path, capsys):
    """A record of the box (export --body-csv of a side-wall run) drives `calibrate`:
    --dry-run prints the standard error and fits nothing; a limit the record cannot meet
    refuses the fit with the number; a box record without its noise is a clear error."""
    scene = tmp_path / "deep.toml"
    scene.write_text(DEEP_SCENE)
    out = tmp_path / "truth"
    assert main(["run", str(scene), "--solver", "hydrostatic", "--friction-model", "sidewall", "--out", str(out),
                 "--quiet"]) == 0
    body = tmp_path / "box.csv"
    assert main(["export", str(out / "deep-hydrostatic.h5"), "--body-csv", str(body)]) == 0
    base = ["calibrate", str(scene), "--solver", "hydrostatic", "--friction-model", "sidewall", "--param", "mu",
            "--start", "mu=0.2", "--body-records", str(body), "--out", str(tmp_path / "fit"), "--quiet"]
    capsys.readouterr()
    assert main([*base, "--body-noise", "0.001", "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "friction = 0.2: standard error +-" in text and not (tmp_path / "fit").exists()
    assert main([*base, "--body-noise", "0.001", "--max-standard-error", "mu=1e-6"]) == 1
    err = capsys.readouterr().err
    assert "standard_error.friction" in err and "<= 1e-06" in err and not (tmp_path / "fit").exists()
    assert main(base) == 1
    assert "body_noise" in capsys.readouterr().err


@pytest.mark.parametrize("given", ["folder", "empty", "unreadable"])
def test_a_file_that_cannot_be_read_is_a_one_line_error_in_every_reader(given, tmp_path, capsys, monkeypatch):
    """Records, box records, trajectories, results files and scene files given as a folder,
    an empty file or a file without read permission: one line naming the file and what is
    wrong, before any run (permission is faked: CI may run as root, who reads anything)."""
    import plungerjax.errors as errors

    bad, toml = tmp_path / "bad.csv", tmp_path / "bad.toml"
    for path, text in ((bad, "time,z\n0,0.13\n"), (toml, "name = 'x'\n")):
        if given == "folder":
            path.mkdir()
        else:
            path.write_text("" if given == "empty" else text)
    if given == "unreadable":
        monkeypatch.setattr(errors.os, "access", lambda p, mode: Path(p) not in (bad, toml))
    why = {"folder": "a folder, not a file", "empty": "empty file", "unreadable": "not readable (permission denied)"}
    quick = ["--resolution", "coarse", "--t-end", "0.05", "--out", str(tmp_path / "out"), "--quiet"]
    for args, path in ((["calibrate", "L10H10P3", "--param", "mu", "--records", str(bad)], bad),
                       (["calibrate", "L10H10P3", "--param", "mu", "--records", str(bad), "--body-records", str(bad),
                         "--noise", "0.001", "--body-noise", "0.001"], bad),
                       (["run", "L10H10P3", "--solver", "rans", "--trajectory", str(bad), *quick], bad),
                       (["run", "--from", str(bad)], bad),
                       (["export", str(bad), "--gauges-csv", str(tmp_path / "g.csv")], bad),
                       (["show", str(toml)], toml)):
        assert main(args) == 1, args
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and str(path) in err and why[given] in err, (args, err)
    assert not (tmp_path / "out").exists() and not (tmp_path / "g.csv").exists()
