"""A student's own check of a notebook before submitting: ``robocourse check`` and the notebook's last cell.

What a check reveals follows the notebook's origin:

- a practice notebook (``new-exercise``, signed with the public practice key): which
  answers are right, and for the others the comparison's feedback (the named mistake);
- an assigned notebook (``assign``): the assignment's ``reveal`` setting, written into
  the notebook's ``robocourse`` metadata.  ``"correctness"`` reveals as for practice;
  ``"form"`` checks only that each answer is well-formed: *form-only* is the part of the
  comparison that needs no reference value: its type (numbers, not a string or None),
  its shape, finite entries, and what its kind demands of any valid answer (a rotation is
  orthonormal with determinant +1, a transform has the bottom row [0 0 0 1]).  A notebook
  without the setting is checked for form only.

``check_notebook(path)`` runs the saved notebook in a fresh kernel, sandboxed when
bubblewrap works here and otherwise unsandboxed with a notice (it is the student's own
code on the student's own machine), then compares in this process.
``check_in_kernel()`` does the same from inside the student's running kernel, for the
answers defined so far; in a grading kernel (``ROBOCOURSE_GRADING`` set) it does nothing.
It finds its notebook from Jupyter's or VS Code's session; elsewhere (a plain Python or
IPython shell) it looks in the working folder for the robocourse notebook whose answers
the kernel defines, says which file it checked, and refuses to guess when several
notebooks there are of the same assignment (name the file: ``check_in_kernel("hw1.ipynb")``).
"""

from __future__ import annotations

import contextlib
import html
import io
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from robocourse.errors import UserError
from robocourse.points import format_points

__all__ = [
    "CheckError",
    "AnswerCheck",
    "CheckReport",
    "check_notebook",
    "check_in_kernel",
    "check_values",
    "form_check",
    "notebook_reveal",
    "notebook_carried_forward",
]

GRADING_ENVIRONMENT = "ROBOCOURSE_GRADING"


class CheckError(UserError, ValueError):
    """The notebook cannot be checked (not a robocourse notebook, unreadable); the message says why."""


@dataclass
class AnswerCheck:
    """One answer's check: ``verdict`` is correct / carried / partly-right / wrong / well-formed /
    malformed / unanswered.

    ``carried`` (and ``carried_from``, the earlier answers it was read with) is an answer
    that is right given the student's own wrong earlier answers (error carried forward).
    """

    name: str
    verdict: str
    feedback: str
    points: float
    score: float | None = None  # only when correctness is revealed
    mistake: str | None = None
    carried_from: tuple = ()

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "verdict": self.verdict,
            "feedback": self.feedback,
            "points": self.points,
            "score": self.score,
            "mistake": self.mistake,
            "carried_from": list(self.carried_from),
        }


