"""The instructor's report: the whole class at a glance, as one static HTML file opened from disk.

``write_report(gradebook, out_dir)`` writes ``report.html`` (and every student's feedback
page under ``feedback/``, which the report links to).  Per assignment it shows:

- how the class did: the score histogram, each exercise's mean and spread, and per
  exercise the share of students with each named mistake (what to address in the next
  lecture);
- what needs the instructor: submissions flagged ``tampered``, ``unidentified`` or
  ``refused-link``, timeouts and other stopped runs, sandbox and grader errors, and
  cells that raised, each linked to the file and to the student's feedback page;
- per student: every attempt with its time, status and score, overrides, late days;
- copying evidence that only per-student variants make possible: an answer that is
  wrong for the student's own variant but right (within the exercise's own comparison
  and tolerance) for another student's variant, and identical wrong answers handed in
  by several students.  It is evidence to look at, never a verdict: a shared study
  group, a worked example on the board or a common slip explain many matches.

Each student's variant is recomputed from the assignment's manifest kept in the
gradebook (exercise ids and seeds; `assignments.assignment.expected_specs`), and answers
are compared with `AnswerSpec.compare` alone: the grader knows no robotics.  Plots are
inline SVG (matplotlib), each with alt text; the page loads nothing from the network.
"""

from __future__ import annotations

import dataclasses
import html
import itertools
import json
import math
import statistics
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from robocourse.errors import UserError
from robocourse.points import format_points

from .feedback import PAGE_CSS, load_detail, page_path, when_text, write_feedback
from .gradebook import Gradebook
from .status import Status

__all__ = ["write_report", "build_report", "copying_evidence", "ReportError", "ATTENTION_STATUSES"]

e = html.escape

# Statuses the instructor should look at (every status other than a plain "graded" is one).
ATTENTION_STATUSES = {str(s): s.instructor for s in Status if s not in (Status.GRADED, Status.CHECKED)}

REPORT_CSS = (
    PAGE_CSS
    + """
body{max-width:72rem}
section.assignment{margin:2rem 0}
.cards{display:flex;flex-wrap:wrap;gap:.8rem;margin:.8rem 0}
.card{border:1px solid var(--line);border-radius:.5rem;padding:.5rem .9rem;min-width:9rem}
.card b{display:block;font-size:1.3rem}
.evidence{border-left:4px solid #d4a72c;padding-left:.8rem}
.flag{font-weight:600}
"""
)


class ReportError(UserError, ValueError):
    """The report cannot be written (an unknown assignment, an unwritable folder)."""


# ------------------------------------------------------------------ statistics


def _exercise_order(manifest: Mapping | None, rows: list) -> list[str]:
    order: list[str] = []
    if manifest:
        for item in manifest.get("assignment", {}).get("exercises", []):
            ex = item.get("ref") or item.get("id")
            if ex and ex not in order:
                order.append(ex)
        if manifest.get("students"):
            first = next(iter(manifest["students"].values()))
            order = [e_["exercise"] for e_ in first.get("exercises", [])] or order
    for r in rows:
        for a in r["answers"]:
            if a.get("exercise") and a["exercise"] not in order:
                order.append(a["exercise"])
    return order


def _exercise_points(row: Mapping) -> dict:
    """Exercise -> (points that count, maximum) for one attempt (overrides applied where set)."""
    per = {}
    for entry in row.get("exercise_scores") or []:
        per[entry["exercise"]] = (float(entry["points"]), float(entry["max_score"]))
    if not per:
        for a in row["answers"]:
            got, top = per.get(a.get("exercise") or a["name"], (0.0, 0.0))
            per[a.get("exercise") or a["name"]] = (got + float(a["score"]), top + float(a["max_score"]))
    return per


def _titles(exercises: Iterable[str]) -> dict:
    from robocourse.exercises import catalogue

    out = {}
    for ex in exercises:
        try:
            out[ex] = catalogue.find(ex)[0].title
        except Exception:  # noqa: BLE001 - an exercise this version does not know
            out[ex] = ex
    return out


# ------------------------------------------------------------------ plots


def _svg(fig, alt: str) -> str:
    from robocourse.exercises.answer_figures import figure_svg as to_svg

    return f"<figure>{to_svg(fig, alt).svg}<figcaption>{e(alt)}</figcaption></figure>"


