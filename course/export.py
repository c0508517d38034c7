"""Chapter notebooks as self-contained HTML pages that read well offline: `robocourse course export`.

`export_html(notebook)` turns a notebook (usually an executed one) into one HTML file with
nothing to fetch: Markdown through markdown-it, every `$...$` and `$$...$$` (and the LaTeX
that sympy displays) as MathML, which browsers render natively without MathJax or a network,
code highlighted with pygments' inline styles, images embedded as data URIs.  Widgets have no
HTML form; each interactive cell shows the ordinary image of its default state that
`robocourse.course.helpers` leaves beside it, and a saved 3-D recording is named, not embedded.
`execute(notebook)` runs a notebook headless first, the way the course tests do.
"""

from __future__ import annotations

import contextlib
import html
import os
import re
from dataclasses import dataclass
from pathlib import Path

from robocourse.errors import UserError

__all__ = [
    "ExportError",
    "ExportResult",
    "execute",
    "export_html",
    "latex_to_mathml",
    "markdown_to_html",
    "export_chapters",
]

RRD_MIME = "application/x-rerun-rrd"
WIDGET_MIME = "application/vnd.jupyter.widget-view+json"
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
# $$...$$ first (may span lines), then $...$ on one line; a backslash-escaped \$ is a dollar sign
_MATH = re.compile(r"(?<!\\)\$\$(.+?)(?<!\\)\$\$|(?<![\\$])\$(?!\s)([^$\n]+?)(?<![\s\\])\$(?!\d)", re.S)
_FENCE = re.compile(r"^(```|~~~).*?^\1[ \t]*$", re.S | re.M)
_CODE_SPAN = re.compile(r"(`+)(?:.+?)\1", re.S)


class ExportError(UserError, ValueError):
    """A notebook that cannot be exported (unreadable, or a cell failed while executing)."""


@dataclass
class ExportResult:
    """One exported page: where it went, and the cells that failed while executing (ids)."""

    path: Path
    failed_cells: list[str]
    executed: bool
    seconds: float = 0.0


# ------------------------------------------------------------------------------ math and Markdown


def latex_to_mathml(latex: str, display: bool = False) -> str:
    """MathML for one formula; LaTeX that latex2mathml cannot read stays visible, marked as such.

    >>> latex_to_mathml(r"\\dot q").startswith('<math display="inline">')
    True
    """
    from latex2mathml.converter import convert

    latex = latex.strip()
    try:  # HTML needs no namespace on <math>: without it the page names no outside address at all
        return convert(latex, display="block" if display else "inline").replace(
            ' xmlns="http://www.w3.org/1998/Math/MathML"', "", 1
        )
    except Exception:  # noqa: BLE001 - latex2mathml raises its own assorted errors on what it does not know
        return f'<code class="unrendered-tex" title="LaTeX the exporter could not convert">{html.escape(latex)}</code>'


def _protect(text: str, pattern, store: list[str], render) -> str:
    def keep(match):
        store.append(render(match))
        return f"\x00{len(store) - 1}\x00"

    return pattern.sub(keep, text)


def markdown_to_html(text: str) -> str:
    """A Markdown cell as HTML, its formulas as MathML (code spans and blocks keep their dollars).

    >>> page = markdown_to_html("The cubic $a_0 + a_1 t$ and `cost $5`")
    >>> "<math" in page and "cost $5" in page and "$a_0" not in page
    True
    """
    from markdown_it import MarkdownIt

    code: list[str] = []
    math: list[str] = []
    # hide code from the math pass, math from markdown, then put both back
    text = _protect(text, _FENCE, code, lambda m: m.group(0))
    text = _protect(text, _CODE_SPAN, code, lambda m: m.group(0))

    def formula(match):
        display = match.group(1) is not None
        math.append(latex_to_mathml(match.group(1) if display else match.group(2), display=display))
        return f"MATHSLOT{len(math) - 1}X"

    text = _MATH.sub(formula, text)
    text = re.sub(r"\x00(\d+)\x00", lambda m: code[int(m.group(1))], text)
    rendered = MarkdownIt("commonmark", {"html": False}).enable("table").render(text)
    return re.sub(r"MATHSLOT(\d+)X", lambda m: math[int(m.group(1))], rendered)


# ------------------------------------------------------------------------------ outputs


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def _highlight(source: str) -> str:
    from pygments import highlight
    from pygments.formatters import HtmlFormatter
    from pygments.lexers import PythonLexer

    return highlight(source, PythonLexer(), HtmlFormatter(cssclass="highlight"))


