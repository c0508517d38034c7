"""The grader's Python API: what a course's own scripts call, and what the CLI only wires up.

    from robocourse import grader

    run = grader.grade(["submitted/"], assignment="release/hw1/manifest.json")
    for result in run.results:
        print(result.student, result.status, result.score)
    grader.feedback(run.gradebook, "feedback/")
    grader.export(run.gradebook, "canvas", out="grades.csv")

Each call returns a typed result (a dataclass) and prints nothing; errors are raised as the
grader's own exceptions (``PipelineError``, ``GradebookError``, ``SandboxUnavailableError``,
``CheckError``, ``FileNotFoundError`` for a missing gradebook), each with a one-line message.
Progress is reported through a callback, so a front end draws it how it likes (the CLI draws
click's progress bar on a terminal).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - names for the annotations only
    from .check import CheckReport
    from .pipeline import SubmissionResult

__all__ = [
    "grade",
    "check",
    "feedback",
    "export",
    "report",
    "GradeRun",
    "FeedbackPages",
    "Export",
    "ReportPage",
    "GradeProgress",
    "PageProgress",
    "default_gradebook",
]

#: ``progress(done, total, result)``: called once with ``(0, total, None)`` when every input
#: has been checked and grading starts, then after each submission with its result.
GradeProgress = Callable[[int, int, "SubmissionResult | None"], None]
#: ``progress(done, total)``: called after each page written.
PageProgress = Callable[[int, int], None]


@dataclass
class GradeRun:
    """What `grade` did: one result per submission found (in the order graded), and the gradebook."""

    results: list = field(default_factory=list)
    gradebook: Path | None = None

    def summary(self) -> str:
        """The plain-text table the CLI prints."""
        from .pipeline import summary_table

        return summary_table(self.results)

    def to_dict(self) -> dict:
        return {
            "results": [r.to_dict() for r in self.results],
            "gradebook": None if self.gradebook is None else str(self.gradebook),
        }


@dataclass
class FeedbackPages:
    """The feedback pages `feedback` wrote, under `folder`."""

    folder: Path
    paths: list[Path] = field(default_factory=list)


@dataclass
class Export:
    """An export's text in `format` (lower case), and the file it was written to (None: not written)."""

    format: str
    text: str
    path: Path | None = None


@dataclass
class ReportPage:
    """The instructor's report file `report` wrote (the feedback pages it links to are beside it)."""

    path: Path


def default_gradebook(manifest=None) -> Path:
    """``gradebook.sqlite`` beside the manifest, or in the working folder without one."""
    return (manifest.path.parent if manifest is not None else Path.cwd()) / "gradebook.sqlite"


def check_writable(db: str | os.PathLike) -> None:
    """Refuse a gradebook path that cannot be written (a folder, under a file, read-only); create its folder."""
    from .pipeline import PipelineError

    db = Path(db)
    if db.is_dir():
        raise PipelineError(f"--db {db}: is a folder, not a gradebook file")
    folder = db.parent if str(db.parent) else Path(".")
    if folder.exists() and not folder.is_dir():
        raise PipelineError(f"--db {db}: cannot be created, {folder} is a file")
    if not folder.exists():
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise PipelineError(f"--db {db}: cannot create its folder ({error.strerror or error})") from None
    if (db.exists() and not os.access(db, os.W_OK)) or (not db.exists() and not os.access(folder, os.W_OK)):
        raise PipelineError(f"--db {db}: not writable")


def _make_pool(executor: str, scheduler: str | None, fork: bool):
    """The executor to grade on (None: the local process pool), after checking it can sandbox."""
    from .pipeline import PipelineError

    if executor == "dask":
        from .kernels.executor_dask import make_dask_executor

        return make_dask_executor(scheduler, fork=fork)  # it checks that every worker can sandbox
    if executor == "local":
        if scheduler is not None:
            raise PipelineError("--scheduler is for --executor dask")
        from .kernels.sandbox import require_sandbox

        require_sandbox()  # student code never runs unsandboxed here
        return None
    raise PipelineError(f"--executor must be local or dask, got {executor!r}")


def _start_zygote_early(paths: list, executor: str, fork: bool) -> None:
    """Start the kernel zygote now where kernels will run here: its imports (the longest step of
    grading one file) then run while the inputs are checked and the notebooks read. A bad input
    stops it with the process."""
    if executor == "local" and any(Path(path).exists() for path in paths):
        from .kernels.executor import prestart

        prestart(fork)


