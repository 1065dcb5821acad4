"""Redraw docs/comparison.png (the README's figure) and print the demo's comparison table.

Run: ``python scripts/readme_figure.py`` from the repository root.
"""

from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from contourfeed.comparison import compare_program  # noqa: E402
from contourfeed.comparison.figure_data import comparison_plot_data  # noqa: E402
from contourfeed.report.demo import MACHINE, ORIGIN  # noqa: E402
from contourfeed.report.plots import plot_comparison  # noqa: E402


def main() -> None:
    comparison = compare_program(REPO / "examples" / "paper_path.ngc", MACHINE, origin=ORIGIN)
    plot_comparison(comparison_plot_data(comparison), REPO / "docs" / "comparison.png", dpi=80)
    print(comparison.table())
    for name in comparison.methods:
        print(f"{name}: speed-up {comparison.speedup(name):.4f}, feed blocks {comparison.speedup(name, True):.4f}")


if __name__ == "__main__":
    main()