def _latex_output(latex: str) -> str:
    latex = latex.strip()
    match = re.fullmatch(r"\$\$?(.*?)\$?\$", latex, re.S)
    body = match.group(1) if match else latex
    body = body.replace(r"\displaystyle", "").strip()
    return f'<div class="math-output">{latex_to_mathml(body, display=True)}</div>'


def _output_html(output: dict) -> str:
    kind = output.get("output_type")
    if kind == "stream":
        css = "stderr" if output.get("name") == "stderr" else "stdout"
        return f'<pre class="output {css}">{html.escape(_ANSI.sub("", _text(output.get("text", ""))))}</pre>'
    if kind == "error":
        trace = _ANSI.sub(
            "", "\n".join(output.get("traceback", [])) or f"{output.get('ename')}: {output.get('evalue')}"
        )
        return f'<pre class="output error">{html.escape(trace)}</pre>'
    data = output.get("data", {})
    parts = []
    if "image/svg+xml" in data:
        parts.append(f'<div class="output image">{_text(data["image/svg+xml"])}</div>')
    elif "image/png" in data:
        parts.append(
            '<div class="output image"><img alt="figure" '
            f'src="data:image/png;base64,{_text(data["image/png"]).strip()}"></div>'
        )
    elif "image/jpeg" in data:
        parts.append(
            '<div class="output image"><img alt="figure" '
            f'src="data:image/jpeg;base64,{_text(data["image/jpeg"]).strip()}"></div>'
        )
    elif "text/latex" in data:
        parts.append(_latex_output(_text(data["text/latex"])))
    elif "text/markdown" in data:
        parts.append(f'<div class="output markdown">{markdown_to_html(_text(data["text/markdown"]))}</div>')
    elif "text/html" in data and WIDGET_MIME not in data:
        cleaned = re.sub(r"<script.*?</script>", "", _text(data["text/html"]), flags=re.S | re.I)
        parts.append(f'<div class="output html">{cleaned}</div>')
    elif "text/plain" in data:
        css = "note" if WIDGET_MIME in data else "text"
        if _text(data["text/plain"]).strip():
            parts.append(f'<pre class="output {css}">{html.escape(_text(data["text/plain"]))}</pre>')
    if RRD_MIME in data:
        size = len(_text(data[RRD_MIME])) * 3 // 4
        parts.append(
            f'<p class="output note">A 3-D recording ({size / 1024:.0f} kB) is saved in the notebook: '
            "open the notebook with the viz extra installed to replay it in rerun's viewer.</p>"
        )
    return "\n".join(parts)


# ------------------------------------------------------------------------------ the page

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 58rem; margin: 2rem auto;
       padding: 0 1rem; line-height: 1.5; color: #1b1b1b; background: #fff; }