@dataclass
class CheckReport:
    """A check of one notebook; prints as a text table, shows as an HTML table in Jupyter."""

    path: str | None
    reveal: str  # "correctness" or "form"
    answers: list = field(default_factory=list)
    status: str = "checked"  # or the execution status (timeout, kernel-died, ...)
    reason: str = ""
    sandboxed: bool | None = None
    notices: list = field(default_factory=list)

    @property
    def score(self) -> float | None:
        if self.reveal != "correctness":
            return None
        return sum(a.score or 0.0 for a in self.answers)

    @property
    def max_score(self) -> float:
        return sum(a.points for a in self.answers)

    def to_dict(self) -> dict:
        return {
            "path": self.path,
            "reveal": self.reveal,
            "status": self.status,
            "reason": self.reason,
            "sandboxed": self.sandboxed,
            "score": self.score,
            "max_score": self.max_score,
            "notices": list(self.notices),
            "answers": [a.to_dict() for a in self.answers],
        }

    def text(self) -> str:
        lines = [f"checked {self.path}"] if self.path else []
        lines += list(self.notices)
        if self.status != "checked":
            lines.append(f"the notebook did not run to the end: {self.status}: {self.reason}")
        what = (
            "correctness"
            if self.reveal == "correctness"
            else "form only (type, shape, finite values); correctness is shown after grading"
        )
        lines.append(f"checking {what}")
        width = max([len(a.name) for a in self.answers] + [6])
        for a in self.answers:
            points = (
                f"{format_points(a.score)}/{format_points(a.points)}"
                if a.score is not None
                else f"{format_points(a.points)} pt"
            )
            lines.append(f"  {a.name:<{width}}  {a.verdict:<12} {points:>9}  {a.feedback}")
        if self.score is not None:
            lines.append(f"  {'total':<{width}}  {'':<12} {format_points(self.score)}/{format_points(self.max_score)}")
        if any(a.carried_from for a in self.answers):
            lines.append(
                "  (carried: right given your own earlier answer, which is wrong; scored as grading will "
                "score it, the error carried forward)"
            )
        return "\n".join(lines)

    __str__ = text

    def __repr__(self) -> str:
        return self.text()

    def _repr_html_(self) -> str:
        e = html.escape
        colour = {"correct": "#1a7f37", "well-formed": "#1a7f37", "partly-right": "#9a6700", "carried": "#9a6700"}
        rows = "".join(
            f"<tr><td><code>{e(a.name)}</code></td><td style='color:{colour.get(a.verdict, '#cf222e')}'>"
            f"<b>{e(a.verdict)}</b></td><td>{'' if a.score is None else f'{format_points(a.score)} / '}"
            f"{format_points(a.points)}</td>"
            f"<td>{e(a.feedback)}</td></tr>"
            for a in self.answers
        )
        notes = "".join(f"<p><i>{e(n)}</i></p>" for n in self.notices)
        if self.status != "checked":
            notes += f"<p><b>{e(self.status)}</b>: {e(self.reason)}</p>"
        head = (
            "Checking correctness"
            if self.reveal == "correctness"
            else "Checking form only (type, shape, finite values); correctness is shown after grading"
        )
        if self.path:
            head += f" of {Path(self.path).name}"
        return (
            f"{notes}<p>{e(head)}</p><table><tr><th>answer</th><th>check</th><th>points</th>"
            f"<th>feedback</th></tr>{rows}</table>"
        )


# ------------------------------------------------------------------ the rules


def notebook_reveal(nb: Mapping) -> str:
    """What a check of this notebook may reveal: "correctness" (practice, or the assignment allows it) or "form"."""
    meta = nb.get("metadata", {}).get("robocourse", {}) if isinstance(nb, Mapping) else {}
    if not isinstance(meta, Mapping):
        return "form"
    if meta.get("signed_with", "practice") == "practice" and not meta.get("assignment"):
        return "correctness"
    return "correctness" if meta.get("reveal") == "correctness" else "form"


def form_check(spec, value) -> tuple[str, str]:
    """(verdict, feedback) of the reference-free part of the comparison: type, shape, finite, kind's validity."""
    from robocourse.exercises import kinds

    kind = kinds.get_kind(spec.kind)
    options = dict(spec.options)
    if kinds.is_unanswered(value):
        return "unanswered", "not answered: replace the ... placeholder with your answer"
    try:
        # The reference fixes only the expected shape here; its values are never compared.
        kind.check_form(value, spec.reference, options)
    except kinds.AnswerError as error:
        return "malformed", error.feedback
    except Exception:  # noqa: BLE001 - a hostile value is just malformed
        return "malformed", "your answer could not be read; write it as numbers (a float, or a numpy array)"
    return "well-formed", f"well-formed ({spec.describe})" if spec.describe else "well-formed"


def notebook_carried_forward(nb: Mapping) -> float:
    """The fraction of the points a carried-forward answer earns: the assignment's (in the
    notebook's metadata), else 1."""
    meta = nb.get("metadata", {}).get("robocourse", {}) if isinstance(nb, Mapping) else {}
    value = meta.get("carried_forward", 1.0) if isinstance(meta, Mapping) else 1.0
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) and 0 <= value <= 1 else 1.0


