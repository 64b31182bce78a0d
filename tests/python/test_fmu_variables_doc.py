"""controller-fmu/VARIABLES.md against the built FMUs, read by FMPy's modelDescription parser.

The Rust test only proves that the committed file equals what the generator writes today; this
one proves that what it writes is what importers see: every variable of every FMU, with the
value reference, causality, variability, initial, unit, start, min, max and description FMPy
reads from the archive, and nothing else.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import fmpy
import pytest

from test_fmu_common import ALL_FMUS, ROOT, fmu_path, model_description_xml

DOC = ROOT / "controller-fmu" / "VARIABLES.md"


def unescape(cell: str) -> str:
    return re.sub(r"\\(.)", r"\1", cell.strip())


def tables() -> dict[str, list[dict[str, str]]]:
    """{modelIdentifier: [row as {column: text}]} from the Markdown."""
    out: dict[str, list[dict[str, str]]] = {}
    current = None
    header: list[str] = []
    for line in DOC.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            out[current] = []
            header = []
        elif current and line.startswith("|") and not line.startswith("|:"):
            # Split on unescaped pipes only.
            cells = [unescape(c) for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            if not header:
                header = cells
            else:
                out[current].append(dict(zip(header, cells)))
    return out


def same_number(text: str, value) -> bool:
    return value is not None and text != "" and float(text) == float(value)


@pytest.mark.parametrize("model_identifier", ALL_FMUS)
def test_reference_matches_fmpy(model_identifier):
    rows = tables()[model_identifier]
    md = fmpy.read_model_description(str(fmu_path(model_identifier)), validate=True)
    assert [r["name"].strip("`") for r in rows] == [v.name for v in md.modelVariables]
    # FMPy fills in the initial the standard implies; the reference shows the declared one.
    declared_initial = [
        sv.get("initial", "")
        for sv in ET.fromstring(model_description_xml(model_identifier)).iter("ScalarVariable")
    ]
    for row, v, initial in zip(rows, md.modelVariables, declared_initial):
        where = f"{model_identifier}.{v.name}"
        assert int(row["value reference"]) == v.valueReference, where
        assert row["causality"] == v.causality, where
        assert row["variability"] == v.variability, where
        assert row["initial"] == initial, where
        assert row["unit"] == (v.unit or ""), where
        assert row["description"] == (v.description or ""), where
        if v.start is None:
            assert row["start"] == "", where
        elif v.type == "Boolean":
            assert row["start"] == str(v.start).lower(), where
        else:
            assert same_number(row["start"], v.start), where
        for attr in ("min", "max"):
            value = getattr(v, attr)
            if value is None:
                assert row[attr] == "", (where, attr)
            else:
                assert same_number(row[attr], value), (where, attr)
