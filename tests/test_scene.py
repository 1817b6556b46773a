import dataclasses

import jax
import pytest

import plungerjax as pj
from plungerjax.errors import SceneError
from plungerjax.scene import TABLE1, valid_names
from plungerjax.scenefile import read_scene_file, scene_from_dict, scene_to_toml


def test_table1_has_the_19_named_tests():
    assert len(TABLE1) == 19 and len(set(TABLE1)) == 19
    assert set(TABLE1) <= set(valid_names()) and len(valid_names()) == 36


@pytest.mark.parametrize("name,length,depth,start", [
    ("L10H18P3", 0.10, 0.18, 0.03), ("L5H6M3", 0.05, 0.06, -0.03), ("L15H6PM0", 0.15, 0.06, 0.0),
    ("L15H23P3", 0.15, 0.23, 0.03),  # not in Table 1, still valid
])
def test_name_is_parsed(name, length, depth, start):
    s = pj.from_name(name)
    assert (s.box.length, s.water.depth, s.box.start) == pytest.approx((length, depth, start))
    assert s.box.height == 0.10 and s.box.density == 1330.0 and s.box.friction == 0.66
    assert s.gauges.x == (0.40, 0.85)
    assert s.box_bottom0() == pytest.approx(depth + start)


def test_cases_by_number():
    assert pj.from_name("II").name == "L10H10P3"
    assert pj.from_name("I").name == "L10H10M3" and pj.from_name("III").name == "L10H18P3"


@pytest.mark.parametrize("bad,suggest", [("L10H18X3", "L10H18P3"), ("L10H12P3", "L10H10P3"), ("l10h10p3", "L10H10P3")])
def test_bad_name_suggests_nearest(bad, suggest):
    with pytest.raises(SceneError, match=suggest) as e:
        pj.from_name(bad)
    assert e.value.field == "name" and bad in str(e.value)


@pytest.mark.parametrize("build,field", [
    (lambda: pj.Scene(water=pj.Water(depth=0.10), box=pj.Box(start=-0.12)), "box.start"),
    (lambda: pj.Scene(box=pj.Box(length=0.0)), "box.length"),
    (lambda: pj.Scene(box=pj.Box(height=-0.1)), "box.height"),
    (lambda: pj.Scene(box=pj.Box(density=0.0)), "box.density"),
    (lambda: pj.Scene(box=pj.Box(friction=-0.1)), "box.friction"),
    (lambda: pj.Scene(flume=pj.Flume(height=0.3), water=pj.Water(depth=0.35)), "water.depth"),
    (lambda: pj.Scene(water=pj.Water(depth=-0.1)), "water.depth"),
    (lambda: pj.Scene(gauges=pj.Gauges(x=(0.4, 13.0))), "gauges.x"),
    (lambda: pj.Scene(gauges=pj.Gauges(x=(0.05,))), "gauges.x"),
    (lambda: pj.Scene(flume=pj.Flume(length=-1.0)), "flume.length"),
    (lambda: pj.Scene(box=pj.Box(start=0.30)), "box.start"),
])
def test_invalid_scene_names_field_value_range(build, field):
    with pytest.raises(SceneError) as e:
        build()
    assert e.value.field == field
    assert "allowed" in str(e.value) and field in str(e.value)


def test_gauge_inside_box_says_so():
    with pytest.raises(SceneError, match="inside the box"):
        pj.Scene(gauges=pj.Gauges(x=(0.05,)))


@pytest.mark.parametrize("name", TABLE1)
def test_toml_round_trip(tmp_path, name):
    s = pj.from_name(name)
    p = tmp_path / "s.toml"
    p.write_text(scene_to_toml(s))
    assert read_scene_file(p) == s


def test_scene_file_schema_and_unknown_keys(tmp_path):
    p = tmp_path / "dam.toml"
    p.write_text("""
[flume]
length = 1.0
height = 0.4
[water]
column = { width = 0.2, height = 0.2 }
[gauges]
x = [0.5]
[run]
t_end = 0.5
dx = 0.004
dz = 0.002
""")
    s = pj.load(str(p))
    assert s.box is None and s.water.column == pj.scene.Column(0.2, 0.2) and s.water.depth == 0.0
    assert s.name == "dam" and s.run.resolution == "custom" and s.run.dx == 0.004
    pl = pj.plan(s, "rans")
    assert pl.dx == 0.004 and pl.dz == 0.002
    for doc, key in [({"box": {"lenght": 0.1}}, "box.lenght"), ({"boxx": {}}, "boxx"),
                     ({"water": {"column": {"width": 0.1, "heigth": 0.1}, "depth": 0}}, "water.column.heigth")]:
        with pytest.raises(SceneError) as e:
            scene_from_dict(doc)
        assert e.value.field == key


