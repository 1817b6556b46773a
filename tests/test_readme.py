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
