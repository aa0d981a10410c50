"""The arrows of shared/notes/architecture.md: plant and controllers never reach up into closedloop, and
nothing but benchmarks imports closedloop or benchmarks."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {
    "qpso": {"allocators", "plant", "controllers", "closedloop", "benchmarks"},
    "allocators": {"plant", "controllers", "closedloop", "benchmarks"},
    "plant": {"controllers", "closedloop", "benchmarks"},
    "controllers": {"closedloop", "benchmarks"},
    "closedloop": {"benchmarks"},
}


def _imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_only_point_down(package):
    offenders = {
        str(path.relative_to(ROOT)): sorted(_imported_packages(path) & FORBIDDEN[package])
        for path in (ROOT / package).rglob("*.py")
    }
    assert {file: bad for file, bad in offenders.items() if bad} == {}
