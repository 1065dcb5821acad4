"""The self-contained HTML page and the optimize command's HTML report."""

from __future__ import annotations

import os
import re
import subprocess
import sys

from contourfeed.report.html import Section, Table, render
from tests.conftest import REPO


def test_page_escapes_text_and_marks_cells(tmp_path) -> None:  # noqa: ANN001
    png = tmp_path / "x.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 8)
    page = render("a <b> & c", [Section("s", paragraphs=["x < y"], tables=[
        Table(["m", "v"], [["<m>", 1.234567], ["n", float("inf")]], {(0, 1): "bad"})],
        figures=[(png, "fig")])])
    assert "<title>a &lt;b&gt; &amp; c</title>" in page
    assert "<p>x &lt; y</p>" in page
    assert '<td class="bad">1.235</td>' in page
    assert "<td>&ndash;</td>" in page  # a non-finite value
    assert "data:image/png;base64,iVBORw0KGgo" in page
    assert not re.search(r'(src|href)="(?!data:)', page)


def test_optimize_writes_an_html_report(tmp_path) -> None:  # noqa: ANN001
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    done = subprocess.run([sys.executable, "-m", "contourfeed", "optimize", str(REPO / "examples" / "paper_path.ngc"),
                           "--machine", str(REPO / "tests" / "data" / "cartesian_frictionless.toml"),
                           "--report", "r.html"], capture_output=True, text=True, env=env, cwd=tmp_path, check=False)
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "r.html").read_text()
    assert text.count("data:image/png;base64,") == 1
    assert "cycle time" in text and "http" not in text