def test_params_are_a_pytree_of_arrays():
    p = pj.from_name("L10H18P3").params()
    leaves = jax.tree_util.tree_leaves(p)
    assert len(leaves) == 6 and all(hasattr(x, "dtype") for x in leaves)
    assert float(p.depth) == 0.18 and float(p.start) == 0.03 and float(p.friction) == 0.66 and float(p.length) == 0.10
    assert float(p.replace(friction=0.3).friction) == 0.3


def test_scene_is_hashable_and_frozen():
    s = pj.from_name("L10H10P3")
    hash(s)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.name = "x"


def test_a_physics_table_fixes_the_plan_switches_and_flags_override_it(tmp_path):
    """`[physics]` in a scene file (model switches) reaches the plan and survives the round
    trip; a switch given to `plan` (the CLI's flag) wins over the file's."""
    p = tmp_path / "vented.toml"
    p.write_text('[water]\ndepth = 0.1\n[physics]\nair = "vented"\nbottom = "smooth-wall"\nturbulence = "laminar"\n')
    s = pj.load(str(p))
    assert s.physics == pj.scene.Physics(air="vented", bottom="smooth-wall", turbulence="laminar")
    assert read_scene_file(_written(tmp_path, s)) == s
    pl = pj.plan(s, "rans", resolution="coarse")
    assert (pl.air, pl.bottom, pl.turbulence) == ("vented", "smooth-wall", "laminar")
    assert pj.plan(s, "rans", resolution="coarse", air="kept").air == "kept"
    assert pj.plan(pj.from_name("L10H10P3"), "rans", resolution="coarse").air == "kept"  # the default
    assert "[physics]" not in scene_to_toml(pj.from_name("L10H10P3"))  # no table when nothing is fixed


def _written(folder, scene):
    path = folder / "again.toml"
    path.write_text(scene_to_toml(scene))
    return path


@pytest.mark.parametrize("doc, field, allowed", [
    ({"physics": {"air": "open"}}, "physics.air", "kept, vented"),
    ({"physics": {"kernel": "johnson"}}, "physics.kernel", "a known key of [physics]"),
    ({"physics": {"density_diffusion": 2.0}}, "physics.density_diffusion", "[0, 1]"),
])
def test_a_bad_physics_table_names_the_field(doc, field, allowed):
    with pytest.raises(SceneError) as e:
        scene_from_dict(doc)
    assert e.value.field == field and allowed in str(e.value)


def test_enclosed_air_is_a_grid_switch():
    scene = pj.from_name("L10H10P3")
    with pytest.raises(SceneError) as e:
        pj.plan(scene, "sph", resolution="coarse", air="vented")
    assert e.value.field == "air" and "grid alone" in str(e.value)
    with pytest.raises(SceneError) as e:
        pj.plan(scene, "rans", resolution="coarse", air="sealed")
    assert e.value.field == "air" and "kept, vented" in str(e.value)


def test_a_scene_file_reproduces_a_runs_settings(tmp_path):
    """[run] holds the dt scale, the frames and a trajectory (relative to the scene file);
    the plan honours them; `show --toml` writes them back; the flags override them."""
    (tmp_path / "fall.csv").write_text("time,z\n0,0.13\n1,0.0\n")
    p = tmp_path / "driven.toml"
    p.write_text('[water]\ndepth = 0.1\n[box]\nlength = 0.1\n[run]\nt_end = 0.1\nframes = 0.05\ndt_scale = 0.5\n'
                 'trajectory = "fall.csv"\n')
    s = pj.load(str(p))
    assert s.run.trajectory == str(tmp_path / "fall.csv") and s.run.snapshot_times() == (0.0, 0.05, 0.1)
    pl = pj.plan(s, "rans", resolution="coarse")
    assert pl.box_motion == "prescribed" and pl.dt_scale == 0.5 and pl.snapshot_outputs == (0, 5, 10)
    assert pj.plan(s, "rans", resolution="coarse", dt_scale=1.0).dt == pytest.approx(2 * pl.dt)
    assert read_scene_file(_written(tmp_path, s)) == s
    for key, value, allowed in (("frames", "0.5", "(0, t_end"), ("dt_scale", "20.0", "(0, 10]")):
        p.write_text(f"[run]\nt_end = 0.1\n{key} = {value}\n")
        with pytest.raises(SceneError) as e:
            pj.load(str(p))
        assert e.value.field == f"run.{key}" and allowed in str(e.value)
