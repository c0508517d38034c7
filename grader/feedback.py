"""Feedback files: one self-contained HTML page per student and assignment, readable in any browser.

A page shows the attempt that counts (by the assignment's policy), its status, and its
answers grouped by exercise: the exercise's title, textbook reference and a one-line
reminder of the question, then per answer the student's value, the score, the named
mistake and what to do about it, and the reference when the assignment's ``feedback =
"reference"``.  Numbers read as the notes write them (`exercises.formatting`: 6
significant digits, round-off beside larger entries as 0), matrices as aligned tables,
symbolic references as MathML; pictures (`exercises.answer_figures`) are inline SVG
with alt text.  The page needs no network: no script, no font, no external asset.

What the page reads from the gradebook (`Gradebook.final_results`): the submission row
(status, reason, attempt, submission time, ``cell_errors``, and the ``late``,
``auto_score`` and ``exercise_scores`` of overrides and late work), and per answer its row
with the detail the pipeline recorded (JSON, all optional): ``{"kind": ..., "student": <the
answer as sent>, "series": {"t", "student", "lower", "upper", "labels", "unit"},
"reference": ..., "note": <a reassignment>, "carried_from": [earlier answers]}``.  With the
assignment's manifest kept in the gradebook, each student's variant is recomputed for the
question line, the expected values and the pictures; without it (practice, an older
gradebook) the page shows what the rows hold.
"""

from __future__ import annotations

import contextlib
import html
import json
import re
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from robocourse.points import format_points

from .gradebook import Gradebook
from .status import Status

__all__ = ["write_feedback", "render_page", "page_path", "exercise_views", "when_text", "PAGE_CSS"]

e = html.escape

PAGE_CSS = """
:root{--ok:#1a7f37;--part:#9a6700;--bad:#cf222e;--ink:#1f2328;--muted:#59636e;--line:#d1d9e0;--soft:#f6f8fa}
*{box-sizing:border-box}
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"Noto Sans",sans-serif;max-width:60rem;margin:1.5rem auto;
  padding:0 1rem;color:var(--ink);line-height:1.45}
h1{font-size:1.6rem;margin:.2rem 0} h2{font-size:1.2rem;margin:0} h3{font-size:1.05rem;margin:1.4rem 0 .4rem}
.sub,.meta{color:var(--muted);margin:.2rem 0} .meta{font-size:.9rem}
.total{display:flex;align-items:center;gap:1rem;margin:1rem 0;font-size:1.15rem}
.bar{flex:1;max-width:20rem;height:.7rem;background:var(--soft);border:1px solid var(--line);border-radius:.4rem;
  overflow:hidden}
.bar span{display:block;height:100%;background:var(--ok)}
.note{padding:.6rem .8rem;border-radius:.4rem;margin:.8rem 0;border:1px solid #d4a72c;background:#fff8c5}
.note.info{border-color:#54aeff;background:#ddf4ff}
.note.bad{border-color:#ff8182;background:#ffebe9}
nav ol{margin:.3rem 0;padding-left:1.4rem} nav li{margin:.1rem 0}
section.exercise{border:1px solid var(--line);border-radius:.5rem;margin:1.2rem 0;padding:.9rem 1rem}
.exhead{display:flex;justify-content:space-between;gap:1rem;align-items:baseline}
.question{margin:.4rem 0 .2rem;font-style:normal;border-left:3px solid var(--line);padding-left:.6rem}
.answer{border-top:1px solid var(--line);margin-top:.8rem;padding-top:.7rem}
.ahead{display:flex;flex-wrap:wrap;gap:.6rem;align-items:baseline}
.pts{font-variant-numeric:tabular-nums;white-space:nowrap;color:var(--muted)}
.badge{font-weight:600;padding:.05rem .45rem;border-radius:1rem;border:1px solid currentColor;font-size:.9rem}
.ok .badge{color:var(--ok)} .part .badge{color:var(--part)} .bad .badge{color:var(--bad)}
.none .badge{color:var(--muted)}
dl{display:grid;grid-template-columns:max-content 1fr;gap:.35rem .9rem;margin:.6rem 0}
dt{color:var(--muted);font-size:.92rem} dd{margin:0}
table.matrix{border-collapse:separate;border-spacing:.9rem 0;border-left:2px solid var(--ink);
  border-right:2px solid var(--ink);
  border-radius:.25rem;padding:.15rem 0;margin:.1rem 0;display:inline-table}
table.matrix td{text-align:right;padding:.05rem 0;font-family:ui-monospace,"SFMono-Regular",Menlo,Consolas,monospace;
  font-size:.92rem}
table.matrix th{font-weight:normal;color:var(--muted);font-size:.85rem;text-align:right}
.num{font-variant-numeric:tabular-nums} span.num{font-family:ui-monospace,Menlo,Consolas,monospace}
.unit{color:var(--muted);margin-left:.3rem}
code{background:var(--soft);padding:.05rem .3rem;border-radius:.2rem;font-size:.92em}
figure{margin:.6rem 0} figure svg{max-width:100%;height:auto;display:block}
figcaption{color:var(--muted);font-size:.88rem}
details summary{cursor:pointer;color:var(--muted)}
table.list{border-collapse:collapse;width:100%;margin:.5rem 0}
table.list th,table.list td{border-bottom:1px solid var(--line);
  padding:.35rem .5rem;text-align:left;vertical-align:top} table.list th{background:var(--soft)}
td.r,th.r{text-align:right;font-variant-numeric:tabular-nums}
math{font-size:1.1rem;font-family:"STIX Two Math","Cambria Math","Latin Modern Math","DejaVu Math TeX Gyre",math}
mtable.mx{border-left:1.5px solid;
  border-right:1.5px solid;border-radius:.2rem;padding:.1rem 0} mtable.mx mtd{padding:.15rem .55rem}
footer{color:var(--muted);font-size:.85rem;margin:2rem 0}
"""