def check_values(specs: Mapping, values: Mapping, reveal: str, carried_forward: float = 1.0) -> list[AnswerCheck]:
    """Check extracted values (``{name: {"value": ...} | {"error", "reason"}}``) against `specs`.

    With correctness revealed, an answer right from the student's own wrong earlier answers
    is ``carried`` at `carried_forward` of its points, as grading will score it.
    """
    from robocourse.exercises.carry import grade_answers

    undefined = {name: {"error": "undefined", "reason": f"{name} is not defined"} for name in specs}
    graded = (
        grade_answers(
            specs, {**undefined, **{k: v for k, v in values.items() if k in specs}}, carried_forward=carried_forward
        )
        if reveal == "correctness"
        else {}
    )
    out = []
    for name, spec in specs.items():
        entry = values.get(name, undefined[name])
        points = float(spec.points)
        if reveal == "correctness":
            result = graded[name].result
            if result.mistake == "unanswered":
                verdict = "unanswered"
            elif graded[name].carried:
                verdict = "carried" if result.fraction >= carried_forward else "partly-right"
            else:
                verdict = "correct" if result.correct else "partly-right" if result.fraction > 0 else "wrong"
            note = entry.get("note") if isinstance(entry, Mapping) else None  # reassigned after its cell
            out.append(
                AnswerCheck(
                    name,
                    verdict,
                    f"{result.feedback}; {note}" if note else result.feedback,
                    points,
                    round(result.fraction * points, 6),
                    result.mistake,
                    graded[name].carried_from,
                )
            )
        else:
            verdict, feedback = form_check(spec, entry)
            out.append(AnswerCheck(name, verdict, feedback, points))
    return out


def _specs_of(nb: Mapping) -> dict:
    from robocourse.exercises.notebook import NotebookError, notebook_specs

    try:
        return notebook_specs(nb)
    except (NotebookError, LookupError, ValueError) as error:
        raise CheckError(f"cannot check this notebook: {error}") from None


# ------------------------------------------------------------------ robocourse check NOTEBOOK


def check_notebook(
    path: str | os.PathLike, *, limits: Mapping | None = None, allow_unsandboxed: bool | None = None
) -> CheckReport:
    """Run a saved notebook in a fresh kernel and check its answers (rules in the module docstring).

    `allow_unsandboxed` None: sandboxed when possible, otherwise unsandboxed with a notice.
    """
    from robocourse.exercises.notebook import NotebookError, read_notebook

    from .kernels.execute import execute_notebook
    from .kernels.sandbox import sandbox_unavailable_reason
    from .pipeline import strip_check_cells

    try:
        nb = read_notebook(Path(path))
    except NotebookError as error:
        raise CheckError(str(error)) from None
    specs = _specs_of(nb)
    reveal = notebook_reveal(nb)
    report = CheckReport(str(path), reveal)
    unavailable = sandbox_unavailable_reason()
    if unavailable is not None:
        if allow_unsandboxed is False:
            raise CheckError(f"cannot sandbox the notebook: {unavailable}")
        report.notices.append(f"note: running your notebook without a sandbox ({unavailable})")
    strip_check_cells(nb)
    requests = [{"name": name, "encoding": dict(spec.encoding)} for name, spec in specs.items()]
    result = execute_notebook(dict(nb), requests, dict(limits or {}) or None, allow_unsandboxed=unavailable is not None)
    report.sandboxed = result.sandboxed
    if result.status != "graded":
        report.status, report.reason = result.status, result.reason
    report.notices += [f"note: {w}" for w in result.warnings]
    for cell in result.cells:
        if cell.get("error"):
            report.notices.append(
                f"note: cell {cell['index']} raised {cell['error']['ename']}: {cell['error']['evalue'][:200]}"
            )
    report.answers = check_values(specs, result.answers, reveal, notebook_carried_forward(nb))
    return report


# ------------------------------------------------------------------ the notebook's last cell


def _kernel_namespace() -> dict:
    try:
        from IPython import get_ipython

        shell = get_ipython()
        if shell is not None:
            return shell.user_ns
    except ImportError:
        pass
    return vars(sys.modules["__main__"])


class _Ambiguous(Exception):
    """Several notebooks in the folder could be this kernel's: the message names them."""


def _identity(meta: Mapping) -> str:
    """What makes two notebooks 'the same assignment': its id, or (practice) the variants it draws."""
    import json

    if isinstance(meta.get("assignment"), str) and meta["assignment"]:
        return f"assignment {meta['assignment']}"
    return "practice " + json.dumps(meta.get("variants"), sort_keys=True)


