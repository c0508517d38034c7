"""The grading pipeline: submissions in, recorded grades and per-notebook results out, one notebook at a time.

``grade_submissions(paths, manifest=..., db=...)`` finds the notebooks under ``paths``,
works out whose submission each is and what it is graded against, runs them through the
executor (each in its own sandboxed kernel), compares every extracted answer with its
answer spec in this process, records each submission in the gradebook in one
transaction, and yields a ``SubmissionResult`` as each one finishes.  It streams: only a
bounded window of notebooks (``window_notebooks`` / ``window_bytes``) is ever held in
memory, however large the batch.

Whose submission, and graded against what
-----------------------------------------
With a manifest (``robocourse assign`` wrote it), the student is found from the
submission's *location*, never from the notebook's own metadata, in this order:

1. the file is the notebook ``assign`` issued to a student (``hw1-s001.ipynb``), or is
   named by the roster id (``s001.ipynb``);
2. a folder on the path below the PATH given is named by the roster id
   (``submitted/s001/hw1/anything.ipynb``, as nbgrader collects them);
3. the file name holds the roster id as a whole word, delimited by ``_`` ``-`` ``.``,
   space or the ends (``Doe Jane_s001_attempt_hw1.ipynb``, as LMS downloads are named);
   when several roster ids match, the longest wins, and a tie is ``unidentified``.

Files are found and read without following links: a symbolic link (to a file or a
folder) named as a submission, or a file with more than one name (a hard link), is not
read; it gets status ``refused-link`` with a sentence, recorded for the student whose
location it has, and every real file is graded for the student whose location *it* has
(a link can never make another student's work disappear or count twice).  Each file is
opened component by component under the PATH given with ``O_NOFOLLOW``, checked (a
regular file, one name) on the open descriptor and read from that same descriptor, so
nothing can be swapped between the check and the read.

When it was submitted
---------------------
Attempts are ordered by submission time (``submitted_at``, kept in the gradebook and
shown in ``grade --json``), never by when grading finished, so ``latest`` is the same
whatever ``--jobs`` is.  (The gradebook renumbers a student's attempts when an earlier
submission is recorded after a later one; a result already streamed keeps the number it
had when it was recorded, and its ``submitted_at`` says where it stands.)
The time is, first found: the times CSV given with ``--times``
(columns ``file`` and ``submitted_at``); nbgrader's ``timestamp.txt`` beside the notebook;
a time in the file name where the LMS's download format has one (Blackboard's
``<assignment>_<user>_attempt_YYYY-MM-DD-HH-MM-SS_<file>``; Moodle's and Canvas's
download names carry none); else the file's modification time.

The answers are compared with the manifest's variant for that student
(``assignment.expected_specs``).  A notebook whose metadata claims another student,
assignment, exercise or seed, or whose signature does not verify under the course
secret, gets status ``tampered`` with the reasons; its answers are *still* scored
against the student's expected variant (so tampering gains nothing) and recorded, for
the instructor to review: the export shows the status beside the score.

Without a manifest (practice notebooks from ``new-exercise``) the specs come from the
notebook's metadata, which must verify under the public practice key; the student is
the metadata's student or else the file name, the assignment ``practice``.

Resume: a submission whose (student, assignment, content hash) is already in the
gradebook is not run again; it is reported from the gradebook with
``already_graded=True``.  A changed file is a new attempt.

The grader never knows robotics: it asks the exercise side for answer specs and scores
them with ``exercises.carry.grade_answers`` (``spec.compare``, and a dependent answer also
against the reference recomputed from the student's own earlier answers).
The notebook's check cell (cell metadata ``robocourse.part ==
"check"``) is removed before execution, and kernels run with ``ROBOCOURSE_GRADING=1``
so that a check cell kept under another name is a no-op; reference answers never enter
the kernel.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from robocourse.assignments.manifest import Manifest as ManifestFile
from robocourse.assignments.manifest import ManifestError
from robocourse.errors import UserError
from robocourse.points import format_points

from .status import Status

__all__ = [
    "PipelineError",
    "SubmissionResult",
    "Manifest",
    "discover_notebooks",
    "load_manifest",
    "identify_student",
    "grade_submissions",
    "summary_table",
    "grading_limits",
    "DEFAULT_CELL_TIMEOUT_S",
    "read_submission_times",
    "submission_time",
    "assigned_notebooks",
    "refuse_assigned_without_manifest",
    "cell_errors",
]

DEFAULT_CELL_TIMEOUT_S = 30.0
PRACTICE_ASSIGNMENT = "practice"
_SKIP_DIRS = {".ipynb_checkpoints", "__pycache__", ".git"}


class PipelineError(UserError, ValueError):
    """Grading cannot start: a missing path, no notebooks, a manifest that is not one, ..."""


@dataclass
class SubmissionResult:
    """One submission's outcome; ``to_dict`` is the ``--json`` contract's result object."""

    path: str
    student: str | None
    assignment: str | None
    exercises: list
    status: str
    reason: str = ""
    score: float = 0.0
    max_score: float = 0.0
    answers: list = field(default_factory=list)  # {"name", "score", "max_score", "feedback", "mistake", "carried_from"}
    already_graded: bool = False
    attempt: int | None = None
    flags: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    seconds: float = 0.0
    submitted_at: float | None = None  # seconds since the epoch
    submitted_from: str = ""  # where that time was read (see the module docstring)
    late: dict | None = None  # late.Lateness.to_dict() when the assignment has a due time
    cell_errors: list = field(default_factory=list)  # {"cell", "exception", "message"}: cells that raised

    def to_dict(self) -> dict:
        from robocourse.assignments.late import iso_time

        return {
            "path": self.path,
            "student": self.student,
            "assignment": self.assignment,
            "exercises": list(self.exercises),
            "status": self.status,
            "reason": self.reason,
            "score": round(float(self.score), 6),
            "max_score": round(float(self.max_score), 6),
            "answers": [dict(a) for a in self.answers],
            "already_graded": self.already_graded,
            "attempt": self.attempt,
            "submitted_at": iso_time(self.submitted_at),
            "submitted_from": self.submitted_from,
            "late": self.late,
            "cell_errors": [dict(c) for c in self.cell_errors],
        }


class Manifest(ManifestFile):
    """An assignment's manifest (assignments/manifest.py reads and writes it), with its due time parsed."""

    @property
    def due(self) -> float | None:
        """The due time in seconds since the epoch, or None."""
        from robocourse.assignments.late import LateError, parse_due

        try:
            return parse_due(self.data["assignment"].get("due"))
        except LateError as error:
            raise PipelineError(f"{self.path}: {error}") from None


