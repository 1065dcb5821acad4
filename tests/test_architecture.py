"""The package layout of docs/architecture.md is the tree's: one package per stage, imports only downwards.

The table "Packages" in docs/architecture.md names every package (and the two loose modules
beside them) with the packages it may import. These tests read that table and every import
statement in src/ (module level, inside functions and under TYPE_CHECKING alike) and fail on a
package the table does not name, a named package that does not exist, an import the table
does not allow, a cycle, a source file over 800 lines, or more than four loose modules.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import REPO

PACKAGE = REPO / "src" / "contourfeed"
DOC = REPO / "docs" / "architecture.md"
MAX_LINES = 800
#: The facade: loads the entry points on first use and is imported by no module of the package.
ROOT = "__init__"


def declared_layout() -> dict[str, set[str]]:
    """Package (or loose module) -> the packages it may import, from the doc's table."""
    text = DOC.read_text(encoding="utf-8")
    table = text.split("## Packages", 1)[1].split("\n## ", 1)[0]
    layout: dict[str, set[str]] = {}
    for line in table.splitlines():
        match = re.match(r"\|\s*`([a-z_]+)(/|\.py)`\s*\|[^|]*\|([^|]*)\|\s*$", line)
        if match:
            name, allowed = match.group(1), match.group(3).strip()
            layout[name] = {"*"} if allowed == "every package" else {a.strip() for a in allowed.split(",") if a.strip()}
    return layout


def unit_of(module: Path) -> str:
    """The top-level unit of a source file: its package, or the loose module's name."""
    parts = module.relative_to(PACKAGE).parts
    return parts[0] if len(parts) > 1 else parts[0].removesuffix(".py")


def imported_units(module: Path, source: str | None = None) -> set[str]:
    """Top-level units of contourfeed that ``module`` imports anywhere (functions included)."""
    tree = ast.parse(module.read_text(encoding="utf-8") if source is None else source)
    package_parts = module.relative_to(PACKAGE.parent).with_suffix("").parts
    found: set[str] = set()
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(package_parts[: len(package_parts) - node.level])
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            names = [f"{name}.{alias.name}" for alias in node.names]
            if name != "contourfeed":  # "from contourfeed import x" is x's import, checked as such
                names.append(name)
        for name in names:
            parts = name.split(".")
            if parts[0] == "contourfeed":
                found.add(parts[1] if len(parts) > 1 else ROOT)
    return found


def sources() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def actual_units() -> set[str]:
    units = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    units |= {p.stem for p in PACKAGE.glob("*.py") if p.stem not in (ROOT, "__main__")}
    return units


def test_the_doc_names_every_package_and_only_existing_ones() -> None:
    declared = set(declared_layout())
    assert declared, "no package table found in docs/architecture.md"
    assert declared == actual_units(), (f"named but missing: {sorted(declared - actual_units())}; "
                                        f"present but not named: {sorted(actual_units() - declared)}")


def test_every_import_is_allowed_by_the_doc() -> None:
    layout = declared_layout()
    broken = []
    for module in sources():
        unit = unit_of(module)
        if unit in (ROOT, "__main__"):
            continue
        allowed = layout[unit]
        for target in imported_units(module) - {unit}:
            if target == "__version__":  # the version string of the root, read by --version
                continue
            if "*" in allowed and target != ROOT:
                continue
            if target not in allowed:
                broken.append(f"{module.relative_to(PACKAGE)} imports {target}")
    assert not broken, "imports the table of docs/architecture.md does not allow:\n" + "\n".join(broken)


def test_the_declared_layers_have_no_cycle() -> None:
    layout = declared_layout()
    assert [unit for unit, allowed in layout.items() if "*" in allowed] == ["cli"]
    graph = {unit: allowed for unit, allowed in layout.items() if "*" not in allowed}
    assert not any("cli" in allowed for allowed in graph.values()), "nothing imports the command line"
    done: set[str] = set()

    def visit(unit: str, trail: tuple[str, ...]) -> None:
        assert unit not in trail, f"import cycle: {' -> '.join(trail + (unit,))}"
        if unit in done:
            return
        for target in graph[unit]:
            visit(target, trail + (unit,))
        done.add(unit)

    for unit in graph:
        visit(unit, ())


def test_the_checker_sees_imports_inside_functions() -> None:
    """The scan is not blind to a late (function-level) or relative import."""
    module = PACKAGE / "topp" / "solver.py"
    source = module.read_text(encoding="utf-8")
    assert "output" not in imported_units(module)
    late = source + "\n\ndef _late():\n    from contourfeed.output.fit import fit_feed\n"
    assert "output" in imported_units(module, late)
    relative = source + "\n\ndef _late():\n    from ..planning import optimize\n"
    assert "planning" in imported_units(module, relative)


@pytest.mark.parametrize("module", sources(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_source_file_over_800_lines(module: Path) -> None:
    lines = module.read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{module.relative_to(PACKAGE)} has {lines} lines"


def test_at_most_four_loose_modules() -> None:
    loose = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(loose) <= 4, loose


def test_matplotlib_only_in_report() -> None:
    drawing = [str(p.relative_to(PACKAGE)) for p in sources()
               if unit_of(p) != "report" and re.search(r"^\s*(import|from) matplotlib", p.read_text(encoding="utf-8"), re.M)]
    assert not drawing, drawing


def test_the_public_entry_points_resolve() -> None:
    import contourfeed

    for name in contourfeed.__all__:
        assert getattr(contourfeed, name) is not None, name
    from contourfeed.planning.optimize import optimize_program

    assert contourfeed.optimize_program is optimize_program