def _find_notebook(namespace: Mapping, specs_names: set | None = None) -> Path | None:
    """The notebook this kernel runs: Jupyter's session path, VS Code's, or the one match in the folder.

    Raises _Ambiguous when the best match in the folder has siblings of the same assignment.
    """
    for candidate in (
        os.environ.get("JPY_SESSION_NAME"),
        namespace.get("__vsc_ipynb_file__"),
        namespace.get("__session__"),
    ):
        if isinstance(candidate, str) and candidate.endswith(".ipynb") and Path(candidate).is_file():
            return Path(candidate)
    import json

    candidates = []
    for path in sorted(Path.cwd().glob("*.ipynb")):
        try:
            meta = json.loads(path.read_text(encoding="utf-8")).get("metadata", {}).get("robocourse")
        except (OSError, ValueError, UnicodeDecodeError, AttributeError):
            continue
        if not isinstance(meta, dict) or not isinstance(meta.get("answers"), list):
            continue
        names = [a.get("variable") for a in meta["answers"] if isinstance(a, dict)]
        defined = sum(1 for n in names if isinstance(n, str) and n in namespace)
        candidates.append(((defined == len(names), defined), _identity(meta), path))
    if not candidates:
        return None
    _, best_identity, best = max(candidates, key=lambda c: c[0])
    same = [path for _, identity, path in candidates if identity == best_identity]
    if len(same) > 1:
        what = best_identity if best_identity.startswith("assignment") else "the same exercises"
        raise _Ambiguous(
            f"several notebooks here are of {what} ({', '.join(p.name for p in same)}): "
            f"not guessing which one this is; call check_in_kernel('NAME.ipynb') with its file"
        )
    return best


def check_in_kernel(notebook: str | os.PathLike | None = None, *, display: bool = True):
    """Check the answers defined so far in this kernel and show a table (``display=False``: return the CheckReport).

    `notebook` is the notebook's file (found automatically in Jupyter, VS Code, or as the
    robocourse notebook in the working folder whose answers this kernel defines).
    In a grading kernel (``ROBOCOURSE_GRADING`` set) it does nothing and returns None.
    """
    if os.environ.get(GRADING_ENVIRONMENT):
        return None
    from robocourse.exercises.notebook import NotebookError, read_notebook

    from .extract import ExtractionError, extraction_code, new_nonce, parse_extraction_output
    from .kernels.sandbox import Limits

    namespace = _kernel_namespace()
    try:
        path = Path(notebook) if notebook is not None else _find_notebook(namespace)
    except _Ambiguous as error:
        print(f"cannot check: {error}")
        return None
    if path is None:
        message = (
            "cannot find this notebook's file; save it and call check_in_kernel('NAME.ipynb'), "
            "or run: robocourse check NAME.ipynb"
        )
        print(message)
        return None
    try:
        nb = read_notebook(path)
    except NotebookError as error:
        print(f"cannot check: {error}")
        return None
    specs = _specs_of(nb)
    reveal = notebook_reveal(nb)
    limits = Limits(answer_seconds=5.0)
    requests = [{"name": name, "encoding": dict(spec.encoding)} for name, spec in specs.items()]
    nonce = new_nonce()
    captured = io.StringIO()
    # The same encoder the grader uses, on the kernel's own globals: the check sees the
    # answers exactly as grading will.
    with contextlib.redirect_stdout(captured):
        exec(extraction_code(requests, nonce, limits), namespace)  # noqa: S102 - our own code
    try:
        values = parse_extraction_output(captured.getvalue(), nonce, requests, limits)
    except ExtractionError as error:
        values = {}
        status, reason = "extraction-failed", str(error)
    else:
        status, reason = "checked", ""
    report = CheckReport(
        str(path), reveal, check_values(specs, values, reveal, notebook_carried_forward(nb)), status, reason
    )
    if display:
        try:
            from IPython import get_ipython
            from IPython.display import display as show

            if get_ipython() is not None:
                show(report)
                return None
        except ImportError:
            pass
        print(report.text())
        return None
    return report