# ------------------------------------------------------------------ finding submissions


def discover_notebooks(paths: Iterable[str | os.PathLike]) -> list[tuple[Path, Path]]:
    """(notebook, the PATH it was found under) for every ``.ipynb`` under `paths`, sorted, once each.

    A folder is searched recursively (skipping checkpoints and hidden folders) without
    following links: a symbolic link named ``*.ipynb``, or a linked folder, is listed as it
    is (its own entry, refused when read), never as the file it points to.  Raises
    PipelineError for a path that does not exist or a batch without any notebook.
    """
    found: dict[str, tuple[Path, Path]] = {}
    paths = list(paths)
    if not paths:
        raise PipelineError("give at least one notebook or folder of notebooks")
    for given in paths:
        root = Path(given)
        if not root.exists() and not root.is_symlink():
            raise PipelineError(f"{root}: no such file or folder")
        if root.is_symlink() and not root.exists():  # a dangling link given by name: refused when read
            found.setdefault(os.path.join(os.path.realpath(root.parent), root.name), (root, root.parent))
            continue
        if root.is_file() or (root.is_symlink() and root.name.endswith(".ipynb")):
            # The key is the name's own place (its folder resolved, not the link).
            found.setdefault(os.path.join(os.path.realpath(root.parent), root.name), (root, root.parent))
            continue
        real_root = os.path.realpath(root)
        for folder, dirs, files in os.walk(root):  # followlinks=False: linked folders are not entered
            relative = os.path.relpath(folder, root)
            linked = [d for d in dirs if os.path.islink(os.path.join(folder, d))]
            dirs[:] = sorted(d for d in dirs if d not in _SKIP_DIRS and not d.startswith(".") and d not in linked)
            for name in sorted(files) + sorted(d for d in linked if not d.startswith(".") and d not in _SKIP_DIRS):
                if (name.endswith(".ipynb") or name in linked) and not name.startswith("."):
                    path = Path(folder) / name
                    found.setdefault(os.path.normpath(os.path.join(real_root, relative, name)), (path, root))
    if not found:
        raise PipelineError(f"no notebooks (.ipynb files) in {', '.join(str(p) for p in paths)}")
    return sorted(found.values(), key=lambda item: str(item[0]))


# ------------------------------------------------------------------ reading without following links

