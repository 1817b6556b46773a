"""The README's set-up commands are what .ci/run runs; its Python examples and scene file run as
written; its benchmark block is the one table.py writes."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_opens_with_the_two_commands():
    first = _blocks("sh")[0].strip().splitlines()
    assert len(first) == 2
    assert "pip install ." in first[0] and "plungerjax" in first[0].split("&&")[-1]
    assert "'.[test]'" in first[1] and "pytest" in first[1]
    ci = (README.parent / ".ci" / "run").read_text()
    assert "README.md" in ci  # .ci/run takes its commands from the README


def test_python_examples_run(capsys):
    blocks = _blocks("python")
    assert len(blocks) == 4  # the grid solver's Case II; then, hydrostatic: run, gradient, sweep
    ns = {}
    for code in blocks:
        exec(compile(code, str(README), "exec"), ns)
    out = capsys.readouterr().out.splitlines()
    h_over_depth, t_stop_grid = map(float, out[0].split())
    assert 0.40 < h_over_depth < 0.50  # coarse Case II: 0.448 (docs/paper.md); the paper's ~0.4
    assert 0.25 < t_stop_grid < 0.40  # the box reaches the bottom (0.365 s at the paper grid)
    t_stop, shape = out[1].split(" ", 1)
    assert 0.1 < float(t_stop) < 0.2 and shape == "(41, 2)"
    d_start, d_density = map(float, out[2].split())
    assert d_start > 0.5 and d_density != 0.0  # the box is still falling at 0.15 s
    assert ns["result"].body.z.shape == (41,)


def test_the_scene_file_example_is_a_valid_scene_file(tmp_path):
    """The README's scene file, [physics] included, reads as written, and its switches reach
    the plan unless a flag overrides them."""
    import plungerjax as pj
    from plungerjax.scenefile import read_scene_file

    (toml,) = _blocks("toml")
    path = tmp_path / "my-test.toml"
    path.write_text(toml)
    scene = read_scene_file(path)
    assert scene.name == "my-test" and scene.box.start == 0.03 and scene.flume.width == 0.30
    assert set(scene.physics.switches()) == {"friction_model", "turbulence", "bottom", "air", "sph_kernel",
                                             "density_diffusion"}
    assert scene.physics.air == "kept" and scene.physics.density_diffusion == 0.0
    path.write_text(toml.replace('air = "kept"', 'air = "vented"'))  # a scene's switch reaches the plan,
    vented = read_scene_file(path)                                     # and a flag overrides it
    assert pj.plan(vented, "rans", resolution="coarse", t_end=0.5).air == "vented"
    assert pj.plan(vented, "rans", resolution="coarse", t_end=0.5, air="kept").air == "kept"


def test_benchmark_tables_write_the_docs_page_and_the_readmes_headline(tmp_path):
    """`python benchmarks/table.py --write` puts every table on docs/benchmarks.md and a short
    headline, linking that page, between the README's markers."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("table", README.parent / "benchmarks" / "table.py")
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    readme, page = tmp_path / "README.md", tmp_path / "benchmarks.md"
    readme.write_text(README.read_text())
    table.write(readme, page)
    block = readme.read_text().split(table.BEGIN)[1].split(table.END)[0]
    assert block.strip() == table.headline().strip() and "docs/benchmarks.md" in block
    assert len(block.splitlines()) <= 12  # a headline, not the tables
    assert page.read_text() == table.DOCS_HEADER + table.tables()
    assert "Grid solver speed" in page.read_text() and "SPH speed" in page.read_text()
    outside = lambda text: (text.split(table.BEGIN)[0], text.split(table.END)[1])  # noqa: E731
    assert outside(readme.read_text()) == outside(README.read_text())  # nothing else changes


# --- docs/: the same for its pages, and every citation of them resolves --------------------------------------------

DOCS = README.parent / "docs"
CITING = ("plungerjax", "tests", "benchmarks", "calibrate", "notebooks")  # the folders whose text cites docs/
CITATION = re.compile(r'docs/([\w-]+\.md)(?:,\s*"([^"]+)")?')  # docs/physics.md, "Body dynamics"


def _doc_blocks():
    return [(page.name, code) for page in sorted(DOCS.glob("*.md"))
            for code in re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)]


def _headings(page):
    return {h.strip() for h in re.findall(r"^#+ (.*)$", page.read_text(), flags=re.M)}


def test_docs_python_examples_run(capsys):
    """Each ```python block of docs/*.md runs as written (short: coarse presets), in its
    page's order, one namespace per page."""
    import time

    blocks = _doc_blocks()
    assert blocks  # design.md (the solver contract) and physics.md (the friction models)
    spaces = {}
    for name, code in blocks:
        t0 = time.perf_counter()
        exec(compile(code, str(DOCS / name), "exec"), spaces.setdefault(name, {}))
        assert time.perf_counter() - t0 < 30, name  # a page's example, not a study
    out = capsys.readouterr().out
    assert "excess 0.0 N/m" in out and "coulomb 17.593 N/m" in out  # physics.md, "Body dynamics"
    assert "t = 0.010 s" in out  # design.md, "The solver contract": one output interval


def test_every_cited_docs_page_and_section_exists():
    """Every `docs/<page>.md` the package, tests, benchmarks, calibration studies and
    notebooks cite exists, and a section named after it (`docs/physics.md, "Gauges"`) is a
    heading of that page; the docs' own links between pages resolve; and nothing cites the
    planning notes that stayed outside the repository."""
    cited, missing = 0, []
    old = ("PHYSICS" + ".md", "DESIGN" + ".md")  # spelled apart so this file does not cite them
    for folder in CITING:
        for path in sorted((README.parent / folder).rglob("*")):
            if path.suffix not in (".py", ".md", ".ipynb") or not path.is_file():
                continue
            text = path.read_text()
            assert not any(name in text for name in old), f"{path}: cite docs/physics.md or docs/design.md"
            for page, section in CITATION.findall(text):
                cited += 1
                target = DOCS / page
                if not target.exists():
                    missing.append(f"{path}: docs/{page}")
                elif section and section not in _headings(target):
                    missing.append(f'{path}: docs/{page}, "{section}"')
    assert cited > 20 and not missing, missing
    for page in DOCS.glob("*.md"):
        for link in re.findall(r"\]\(([\w-]+\.md)(?:#[\w-]+)?\)", page.read_text()):
            assert (DOCS / link).exists(), f"{page.name} links to {link}"
