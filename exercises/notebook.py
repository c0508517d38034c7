"""Student notebooks (nbformat v4) built from exercise variants, filled notebooks, and their signatures.

A notebook holds a title, each exercise's question (Markdown + LaTeX), a code cell with
the variant's given values, one answer cell per answer (cell metadata
``{"robocourse": {"answer": "<variable>"}}``, a placeholder ``name = ...``), and a last
cell that checks the answers.  Notebook metadata ``robocourse`` names the variants
(exercise ids, seeds or textbook refs), the student and assignment, and an HMAC
signature over that identity, keyed by the course secret (assigned notebooks) or by the
public practice key, so edits of the variant are visible.  Nothing here runs a notebook.

The output is deterministic: cell ids are numbered, and the only time in it is the
`created` argument, so the same variant always gives byte-identical files.

>>> from robocourse.exercises.rotations import ELEMENTARY_ROTATION as ex
>>> nb = build_notebook([ex.variant(seed=3)])
>>> [c.metadata["robocourse"]["answer"] for c in nb.cells if "answer" in c.metadata.get("robocourse", {})]
['R']
>>> verify_signature(nb)
True
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from robocourse.errors import UserError

from . import seeding
from .base import AnswerSpec, Symbols, Variant, jsonable

__all__ = [
    "FORMAT",
    "NotebookError",
    "build_notebook",
    "answer_variables",
    "notebook_identity",
    "verify_signature",
    "notebook_variants",
    "notebook_specs",
    "answer_cells",
    "fill_notebook",
    "solve_notebook",
    "python_literal",
    "read_notebook",
    "write_notebook",
    "notebook_bytes",
    "CHECK_CELL",
]

FORMAT = 1
_KEY = "robocourse"

CHECK_CELL = """# Check your answers: run this cell after filling in the answer cells above.
# It gives feedback only; your grade comes from the notebook you submit.
try:
    from robocourse.grader.check import check_in_kernel
except ImportError:  # the checker is not installed in this environment
    check_in_kernel = None
if check_in_kernel is None:
    print("The answer checker is not available here; save the notebook and run: robocourse check NOTEBOOK.ipynb")
