"""`robocourse course export`: offline HTML of the chapter notebooks, and what a person sees of it.

The page is rendered in headless Chromium driven over the DevTools protocol
(tests/chromium_page.py), so that every request the page makes is listed: a page that reads
offline asks for nothing but itself and its data: URIs.  The screenshots go to
tests/output/ for a developer to open.
"""

from __future__ import annotations

import base64
import io
import json
from pathlib import Path

import nbformat
import pytest
from chromium_page import CHROMIUM, OUTPUT, Chromium
from typer.testing import CliRunner

from robocourse.cli.main import app
from robocourse.course import export

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


# ------------------------------------------------------------------------------ conversion (fast)


def test_markdown_math_becomes_mathml_and_code_keeps_its_dollars():
    page = export.markdown_to_html(
        "Cubic $a_0 + a_1 t$, and\n$$\\dot q = J^{-1} v$$\n\n`echo $HOME` and\n\n"
        "```bash\nrobocourse new-exercise $X\n```\n\n| a | b |\n|---|---|\n| $x$ | 2 |"
    )
    assert page.count("<math") == 3 and 'display="block"' in page
    assert "echo $HOME" in page and "new-exercise $X" in page
    assert "<table>" in page and "$a_0" not in page


def test_unknown_latex_stays_visible_instead_of_breaking_the_page():
    out = export.latex_to_mathml(r"\notacommand{x}")
    assert out.startswith("<math") or "unrendered-tex" in out


def test_outputs_of_every_kind(tmp_path):
    png = base64.b64encode(b"\x89PNG fake").decode()
    nb = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_markdown_cell("# Title\n\nSome $x^2$."),
            nbformat.v4.new_code_cell(
                "1",
                outputs=[
                    nbformat.v4.new_output("stream", name="stdout", text="hello <b>\n"),
                    nbformat.v4.new_output("display_data", data={"image/png": png, "text/plain": "<Figure>"}),
                    nbformat.v4.new_output(
                        "display_data",
                        data={
                            "text/latex": "$\\displaystyle \\left[\\begin{matrix}1\\end{matrix}\\right]$",
                            "text/plain": "Matrix([[1]])",
                        },
                    ),
                    nbformat.v4.new_output(
                        "display_data",
                        data={
                            export.WIDGET_MIME: {"model_id": "x", "version_major": 2, "version_minor": 0},
                            "text/plain": "sliders: a from 0 to 1",
                        },
                    ),
                    nbformat.v4.new_output(
                        "display_data",
                        data={
                            export.RRD_MIME: base64.b64encode(b"x" * 3000).decode(),
                            "image/png": png,
                            "text/plain": "3-D",
                        },
                    ),
                    nbformat.v4.new_output(
                        "error", ename="ValueError", evalue="bad", traceback=["\x1b[31mValueError\x1b[0m: bad"]
                    ),
                ],
            ),
        ]
    )
    page = export.export_html(nb)
    assert "<title>Title</title>" in page
    assert "hello &lt;b&gt;" in page and "\x1b" not in page
    assert page.count('src="data:image/png;base64,') == 2
    assert page.count("<math") == 2  # the Markdown formula and sympy's LaTeX
    assert "sliders: a from 0 to 1" in page and "3-D recording" in page and "ValueError" in page
    assert "http://" not in page and "https://" not in page


# ------------------------------------------------------------------------------ the command


def test_export_without_executing_writes_one_page_per_chapter(tmp_path):
    result = runner.invoke(app, ["course", "export", "A", "1", "-o", str(tmp_path), "--no-execute"])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["01-introduction.html", "A-matrix-inversion.html"]
    page = (tmp_path / "A-matrix-inversion.html").read_text()
    assert "<math" in page and "Try it" in page


def test_export_bad_input_is_one_line(tmp_path):
    result = runner.invoke(app, ["course", "export", "trajectry", "-o", str(tmp_path / "out")])
    assert result.exit_code == 2 and "no course notebook 'trajectry'" in result.output
    assert result.output.strip().count("\n") == 0 and not (tmp_path / "out").exists()
    broken = tmp_path / "broken.ipynb"
    broken.write_text("{not json")
    result = runner.invoke(app, ["course", "export", str(broken), "-o", str(tmp_path / "out")])
    assert result.exit_code == 2 and "not a readable notebook" in result.output and "Traceback" not in result.output


def test_a_failing_cell_is_reported_and_the_page_still_written(tmp_path):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Broken"), nbformat.v4.new_code_cell("1 / 0")])
    nb.cells[1]["id"] = "the-cell"
    path = tmp_path / "broken.ipynb"
    nbformat.write(nb, path)
    result = runner.invoke(app, ["course", "export", str(path), "-o", str(tmp_path / "out"), "--execute"])
    assert result.exit_code == 1
    assert "cell the-cell raised an error" in result.output
    assert "ZeroDivisionError" in (tmp_path / "out" / "broken.html").read_text()


# ------------------------------------------------------------------------------ seen in Chromium