_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_DIRECTORY = getattr(os, "O_DIRECTORY", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
TIMESTAMP_FILE = "timestamp.txt"  # what nbgrader's collect leaves beside a submission


@dataclass
class _Opened:
    """One submission file as read: its bytes and status, or why it was not read."""

    data: bytes = b""
    mtime: float | None = None
    refused: str = ""  # why it was refused as a link ('' when read)
    unreadable: str = ""  # why it could not be read
    link_identity: bytes = b""  # what a refused link is, for its record's content hash
    timestamp: str | None = None  # the text of timestamp.txt beside it, if there is one


def _relative_parts(path: Path, root: Path) -> list[str]:
    relative = os.path.relpath(os.path.abspath(path), os.path.abspath(root))
    parts = [p for p in Path(relative).parts if p not in ("", ".")]
    if not parts or parts[0] == "..":
        raise ValueError(f"{path} is not under {root}")
    return parts


def _open_submission(path: Path, root: Path) -> _Opened:
    """Read `path` beneath `root` without following a link at any step below `root`.

    Every folder below `root` and the file itself are opened relative to the folder before
    them with O_NOFOLLOW; the file is checked (regular, one name) on its descriptor and read
    from it, so what is checked is what is read.
    """
    from .kernels.execute import NOTEBOOK_MAX_BYTES

    try:
        parts = _relative_parts(path, root)
    except ValueError as error:
        return _Opened(unreadable=str(error))
    fds = []
    try:
        try:
            fds.append(os.open(os.path.realpath(root), os.O_RDONLY | _DIRECTORY | _CLOEXEC))
        except OSError as error:
            return _Opened(unreadable=f"cannot open its folder: {error.strerror or error}")
        for depth, part in enumerate(parts[:-1]):
            try:
                fds.append(os.open(part, os.O_RDONLY | _DIRECTORY | _NOFOLLOW | _CLOEXEC, dir_fd=fds[-1]))
            except OSError as error:
                if _is_link(part, fds[-1]):
                    folder = "/".join(parts[: depth + 1])
                    return _refused_symlink(part, fds[-1], f"its folder {folder} is a symbolic link")
                return _Opened(unreadable=f"cannot open its folder: {error.strerror or error}")
        name = parts[-1]
        try:
            fd = os.open(name, os.O_RDONLY | _NOFOLLOW | _NONBLOCK | _CLOEXEC, dir_fd=fds[-1])
        except OSError as error:
            if _is_link(name, fds[-1]):
                return _refused_symlink(name, fds[-1], "it is a symbolic link")
            return _Opened(unreadable=f"cannot read the file: {error.strerror or error}")
        with os.fdopen(fd, "rb", closefd=True) as handle:
            info = os.fstat(handle.fileno())
            import stat as _stat

            if _stat.S_ISDIR(info.st_mode):
                return _Opened(unreadable="it is a folder, not a notebook file", mtime=info.st_mtime)
            if not _stat.S_ISREG(info.st_mode):
                return _Opened(unreadable="it is not a regular file (a pipe, socket or device)", mtime=info.st_mtime)
            if info.st_nlink > 1:
                identity = f"hardlink:{info.st_dev}:{info.st_ino}".encode()
                return _Opened(
                    mtime=info.st_mtime,
                    link_identity=identity,
                    refused=(
                        f"it is one of {info.st_nlink} names of the same file (a hard link), so it cannot be told "
                        "apart from another submission; it was not graded: submit the notebook itself, "
                        "as its own file (links made by copying with cp -l or rsync --link-dest: grade a plain copy)"
                    ),
                )
            data = handle.read(NOTEBOOK_MAX_BYTES + 1)
            # The name must still be this very file (same device and inode): a name swapped while
            # it was opened and read is reported, not graded under the new name's owner.
            try:
                named = os.stat(name, dir_fd=fds[-1], follow_symlinks=False)
            except OSError:
                named = None
            if named is None or (named.st_dev, named.st_ino) != (info.st_dev, info.st_ino):
                return _Opened(unreadable="the file was replaced while it was read; grade again", mtime=info.st_mtime)
        opened = _Opened(data=data, mtime=info.st_mtime)
        opened.timestamp = _read_small(TIMESTAMP_FILE, fds[-1])
        return opened
    finally:
        for fd in fds:
            os.close(fd)


def _is_link(name: str, dir_fd: int) -> bool:
    import stat as _stat

    try:
        return _stat.S_ISLNK(os.stat(name, dir_fd=dir_fd, follow_symlinks=False).st_mode)
    except OSError:
        return False


def _refused_symlink(name: str, dir_fd: int, what: str) -> _Opened:
    try:
        target = os.readlink(name, dir_fd=dir_fd)  # the link's own text; nothing is followed
    except OSError:
        target = ""
    try:
        mtime = os.stat(name, dir_fd=dir_fd, follow_symlinks=False).st_mtime
    except OSError:
        mtime = None
    return _Opened(
        mtime=mtime,
        link_identity=f"symlink:{target}".encode("utf-8", "surrogateescape"),
        refused=(
            f"{what} (to {target!r}), not a notebook file of its own; links are never followed, so it was "
            "not graded: submit the notebook itself"
        ),
    )


def _read_small(name: str, dir_fd: int, limit: int = 256) -> str | None:
    """A small text file beside the submission (not following a link), or None."""
    import stat as _stat

    try:
        fd = os.open(name, os.O_RDONLY | _NOFOLLOW | _NONBLOCK | _CLOEXEC, dir_fd=dir_fd)
    except OSError:
        return None
    with os.fdopen(fd, "rb") as handle:
        if not _stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
            return None
        return handle.read(limit).decode("utf-8", "replace")


# ------------------------------------------------------------------ submission times

_BLACKBOARD_TIME = re.compile(r"_attempt_(\d{4})-(\d{2})-(\d{2})-(\d{2})-(\d{2})-(\d{2})(?=[_.]|$)")
_FILE_COLUMNS = ("file", "path", "filename", "notebook")
_TIME_COLUMNS = ("submitted_at", "submitted", "timestamp", "time", "date")


def read_submission_times(path: str | os.PathLike) -> dict[str, float]:
    """File name or path -> submission time, from a CSV with a file column and a time column.

    The file column is one of file, path, filename, notebook (a path relative to the folder
    given to ``grade``, or a bare file name); the time column one of submitted_at,
    submitted, timestamp, time, date (ISO 8601; without an offset, the local time here).
    Raises PipelineError naming the line of a time that cannot be read.
    """
    import csv

    from robocourse.assignments.late import LateError, parse_time

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise PipelineError(f"--times {path}: cannot read it ({error.strerror or error})") from None
    except UnicodeDecodeError:
        raise PipelineError(f"--times {path}: not UTF-8 text") from None
    reader = csv.DictReader(text.splitlines())
    columns = {(name or "").strip().lower(): name for name in (reader.fieldnames or [])}
    file_column = next((columns[c] for c in _FILE_COLUMNS if c in columns), None)
    time_column = next((columns[c] for c in _TIME_COLUMNS if c in columns), None)
    if file_column is None or time_column is None:
        raise PipelineError(
            f"--times {path}: the header needs a file column ({', '.join(_FILE_COLUMNS)}) and a "
            f"time column ({', '.join(_TIME_COLUMNS)})"
        )
    times = {}
    for line, row in enumerate(reader, start=2):
        name, value = (row.get(file_column) or "").strip(), (row.get(time_column) or "").strip()
        if not name and not value:
            continue
        try:
            moment = parse_time(value)
        except LateError as error:
            raise PipelineError(f"--times {path}:{line}: {error}") from None
        if not name or moment is None:
            raise PipelineError(f"--times {path}:{line}: needs both a file and a time")
        times[Path(name).as_posix()] = moment
    return times


def submission_time(path: Path, root: Path, opened: _Opened, times: Mapping | None = None) -> tuple:
    """(seconds since the epoch, where it was read) for one submission (order in the module docstring)."""
    from robocourse.assignments.late import LateError, parse_time

    if times:
        relative = os.path.relpath(os.path.abspath(path), os.path.abspath(root))
        for key in (Path(relative).as_posix(), path.name):
            if key in times:
                return float(times[key]), "times-csv"
    if opened.timestamp:
        try:
            return parse_time(opened.timestamp.strip(), naive_is_utc=True), "timestamp.txt"
        except LateError:
            pass
    match = _BLACKBOARD_TIME.search(path.stem)
    if match:
        import datetime

        try:
            year, month, day, hour, minute, second = map(int, match.groups())
            return datetime.datetime(year, month, day, hour, minute, second).timestamp(), "file-name"
        except ValueError:
            pass
    return opened.mtime, "file-mtime" if opened.mtime is not None else ""


# ------------------------------------------------------------------ assigned notebooks need a manifest


def assigned_notebooks(found: Iterable[tuple[Path, Path]]) -> list[Path]:
    """The notebooks among `found` that ``assign`` issued (signed with a course secret)."""
    out = []
    for path, root in found:
        opened = _open_submission(path, root)
        if not opened.data or b'"signed_with"' not in opened.data:
            continue
        try:
            meta = _parse_submission(opened.data).get("metadata", {}).get("robocourse")
        except Exception:  # noqa: BLE001 - an unreadable notebook is reported when it is graded
            continue
        if isinstance(meta, dict) and meta.get("signed_with") == "course":
            out.append(path)
    return out


def refuse_assigned_without_manifest(found: list) -> None:
    """PipelineError if a batch graded without a manifest holds assigned notebooks (before any gradebook
    is written: practice grades of homework would only have to be undone)."""
    assigned = assigned_notebooks(found)
    if assigned:
        names = ", ".join(p.name for p in assigned[:3]) + (
            f" and {len(assigned) - 3} more" if len(assigned) > 3 else ""
        )
        raise PipelineError(
            f"{len(assigned)} of these notebooks were assigned with a course secret ({names}); "
            "grade them with --assignment manifest.json (robocourse assign wrote it)"
        )


def load_manifest(path: str | os.PathLike, course: str | os.PathLike | None = None) -> Manifest:
    """Read an assignment's manifest.json and find the course secret (``course`` or the nearest course.toml)."""
    from robocourse.assignments.assignment import AssignmentError, read_course

    try:
        manifest = Manifest.read(path)
    except ManifestError as error:
        raise PipelineError(str(error)) from None
    manifest_file = manifest.path
    assert manifest_file is not None  # read keeps the file it read
    secret = None
    candidates = (
        [Path(course)]
        if course is not None
        else [folder / "course.toml" for folder in [manifest_file.parent, *manifest_file.resolve().parent.parents]]
    )
    for candidate in candidates:
        if candidate.is_file():
            try:
                secret = read_course(candidate).secret
            except AssignmentError as error:
                raise PipelineError(str(error)) from None
            break
    else:
        if course is not None:
            raise PipelineError(f"{course}: no such course file")
    manifest.secret = secret
    return manifest


def identify_student(path: Path, root: Path, manifest: Manifest) -> str | None:
    """The roster id a submission belongs to, by its location (rules in the module docstring)."""
    students = manifest.students
    issued = {entry.get("notebook"): sid for sid, entry in students.items() if entry.get("notebook")}
    if path.name in issued:
        return issued[path.name]
    if path.stem in students:
        return path.stem
    try:  # the location as named, never where a link points
        folders = Path(os.path.abspath(path)).parent.relative_to(Path(os.path.abspath(root))).parts
    except ValueError:
        folders = ()
    for folder in reversed(folders):
        if folder in students:
            return folder
    matches = [sid for sid in students if re.search(r"(?:^|[\s_.\-])" + re.escape(sid) + r"(?:$|[\s_.\-])", path.stem)]
    if not matches:
        return None
    longest = max(len(sid) for sid in matches)
    best = [sid for sid in matches if len(sid) == longest]
    return best[0] if len(best) == 1 else None


# ------------------------------------------------------------------ limits


def grading_limits(cell_timeout_s: float | None = None, overrides: Mapping | None = None) -> dict:
    """Limits for a batch: ``--timeout`` is the per-cell wall time; a notebook may run 4x that in all."""
    limits = dict(overrides or {})
    if cell_timeout_s is not None:
        if not cell_timeout_s > 0:
            raise PipelineError(f"--timeout must be a positive number of seconds, got {cell_timeout_s}")
        limits.setdefault("cell_timeout_s", float(cell_timeout_s))
        limits.setdefault("notebook_timeout_s", float(max(4 * cell_timeout_s, 30.0)))
    return limits


# ------------------------------------------------------------------ preparing one submission


@dataclass
class _Prepared:
    """What the pipeline knows about one submission before (and while) it runs."""

    key: str
    path: Path
    digest: str
    submitted_at: float | None
    student: str | None
    assignment: str | None
    exercises: list
    specs: dict  # variable -> AnswerSpec
    flags: list
    status: str | None = None  # set when the submission is not run (invalid, unidentified, ...)
    reason: str = ""
    notebook: dict | None = None
    size: int = 0
    policy: dict = field(default_factory=dict)  # the manifest's grading rules (Manifest.rules)
    exercise_of: dict = field(default_factory=dict)  # answer variable -> exercise id
    carried_forward: float = 1.0  # the assignment's fraction for answers carried from wrong earlier parts
    submitted_from: str = ""


def strip_check_cells(nb) -> None:
    cells = []
    for cell in nb.get("cells", []):
        meta = cell.get("metadata", {}).get("robocourse") if isinstance(cell.get("metadata"), dict) else None
        if isinstance(meta, dict) and meta.get("part") == "check":
            continue
        cells.append(cell)
    nb["cells"] = cells


def _manifest_exercises(manifest: Manifest, student: str | None) -> list:
    if student is None or student not in manifest.students:
        return [e.get("id") for e in manifest.data["assignment"].get("exercises", [])]
    return [e["exercise"] for e in manifest.students[student]["exercises"]]


class _SpecCache:
    """Answer specs per student (manifest) or per variant identity (practice), computed once per run."""

    def __init__(self, manifest: Manifest | None):
        self.manifest = manifest
        self.cache: dict = {}

    def expected(self, student: str) -> dict:
        if student not in self.cache:
            from robocourse.assignments.assignment import expected_specs

            assert self.manifest is not None  # a student's specs are asked for only when grading by a manifest
            self.cache[student] = expected_specs(self.manifest.data, student)
        return self.cache[student]

    def practice(self, nb) -> dict:
        from robocourse.exercises.notebook import notebook_specs
        from robocourse.exercises.seeding import canonical_json

        key = canonical_json(nb["metadata"]["robocourse"].get("variants"))
        if key not in self.cache:
            self.cache[key] = notebook_specs(nb)
        return self.cache[key]


def _prepare(
    index: int, path: Path, root: Path, manifest: Manifest | None, specs: _SpecCache, times: Mapping | None = None
) -> _Prepared:
    """What is known of one submission before it runs; `status` is set when it is not to run."""
    from .gradebook import content_hash

    opened = _open_submission(path, root)
    submitted_at, submitted_from = submission_time(path, root, opened, times)
    if opened.unreadable:
        student = identify_student(path, root, manifest) if manifest is not None else None
        return _Prepared(
            f"{index}",
            path,
            "",
            submitted_at,
            student,
            None,
            [],
            {},
            [],
            Status.UNREADABLE,
            opened.unreadable,
            submitted_from=submitted_from,
        )
    data = opened.data
    # A refused link is recorded under what it is (its target, or its inode), never under
    # the content of the file it names: that file is graded for its own student.
    digest = content_hash(b"refused-link\0" + opened.link_identity) if opened.refused else content_hash(data)
    item = _Prepared(
        f"{index}:{digest[:12]}",
        path,
        digest,
        submitted_at,
        None,
        None,
        [],
        {},
        [],
        size=len(data),
        submitted_from=submitted_from,
    )
    if opened.refused:
        _refuse_link(item, opened.refused, path, root, manifest, specs)
    elif manifest is None or _identify(item, path, root, manifest, specs):
        _read_notebook(item, data, path, manifest, specs)
    return item


def _refuse_link(item: _Prepared, reason: str, path: Path, root: Path, manifest: Manifest | None, specs) -> None:
    """A symbolic link is not run: recorded as refused, for the student its name says (assigned) or its stem."""
    item.status, item.reason = Status.REFUSED_LINK, reason
    if manifest is not None:
        item.assignment, item.policy = manifest.assignment_id, manifest.rules
        item.student = identify_student(path, root, manifest)
        item.exercises = _manifest_exercises(manifest, item.student)
        if item.student is not None:
            item.specs = specs.expected(item.student)
    else:
        item.student, item.assignment = path.stem, PRACTICE_ASSIGNMENT


def _identify(item: _Prepared, path: Path, root: Path, manifest: Manifest, specs: _SpecCache) -> bool:
    """The assignment's rules, the student and their answer specs; False (unidentified) without a roster id."""
    item.assignment = manifest.assignment_id
    item.policy = manifest.rules
    item.carried_forward = _carried_forward(manifest)
    item.student = identify_student(path, root, manifest)
    item.exercises = _manifest_exercises(manifest, item.student)
    if item.student is None:
        item.status, item.reason = (
            Status.UNIDENTIFIED,
            (
                "no roster id in the file name or folder (name it <student id>.ipynb, or put it in a "
                "folder named by the student id)"
            ),
        )
        return False
    item.specs = specs.expected(item.student)
    return True


def _read_notebook(item: _Prepared, data: bytes, path: Path, manifest: Manifest | None, specs: _SpecCache) -> None:
    """The notebook to run, without its check cells: signature flags (assigned) or its variants' specs (practice)."""
    from .kernels.execute import InvalidNotebookError, load_notebook

    try:
        nb = load_notebook(_parse_submission(data))
    except InvalidNotebookError as error:
        item.status, item.reason = Status.INVALID_NOTEBOOK, str(error)
        if manifest is None:
            item.student = path.stem
            item.assignment = PRACTICE_ASSIGNMENT
        return
    if manifest is not None:
        from robocourse.assignments.assignment import submission_flags

        secret = manifest.secret or "robocourse-no-course-secret-available"
        assert item.student is not None  # with a manifest, only an identified submission is read
        flags = submission_flags(nb, manifest.data, item.student, secret)
        if manifest.secret is None:
            flags = [f for f in flags if not f.startswith("the notebook's signature")]
        item.flags = flags
    else:
        _practice_specs(item, nb, path, specs)
        if item.status is not None:
            return
    strip_check_cells(nb)
    item.notebook = nb


def _parse_submission(data: bytes):
    """The submission's JSON document; never treats its content as a path or code."""
    from .kernels.execute import NOTEBOOK_MAX_BYTES, InvalidNotebookError

    if len(data) > NOTEBOOK_MAX_BYTES:
        raise InvalidNotebookError(f"the notebook file is larger than {NOTEBOOK_MAX_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InvalidNotebookError("the notebook file is not UTF-8 text") from None
    try:
        document = json.loads(text)
    except RecursionError:
        raise InvalidNotebookError("the notebook's JSON is nested too deeply") from None
    except ValueError as error:
        raise InvalidNotebookError(f"the notebook is not JSON ({error})"[:300]) from None
    if not isinstance(document, dict):
        raise InvalidNotebookError("the notebook's JSON is not an object")
    return document


def _practice_specs(item: _Prepared, nb, path: Path, specs: _SpecCache) -> None:
    from robocourse.exercises.notebook import NotebookError, verify_signature

    meta = nb.get("metadata", {}).get("robocourse")
    item.assignment = PRACTICE_ASSIGNMENT
    student = meta.get("student") if isinstance(meta, dict) else None
    item.student = student if isinstance(student, str) and student else path.stem
    if not isinstance(meta, dict) or not isinstance(meta.get("variants"), list):
        item.status, item.reason = (
            Status.INVALID_NOTEBOOK,
            ("not a robocourse exercise notebook (no 'robocourse' metadata naming its variants)"),
        )
        return
    item.exercises = [str(v.get("exercise")) for v in meta["variants"] if isinstance(v, dict)]
    answers = meta["answers"] if isinstance(meta.get("answers"), list) else []
    item.exercise_of = {
        a["variable"]: str(a.get("exercise", ""))
        for a in answers
        if isinstance(a, dict) and isinstance(a.get("variable"), str)
    }
    if meta.get("signed_with") == "course":
        item.status, item.reason = (
            Status.NEEDS_MANIFEST,
            ("this notebook was assigned (signed with the course secret); grade it with --assignment manifest.json"),
        )
        return
    if not verify_signature(nb):
        item.status, item.reason = (
            Status.TAMPERED,
            ("the notebook's variant metadata does not match its signature (it was edited)"),
        )
        return
    try:
        item.specs = specs.practice(nb)
    except (NotebookError, LookupError, ValueError) as error:
        item.status, item.reason = Status.INVALID_NOTEBOOK, f"its exercise metadata cannot be used: {error}"[:300]


# ------------------------------------------------------------------ scoring


def score_answers(
    specs: Mapping,
    answers: Mapping,
    *,
    status: str = "graded",
    reveal_reference: bool = False,
    carried_forward: float = 1.0,
) -> list[dict]:
    """Per answer variable: score, max score, feedback, mistake and carried_from, from the extracted values.

    `answers` is the execution result's ``{name: {"value": ...} | {"error", "reason"}}``.
    A submission that did not run (``status`` other than graded / tampered) scores 0 with
    a feedback naming the status.  `reveal_reference` (the assignment's ``feedback =
    "reference"``) keeps each answer's reference in its detail for the feedback page.
    The comparison is the exercise side's (`exercises.carry.grade_answers`): an answer
    graded against the student's own wrong earlier answers, at the fraction
    `carried_forward` of its points, lists their variables in ``carried_from`` (also kept
    in its detail, so the gradebook has it); for every other answer it is empty.
    """
    from robocourse.exercises import kinds
    from robocourse.exercises.carry import grade_answers

    missing = {"error": "missing", "reason": "not extracted"}
    ran = status in (Status.GRADED, Status.TAMPERED)
    usable = {name: answers.get(name, missing) for name in specs if ran or "value" in answers.get(name, missing)}
    graded = grade_answers(specs, usable, carried_forward=carried_forward)
    scored = []
    for name, spec in specs.items():
        entry = answers.get(name, missing)
        if name not in usable:
            scored.append(
                {
                    "name": name,
                    "score": 0.0,
                    "max_score": float(spec.points),
                    "feedback": f"not graded: the notebook's status is {status}",
                    "mistake": None,
                    "exercise": "",
                    "detail": {},
                    "carried_from": [],
                }
            )
            continue
        result = graded[name].result
        # A carried answer's plot shows the band it was graded against: the one from the student's own start.
        shown = (
            graded[name].reference if graded[name].carried and graded[name].reference is not None else spec.reference
        )
        detail = kinds.get_kind(spec.kind).detail(name, entry, shown, spec.options)
        if reveal_reference:
            detail["reference"] = spec.reference
        carried_from = list(graded[name].carried_from)
        if carried_from:
            detail["carried_from"] = carried_from
            detail["carried_forward"] = float(carried_forward)  # the fraction it was carried at
        feedback = result.feedback
        if isinstance(entry.get("note"), str):  # the name was reassigned after its answer cell
            feedback, detail["note"] = f"{feedback}; {entry['note']}", entry["note"]
        scored.append(
            {
                "name": name,
                "score": round(float(result.fraction) * float(spec.points), 6),
                "max_score": float(spec.points),
                "feedback": feedback,
                "mistake": result.mistake,
                "exercise": "",
                "detail": detail,
                "carried_from": carried_from,
            }
        )
    return scored


def _carried_forward(manifest: Manifest | None) -> float:
    """The assignment's carried-forward fraction (1 when the manifest predates it, or for practice)."""
    if manifest is None:
        return 1.0
    value = manifest.data["assignment"].get("carried_forward", 1.0)
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) and 0 <= value <= 1 else 1.0


# ------------------------------------------------------------------ the run


def cell_errors(cells) -> list[dict]:
    """The cells that raised, from an execution's per-cell record: number, exception type, first line.

    >>> cell_errors([{"index": 2, "error": None}, {"index": 5, "error": {"ename": "NameError",
    ...              "evalue": "name 'x' is not defined\\nmore"}}])
    [{'cell': 6, 'exception': 'NameError', 'message': "name 'x' is not defined"}]
    """
    found = []
    for cell in cells or ():
        error = cell.get("error") if isinstance(cell, dict) else None
        if isinstance(error, dict):
            lines = str(error.get("evalue", "")).strip().splitlines()
            index = cell.get("index")
            # numbered from 1, as a student counts the notebook's cells
            found.append(
                {
                    "cell": index + 1 if isinstance(index, int) else index,
                    "exception": str(error.get("ename", ""))[:100],
                    "message": (lines[0] if lines else "")[:200],
                }
            )
    return found


def _result_from_record(item: _Prepared, row: dict, lateness=None) -> SubmissionResult:
    try:
        raised = json.loads(row.get("cell_errors") or "[]")
    except ValueError:
        raised = []
    result = SubmissionResult(
        path=str(item.path),
        student=item.student,
        assignment=item.assignment,
        exercises=json.loads(row.get("exercises") or "[]"),
        status=row["status"],
        reason=row["reason"],
        score=row["score"],
        max_score=row["max_score"],
        answers=[
            {
                "name": a["name"],
                "score": a["score"],
                "max_score": a["max_score"],
                "feedback": a["feedback"],
                "mistake": a["mistake"],
                "carried_from": _detail_of(a).get("carried_from", []),
            }
            for a in row["answers"]
        ],
        already_graded=True,
        attempt=row["attempt"],
        submitted_at=row.get("submitted_at"),
        submitted_from=row.get("submitted_from") or "",
        cell_errors=raised if isinstance(raised, list) else [],
    )
    if lateness is not None:
        result.late = lateness(result.submitted_at, result.score).to_dict()
    return result


def _detail_of(answer: Mapping) -> dict:
    detail = answer.get("detail")
    if isinstance(detail, str):
        try:
            detail = json.loads(detail or "{}")
        except ValueError:
            return {}
    return detail if isinstance(detail, dict) else {}


def _lateness(manifest: Manifest | None):
    """score -> Lateness of an attempt, by the manifest's due time and late policy (None without a due time)."""
    if manifest is None or manifest.due is None:
        return None
    from robocourse.assignments.late import LateError, late_policy

    try:
        policy = late_policy(manifest.late)
    except LateError as error:
        raise PipelineError(f"{manifest.path}: {error}") from None
    due = manifest.due
    maximum = max((float(e.get("points") or 0) for e in manifest.students.values()), default=0.0)
    return lambda submitted_at, score: policy.assess(submitted_at, due, max_score=maximum, score=score)


def _finish(item: _Prepared, execution, gradebook, exercise_of: Mapping, lateness=None) -> SubmissionResult:
    """Score one submission (run, or `execution` None when it was not), record it, and say what happened."""
    status = execution.status if execution is not None else item.status
    assert status is not None  # a submission that is not run has the status that says why
    reason = execution.reason if execution is not None else item.reason
    warnings = list(execution.warnings) if execution is not None else []
    if status == Status.GRADED and item.flags:
        status, reason = Status.TAMPERED, "; ".join(item.flags)
    elif item.flags:
        reason = f"{reason} (and: {'; '.join(item.flags)})"
    answers = _scored_answers(item, execution, status, exercise_of)
    score = sum(a["score"] for a in answers)
    max_score = sum(a["max_score"] for a in answers)
    result = SubmissionResult(
        path=str(item.path),
        student=item.student,
        assignment=item.assignment,
        exercises=item.exercises,
        status=status,
        reason=reason,
        score=score,
        max_score=max_score,
        answers=[
            {k: a[k] for k in ("name", "score", "max_score", "feedback", "mistake", "carried_from")} for a in answers
        ],
        flags=list(item.flags),
        warnings=warnings,
        seconds=execution.seconds if execution else 0.0,
        submitted_at=item.submitted_at,
        submitted_from=item.submitted_from,
        cell_errors=cell_errors(execution.cells) if execution is not None else [],
    )
    if lateness is not None:
        result.late = lateness(item.submitted_at, score).to_dict()
    if gradebook is not None and item.student is not None and item.assignment is not None and item.digest:
        _record(gradebook, item, execution, result, answers)
    elif gradebook is not None and item.student is None and item.assignment is not None:
        # Graded for no one: kept so the instructor's report can list the file.
        gradebook.note_unidentified(item.assignment, str(item.path), status, reason, item.digest, item.submitted_at)
    return result


def _scored_answers(item: _Prepared, execution, status: str, exercise_of: Mapping) -> list[dict]:
    """Each expected answer scored, with its exercise, its kind and the value as sent."""
    sent = execution.answers if execution is not None else {}
    answers = score_answers(
        item.specs,
        sent,
        status=status,
        reveal_reference=item.policy.get("feedback") == "reference",
        carried_forward=item.carried_forward,
    )
    for answer in answers:
        answer["exercise"] = exercise_of.get(answer["name"], "")
        # Kept with the grade: the answer's kind and the value as sent, for the feedback page's
        # pictures and the report's comparisons across students.
        answer["detail"] = {**answer["detail"], "kind": item.specs[answer["name"]].kind}
        if isinstance(sent.get(answer["name"]), Mapping) and "value" in sent[answer["name"]]:
            answer["detail"]["student"] = sent[answer["name"]]["value"]
    return answers


def _record(gradebook, item: _Prepared, execution, result: SubmissionResult, answers: list[dict]) -> None:
    """The attempt into the gradebook, with its log and cell timings; `result` learns its attempt number."""
    from .gradebook import AnswerScore, SubmissionRecord

    assert item.student is not None and item.assignment is not None  # _finish records identified attempts only
    log = execution.log if execution is not None else ""
    if result.warnings:
        log = "".join(f"[warning] {w}\n" for w in result.warnings) + log
    record = SubmissionRecord(
        student_id=item.student,
        assignment_id=item.assignment,
        path=str(item.path),
        content_hash=item.digest,
        status=result.status,
        reason=result.reason,
        score=result.score,
        max_score=result.max_score,
        answers=tuple(
            AnswerScore(a["name"], a["score"], a["max_score"], a["feedback"], a["mistake"], a["exercise"], a["detail"])
            for a in answers
        ),
        exercises=tuple(item.exercises),
        submitted_at=item.submitted_at,
        submitted_from=item.submitted_from,
        cell_timing=tuple(execution.cells) if execution is not None else (),
        execution_log=log,
        cell_errors=tuple(result.cell_errors),
    )
    submission_id = gradebook.record(record)
    if submission_id is None:  # another grade run recorded the same content meanwhile
        result.already_graded = True
    rows = _recorded_rows(gradebook, item)
    if rows:
        result.attempt = rows[0]["attempt"]


def _recorded_rows(gradebook, item: _Prepared) -> list[dict]:
    """The gradebook's attempts of this student at this assignment with this submission's content."""
    return [
        r
        for r in gradebook.submissions(student_id=item.student, assignment_id=item.assignment)
        if r["content_hash"] == item.digest
    ]


def _exercise_map(manifest: Manifest | None, item: _Prepared) -> dict:
    """Answer variable -> exercise id: from the manifest (assigned) or the notebook's metadata (practice)."""
    if manifest is not None and item.student in manifest.students:
        return {
            a["variable"]: e["exercise"] for e in manifest.students[item.student]["exercises"] for a in e["answers"]
        }
    return item.exercise_of


def _register(gradebook, manifest: Manifest) -> None:
    from robocourse.assignments.assignment import ATTEMPTS

    rules = manifest.rules
    attempts = rules.get("attempts", "latest")
    totals = [float(entry.get("points") or 0) for entry in manifest.students.values()]
    gradebook.upsert_assignment(
        manifest.assignment_id,
        manifest.data["assignment"].get("title", ""),
        policy=attempts if attempts in ATTEMPTS else "latest",
        max_score=max(totals, default=0.0),
        shows_reference=rules.get("feedback") == "reference",
        due=manifest.due,
        late=manifest.late or None,
    )
    # The manifest (seeds, no secret, no references) lets the report recompute every variant.
    gradebook.store_manifest(manifest.assignment_id, manifest.data)
    for sid, entry in manifest.students.items():
        gradebook.upsert_student(sid, str(entry.get("name", "")), str(entry.get("email", "")))


def grade_submissions(
    paths: Iterable[str | os.PathLike],
    *,
    manifest: Manifest | None = None,
    db: str | os.PathLike | None = None,
    jobs: int | None = None,
    limits: Mapping | None = None,
    executor=None,
    allow_unsandboxed: bool = False,
    window_notebooks: int | None = None,
    window_bytes: int = 64 * 1024 * 1024,
    found: list | None = None,
    fork: bool = True,
    times: Mapping | None = None,
    check_assigned: bool = True,
) -> Iterator[SubmissionResult]:
    """Grade every notebook under `paths`; yields each SubmissionResult as it is recorded.

    `db` is the gradebook file (None: nothing recorded and nothing resumed); `jobs` the
    number of parallel kernels (None: the cores available); `limits` overrides of
    ``sandbox.Limits``; `executor` an ``executor.Executor`` to use instead of
    ``make_executor(jobs)`` (it is not closed here).  `found` is the output of
    ``discover_notebooks`` when the caller already has it (for a progress bar's total).
    `fork=False` starts every kernel with bwrap instead of forking it from a zygote (the
    grades are the same; it is slower).  `times` maps file names (or paths relative to the
    PATH given) to submission times (``read_submission_times``).

    Without a manifest, a batch holding assigned notebooks raises PipelineError before any
    gradebook is written (``check_assigned=False``: the caller has checked already).
    """
    from .gradebook import Gradebook
    from .kernels.executor import default_jobs, make_executor, prestart

    found = discover_notebooks(paths) if found is None else found
    if manifest is None and check_assigned:
        refuse_assigned_without_manifest(found)
    if executor is None and found:
        prestart(fork)  # the zygote imports while the notebooks are read
    lateness = _lateness(manifest)
    gradebook = Gradebook(Path(db)) if db is not None else None
    # A cluster executor (Dask) says how many jobs it runs at once; size windows by that.
    workers = jobs or getattr(executor, "slots", None) or default_jobs()
    executors = _ExecutorOnDemand(
        executor,
        lambda: make_executor(min(workers, max(1, len(found))), allow_unsandboxed=allow_unsandboxed, fork=fork),
    )

    def finish(item, execution):
        return _finish(item, execution, gradebook, _exercise_map(manifest, item), lateness)

    try:
        if gradebook is not None and manifest is not None:
            _register(gradebook, manifest)
        # Each window is one executor.run: large enough that the warm spare kernels pay off,
        # small enough (and capped in bytes) that memory stays bounded.
        window = window_notebooks or max(16, 8 * workers)
        specs = _SpecCache(manifest)
        pending: list[_Prepared] = []
        held = 0
        for index, (path, root) in enumerate(found):
            item = _prepare(index, path, root, manifest, specs, times)
            if _already_recorded(gradebook, item):
                yield _result_from_record(item, _recorded_rows(gradebook, item)[0], lateness)
                continue
            pending.append(item)
            held += item.size
            if len(pending) >= window or held >= window_bytes:
                yield from _run_window(pending, executors, limits, finish)
                pending, held = [], 0
        if pending:
            yield from _run_window(pending, executors, limits, finish)
    finally:
        executors.close()
        if gradebook is not None:
            gradebook.close()


def _already_recorded(gradebook, item: _Prepared) -> bool:
    """Whether the gradebook holds this very attempt (same student, assignment and file digest)."""
    return bool(
        gradebook is not None
        and item.student
        and item.assignment
        and item.digest
        and gradebook.is_recorded(item.student, item.assignment, item.digest)
    )


class _ExecutorOnDemand:
    """The executor given, or one made when a window first has a notebook to run (closed at the end)."""

    def __init__(self, given, make):
        self.given, self.make, self.own = given, make, None

    def get(self):
        if self.given is None and self.own is None:
            self.own = self.make()
        return self.given if self.given is not None else self.own

    def close(self) -> None:
        if self.own is not None:
            self.own.close()


def _run_window(pending: list[_Prepared], executors: _ExecutorOnDemand, limits, finish) -> Iterator[SubmissionResult]:
    """One window: the submissions that do not run finished at once, the others in one executor.run."""
    from .kernels.executor import ExecutionJob

    batch = {item.key: item for item in pending}
    runnable = [item for item in pending if item.notebook is not None]
    for item in pending:
        if item.notebook is None:
            yield finish(item, None)
    if runnable:
        executor = executors.get()
        job_list = [
            ExecutionJob(
                item.key,
                item.notebook,
                [{"name": name, "encoding": dict(spec.encoding)} for name, spec in item.specs.items()],
                dict(limits or {}) or None,
                validated=True,  # _prepare loaded it: parsed and checked once
            )
            for item in runnable
        ]
        for item in runnable:
            item.notebook = None  # the job holds it now; freed when the window is done
        for key, execution in executor.run(job_list):
            yield finish(batch[key], execution)
        del job_list


def summary_table(results: list) -> str:
    """The end-of-batch table: one line per submission, then counts per status."""
    if not results:
        return "no submissions"
    rows = [("student", "score", "status", "notebook")]
    # Results arrive in the order they finish; the table reads better in roster order.
    results = sorted(results, key=lambda r: (r.student or "", r.path))
    for r in results:
        status = r.status + (" (already graded)" if r.already_graded else "")
        rows.append((r.student or "?", f"{format_points(r.score)}/{format_points(r.max_score)}", status, r.path))
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    lines = ["  ".join(f"{cell:<{widths[i]}}" if i < 3 else cell for i, cell in enumerate(row)) for row in rows]
    counts: dict = {}
    for r in results:
        counts[r.status] = counts.get(r.status, 0) + 1
    fresh = sum(1 for r in results if not r.already_graded)
    lines.append("")
    lines.append(
        f"{len(results)} submission{'s' if len(results) != 1 else ''} ({fresh} graded now, "
        f"{len(results) - fresh} already in the gradebook): "
        + ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    )
    carried = [r for r in results if any(a.get("carried_from") for a in r.answers)]
    if carried:
        count = sum(1 for r in carried for a in r.answers if a.get("carried_from"))
        lines.append(
            f"carried forward: {count} answer{'s' if count != 1 else ''} in {len(carried)} "
            f"submission{'s' if len(carried) != 1 else ''} scored from the student's own earlier answers "
            "(see each answer's carried_from)"
        )
    for r in results:
        if r.status != "graded" and r.reason and not r.already_graded:
            lines.append(f"  {Path(r.path).name}: {r.status}: {r.reason[:200]}")
        late = r.late or {}
        if late.get("note") and (late.get("penalty") or not late.get("accepted", True)) and not r.already_graded:
            lines.append(f"  {Path(r.path).name}: late: {late['note']}")
        for raised in r.cell_errors:
            lines.append(
                f"  {Path(r.path).name}: cell {raised.get('cell')} raised {raised.get('exception')}: "
                f"{str(raised.get('message', ''))[:160]}"
            )
    return "\n".join(lines)
