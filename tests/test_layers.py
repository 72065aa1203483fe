"""The layers of docs/architecture.md point one way and no module imports itself in a circle:
the import-linter contract of pyproject.toml ([tool.importlinter]) and a cycle search on the
same import graph (grimp, import-linter's own graph library)."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _lint_imports() -> str | None:
    here = Path(sys.executable).parent / "lint-imports"
    return str(here) if here.exists() else shutil.which("lint-imports")


@pytest.mark.skipif(_lint_imports() is None, reason="import-linter is not installed (pip install '.[test]')")
def test_the_layer_contract_is_kept():
    """`lint-imports` on pyproject.toml's contract: 0 imports pointing up the layers."""
    proc = subprocess.run([_lint_imports(), "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "1 kept, 0 broken" in proc.stdout


def _cycles(graph) -> list[tuple[str, str]]:
    out = set()
    for m in graph.modules:
        for imported in graph.find_modules_directly_imported_by(m):
            if graph.find_shortest_chain(importer=imported, imported=m):
                out.add(tuple(sorted((m, imported))))
    return sorted(out)


def test_no_module_imports_itself_through_others():
    """No two modules of bcfe_tools or bcfe_cli reach each other through imports (function-level
    imports count: grimp reads every import statement)."""
    assert _cycles(grimp.build_graph("bcfe_tools", "bcfe_cli")) == []


def test_the_cycle_search_finds_a_cycle(tmp_path, monkeypatch):
    """The search reports a two-module circle hidden in a function-level import."""
    pkg = tmp_path / "circ"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from circ import b\n")
    (pkg / "b.py").write_text("def f():\n    from circ import a\n    return a\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert _cycles(grimp.build_graph("circ")) == [("circ.a", "circ.b")]
