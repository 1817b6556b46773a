"""benchmarks/_common.py writes the results JSON: a partial rerun (a script that updates
`earlier`'s runs) records the machine, date and commit of this write, not the last one's."""

import importlib.util
import json
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def load_common():
    spec = importlib.util.spec_from_file_location("benchmarks_common", BENCHMARKS / "_common.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_partial_rerun_records_this_writes_machine(tmp_path, monkeypatch):
    common = load_common()
    monkeypatch.setattr(common, "RESULTS", tmp_path)
    monkeypatch.setattr(common, "machine", lambda: {"date": "2026-12-24", "commit": "new"})
    (tmp_path / "x.json").write_text(json.dumps({"benchmark": "x", "machine": {"date": "2026-12-01", "commit": "old"},
                                                 "runs": {"a": 1}}))
    out = common.earlier("x")
    out["runs"]["b"] = 2
    common.write("x", out)
    written = json.loads((tmp_path / "x.json").read_text())
    assert written["machine"] == {"date": "2026-12-24", "commit": "new"}
    assert written["runs"] == {"a": 1, "b": 2}
    assert list(written)[:2] == ["benchmark", "machine"]