.cell { margin: 1.2rem 0; }
.code .source { border-left: 3px solid #4a7bb7; background: #f6f8fa; margin: 0; }
.highlight pre { margin: 0; padding: 0.6rem 0.8rem; overflow-x: auto; font-size: 0.85rem; }
pre.output { background: #fff; border-left: 3px solid #ddd; margin: 0.3rem 0 0; padding: 0.4rem 0.8rem;
             font-size: 0.85rem; overflow-x: auto; white-space: pre-wrap; }
pre.output.stderr, pre.output.error { border-left-color: #c0392b; background: #fdf0ef; }
.note { color: #555; font-style: italic; }
.output.image img { max-width: 100%; height: auto; }
table { border-collapse: collapse; } th, td { border: 1px solid #ccc; padding: 0.25rem 0.6rem; }
math[display="block"] { margin: 0.6rem 0; }
.unrendered-tex { color: #a33; }
"""


def export_html(notebook, title: str | None = None) -> str:
    """The whole notebook as one offline HTML page (`notebook`: a parsed notebook dict or NotebookNode)."""
    from pygments.formatters import HtmlFormatter

    cells = notebook.get("cells", [])
    body = []
    for cell in cells:
        source = _text(cell.get("source", ""))
        ident = html.escape(str(cell.get("id", "")), quote=True)
        if cell.get("cell_type") == "markdown":
            body.append(f'<section class="cell markdown" id="{ident}">{markdown_to_html(source)}</section>')
        elif cell.get("cell_type") == "code":
            outputs = "\n".join(_output_html(o) for o in cell.get("outputs", []))
            body.append(
                f'<section class="cell code" id="{ident}"><div class="source">{_highlight(source)}</div>'
                f"{outputs}</section>"
            )
    if title is None:
        first = next((_text(c["source"]) for c in cells if c.get("cell_type") == "markdown"), "notebook")
        title = first.strip().splitlines()[0].lstrip("#").strip() if first.strip() else "notebook"
    styles = _CSS + HtmlFormatter(cssclass="highlight").get_style_defs(".highlight")
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{html.escape(title)}</title>\n<style>{styles}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )


# ------------------------------------------------------------------------------ executing


def execute(notebook, workdir, *, timeout: float = 600.0):
    """Run `notebook` (a NotebookNode) top to bottom in a fresh kernel in `workdir`; returns it executed.

    A failing cell does not stop the run: its error stays in the cell's output, as in Jupyter.
    """
    import tempfile

    import nbclient
    from traitlets.config import Config

    # The kernel's sockets are files in a private directory (IPC), not TCP ports on localhost
    # that any local user could reach (ipykernel warns about those); the path is absolute, as
    # the kernel runs in `workdir`. nbclient makes (and so shuts down) the kernel manager.
    with tempfile.TemporaryDirectory(prefix="robocourse-kernel-") as sockets:
        sockets_config = {"transport": "ipc", "ip": os.path.join(sockets, "kernel")}
        # the shell channel is polled every second: under load a reply whose wake-up was missed
        # (seen with widgets in a cell) is then found at once instead of after nbclient's 5 s default
        client = nbclient.NotebookClient(
            notebook,
            config=Config({"KernelManager": sockets_config}),
            kernel_name="python3",
            timeout=timeout,
            allow_errors=True,
            shell_timeout_interval=1,
            resources={"metadata": {"path": str(workdir)}},
        )
        client.execute()
    return notebook


def _failed(notebook) -> list[str]:
    return [
        str(c.get("id", i))
        for i, c in enumerate(notebook.cells)
        if any(o.get("output_type") == "error" for o in c.get("outputs", []))
    ]


def _trust(nb) -> None:
    """Sign a notebook this process has just executed with the user's own Jupyter secret, as
    Jupyter does when it saves a notebook it ran, so its HTML and JavaScript outputs show when the
    user opens it. A notebook exported as it was given is never signed: its outputs are not ours.
    Where the user's Jupyter data folder cannot be written, the notebook stays untrusted (Jupyter
    then asks before it shows those outputs)."""
    from nbformat.sign import NotebookNotary

    with contextlib.suppress(OSError, ImportError):  # sqlite3 missing or the data folder read-only
        NotebookNotary().sign(nb)


def export_chapters(
    names,
    destination,
    *,
    execute_notebooks: bool | None = None,
    timeout: float = 600.0,
    keep_notebook: bool = False,
    progress=None,
) -> list[ExportResult]:
    """Export chapters (names a student types, or paths of .ipynb files) into `destination` as HTML.

    A shipped chapter is executed first unless `execute_notebooks` is False; a notebook file is
    exported with the outputs it has unless `execute_notebooks` is True.  Every name is checked
    before anything runs.  `progress(message)` hears about each page as it is written.
    """
    import tempfile
    import time

    import nbformat

    from .chapters import find, notebooks, output_folder

    chosen = []
    for name in names or [n.key for n in notebooks()]:
        path = Path(name)
        if path.suffix == ".ipynb" and path.exists():
            try:
                chosen.append((path.stem, nbformat.read(path, as_version=4), bool(execute_notebooks)))
            # a malformed file makes nbformat raise anything from AttributeError to jsonschema's errors
            except Exception as error:  # noqa: BLE001 - each is the user's bad file, said in one line
                raise ExportError(f"{path}: not a readable notebook ({type(error).__name__})") from None
        else:
            entry = find(str(name))
            chosen.append((entry.file[:-6], nbformat.reads(entry.text(), as_version=4), execute_notebooks is not False))
    destination = output_folder(destination)
    results = []
    for stem, nb, run in chosen:
        start = time.monotonic()
        if run:
            with tempfile.TemporaryDirectory(prefix="robocourse-export-") as workdir:
                execute(nb, workdir, timeout=timeout)
        page = destination / f"{stem}.html"
        page.write_text(export_html(nb), encoding="utf-8")
        if keep_notebook:
            # a widget's saved state cannot work without its kernel (and would name the kernel's
            # local asset server): the outputs keep each widget's text line and, beside it, the
            # images and recordings that the notebook reads without one
            nb.metadata.pop("widgets", None)
            if run:
                _trust(nb)
            nbformat.write(nb, destination / f"{stem}.ipynb")
        result = ExportResult(page, _failed(nb), run, time.monotonic() - start)
        results.append(result)
        if progress is not None:
            progress(result)
    return results
