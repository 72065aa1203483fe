"""Code, tests, benchmarks and docs are reference: they say what the code does and why,
not which issue asked for it (the history lives in git)."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("bcfe_tools", "cli", "tests", "benchmarks", "docs", "tools", "data")
ISSUE = re.compile(r"\bissues? ?#?\d+|\bissue #", re.IGNORECASE)


def _texts():
    for folder in FOLDERS:
        for p in sorted((ROOT / folder).rglob("*")):
            if p.suffix in (".py", ".md", ".toml", ".c", ".h", ".hpp") and p.is_file() and p != Path(__file__):
                yield p
    yield ROOT / "README.md"


def test_no_issue_numbers_in_code_or_docs():
    """No file names an issue by number ("issue 11", "issues 5 and 12", "issue #3")."""
    hits = [f"{p.relative_to(ROOT)}:{i}: {line.strip()[:80]}" for p in _texts()
            for i, line in enumerate(p.read_text(encoding="utf-8", errors="replace").splitlines(), 1)
            if ISSUE.search(line)]
    assert not hits, f"{len(hits)} lines name an issue, first: " + "; ".join(hits[:5])


def test_the_pattern_catches_the_forms_used():
    """The pattern finds the forms that stood in the code, and not ordinary words."""
    for text in ("(issue 11, failure 2)", "Issue 12's speed work", "issues 5 §8 and 12", "see issue #3"):
        assert ISSUE.search(text), text
    for text in ("the tissue 3 test", "an issue with the data", "issued 5 times"):
        assert not ISSUE.search(text), text