else:
    check_in_kernel()"""


class NotebookError(UserError, ValueError):
    """A notebook that is not a robocourse notebook, or whose metadata is broken; the message says which."""


class NotebookNode(dict):
    """A notebook or a part of one: a dict whose keys read as attributes, as nbformat's NotebookNode.

    Building and writing a notebook needs no more than this and the json module; importing
    nbformat (and jsonschema with it) would cost `new-exercise` 0.1 CPU-s.  Reading one
    (`read_notebook`) still goes through nbformat, which checks it.  As in nbformat's, a
    mapping stored in it becomes a NotebookNode (`_from_dict`).
    """

    def __setitem__(self, key, value):
        if isinstance(value, Mapping) and not isinstance(value, NotebookNode):
            value = _from_dict(value)
        super().__setitem__(key, value)

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name, value):
        self[name] = value

    def __delattr__(self, name):
        try:
            del self[name]
        except KeyError:
            raise AttributeError(name) from None


def _from_dict(value: Any) -> Any:
    """`value` with every mapping in it a NotebookNode, as nbformat.from_dict gives."""
    if isinstance(value, Mapping):
        return NotebookNode({key: _from_dict(item) for key, item in value.items()})
    if isinstance(value, (list, tuple)):
        return [_from_dict(item) for item in value]
    return value


# ------------------------------------------------------------------ literals


def _float(x: float) -> str:
    if isinstance(x, bool):
        return repr(x)
    if isinstance(x, int):
        return repr(x)
    if not math.isfinite(x):
        return f"float({str(x)!r})"
    text = repr(float(x))
    return "0.0" if text == "-0.0" else text


def _nested(value: Any) -> str:
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{str(k)!r}: {_nested(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_nested(v) for v in value) + "]"
    if isinstance(value, str):
        return repr(value)
    return _float(value)


def _numeric_list(value: Any) -> bool:
    if isinstance(value, (list, tuple)):
        return len(value) > 0 and all(_numeric_list(v) for v in value)
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def python_literal(value: Any, kind: str = "", symbols: Sequence[str] = ()) -> str:
    """Python source that rebuilds `value` in the notebook (numpy arrays, sympy for symbolic answers).

    A symbolic answer's `symbols` are passed to sympify explicitly, so names such as
    `gamma` or `beta` mean the notebook's symbols, not sympy's functions of that name.

    >>> python_literal([[1, 0.5], [0, 1]])
    'np.array([[1, 0.5], [0, 1]])'
    >>> python_literal("cos(gamma)", "symbolic", ["gamma"])
    "sp.sympify('cos(gamma)', locals={'gamma': gamma})"
    >>> python_literal(3, "integer"), python_literal(-0.0)
    ('3', '0.0')
    >>> python_literal({"name": "arm", "gravity": [0, 0, -9.81]})
    "{'name': 'arm', 'gravity': [0, 0, -9.81]}"
    """
    value = jsonable(value)
    if kind:
        from . import kinds

        literal = kinds.get_kind(kind).notebook_literal(value, {"symbols": list(symbols)})
        if literal is not None:
            return literal
    if isinstance(value, (list, tuple)):
        if _numeric_list(value):
            return f"np.array({_nested(value)})"
        return _nested(value)
    if isinstance(value, Mapping):  # a given such as a robot description
        return _nested(value)
    if isinstance(value, str):
        return repr(value)
    return _float(value)


# ------------------------------------------------------------------ building


def answer_variables(variants: Sequence[Variant]) -> list[list[tuple[str, str]]]:
    """Per variant, (answer name, notebook variable) pairs; names used by two exercises get a `qN_` prefix.

    >>> from robocourse.exercises.rotations import ELEMENTARY_ROTATION as ex
    >>> answer_variables([ex.variant(seed=1), ex.variant(seed=2)])
    [[('R', 'q1_R')], [('R', 'q2_R')]]
    """
    names = [[spec.name for spec in v.answers(mistakes=False)] for v in variants]
    return prefixed_names(names)


def prefixed_names(names: list[list[str]]) -> list[list[tuple[str, str]]]:
    """Per group, (name, notebook variable) pairs: a name used by two groups gets a `qN_` prefix."""
    counts: dict[str, int] = {}
    for group in names:
        for n in set(group):
            counts[n] = counts.get(n, 0) + 1
    return [[(n, f"q{i}_{n}" if counts[n] > 1 else n) for n in group] for i, group in enumerate(names, 1)]


def _identity(variants: Iterable[Mapping], student: str | None, assignment: str | None) -> dict:
    return {"variants": list(variants), "student": student, "assignment": assignment}


def _cell_id(n: int) -> str:
    return f"rc-{n:03d}"


def _given_lines(givens: Mapping[str, Any], rename: Mapping[str, str]) -> list[str]:
    lines = []
    for name, value in givens.items():
        if isinstance(value, Symbols):
            lines.append(f"{', '.join(value)}{',' if len(value) == 1 else ''} = sp.symbols({' '.join(value)!r})")
        else:
            lines.append(f"{rename.get(name, name)} = {python_literal(value)}")
    return lines


def _answer_source(spec, variable: str, fill: bool) -> str:
    from . import kinds

    value = python_literal(spec.reference, spec.kind, spec.options.get("symbols", ())) if fill else "..."
    comment = f"  # expected: {spec.describe}" if spec.describe else ""
    comment += kinds.get_kind(spec.kind).notebook_comment(spec.options)
    plural = "s" if spec.points != 1 else ""
    from robocourse.points import format_points

    return f"# Answer ({format_points(spec.points)} point{plural})\n{variable} = {value}{comment}"


def _code_cell(source: str) -> NotebookNode:
    # what nbformat.v4.new_code_cell makes, without validating each cell: build_notebook
    # validates the whole notebook once (per-cell validation was a fifth of `assign`'s CPU)
    return NotebookNode(cell_type="code", metadata=NotebookNode(), execution_count=None, source=source, outputs=[])


def _markdown_cell(source: str) -> NotebookNode:
    return NotebookNode(cell_type="markdown", metadata=NotebookNode(), source=source)


def build_notebook(
    variants: Sequence[Variant],
    *,
    student: str | None = None,
    assignment: str | None = None,
    title: str | None = None,
    key: str | bytes = seeding.PRACTICE_KEY,
    signed_with: str = "practice",
    created: str | None = None,
    fill: bool = False,
    points: Sequence[Sequence[float]] | None = None,
    reveal: str | None = None,
    specs: Sequence[Sequence[AnswerSpec]] | None = None,
) -> NotebookNode:
    """A student notebook for one or more variants (with `fill`, the reference answers written in).

    `key` signs the variant identity: the course secret for assigned notebooks, the public
    practice key otherwise (`signed_with` records which).  `created` is an ISO time string
    or None (no time in the notebook, so the bytes depend only on the variants).  `points`,
    per variant and answer, overrides the answers' points (an assignment's scaling).
    `reveal` (assigned notebooks) is what the student's check may show: "correctness" or
    "form" (the assignment's setting; `robocourse.grader.check` reads it).
    """
    if not variants:
        raise ValueError("a notebook needs at least one exercise variant")
    # `specs`: the variants' answers, where the caller has them already (`assign` does)
    # (the cells show no mistake: without them, a symbolic variant is built without sympy)
    specs = [v.answers(mistakes=False) for v in variants] if specs is None else [list(group) for group in specs]
    if points is not None:
        specs = [[dataclasses.replace(s, points=p) for s, p in zip(group, ps)] for group, ps in zip(specs, points)]
    variables, given_names = _notebook_names(variants, specs)
    from . import kinds

    symbolic = any(kinds.get_kind(s.kind).needs_sympy for group in specs for s in group) or any(
        isinstance(g, Symbols) for v in variants for g in v.givens().values()
    )
    cells = _Cells()
    _add_title_cells(cells, variants, title=title, student=student, assignment=assignment, symbolic=symbolic)
    answer_map = []
    for index, (variant, group, names, gnames) in enumerate(zip(variants, specs, variables, given_names)):
        answer_map += _add_exercise_cells(
            cells, index, variant, group, names, gnames, several=len(variants) > 1, fill=fill, assignment=assignment
        )
    cells.add(_code_cell(CHECK_CELL), {"part": "check"})

    nb = NotebookNode(nbformat=4, nbformat_minor=5, metadata=NotebookNode(), cells=list(cells))
    identities = [v.identity() for v in variants]
    identity = _identity(identities, student, assignment)
    nb.metadata = {
        "kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"},
        "language_info": {"name": "python"},
        _KEY: {
            "format": FORMAT,
            "exercises": [v.exercise.id for v in variants],
            "seeds": [v.seed for v in variants],
            "variants": identities,
            "student": student,
            "assignment": assignment,
            "created": created,
            "answers": answer_map,
            "filled": bool(fill),
            "signed_with": signed_with,
            "signature": seeding.sign(key, identity),
        },
    }
    if reveal is not None:
        nb.metadata[_KEY]["reveal"] = reveal
    # valid nbformat v4.5 by construction: the tests validate every generator's notebooks with nbformat
    return nb


def _notebook_names(variants: Sequence[Variant], specs: Sequence[Sequence[AnswerSpec]]) -> tuple[list, list]:
    """Per variant, (name, notebook variable) of its answers and of its numeric givens, prefixed where they clash.

    A given of one exercise must not overwrite another exercise's answer of the same name.
    """
    variables = prefixed_names([[s.name for s in group] for group in specs])
    given_names = prefixed_names([[n for n, g in v.givens().items() if not isinstance(g, Symbols)] for v in variants])
    answer_names = {variable for group in variables for _, variable in group}
    given_names = [
        [(n, f"q{i}_{n}" if var == n and var in answer_names else var) for n, var in group]
        for i, group in enumerate(given_names, 1)
    ]
    return variables, given_names


class _Cells(list):
    """The notebook's cells in order, each with its stable id and its robocourse metadata."""

    def add(self, cell, meta: Mapping | None = None) -> None:
        cell["id"] = _cell_id(len(self))
        if meta:
            cell.metadata[_KEY] = dict(meta)
        self.append(cell)


def _add_title_cells(
    cells: _Cells, variants: Sequence[Variant], *, title: str | None, student, assignment, symbolic: bool
) -> None:
    """The heading (who it is for, how to answer) and the imports cell."""
    several = len(variants) > 1
    heading = title or (variants[0].exercise.title if not several else "Exercises")
    intro = [f"# {heading}", ""]
    if student:
        intro.append(f"Student: `{student}`" + (f", assignment `{assignment}`" if assignment else ""))
        intro.append("")
    intro.append(
        "Work in any cells you like. Put each answer in its answer cell, replacing the `...` "
        "placeholder, and keep the variable name. The last cell checks your answers."
    )
    cells.add(_markdown_cell("\n".join(intro)), {"part": "title"})
    imports = ["import numpy as np"] + (["import sympy as sp"] if symbolic else [])
    cells.add(_code_cell("\n".join(imports)), {"part": "setup"})


def _add_exercise_cells(
    cells: _Cells, index: int, variant: Variant, group, names, gnames, *, several: bool, fill: bool, assignment
) -> list[dict]:
    """One exercise: its question, its given values and an answer cell per answer; returns the answers' entries."""
    ex = variant.exercise
    label = f"## Exercise {index + 1}: {ex.title}" if several else f"## {ex.title}"
    source = variant.ref.replace("-", " ").capitalize() if variant.ref else None
    text = [label, ""]
    if source:
        text += [f"*(Lecture notes, {source}.)*", ""]
    text += [variant.question(), "", f"*Learning outcome:* {ex.outcome}"]
    if ex.hint and assignment is None:
        # Practice notebooks only: an instructor's assignment decides about hints itself.
        text += ["", f"<details><summary>Hint</summary>\n\n{ex.hint}\n\n</details>"]
    cells.add(_markdown_cell("\n".join(text)), {"part": "question", "exercise": ex.id, "index": index})
    givens = variant.givens()
    if givens:
        rename = dict(gnames)
        cells.add(
            _code_cell("# Given values of this variant\n" + "\n".join(_given_lines(givens, rename))),
            {"part": "givens", "exercise": ex.id, "index": index},
        )
    answers = []
    for spec, (name, variable) in zip(group, names):
        cells.add(
            _code_cell(_answer_source(spec, variable, fill)),
            {"answer": variable, "exercise": ex.id, "name": name, "index": index},
        )
        answers.append(
            {
                "variable": variable,
                "exercise": ex.id,
                "answer": name,
                "index": index,
                "kind": spec.kind,
                "points": spec.points,
            }
        )
    return answers


# ------------------------------------------------------------------ reading back


def _meta(nb: Mapping) -> dict:
    meta = nb.get("metadata", {}).get(_KEY) if isinstance(nb, Mapping) else None
    if not isinstance(meta, Mapping) or not isinstance(meta.get("variants"), list):
        raise NotebookError("not a robocourse exercise notebook (no 'robocourse' metadata with its variants)")
    return dict(meta)


def notebook_identity(nb: Mapping) -> dict:
    """The variant identity recorded in a notebook (what its signature covers)."""
    meta = _meta(nb)
    return _identity(meta["variants"], meta.get("student"), meta.get("assignment"))


def verify_signature(nb: Mapping, key: str | bytes = seeding.PRACTICE_KEY) -> bool:
    """True when the notebook's signature matches its recorded variant identity under `key`."""
    try:
        meta = _meta(nb)
        return seeding.verify(key, notebook_identity(nb), meta.get("signature"))
    except (NotebookError, TypeError, ValueError):
        return False


def notebook_variants(nb: Mapping) -> list[Variant]:
    """The variants a notebook's metadata names, rebuilt from the catalogue."""
    from .catalogue import load

    out = []
    for i, identity in enumerate(_meta(nb)["variants"]):
        if not isinstance(identity, Mapping) or not isinstance(identity.get("exercise"), str):
            raise NotebookError(f"variant {i + 1} of the notebook's metadata has no exercise id")
        ex = load(identity["exercise"])
        if "seed" in identity:
            out.append(ex.variant(seeding.check_seed(identity["seed"], f"variant {i + 1}'s seed")))
        elif "ref" in identity:
            out.append(ex.variant(ref=identity["ref"]))
        elif "params" in identity:
            out.append(ex.variant(params=identity["params"]))
        else:
            raise NotebookError(f"variant {i + 1} of the notebook's metadata has no seed, ref or params")
    return out


def answer_cells(nb: Mapping) -> dict[str, int]:
    """Answer variable -> index of its cell."""
    out = {}
    for i, cell in enumerate(nb.get("cells", [])):
        name = cell.get("metadata", {}).get(_KEY, {}).get("answer")
        if isinstance(name, str):
            out[name] = i
    return out


def notebook_specs(nb: Mapping) -> dict:
    """Notebook variable -> AnswerSpec for the variants a notebook's metadata names.

    For a practice check only: a grader takes the expected variant from the manifest
    (`assignment.expected_specs`), never from a submission.  The grader's extraction request
    of each answer is ``{"name": variable, "encoding": spec.encoding}``.
    """
    variants = notebook_variants(nb)
    specs = [v.answers() for v in variants]
    names = prefixed_names([[s.name for s in group] for group in specs])
    out = {variable: spec for group, pairs in zip(specs, names) for spec, (_, variable) in zip(group, pairs)}
    # An assigned notebook records the assignment's points per answer; a check shows those.
    meta = nb.get("metadata", {}).get("robocourse", {}) if isinstance(nb, Mapping) else {}
    for item in meta.get("answers", []) if isinstance(meta.get("answers"), list) else []:
        variable, points = (item.get("variable"), item.get("points")) if isinstance(item, Mapping) else (None, None)
        if variable in out and isinstance(points, (int, float)) and not isinstance(points, bool) and points >= 0:
            out[variable] = dataclasses.replace(out[variable], points=float(points))
    return out


def solve_notebook(nb: Mapping) -> dict:
    """The reference answers of a notebook's variants: per exercise and by notebook variable."""
    variants = notebook_variants(nb)
    names = prefixed_names([[s.name for s in v.answers()] for v in variants])
    exercises, by_variable = [], {}
    for v, group in zip(variants, names):
        solution = v.solution()
        exercises.append(
            {
                "exercise": v.exercise.id,
                **({"seed": v.seed} if v.seed is not None else {}),
                **({"ref": v.ref} if v.ref else {}),
                "params": v.params,
                "answers": solution,
            }
        )
        for name, variable in group:
            by_variable[variable] = solution[name]
    return {"exercises": exercises, "answers": by_variable}


def fill_notebook(nb: Mapping) -> NotebookNode:
    """A copy of `nb` with the reference answers written into its answer cells (other cells kept)."""
    variants = notebook_variants(nb)
    out = _from_dict(copy.deepcopy(dict(nb)))
    cells = answer_cells(out)
    names = prefixed_names([[s.name for s in v.answers()] for v in variants])
    for group, specs in zip(names, (v.answers() for v in variants)):
        for (_, variable), spec in zip(group, specs):
            if variable not in cells:
                raise NotebookError(f"the notebook has no answer cell for {variable!r}")
            cell = out.cells[cells[variable]]
            cell.source = _answer_source(spec, variable, True)
            cell.outputs = []
            cell.execution_count = None
    out.metadata[_KEY]["filled"] = True
    return out


class _BytesEncoder(json.JSONEncoder):
    # as nbformat's writer: base64 attachments given as bytes are written as their ASCII text
    def default(self, o):
        return o.decode("ascii") if isinstance(o, bytes) else super().default(o)


# the MIME types whose text nbformat writes as a list of lines, besides text/*
_SPLIT_MIMES = {"application/javascript", "image/svg+xml"}


def _split_bundle(data: dict) -> None:
    for key, value in list(data.items()):
        if isinstance(value, str) and (key.startswith("text/") or key in _SPLIT_MIMES):
            data[key] = value.splitlines(True)


def notebook_bytes(nb: Mapping) -> bytes:
    """The file content of a notebook: nbformat's canonical JSON (`nbformat.writes`), newline at the end.

    Written here, byte for byte as nbformat writes it (a test compares them): multi-line text
    as lists of lines, transient keys dropped, sorted keys, one space of indent.  Without
    nbformat's validation, which only logs.
    """
    out = copy.deepcopy(dict(nb))
    metadata = out.get("metadata", {})
    for transient in ("orig_nbformat", "orig_nbformat_minor", "signature"):
        metadata.pop(transient, None)
    for cell in out.get("cells", []):
        if isinstance(cell.get("source"), str):
            cell["source"] = cell["source"].splitlines(True)
        for attachment in cell.get("attachments", {}).values():
            _split_bundle(attachment)
        cell.get("metadata", {}).pop("trusted", None)
        for output in cell.get("outputs", []) if cell.get("cell_type") == "code" else []:
            if output.get("output_type") in {"execute_result", "display_data"}:
                _split_bundle(output.get("data", {}))
            elif output.get("output_type") == "stream" and isinstance(output.get("text"), str):
                output["text"] = output["text"].splitlines(True)
    text = json.dumps(out, cls=_BytesEncoder, indent=1, sort_keys=True, separators=(",", ": "), ensure_ascii=False)
    return (text + "\n").encode("utf-8")


def write_notebook(nb: Mapping, path: str | Path) -> Path:
    """Write `nb` to `path`, creating parent folders; errors name the path."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(notebook_bytes(nb))
    except OSError as exc:
        raise NotebookError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def read_notebook(path: str | Path) -> NotebookNode:
    """Read a notebook file; a missing, unreadable or invalid file raises NotebookError naming it."""
    import nbformat

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise NotebookError(f"no such notebook: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise NotebookError(f"cannot read {path}: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        return nbformat.reads(text, as_version=4)
    except (json.JSONDecodeError, nbformat.reader.NotJSONError, ValueError) as exc:
        raise NotebookError(f"{path} is not a valid notebook ({str(exc).splitlines()[0][:120]})") from None
