"""The project carries its own docs: every relative link resolves inside the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", ROOT / "models" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)")


@pytest.mark.parametrize("doc", DOCS, ids=[str(d.relative_to(ROOT)) for d in DOCS])
def test_relative_links_resolve_inside_the_repository(doc):
    links = [m for m in LINK.findall(doc.read_text(encoding="utf-8")) if "://" not in m]
    for link in links:
        target = (doc.parent / link).resolve()
        assert target.is_relative_to(ROOT), f"{doc.name}: {link} points outside the repository"
        assert target.exists(), f"{doc.name}: {link} does not exist"


def test_nothing_points_to_files_users_do_not_have():
    here = Path(__file__).resolve()
    texts = [*DOCS, *ROOT.joinpath("trailersim").rglob("*.py"), *ROOT.joinpath("tests").glob("*.py")]
    texts = [p for p in texts if p.resolve() != here]
    outside = ["..", "/shared"], ["DESIGN", ".md"], ["DESIGN", " §"]  # split: this file names none of them
    pattern = re.compile("|".join(re.escape("".join(parts)) for parts in outside))
    offenders = [str(p.relative_to(ROOT)) for p in texts if pattern.search(p.read_text(encoding="utf-8"))]
    assert not offenders