# The sentence a student reads for each status (status.py).
_STATUS_TEXT = {str(s): s.student for s in Status if s is not Status.CHECKED}


def when_text(epoch: Any) -> str:
    """A time stamp (seconds since the epoch) as a person reads it, in UTC."""
    try:
        return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(float(epoch)))
    except (TypeError, ValueError, OverflowError, OSError):
        return ""


def load_detail(detail: Any) -> dict:
    """A gradebook score's ``detail`` as a dict (stored as JSON text; {} when it is not a JSON object)."""
    if isinstance(detail, dict):
        return detail
    try:
        value = json.loads(detail or "{}")
    except (TypeError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def _json_field(value: Any, default):
    if value is None:
        return default
    if isinstance(value, (list, dict)):
        return value
    try:
        return json.loads(value)
    except (TypeError, ValueError):
        return default


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "x"


def page_path(out_dir: str | Path, assignment_id: str, student_id: str) -> Path:
    """Where a student's feedback page for an assignment is written under `out_dir`."""
    return Path(out_dir) / _safe(assignment_id) / f"{_safe(student_id)}.html"


# ------------------------------------------------------------------ what the exercise side tells us


def exercise_views(manifest: Mapping | None, student_id: str, answers: Iterable[Mapping]) -> list[dict]:
    """The page's exercise groups: per exercise its heading data and its answers' rows (with specs).

    Each group: ``index``, ``id``, ``title``, ``chapter``, ``refs`` (textbook references),
    ``ref`` (the notes' variant given, if any), ``question`` (HTML line), ``outcome``,
    ``hint``, ``arm``, ``answers``: [(row, spec or None, answer name)].  Rows no exercise
    claims come last, in a group of their own.
    """
    rows = {a["name"]: a for a in answers}
    groups: list[dict] = []
    claimed: set = set()
    entry = (manifest or {}).get("students", {}).get(student_id) if isinstance(manifest, Mapping) else None
    specs: dict = {}
    if entry is not None and isinstance(manifest, Mapping):  # (an entry is only read from a manifest)
        try:
            from robocourse.assignments.assignment import expected_specs

            specs = expected_specs(manifest, student_id)
        except Exception:  # noqa: BLE001 - an exercise since removed from the catalogue: show the rows alone
            specs = {}
        for item in entry.get("exercises", []):
            group = _describe(item.get("exercise", ""), item.get("seed"), item.get("ref"))
            group["index"] = int(item.get("index", len(groups))) + 1
            group["answers"] = []
            for answer in item.get("answers", []):
                variable = answer.get("variable")
                if variable in rows:
                    group["answers"].append((rows[variable], specs.get(variable), answer.get("answer", variable)))
                    claimed.add(variable)
            groups.append(group)
    else:  # practice, or an older gradebook: group by the exercise each row names
        order: dict = {}
        for a in answers:
            exercise = a.get("exercise") or ""
            if not exercise:
                continue
            if exercise not in order:
                order[exercise] = _describe(exercise, None, None)
                order[exercise]["index"] = len(order)
                order[exercise]["answers"] = []
                groups.append(order[exercise])
            order[exercise]["answers"].append((a, None, a["name"]))
            claimed.add(a["name"])
    rest = [(a, None, a["name"]) for a in answers if a["name"] not in claimed]
    if rest:
        groups.append(
            {
                "index": len(groups) + 1,
                "id": "",
                "title": "Other answers",
                "chapter": None,
                "refs": [],
                "ref": None,
                "question": "",
                "outcome": "",
                "hint": "",
                "arm": None,
                "answers": rest,
            }
        )
    return groups


def _describe(exercise_id: str, seed: Any, ref: Any) -> dict:
    from robocourse.exercises import catalogue
    from robocourse.exercises.formatting import question_line

    out = {
        "id": exercise_id,
        "title": exercise_id or "Exercise",
        "chapter": None,
        "refs": [],
        "ref": ref,
        "question": "",
        "outcome": "",
        "hint": "",
        "arm": None,
    }
    try:
        found, _ = catalogue.find(exercise_id)
        exercise = found.load()
    except Exception:  # noqa: BLE001 - unknown to this version of the catalogue
        return out
    out.update(
        title=exercise.title,
        chapter=exercise.chapter,
        refs=list(found.refs),
        outcome=exercise.outcome,
        hint=exercise.hint or "",
    )
    try:
        variant = exercise.variant(ref=ref) if ref else exercise.variant(seed) if seed is not None else None
    except Exception:  # noqa: BLE001
        variant = None
    if variant is not None:
        # A question or an arm that cannot be built leaves the heading without it, never a failed page.
        with contextlib.suppress(Exception):
            out["question"] = question_line(variant.question())
        arm = getattr(exercise, "arm", None)
        if callable(arm):
            with contextlib.suppress(Exception):
                out["arm"] = arm(variant.params)
    return out


# ------------------------------------------------------------------ one answer


def _verdict(row: Mapping, detail: Mapping) -> tuple[str, str]:
    """(css class, badge text); the symbol carries the verdict as well as the colour."""
    score, top = float(row["score"]), float(row["max_score"])
    if str(row.get("feedback") or "").startswith("not graded:") and "student" not in detail:
        return "none", "○ not graded (see above)"  # the notebook did not run: nothing was read
    if row.get("mistake") == "unanswered":
        return "none", "○ not answered"
    carried = bool(detail.get("carried_from")) or _carried(row)
    if top > 0 and score >= top - 1e-9:
        return ("ok", "✓ full credit, carried forward") if carried else ("ok", "✓ correct")
    if carried and score > 0:
        return "part", "◐ credit carried forward"
    if score > 0:
        return "part", "◐ partly right"
    return "bad", "✗ not yet right"


def _carried(row: Mapping) -> bool:
    return "given your" in str(row.get("feedback") or "") or "carried forward" in str(row.get("feedback") or "")


def _decoded(value: Any) -> Any:
    from robocourse.exercises import kinds

    try:
        decoded = kinds.decode(value)
    except Exception:  # noqa: BLE001 - shown as what it is below
        return None
    return None if decoded is kinds.UNANSWERED else decoded


def _value_block(value: Any, kind: str, spec, unit: str | None) -> str:
    """The student's (decoded) value or a reference, as HTML: numbers, tables, long series folded."""
    from robocourse.exercises.formatting import value_html

    if value is None:
        return "<span class='sub'>(no value)</span>"
    if isinstance(value, str):
        return f"<code>{e(value[:300])}</code>"
    size = len(json.dumps(value, default=str)) if isinstance(value, list) else 1
    known = _kind(kind)
    shown = known.value_html(value, spec.options) if known is not None and spec is not None else None
    if shown is not None:
        return shown
    body = value_html(value, unit)
    if size > 600:
        count = len(value)
        return f"<details><summary>show all {count} rows</summary>{body}</details>"
    return body


def _reference_block(spec, detail: Mapping, unit: str | None) -> str:
    from robocourse.exercises.formatting import value_html

    reference = spec.reference if spec is not None else detail.get("reference")
    if reference is None:
        return ""
    kind = _kind(spec.kind if spec is not None else str(detail.get("kind") or ""))
    if kind is not None:
        try:
            shown = kind.reference_html(reference, spec.options if spec is not None else {})
        except Exception:  # noqa: BLE001 - a reference sympy cannot print: show its text
            shown = f"<code>{e(str(reference)[:500])}</code>"
        if shown is not None:
            return shown
    if isinstance(reference, str):
        return f"<code>{e(reference[:500])}</code>"
    body = value_html(reference, unit)
    return (
        f"<details><summary>show the expected values</summary>{body}</details>"
        if len(json.dumps(reference)) > 600
        else body
    )


def _kind(name: str):
    """The answer kind called `name`, or None (a row recorded under a kind no longer known)."""
    from robocourse.exercises import kinds

    return kinds.KINDS.get(name)


def _shows_unit(kind: str) -> bool:
    return _kind(kind) is not None and _kind(kind).shows_unit


def _answer_html(row: Mapping, spec, answer_name: str, group: dict, show_reference: bool) -> str:
    from robocourse.exercises.answer_figures import answer_pictures
    from robocourse.exercises.formatting import advice, mistake_label

    detail = load_detail(row.get("detail"))
    kind = spec.kind if spec is not None else str(detail.get("kind") or "")
    if not kind and isinstance(detail.get("series"), Mapping):
        kind = "trajectory"  # a row recorded before answer kinds were kept
    options = dict(spec.options) if spec is not None else {}
    unit = options.get("unit") if _shows_unit(kind) else None
    css, badge = _verdict(row, detail)
    out = [
        f"<div class='answer {css}'><div class='ahead'><code>{e(row['name'])}</code>"
        f"<span class='badge'>{e(badge)}</span>"
        f"<span class='pts'>{format_points(row['score'])} / {format_points(row['max_score'])} points</span>"
    ]
    if row.get("overridden"):
        out.append("<span class='sub'>(automatic score: this exercise's points were set by the instructor)</span>")
    out.append("</div><dl>")
    if spec is not None and spec.describe:
        out.append(f"<dt>asked for:</dt><dd>{e(spec.describe)}</dd>")
    student = _decoded(detail["student"]) if "student" in detail else None
    if "student" in detail and row.get("mistake") != "unanswered":
        out.append(f"<dt>your answer:</dt><dd>{_value_block(student, kind, spec, unit)}</dd>")
    feedback = str(row.get("feedback") or "")
    note = str(detail.get("note") or detail.get("reassigned") or "")
    if note and feedback.endswith(f"; {note}"):
        feedback = feedback[: -len(note) - 2]  # said on its own line below
    if badge.startswith("○ not graded"):
        pass  # the status note at the top says why; nothing here is the answer's fault
    elif row.get("mistake") == "unanswered":
        out.append(f"<dt>what to do:</dt><dd>{e(advice('unanswered'))}</dd>")
    elif badge.endswith("carried forward"):  # right for the student's own earlier answers
        earlier = ", ".join(str(v) for v in detail.get("carried_from") or [])
        out.append(
            f"<dt>how it was read:</dt><dd>{e(feedback)}"
            + (f" (read with your <code>{e(earlier)}</code>)" if earlier else "")
            + "</dd>"
        )
    elif css != "ok":
        mistake = row.get("mistake")
        if mistake and mistake != "unanswered":
            out.append(
                f"<dt>what is wrong:</dt><dd><b>{e(mistake_label(mistake))}</b>"
                f"{': ' + e(feedback) if feedback else ''}</dd>"
            )
        elif feedback:
            out.append(f"<dt>what is wrong:</dt><dd>{e(feedback)}</dd>")
        todo = advice(mistake)
        if todo:
            out.append(f"<dt>what to do:</dt><dd>{e(todo)}</dd>")
        elif group.get("hint") and mistake != "unanswered" and not group.get("hint_shown"):
            out.append(f"<dt>hint:</dt><dd>{e(group['hint'])}</dd>")
            group["hint_shown"] = True  # once per exercise
    elif feedback and feedback != "correct":
        out.append(f"<dt>note:</dt><dd>{e(feedback)}</dd>")
    if note:  # the name was reassigned after its answer cell
        out.append(f"<dt>note:</dt><dd>{e(note)}</dd>")
    if show_reference:
        ref = _reference_block(spec, detail, unit)
        if ref:
            out.append(f"<dt>reference:</dt><dd>{ref}</dd>")
    out.append("</dl>")
    if kind:
        reference = (spec.reference if spec is not None else detail.get("reference")) if show_reference else None
        for picture in answer_pictures(
            kind,
            student,
            reference,
            options,
            reveal=show_reference and reference is not None,
            arm=group.get("arm"),
            detail=detail,
            name=row["name"],
        ):
            out.append(f"<figure>{picture.svg}<figcaption>{e(picture.alt)}</figcaption></figure>")
    out.append("</div>")
    return "".join(out)


# ------------------------------------------------------------------ the page


def _ref_text(ref: str) -> str:
    """A textbook reference as the notes print it: ``tutorial-2.1`` -> ``Tutorial 2.1``."""
    head, _, rest = str(ref).partition("-")
    return f"{head.capitalize()} {rest.replace('-', ' ')}".strip()


def _ref_list(refs: list) -> str:
    texts = [_ref_text(r) for r in refs]
    return texts[0] if len(texts) == 1 else ", ".join(texts[:-1]) + " and " + texts[-1]


def raised_cells(result: Mapping) -> list[Mapping]:
    """The cells that raised: the record's ``cell_errors`` (numbered as the grader numbers cells), else the
    errors of its cell timing (a record written before that column)."""
    cells = _json_field(result.get("cell_errors"), None) or _json_field(result.get("raised_cells"), None)
    if cells is None:
        cells = []
        for timing in _json_field(result.get("cell_timing"), []):
            error = timing.get("error") if isinstance(timing, Mapping) else None
            if isinstance(error, Mapping):
                message = str(error.get("evalue") or "").strip().splitlines()
                cells.append(
                    {
                        "cell": int(timing.get("index", 0)) + 1,
                        "ename": error.get("ename") or "an error",
                        "message": message[0][:200] if message else "",
                    }
                )
    return [c for c in cells if isinstance(c, Mapping)] if isinstance(cells, list) else []


def raised_cell_text(cell: Mapping) -> str:
    number = cell.get("cell", cell.get("index", cell.get("cell_index", "?")))
    kind = cell.get("ename") or cell.get("type") or cell.get("exception") or "an error"
    message = cell.get("message") or cell.get("evalue") or ""
    return f"cell {number} raised {kind}" + (f": {message}" if message else "")


def _late_html(result: Mapping) -> str:
    """The late note (`Gradebook.results`' ``late``: days, penalty, accepted, note), '' when on time."""
    late = _json_field(result.get("late"), None)
    if not isinstance(late, Mapping) or not late.get("note"):
        return ""
    css = "note bad" if late.get("accepted") is False else "note"
    return f"<p class='{css}'><b>Late:</b> {e(str(late['note']))}.</p>"


def _overrides_of(result: Mapping) -> dict:
    """Exercise id -> its `exercise_scores` entry, for the exercises the instructor set by hand."""
    return {
        entry.get("exercise"): entry
        for entry in result.get("exercise_scores") or []
        if isinstance(entry, Mapping) and entry.get("overridden")
    }


def _override_html(entry: Mapping) -> str:
    override = entry.get("override") or {}
    note = str(override.get("note") or "")
    by = str(override.get("set_by") or "")
    when = when_text(override.get("set_at")) if override.get("set_at") else ""
    who = f" ({e(by)})" if by else ""
    return (
        f"<p class='note info'><b>Points set by the instructor{who}:</b> {format_points(entry['points'])} / "
        f"{format_points(entry['max_score'])} (the automatic score was {format_points(entry['auto'])})"
        f"{' on ' + e(when) if when else ''}{': ' + e(note) if note else ''}</p>"
    )


def render_page(
    result: dict, student: dict, assignment: dict, *, manifest: Mapping | None = None, attempts: list | None = None
) -> str:
    """The HTML feedback page for one counted attempt (a row of `Gradebook.final_results`).

    `manifest` (the assignment's, as kept in the gradebook) gives each exercise's heading,
    the expected values and the pictures; `attempts` the student's recorded attempts, oldest
    first, for the line saying which one counts.
    """
    show_reference = assignment.get("reveal", "none") == "reference"  # the gradebook column (not the check's reveal)
    parts = _page_head(result, student, assignment, attempts)
    parts += _status_notes(result)
    groups = exercise_views(manifest, student["id"], result["answers"])
    overridden = _overrides_of(result)
    points = [_group_points(g, overridden) for g in groups]
    if groups and len(groups) > 1:
        parts.append("<nav aria-label='exercises'><ol>")
        for g, (got, of) in zip(groups, points):
            parts.append(
                f"<li><a href='#ex-{g['index']}'>{e(g['title'])}</a> "
                f"<span class='pts'>{format_points(got)} / {format_points(of)}</span></li>"
            )
        parts.append("</ol></nav>")
    for g, (got, of) in zip(groups, points):
        parts += _exercise_section(g, got, of, overridden.get(g.get("id")), show_reference)
    if not result["answers"]:
        parts.append("<p class='sub'>No answers were read from this submission.</p>")
    parts.append(
        f"<footer>Generated by robocourse on {e(when_text(time.time()))}. "
        f"Numbers are shown to 6 significant digits.</footer></body></html>"
    )
    return "\n".join(parts)


def _page_head(result: dict, student: dict, assignment: dict, attempts: list | None) -> list[str]:
    """The document head, the header (who, which attempt, when) and the total score with its bar."""
    title = assignment.get("title") or assignment["id"]
    who = student.get("name") or student["id"]
    score, top = float(result["score"]), float(result["max_score"])
    share = max(0.0, min(1.0, score / top)) if top > 0 else 0.0
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>{e(title)}: feedback for {e(who)}</title><style>{PAGE_CSS}</style></head><body>",
        f"<header><h1>{e(title)}</h1>",
        f"<p class='sub'>Feedback for <b>{e(who)}</b> ({e(student['id'])})",
    ]
    which = f"attempt {result['attempt']}"
    if attempts and len(attempts) > 1:
        which += f" of {len(attempts)} (the {'best' if result.get('policy') == 'best' else 'latest'} counts)"
    stamp = when_text(result.get("submitted_at"))
    parts.append(f" &middot; {e(which)}" + (f" &middot; submitted {e(stamp)}" if stamp else "") + "</p></header>")
    auto = result.get("auto_score")
    changed = auto is not None and abs(float(auto) - score) > 1e-9
    parts.append(
        f"<div class='total' role='group' aria-label='total score'><span>Score <b>{format_points(score)}</b>"
        f" / {format_points(top)} points</span><span class='bar' aria-hidden='true'>"
        f"<span style='width:{share * 100:.0f}%'></span></span>"
        + (f"<span class='sub'>automatic score {format_points(auto)}; see the notes below</span>" if changed else "")
        + "</div>"
    )
    return parts