def render_in_chromium(url: str, screenshot: Path, width: int = 1280, height: int = 1600) -> dict:
    """Load `url` in headless Chromium; returns requests, failures, page facts, and writes a full-page PNG."""
    with Chromium(width=width, height=height, timeout=120) as browser:
        browser.navigate(url)
        browser.wait_for_load()
        browser.settle(1.0)  # anything the page would still ask for after loading
        facts = browser.evaluate(
            """({
            math: document.querySelectorAll('math').length,
            mathHeight: Math.max(0, ...Array.from(document.querySelectorAll('math'))
                .map(m => m.getBoundingClientRect().height)),
            images: Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length,
            prose: Array.from(document.querySelectorAll('section.markdown')).map(e => e.innerText).join('\\n'),
            height: document.documentElement.scrollHeight })"""
        )
        png = browser.screenshot(screenshot, full_page=True, max_height=12000, scale=0.6)
        seen = browser.record
    failed = seen.failed + [(url, "cancelled") for url in seen.canceled]
    return {"requests": seen.requests, "failed": failed, "png": png.read_bytes(), **facts}


def _not_blank(png: bytes) -> bool:
    import matplotlib.image

    pixels = matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3]
    return pixels.std() > 0.05 and (pixels.mean(axis=-1) < 0.5).mean() > 0.01


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_an_executed_chapter_exported_renders_offline_in_chromium(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("RERUN_NOTEBOOK_ASSET", raising=False)
    result = runner.invoke(app, ["course", "export", "4", "-o", str(tmp_path), "--keep-notebook"])
    assert result.exit_code == 0, result.output
    page = tmp_path / "04-trajectory-planning.html"
    text = page.read_text()
    assert "<math" in text and "data:image/png;base64," in text

    seen = render_in_chromium(page.as_uri(), OUTPUT / "course-export-04.png")
    outside = [u for u in seen["requests"] if not u.startswith(("file://", "data:"))]
    assert outside == [], f"the page asks for {outside[:3]}"
    assert seen["failed"] == [], seen["failed"][:3]
    assert seen["math"] >= 12 and seen["mathHeight"] > 10  # MathML laid out, not an empty element
    assert seen["images"] >= 8  # figures, slider defaults, the 3-D still
    import re

    raw = re.findall(r"\$[^$\s][^$\n]{0,40}\$", seen["prose"])
    assert raw == [], f"raw LaTeX left in the page: {raw[:3]}"
    assert _not_blank(seen["png"])
    executed = tmp_path / "04-trajectory-planning.ipynb"
    assert executed.stat().st_size < 3_000_000
    kept = json.loads(executed.read_text())
    assert "widgets" not in kept["metadata"]  # no widget state that needs a kernel
    assert any(export.RRD_MIME in o.get("data", {}) for c in kept["cells"] for o in c.get("outputs", []))


@pytest.mark.parametrize("executed", [True, False], ids=["executed", "as-given"])
def test_a_kept_notebook_is_trusted_only_when_this_run_executed_it(tmp_path, monkeypatch, executed):
    import nbformat
    from nbformat.sign import NotebookNotary
    from nbformat.v4 import new_code_cell, new_notebook

    monkeypatch.setenv("JUPYTER_DATA_DIR", str(tmp_path / "jupyter"))
    source = tmp_path / "mine.ipynb"
    nb = new_notebook(cells=[new_code_cell("from IPython.display import HTML\nHTML('<b>bold</b>')")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, source)
    export.export_chapters([str(source)], tmp_path / "out", execute_notebooks=executed, keep_notebook=True)
    kept = nbformat.read(tmp_path / "out" / "mine.ipynb", as_version=4)
    (tmp_path / "jupyter").mkdir(exist_ok=True)  # the as-given case made no secret yet
    notary = NotebookNotary(data_dir=str(tmp_path / "jupyter"))
    assert notary.check_signature(kept) == executed


def _kernel_children() -> set:
    """This process's children that are Jupyter kernels."""
    import contextlib
    import os

    kernels = set()
    for task in os.listdir("/proc/self/task"):
        with open(f"/proc/self/task/{task}/children") as handle:
            for pid in handle.read().split():
                with contextlib.suppress(OSError), open(f"/proc/{pid}/cmdline", "rb") as cmdline:
                    if b"ipykernel_launcher" in cmdline.read():
                        kernels.add(pid)
    return kernels


def test_a_chapters_kernel_listens_on_private_sockets_and_is_gone_after(tmp_path):
    """The kernel that runs a chapter uses IPC sockets (no TCP port on localhost) and is shut
    down when the chapter has run: it leaves no process behind (other tests of this process
    may have left theirs: only a new one counts)."""
    from nbformat.v4 import new_code_cell, new_notebook

    nb = new_notebook(
        cells=[
            new_code_cell(
                "import json, sys\nconnection = json.load(open(sys.argv[sys.argv.index('-f') + 1]))\n"
                "print(connection['transport'], connection['ip'].startswith('/'))"
            )
        ]
    )
    before = _kernel_children()
    export.execute(nb, tmp_path)
    assert nb.cells[0].outputs[0]["text"] == "ipc True\n"
    assert _kernel_children() - before == set()
