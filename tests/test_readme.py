"""The README's set-up commands are what .ci/run runs; its Python examples run as written."""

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
    assert len(blocks) == 3  # run, gradient, sweep
    ns = {}
    for code in blocks:
        exec(compile(code, str(README), "exec"), ns)
    out = capsys.readouterr().out.splitlines()
    t_stop, shape = out[0].split(" ", 1)
    assert 0.1 < float(t_stop) < 0.2 and shape == "(41, 2)"
    d_start, d_density = map(float, out[1].split())
    assert d_start > 0.5 and d_density != 0.0  # the box is still falling at 0.15 s
    assert ns["result"].body.z.shape == (41,)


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