def grade(
    paths: Iterable[str | os.PathLike],
    *,
    assignment: str | os.PathLike | None = None,
    course: str | os.PathLike | None = None,
    db: str | os.PathLike | None = None,
    jobs: int | None = None,
    timeout: float | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    fork: bool = True,
    times: str | os.PathLike | None = None,
    progress: GradeProgress | None = None,
) -> GradeRun:
    """Grade submitted notebooks in sandboxed kernels into a gradebook; re-running resumes.

    `assignment` is the manifest.json (or its folder) from ``assign``; without it, practice
    notebooks are graded against the variants they name.  `course` is course.toml (default:
    the nearest one above the manifest).  `db` the gradebook file (default: gradebook.sqlite
    beside the manifest, or in the working folder).  `jobs` notebooks run at once (default:
    the cores); `timeout` one cell's wall time in seconds.  `executor` is "local" (a process
    pool here) or "dask" (with `scheduler`, a cluster's address).  `fork=False` starts each
    kernel with bubblewrap instead of forking it from a zygote.  `times` a CSV of submission
    times (file, submitted_at).  Everything is checked before any notebook runs: a bad input
    raises and nothing is written.
    """
    paths = list(paths)
    _start_zygote_early(paths, executor, fork)
    from .gradebook import Gradebook
    from .pipeline import (
        PipelineError,
        discover_notebooks,
        grade_submissions,
        grading_limits,
        load_manifest,
        read_submission_times,
        refuse_assigned_without_manifest,
    )

    manifest = load_manifest(assignment, course) if assignment is not None else None
    found = discover_notebooks(paths)
    submission_times = read_submission_times(times) if times is not None else None
    limits = grading_limits(timeout)
    if jobs is not None and jobs < 1:
        raise PipelineError(f"--jobs must be at least 1, got {jobs}")
    db = Path(db) if db is not None else default_gradebook(manifest)
    check_writable(db)
    if db.exists():
        Gradebook(db).close()  # a file that is not a gradebook is refused before anything runs
    pool = _make_pool(executor, scheduler, fork)
    run = GradeRun(gradebook=db)
    try:
        if manifest is None:
            refuse_assigned_without_manifest(found)  # before any gradebook is written
        stream = grade_submissions(
            paths,
            manifest=manifest,
            db=db,
            jobs=jobs,
            limits=limits,
            found=found,
            executor=pool,
            fork=fork,
            times=submission_times,
            check_assigned=False,
        )
        if progress is not None:
            progress(0, len(found), None)
        # Dask's wait() looks for a current client; the executor's own is not the default one.
        current = pool.client.as_current() if pool is not None else contextlib.nullcontext()
        with current:
            for result in stream:
                run.results.append(result)
                if progress is not None:
                    progress(len(run.results), len(found), result)
    finally:
        if pool is not None:
            pool.close()
    return run


def check(
    notebook: str | os.PathLike, *, timeout: float | None = None, allow_unsandboxed: bool | None = None
) -> CheckReport:
    """A student's check of a saved notebook before submitting (see ``grader.check``): which answers are
    right, or only whether they are well-formed, as the assignment allows."""
    from .check import CheckError, check_notebook
    from .pipeline import grading_limits

    notebook = Path(notebook)
    if not notebook.is_file():
        raise CheckError(f"{notebook}: no such notebook")
    return check_notebook(notebook, limits=grading_limits(timeout), allow_unsandboxed=allow_unsandboxed)


def open_gradebook(db: str | os.PathLike):
    """An existing gradebook (FileNotFoundError with a one-line message when there is none)."""
    from .gradebook import Gradebook

    db = Path(db)
    if not db.exists():
        raise FileNotFoundError(f"{db}: no such gradebook (grade some submissions first)")
    return Gradebook(db)


def feedback(
    db: str | os.PathLike,
    out: str | os.PathLike,
    *,
    assignment: str | None = None,
    progress: PageProgress | None = None,
) -> FeedbackPages:
    """Write one HTML feedback page per student and assignment (the attempt that counts) under `out`."""
    from .feedback import write_feedback

    with open_gradebook(db) as gb:
        paths = write_feedback(gb, Path(out), assignment_id=assignment, progress=progress)
    return FeedbackPages(Path(out), list(paths))


def export(
    db: str | os.PathLike,
    fmt: str = "csv",
    *,
    assignment: str | None = None,
    canvas_assignment_ids: Mapping[str, str] | str | None = None,
    canvas_id: str = "sis_user_id",
    out: str | os.PathLike | None = None,
) -> Export:
    """The counted grades (overrides and late penalties applied) as csv, moodle or canvas (any case);
    written to `out` when given."""
    from .export import export_grades

    with open_gradebook(db) as gb:
        text = export_grades(
            gb, fmt, assignment_id=assignment, canvas_assignment_ids=canvas_assignment_ids, canvas_id=canvas_id
        )
    path = None
    if out is not None:
        path = Path(out)
        path.write_text(text, encoding="utf-8")
    return Export(fmt.lower(), text, path)


def report(
    db: str | os.PathLike,
    out: str | os.PathLike,
    *,
    assignment: str | None = None,
    progress: PageProgress | None = None,
) -> ReportPage:
    """Write the instructor's report.html under `out`, with the feedback pages it links to."""
    from .report import write_report

    with open_gradebook(db) as gb:
        path = write_report(gb, Path(out), assignment_id=assignment, progress=progress)
    return ReportPage(Path(path))
