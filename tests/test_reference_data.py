"""The reference data lives in the package (plungerjax/data) and is what its README lists.

The README's checksum table is the record of which files were copied from the project's
reference set: a file edited, added or dropped without the table following fails here.
"""

import hashlib
import re
from pathlib import Path

from plungerjax.validation import REFERENCE_DATA, read_reference_csv

REPO = Path(__file__).resolve().parents[1]


def listed_checksums() -> dict:
    text = (REFERENCE_DATA / "README.md").read_text()
    return dict(re.findall(r"^\| `([\w.-]+\.csv)` \| `([0-9a-f]{64})` \|$", text, re.M))


def test_every_reference_file_has_the_checksum_its_readme_lists():
    listed = listed_checksums()
    present = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in REFERENCE_DATA.glob("*.csv")}
    assert len(listed) == 7
    assert present == listed


def test_every_reference_file_carries_its_provenance_and_parses():
    for p in REFERENCE_DATA.glob("*.csv"):
        assert p.read_text().startswith("#"), f"{p.name} lost its provenance header"
        table = read_reference_csv(p)
        assert all(len(col) > 0 for col in table.values()), p.name


def test_no_code_reads_reference_data_from_outside_the_repository():
    """A clone with nothing beside it must find its data: no path to ../shared, no variable."""
    offenders = []
    for folder in ("plungerjax", "tests", "benchmarks", "calibrate", "notebooks"):
        for p in (REPO / folder).rglob("*"):
            if p.suffix not in {".py", ".ipynb"} or p.name == Path(__file__).name:
                continue
            text = p.read_text()
            if "PLUNGERJAX_SHARED_DATA" in text or re.search(r"""['"/]shared['"]?\s*[/)]""", text):
                offenders.append(str(p.relative_to(REPO)))
    assert offenders == []
