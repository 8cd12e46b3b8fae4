"""Issue 23.4: the analysis selects scenes by label (their names, the scene coordinates), never by
position (no ``.values[`` indexing in granflow.analysis)."""

from __future__ import annotations

import re
from pathlib import Path

import granflow.analysis

ANALYSIS = Path(granflow.analysis.__file__).parent


def test_no_positional_values_indexing_in_analysis():
    hits = [f"{p.name}:{k}" for p in sorted(ANALYSIS.glob("*.py"))
            for k, line in enumerate(p.read_text().splitlines(), 1)
            if re.search(r"\.values\s*\[", line)]
    assert not hits, hits


def test_the_check_sees_an_indexing():
    assert re.search(r"\.values\s*\[", 'h = float(sweep["h"].values[i])')