def _status_notes(result: dict) -> list[str]:
    """Notes above the exercises: a status other than graded, lateness, the cells that raised."""
    parts = []
    status = result["status"]
    if status != "graded":
        css = "note" if status == "tampered" else "note bad"
        said = _STATUS_TEXT.get(status)
        parts.append(
            f"<p class='{css}'><b>{e(said + f' ({status})' if said else status)}</b>"
            f"{'<br>' + e(result['reason']) if result.get('reason') else ''}</p>"
        )
    late = _late_html(result)
    if late:
        parts.append(late)
    raised = raised_cells(result)
    if raised:
        parts.append(
            "<div class='note'><b>Cells that raised an error</b> (the answers after them were still "
            "graded):<ul>" + "".join(f"<li>{e(raised_cell_text(c))}</li>" for c in raised) + "</ul></div>"
        )
    return parts


def _group_points(g: dict, overridden: Mapping) -> tuple[float, float]:
    """An exercise's points and its maximum; the instructor's points where they overrode it."""
    got = sum(float(r["score"]) for r, _, _ in g["answers"])
    of = sum(float(r["max_score"]) for r, _, _ in g["answers"])
    entry = overridden.get(g.get("id"))
    return (float(entry["points"]) if entry else got), of


def _exercise_section(g: dict, got: float, of: float, override: dict | None, show_reference: bool) -> list[str]:
    """One exercise: heading and points, where it is from in the notes, the question, the override, each answer."""
    parts = [
        f"<section class='exercise' id='ex-{g['index']}'><div class='exhead'>"
        f"<h2>{g['index']}. {e(g['title'])}</h2>"
        f"<span class='pts'>{format_points(got)} / {format_points(of)} points</span></div>"
    ]
    meta = []
    if g.get("chapter") is not None:
        meta.append(f"chapter {g['chapter']}")
    if g.get("ref"):
        meta.append(f"the notes' {_ref_text(g['ref'])}")
    elif g.get("refs"):
        meta.append("like the notes' " + _ref_list(g["refs"][:3]))
    if g.get("id"):
        meta.append(f"exercise <code>{e(g['id'])}</code>")
    if meta:
        shown = (m if m.startswith("exercise") else e(m) for m in meta)
        parts.append(f"<p class='meta'>{' &middot; '.join(shown)}</p>")
    if g.get("question"):
        parts.append(f"<p class='question'>{g['question']}</p>")
    if override is not None:
        parts.append(_override_html(override))
    for row, spec, answer_name in g["answers"]:
        parts.append(_answer_html(row, spec, answer_name, g, show_reference))
    parts.append("</section>")
    return parts


def write_feedback(
    gb: Gradebook,
    out_dir: str | Path,
    *,
    assignment_id: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Path]:
    """Write `<assignment>/<student>.html` for every counted attempt; return the paths written.

    `progress(done, total)` is called after each page (pictures take a moment each).
    """
    students = {s["id"]: s for s in gb.students()}
    assignments = {a["id"]: a for a in gb.assignments()}
    manifests: dict = {}
    written = []
    results = gb.final_results(assignment_id)
    for result in results:
        student = students.get(result["student_id"], {"id": result["student_id"], "name": ""})
        assignment = assignments[result["assignment_id"]]
        if assignment["id"] not in manifests:
            getter = getattr(gb, "manifest", None)
            manifests[assignment["id"]] = getter(assignment["id"]) if getter else None
        attempts = gb.submissions(student_id=student["id"], assignment_id=assignment["id"])
        path = page_path(out_dir, assignment["id"], student["id"])
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(
            render_page(result, student, assignment, manifest=manifests[assignment["id"]], attempts=attempts),
            encoding="utf-8",
        )
        written.append(path)
        if progress is not None:
            progress(len(written), len(results))
    return written
