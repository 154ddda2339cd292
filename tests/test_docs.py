"""The documentation stands alone and holds each section once."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_no_section_heading_appears_twice(path):
    """Merges once left whole sections duplicated (and contradicting each other)."""
    headings = [line for line in path.read_text().splitlines() if re.match(r"#{1,3} ", line)]
    repeated = sorted({h for h in headings if headings.count(h) > 1})
    assert not repeated, f"{path.name}: {repeated}"


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_docs_cite_no_issue_or_design_note(path):
    text = path.read_text()
    assert "DESIGN.md" not in text
    assert not re.search(r"\bissue #?\d+", text, flags=re.IGNORECASE)


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_docs_name_no_path_of_a_development_machine(path):
    """A reader's machine has other folders: docs name a variable or a placeholder."""
    found = re.findall(r"(?<![\w.~])/(?:work|home|root|tmp|Users)/[^\s`)\"']*", path.read_text())
    assert not found, f"{path.name}: {found}"