def _histogram(scores: list[float], top: float, title: str) -> str:
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    fig = Figure(figsize=(6.4, 2.8), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    top = top if top > 0 else max(scores, default=1.0) or 1.0
    bins = min(10, max(4, math.ceil(top))) if top <= 20 else 10
    edges = [top * i / bins for i in range(bins + 1)]
    counts = [0] * bins
    for s in scores:
        index = min(bins - 1, max(0, int(s / top * bins))) if top > 0 else 0
        counts[index] += 1
    centres = [(a + b) / 2 for a, b in itertools.pairwise(edges)]
    ax.bar(centres, counts, width=top / bins * 0.92, color="#54aeff", edgecolor="#0550ae", hatch="//", linewidth=1.0)
    for x, c in zip(centres, counts):
        if c:
            ax.text(x, c, str(c), ha="center", va="bottom", fontsize=8)
    ax.set_xlim(0, top)
    ax.set_xlabel(f"score (points out of {format_points(top)})")
    ax.set_ylabel("students")
    locator = ax.yaxis.get_major_locator()
    assert isinstance(locator, MaxNLocator)  # a new axes' AutoLocator, which takes integer=
    locator.set_params(integer=True)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    parts = [f"{c} between {format_points(a)} and {format_points(b)}" for a, b, c in zip(edges, edges[1:], counts) if c]
    alt = (
        f"Histogram of the {len(scores)} counted scores out of {format_points(top)} points: "
        + "; ".join(parts)
        + (f". Median {format_points(statistics.median(scores))}." if scores else ".")
    )
    return _svg(fig, alt)


def _spread(stats: list[dict]) -> str:
    """Per exercise: every student's share of its points as a dot, the mean as a diamond, the IQR as a box."""
    from matplotlib.figure import Figure

    shown = [s for s in stats if s["fractions"]]
    if not shown:
        return ""
    fig = Figure(figsize=(7.2, 0.9 + 0.55 * len(shown)), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    for y, s in enumerate(reversed(shown)):
        values = s["fractions"]
        ordered = sorted(values)
        q1, q3 = _quantile(ordered, 0.25), _quantile(ordered, 0.75)
        ax.add_patch(
            __import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
                (q1 * 100, y - 0.22),
                max((q3 - q1) * 100, 0.6),
                0.44,
                facecolor="#ddf4ff",
                edgecolor="#0550ae",
                hatch="..",
                linewidth=1,
            )
        )
        jitter = [((i * 0.618) % 1 - 0.5) * 0.3 for i in range(len(values))]
        ax.plot(
            [v * 100 for v in values],
            [y + j for j in jitter],
            linestyle="none",
            marker="o",
            ms=4,
            color="#57606a",
            alpha=0.8,
            label="one student" if y == 0 else None,
        )
        ax.plot(
            [s["mean"] * 100],
            [y],
            linestyle="none",
            marker="D",
            ms=8,
            color="#cf222e",
            markeredgecolor="white",
            label="mean" if y == 0 else None,
        )
    ax.set_yticks(range(len(shown)), [s["label"] for s in reversed(shown)], fontsize=8)
    ax.set_xlim(-3, 103)
    ax.set_ylim(-0.6, len(shown) - 0.4)
    ax.set_xlabel("share of the exercise's points [%]")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right", framealpha=0.85)
    fig.tight_layout()
    alt = (
        "Per exercise, each student's share of its points (dots), the middle half (dotted box) and the mean "
        "(diamond): "
        + "; ".join(
            f"{s['label']}: mean {s['mean'] * 100:.0f}%, spread (standard deviation) "
            f"{s['sd'] * 100:.0f} points of percentage"
            for s in shown
        )
        + "."
    )
    return _svg(fig, alt)


def _mistake_bars(rows: list[tuple[str, float]]) -> str:
    from matplotlib.figure import Figure

    if not rows:
        return ""
    rows = rows[:12]
    fig = Figure(figsize=(7.2, 0.8 + 0.4 * len(rows)), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    labels = [label for label, _ in rows][::-1]
    shares = [share * 100 for _, share in rows][::-1]
    ax.barh(range(len(rows)), shares, color="#ffebe9", edgecolor="#cf222e", hatch="xx", linewidth=1)
    for y, v in enumerate(shares):
        ax.text(v + 1, y, f"{v:.0f}%", va="center", fontsize=8)
    ax.set_yticks(range(len(rows)), labels, fontsize=8)
    ax.set_xlim(0, 110)
    ax.set_xlabel("share of the students who handed in this exercise [%]")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    alt = (
        "The most common named mistakes, as the share of students: "
        + "; ".join(f"{label}: {share * 100:.0f}%" for label, share in rows)
        + "."
    )
    return _svg(fig, alt)


def _short(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1].rstrip() + "…"


def _quantile(ordered: list[float], q: float) -> float:
    if not ordered:
        return 0.0
    position = q * (len(ordered) - 1)
    low = math.floor(position)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (position - low)


# ------------------------------------------------------------------ copying evidence


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _variant_map(manifest: Mapping) -> dict:
    """Student -> {(exercise id, answer name): (variable, AnswerSpec, variant identity)}."""
    from robocourse.assignments.assignment import expected_specs

    out = {}
    for sid, entry in manifest.get("students", {}).items():
        try:
            specs = expected_specs(manifest, sid)
        except Exception:  # noqa: BLE001 - an exercise this version cannot rebuild: skip the student
            continue
        mine = {}
        for item in entry.get("exercises", []):
            identity = (item.get("exercise"), item.get("seed"), item.get("ref"))
            for answer in item.get("answers", []):
                spec = specs.get(answer["variable"])
                if spec is not None:
                    mine[(item["exercise"], answer["answer"])] = (answer["variable"], spec, identity)
        out[sid] = mine
    return out


# Mistake names that say how an answer is malformed, not which slip produced it: such an answer
# may still be another variant's right answer, so it is compared.
_UNEXPLAINED = {"unreadable", "shape", "wrong-type", "too-large", "not-finite", "wrong-solution", "incomplete-set"}


def copying_evidence(gb: Gradebook, assignment_id: str) -> dict:
    """What only per-student variants reveal, for the counted attempts of one assignment.

    ``other_variant``: [{student, other, exercise, answer, variable}] for an answer that is
    not right for the student's own variant but is right, by that answer's own comparison
    and tolerance, for the other student's variant (an answer showing a named mistake of its
    own variant is explained by it and not compared: ``explained`` counts them).  ``identical_wrong``: [{exercise,
    answer, students, same_variant, mistake}] for a wrong answer handed in, value for value,
    by several students.  ``available``: False (with ``why``) when the gradebook keeps no
    manifest or no answer values to compare.
    """
    manifest = gb.manifest(assignment_id) if hasattr(gb, "manifest") else None
    rows = gb.final_results(assignment_id)
    out: dict = {
        "available": True,
        "why": "",
        "other_variant": [],
        "identical_wrong": [],
        "compared": 0,
        "explained": 0,
    }
    if not manifest:
        out.update(
            available=False,
            why="the gradebook keeps no manifest for this assignment (it was graded by an "
            "older robocourse, or without --assignment): grade it again to compare",
        )
        return out
    variants = _variant_map(manifest)
    names, holders = _answer_names_and_holders(variants)
    shared: dict = {}
    any_value = False
    for row in rows:
        sid = row["student_id"]
        mine = variants.get(sid)
        if not mine or row["status"] not in ("graded", "tampered"):
            continue
        for a in row["answers"]:
            detail = load_detail(a.get("detail"))
            if "student" not in detail or a.get("mistake") == "unanswered":
                continue
            any_value = True
            key = names.get((sid, a["name"]))
            if key is None:
                continue
            if float(a["score"]) >= float(a["max_score"]) - 1e-9:
                continue  # right for the student's own variant
            _, own, identity = mine[key]
            value = detail["student"]
            shared.setdefault((key, _canonical(value)), []).append((sid, identity, a.get("mistake")))
            if a.get("mistake") and a["mistake"] not in _UNEXPLAINED:
                out["explained"] += 1  # a named mistake on its own variant explains the answer
                continue
            _compare_with_other_variants(out, sid, a["name"], key, own, value, holders.get(key, {}))
    out["identical_wrong"] = _identical_wrong(shared)
    if not any_value and rows:
        out.update(
            available=False,
            why="the gradebook keeps no answer values for this assignment (graded by an "
            "older robocourse): grade it again to compare",
        )
    out["identical_wrong"].sort(key=lambda g: (g["same_variant"], -len(g["students"]), g["exercise"]))
    return out


def _answer_names_and_holders(variants: Mapping) -> tuple[dict, dict]:
    """(student, variable) -> (exercise, answer); and per answer, each distinct reference with who holds it.

    Variants drawn from a small set of params share references, and one comparison serves them all.
    """
    names = {}
    for sid, mine in variants.items():
        for key, (variable, _, _) in mine.items():
            names[(sid, variable)] = key
    holders: dict = {}
    for sid, mine in variants.items():
        for key, (_, spec, _) in mine.items():
            holders.setdefault(key, {}).setdefault(_canonical(spec.reference), (spec, []))[1].append(sid)
    return names, holders


def _compare_with_other_variants(out: dict, sid: str, variable: str, key: tuple, own, value, holders: Mapping) -> None:
    """Adds to ``other_variant`` each other student whose variant `value` is right for, by `own`'s comparison."""
    own_reference = _canonical(own.reference)
    for reference, (spec, who) in holders.items():
        if reference == own_reference:
            continue  # the same variant: a match says nothing
        out["compared"] += 1
        probe = dataclasses.replace(own, reference=spec.reference, wrong_answers=())
        if probe.compare(value).correct:
            for other in who:
                if other != sid:
                    out["other_variant"].append(
                        {"student": sid, "other": other, "exercise": key[0], "answer": key[1], "variable": variable}
                    )


def _identical_wrong(shared: Mapping) -> list[dict]:
    """The wrong values handed in by two students or more, per answer, with whether they share a variant."""
    found = []
    for (key, _), group in shared.items():
        students = sorted({sid for sid, _, _ in group})
        if len(students) < 2:
            continue
        identities = {json.dumps(identity) for _, identity, _ in group}
        mistakes = sorted({m for _, _, m in group if m})
        found.append(
            {
                "exercise": key[0],
                "answer": key[1],
                "students": students,
                "same_variant": len(identities) == 1,
                "mistake": ", ".join(mistakes),
            }
        )
    return found


# ------------------------------------------------------------------ the page


def _raised(row: Mapping) -> list[Mapping]:
    from .feedback import raised_cells

    return raised_cells(row)


def _student_link(sid: str, aid: str, feedback_root: str) -> str:
    return f"<a href='{e(feedback_root)}/{e(page_path('', aid, sid).as_posix())}'>feedback page</a>"


def _file_link(path: str) -> str:
    try:
        uri = Path(path).resolve().as_uri()
    except (ValueError, OSError):
        return e(path)
    return f"<a href='{e(uri)}'><code>{e(Path(path).name)}</code></a>"


@dataclasses.dataclass
class _Section:
    """What each part of one assignment's section of the report reads."""

    gb: Gradebook
    assignment: Mapping
    students: Mapping
    feedback_root: str
    attempts: list  # every recorded attempt
    counted: list  # the attempt that counts, per student
    manifest: Mapping | None
    top: float  # the assignment's points
    order: list[str]  # exercise ids, in the assignment's order
    titles: dict

    @property
    def aid(self) -> str:
        return self.assignment["id"]

    @property
    def ran(self) -> list:
        """The counted attempts whose notebook ran."""
        return [r for r in self.counted if r["status"] in ("graded", "tampered")]

    @property
    def number(self) -> dict:
        """Exercise id -> its number in the assignment."""
        return {ex: i + 1 for i, ex in enumerate(self.order)}


def _assignment_section(gb: Gradebook, assignment: Mapping, students: Mapping, feedback_root: str) -> str:
    aid = assignment["id"]
    attempts = gb.results(aid)
    counted = [r for r in attempts if r.get("counted")]
    manifest = gb.manifest(aid) if hasattr(gb, "manifest") else None
    order = _exercise_order(manifest, counted)
    ctx = _Section(
        gb,
        assignment,
        students,
        feedback_root,
        attempts,
        counted,
        manifest,
        top=float(assignment.get("max_score") or max((r["max_score"] for r in counted), default=0.0)),
        order=order,
        titles=_titles(order),
    )
    parts = [
        f"<section class='assignment' id='a-{e(aid)}'><h2>{e(assignment.get('title') or aid)} "
        f"<small class='sub'>({e(aid)})</small></h2>"
    ]
    parts += _summary_cards(ctx)
    stats, mistakes = _exercise_stats(ctx)
    parts += _how_the_class_did(ctx, stats)
    parts += _what_the_class_got_wrong(ctx, stats, mistakes)
    parts += _needs_attention(ctx)
    parts += _students_table(ctx)
    parts += _copying_section(ctx)
    parts.append("</div></section>")
    return "".join(parts)


def _summary_cards(ctx: _Section) -> list[str]:
    """Handed in, median and mean score, how many need a look, the due time."""
    counted, top = ctx.counted, ctx.top
    scores = [float(r["score"]) for r in counted]
    due = when_text(ctx.assignment.get("due")) if ctx.assignment.get("due") else ""
    roster = len((ctx.manifest or {}).get("students", {})) or len(ctx.students)
    looks = sum(1 for r in ctx.attempts if r["status"] != "graded" or _raised(r)) + len(ctx.gb.unidentified(ctx.aid))
    cards = [
        ("students handed in", f"{len(counted)} of {roster}"),
        ("median score", f"{format_points(statistics.median(scores)) if scores else '-'} / {format_points(top)}"),
        ("mean score", f"{format_points(statistics.fmean(scores)) if scores else '-'}"),
        ("need a look", str(looks)),
    ]
    if due:
        cards.append(("due", due))
    return [
        "<div class='cards'>"
        + "".join(f"<div class='card'><span class='sub'>{e(k)}</span><b>{e(v)}</b></div>" for k, v in cards)
        + "</div>"
    ]


def _exercise_stats(ctx: _Section) -> tuple[list[dict], dict]:
    """Per exercise, the spread of the class's points; and exercise -> mistake -> the students who made it."""
    ran, titles = ctx.ran, ctx.titles
    stats: list[dict] = []
    mistakes: dict = {}
    for ex in ctx.order:
        fractions, got = [], []
        for r in ran:
            per = _exercise_points(r)
            if ex in per and per[ex][1] > 0:
                fractions.append(per[ex][0] / per[ex][1])
                got.append(per[ex][0])
        handed = [r for r in ran if any(a.get("exercise") == ex for a in r["answers"])]
        for r in handed:
            seen = {a.get("mistake") for a in r["answers"] if a.get("exercise") == ex and a.get("mistake")}
            for m in seen:
                mistakes.setdefault(ex, {}).setdefault(m, []).append(r["student_id"])
        maximum = max((_exercise_points(r)[ex][1] for r in ran if ex in _exercise_points(r)), default=0.0)
        stats.append(
            {
                "exercise": ex,
                "label": _short(f"{len(stats) + 1}. {titles.get(ex, ex)}", 36),
                "fractions": fractions,
                "mean": statistics.fmean(fractions) if fractions else 0.0,
                "sd": statistics.pstdev(fractions) if len(fractions) > 1 else 0.0,
                "mean_points": statistics.fmean(got) if got else 0.0,
                "sd_points": statistics.pstdev(got) if len(got) > 1 else 0.0,
                "max": maximum,
                "full": sum(1 for f in fractions if f >= 1 - 1e-9),
                "n": len(handed),
            }
        )
    return stats, mistakes


def _how_the_class_did(ctx: _Section, stats: list[dict]) -> list[str]:
    """The histogram of counted scores, the spread per exercise and its table."""
    titles = ctx.titles
    scores = [float(r["score"]) for r in ctx.counted]
    parts = ["<h3>How the class did</h3>"]
    if scores:
        parts.append(_histogram(scores, ctx.top, "counted scores"))
    parts.append(_spread(stats))
    parts.append(
        "<table class='list'><tr><th>exercise</th><th class='r'>points</th><th class='r'>mean</th>"
        "<th class='r'>spread (sd)</th><th class='r'>full marks</th></tr>"
    )
    for s in stats:
        parts.append(
            f"<tr><td>{e(titles.get(s['exercise'], s['exercise']))} <code>{e(s['exercise'])}</code></td>"
            f"<td class='r'>{format_points(s['max'])}</td><td class='r'>{format_points(s['mean_points'])}</td>"
            f"<td class='r'>{format_points(s['sd_points'])}</td>"
            f"<td class='r'>{s['full']} of {len(s['fractions'])}</td></tr>"
        )
    parts.append("</table>")
    return parts


def _what_the_class_got_wrong(ctx: _Section, stats: list[dict], mistakes: dict) -> list[str]:
    """The named mistakes, most shared first, as bars and a table with who made them."""
    from robocourse.exercises.formatting import mistake_label

    order, titles, number = ctx.order, ctx.titles, ctx.number
    parts = []
    parts.append("<h3>What the class got wrong</h3>")
    flat = []
    for ex in order:
        handed = max(1, next((s["n"] for s in stats if s["exercise"] == ex), 1))
        for m, who in mistakes.get(ex, {}).items():
            flat.append((ex, m, len(set(who)) / handed, sorted(set(who))))
    flat.sort(key=lambda item: -item[2])
    named = [
        (f"{mistake_label(m)} (ex. {number.get(ex, '?')})", share) for ex, m, share, _ in flat if m != "unanswered"
    ]
    if flat:
        parts.append(_mistake_bars(named))
        parts.append(
            "<table class='list'><tr><th>exercise</th><th>mistake</th><th class='r'>share</th><th>students</th></tr>"
        )
        for ex, m, share, who in flat:
            parts.append(
                f"<tr><td>{number.get(ex, '')}. {e(titles.get(ex, ex))}</td><td>{e(mistake_label(m))}</td>"
                f"<td class='r'>{share * 100:.0f}%</td><td>{e(', '.join(who))}</td></tr>"
            )
        parts.append("</table>")
    else:
        parts.append("<p class='sub'>No named mistakes in the counted attempts.</p>")
    return parts


def _needs_attention(ctx: _Section) -> list[str]:
    """Attempts that did not grade, cells that raised, and files graded for no one."""
    gb, aid, attempts, students, feedback_root = ctx.gb, ctx.aid, ctx.attempts, ctx.students, ctx.feedback_root
    parts = []
    parts.append("<h3>Needs your attention</h3>")
    needs = []
    for r in attempts:
        sid = r["student_id"]
        if r["status"] != "graded":
            needs.append((sid, r, r["status"], ATTENTION_STATUSES.get(r["status"], ""), r.get("reason") or ""))
        for cell in _raised(r):
            from .feedback import raised_cell_text

            needs.append((sid, r, "raised", "a cell raised an error", raised_cell_text(cell)))
    for u in gb.unidentified(aid):
        needs.append(
            (
                None,
                {"path": u.get("path", ""), "attempt": "", "submitted_at": u.get("submitted_at")},
                u.get("status", "unidentified"),
                ATTENTION_STATUSES.get(u.get("status", "unidentified"), ""),
                u.get("reason", ""),
            )
        )
    if needs:
        parts.append(
            "<table class='list'><tr><th>student</th><th>attempt</th><th>what</th><th>details</th>"
            "<th>file</th><th>feedback</th></tr>"
        )
        for sid, r, what, meaning, detail in needs:
            who = f"{e(sid)} {e(students.get(sid, {}).get('name', ''))}" if sid else "<i>unknown</i>"
            parts.append(
                f"<tr><td>{who}</td><td>{e(str(r.get('attempt', '')))}</td>"
                f"<td><span class='flag'>{e(what)}</span><br><small>{e(meaning)}</small></td>"
                f"<td>{e(detail[:300])}</td><td>{_file_link(r.get('path', ''))}</td>"
                f"<td>{_student_link(sid, aid, feedback_root) if sid else ''}</td></tr>"
            )
        parts.append("</table>")
    else:
        parts.append("<p class='sub'>Nothing: every submission ran and was graded, and no cell raised.</p>")
    return parts


def _students_table(ctx: _Section) -> list[str]:
    """One row per student of the roster (then any other): their attempts, counted score, overrides, lateness."""
    parts = [
        "<h3>Students</h3><table class='list'><tr><th>student</th><th>attempts (time: score, status)</th>"
        "<th class='r'>counted</th><th>overrides</th><th>late</th><th></th></tr>"
    ]
    by_student: dict = {}
    for r in ctx.attempts:
        by_student.setdefault(r["student_id"], []).append(r)
    roster_ids = list((ctx.manifest or {}).get("students", {})) or sorted(by_student)
    for sid in roster_ids + sorted(set(by_student) - set(roster_ids)):
        parts.append(_student_row(ctx, sid, by_student.get(sid, [])))
    parts.append("</table>")
    return parts


def _student_row(ctx: _Section, sid: str, rows: list) -> str:
    """A student's row of the table: every attempt (the counted one bold), overrides and lateness."""
    titles, top, aid, feedback_root = ctx.titles, ctx.top, ctx.aid, ctx.feedback_root
    name = ctx.students.get(sid, {}).get("name", "")
    tries = (
        "<br>".join(
            f"{'<b>' if r.get('counted') else ''}#{r['attempt']} "
            f"{e(when_text(r.get('submitted_at')) or 'time unknown')}:"
            f" {format_points(r['score'])}, {e(r['status'])}{'</b>' if r.get('counted') else ''}"
            f"{' (counts)' if r.get('counted') and len(rows) > 1 else ''}"
            for r in rows
        )
        or "<span class='sub'>nothing handed in</span>"
    )
    final = next((r for r in rows if r.get("counted")), None)
    overrides = "<br>".join(
        f"{e(titles.get(o['exercise'], o['exercise']))}: {format_points(o['points'])}"
        f"{' (' + e(o['note']) + ')' if o.get('note') else ''}"
        for o in (final or {}).get("overrides", [])
    )
    late = (final or {}).get("late") or {}
    late_text = ""
    if late.get("days"):
        late_text = f"{late['days']} day{'s' if late['days'] != 1 else ''} late, " + (
            f"-{format_points(late['penalty'])} points" if late.get("penalty") else "no points to take off"
        )
    if late and late.get("accepted") is False:
        late_text += " (not accepted)"
    return (
        f"<tr><td>{e(sid)} {e(name)}</td><td>{tries}</td>"
        f"<td class='r'>{format_points(final['score']) + ' / ' + format_points(top) if final else '-'}</td>"
        f"<td>{overrides}</td><td>{e(late_text)}</td>"
        f"<td>{_student_link(sid, aid, feedback_root) if final else ''}</td></tr>"
    )


def _copying_section(ctx: _Section) -> list[str]:
    """The copying evidence: answers that fit another student's variant, identical wrong answers."""
    gb, aid = ctx.gb, ctx.aid
    parts = []
    evidence = copying_evidence(gb, aid)
    parts.append(
        "<h3>Copying evidence to review</h3><div class='evidence'>"
        "<p>Every student has their own variant, so an answer that is right for <i>another</i> "
        "student's numbers and wrong for the student's own is worth a look, as are identical wrong "
        "answers. <b>This is evidence to review, not a verdict</b>: students who studied together, a "
        "worked example from the board or a common slip can explain a match. Talk to the students "
        "before you conclude anything.</p>"
    )
    if not evidence["available"]:
        parts.append(f"<p class='sub'>Not available: {e(evidence['why'])}.</p>")
        return parts
    items = evidence["other_variant"]
    parts.append(f"<h4>Answers that fit another student's variant ({len(items)})</h4>")
    if items:
        parts += _other_variant_table(ctx, items)
    else:
        parts.append(f"<p class='sub'>None found ({evidence['compared']} comparisons with other variants).</p>")
    if evidence["explained"]:
        n = evidence["explained"]
        parts.append(
            f"<p class='sub'>{n} wrong answer{'s' if n != 1 else ''} showing a named mistake of the "
            f"student's own variant {'were' if n != 1 else 'was'} not compared: the mistake explains "
            f"{'them' if n != 1 else 'it'}.</p>"
        )
    groups = evidence["identical_wrong"]
    parts.append(f"<h4>Identical wrong answers ({len(groups)})</h4>")
    if groups:
        parts += _identical_wrong_table(ctx, groups)
    else:
        parts.append("<p class='sub'>None.</p>")
    return parts


def _other_variant_table(ctx: _Section, items: list[dict]) -> list[str]:
    """Pairs of students, most answers first: whose answers are right for whose variant, and which."""
    students, aid, feedback_root, titles, number = ctx.students, ctx.aid, ctx.feedback_root, ctx.titles, ctx.number
    pairs: dict = {}
    for item in items:
        pairs.setdefault((item["student"], item["other"]), []).append(item)
    parts = [
        "<table class='list'><tr><th>student</th><th>answers right for the variant of</th>"
        "<th>which answers</th><th></th></tr>"
    ]
    for (sid, other), found in sorted(pairs.items(), key=lambda kv: -len(kv[1])):
        which = "<br>".join(
            f"<code>{e(i['variable'])}</code> ({number.get(i['exercise'], '?')}. "
            f"{e(titles.get(i['exercise'], i['exercise']))})"
            for i in found
        )
        parts.append(
            f"<tr><td>{e(sid)} {e(students.get(sid, {}).get('name', ''))}</td>"
            f"<td>{e(other)} {e(students.get(other, {}).get('name', ''))}<br><small>"
            f"{len(found)} answer{'s' if len(found) != 1 else ''}</small></td><td>{which}</td>"
            f"<td>{_student_link(sid, aid, feedback_root)}<br>"
            f"{_student_link(other, aid, feedback_root)} ({e(other)})</td></tr>"
        )
    parts.append("</table>")
    return parts


def _identical_wrong_table(ctx: _Section, groups: list[dict]) -> list[str]:
    """The identical wrong answers, with whether the students share a variant and the mistake it shows."""
    from robocourse.exercises.formatting import mistake_label

    titles = ctx.titles
    parts = ["<table class='list'><tr><th>exercise</th><th>answer</th><th>students</th><th>note</th></tr>"]
    for g in groups:
        note = (
            "the same variant: a common mistake gives the same value, weaker evidence"
            if g["same_variant"]
            else "different variants, the same wrong value"
        )
        if g["mistake"]:
            note += f"; named mistake: {mistake_label(g['mistake'])}"
        parts.append(
            f"<tr><td>{e(titles.get(g['exercise'], g['exercise']))}</td>"
            f"<td><code>{e(g['answer'])}</code></td><td>{e(', '.join(g['students']))}</td>"
            f"<td>{e(note)}</td></tr>"
        )
    parts.append("</table>")
    return parts


def build_report(gb: Gradebook, *, assignment_id: str | None = None, feedback_root: str = "feedback") -> str:
    """The report's HTML (links to feedback pages under `feedback_root`, relative to the report)."""
    assignments = [a for a in gb.assignments() if assignment_id is None or a["id"] == assignment_id]
    if assignment_id is not None and not assignments:
        known = ", ".join(a["id"] for a in gb.assignments()) or "none"
        raise ReportError(f"no assignment {assignment_id!r} in the gradebook (it has: {known})")
    students = {s["id"]: s for s in gb.students()}
    title = "Grading report" + (f": {assignments[0].get('title') or assignment_id}" if assignment_id else "")
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>{e(title)}</title><style>{REPORT_CSS}</style></head><body>",
        f"<header><h1>{e(title)}</h1><p class='sub'>{e(str(gb.path.name))} &middot; written "
        f"{e(when_text(time.time()))}</p></header>",
    ]
    if len(assignments) > 1:
        parts.append(
            "<nav aria-label='assignments'><ol>"
            + "".join(f"<li><a href='#a-{e(a['id'])}'>{e(a.get('title') or a['id'])}</a></li>" for a in assignments)
            + "</ol></nav>"
        )
    if not assignments:
        parts.append("<p>The gradebook has no assignments yet: grade some submissions first.</p>")
    for a in assignments:
        parts.append(_assignment_section(gb, a, students, feedback_root))
    parts.append(
        "<footer>Generated by robocourse. Points to 2 decimals; the CSV and LMS exports hold the same "
        "numbers.</footer></body></html>"
    )
    return "\n".join(parts)


def write_report(
    gb: Gradebook,
    out_dir: str | Path,
    *,
    assignment_id: str | None = None,
    feedback_dir: str | Path | None = None,
    write_pages: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Write ``report.html`` into `out_dir`, and the feedback pages it links to; return the report's path.

    The pages go to `feedback_dir` (default ``out_dir/feedback``); `write_pages=False` links to
    pages already written there; `progress(done, total)` follows the pages as they are written.
    """
    import os

    out = Path(out_dir)
    pages = Path(feedback_dir) if feedback_dir is not None else out / "feedback"
    root = Path(os.path.relpath(pages.resolve(), out.resolve())).as_posix()
    text = build_report(gb, assignment_id=assignment_id, feedback_root=root)
    try:
        out.mkdir(parents=True, exist_ok=True)
        if write_pages:
            write_feedback(gb, pages, assignment_id=assignment_id, progress=progress)
        path = out / "report.html"
        path.write_text(text, encoding="utf-8")
    except OSError as error:
        raise ReportError(f"cannot write the report in {out}: {error.strerror or error}") from None
    return path
