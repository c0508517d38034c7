"""The pipeline's parts that need no kernel: finding submissions, whose they are, limits, scoring, resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robocourse.exercises.rotations import ELEMENTARY_ROTATION
from robocourse.grader.pipeline import (
    Manifest,
    PipelineError,
    SubmissionResult,
    _prepare,
    _SpecCache,
    discover_notebooks,
    grade_submissions,
    grading_limits,
    identify_student,
    load_manifest,
    score_answers,
    strip_check_cells,
    summary_table,
)

STUDENTS = {
    "s001": {"notebook": "hw1-s001.ipynb", "exercises": []},
    "s002": {"notebook": "hw1-s002.ipynb", "exercises": []},
    "s0012": {"notebook": "hw1-s0012.ipynb", "exercises": []},
    "jane.doe": {"notebook": "hw1-jane.doe.ipynb", "exercises": []},
}
MANIFEST = Manifest({"assignment": {"id": "hw1", "exercises": []}, "students": STUDENTS}, Path("manifest.json"))


@pytest.mark.parametrize(
    "relative, student",
    [
        ("hw1-s001.ipynb", "s001"),  # the notebook assign issued
        ("s002.ipynb", "s002"),  # named by the roster id
        ("s002/hw1/anything.ipynb", "s002"),  # nbgrader's submitted/<student>/<assignment>/
        ("Doe Jane_s0012_1234_hw1.ipynb", "s0012"),  # an LMS download naming the id as a word
        ("Jane Doe_jane.doe_hw1.ipynb", "jane.doe"),
        ("s0013.ipynb", None),  # no roster id as a whole word
        ("s001_s002.ipynb", None),  # two ids of one length: ambiguous
        ("xs001.ipynb", None),
    ],
)
def test_student_is_identified_by_location(tmp_path, relative, student):
    path = tmp_path / relative
    assert identify_student(path, tmp_path, MANIFEST) == student


def test_folder_above_the_given_path_does_not_count(tmp_path):
    # The grader's own folders (above the PATH given) are not the student's.
    root = tmp_path / "s001" / "downloads"
    assert identify_student(root / "unnamed.ipynb", root, MANIFEST) is None


def test_metadata_never_identifies_the_student(tmp_path):
    from robocourse.exercises.notebook import build_notebook, write_notebook

    nb = build_notebook([ELEMENTARY_ROTATION.variant(seed=1)], student="s001", assignment="hw1")
    path = write_notebook(nb, tmp_path / "submission.ipynb")
    assert identify_student(path, tmp_path, MANIFEST) is None


def test_discovery_finds_notebooks_once_sorted_and_skips_checkpoints(tmp_path):
    for name in ("b.ipynb", "a/c.ipynb", ".ipynb_checkpoints/b-checkpoint.ipynb", "a/notes.txt", ".hidden.ipynb"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("{}")
    found = discover_notebooks([tmp_path, tmp_path / "b.ipynb"])
    assert [p.relative_to(tmp_path).as_posix() for p, _ in found] == ["a/c.ipynb", "b.ipynb"]


@pytest.mark.parametrize(
    "setup, message",
    [
        (lambda d: [d / "missing"], "no such file or folder"),
        (lambda d: [d], "no notebooks"),
        (lambda d: [], "at least one"),
    ],
)
def test_bad_paths_are_one_clear_error(tmp_path, setup, message):
    with pytest.raises(PipelineError, match=message):
        discover_notebooks(setup(tmp_path))


@pytest.mark.parametrize(
    "text, message",
    [
        ("not json", "not JSON"),
        ("[]", "not an assignment manifest"),
        ('{"assignment": {"id": "a"}, "students": {"s": 1}}', "has no exercises"),
    ],
)
def test_a_manifest_that_is_not_one_is_refused(tmp_path, text, message):
    path = tmp_path / "manifest.json"
    path.write_text(text)
    with pytest.raises(PipelineError, match=message):
        load_manifest(path)
    with pytest.raises(PipelineError, match="no such manifest"):
        load_manifest(tmp_path / "other.json")


def test_manifest_finds_the_course_secret_above_it(tmp_path):
    from robocourse.assignments.assignment import assign, init_course, read_course

    init_course(tmp_path)
    assign(tmp_path / "hw1.toml", tmp_path / "roster.csv", tmp_path / "out")
    manifest = load_manifest(tmp_path / "out")
    assert manifest.secret == read_course(tmp_path / "course.toml").secret
    assert manifest.assignment_id == "hw1" and set(manifest.students) == {"s001", "s002"}


def test_timeout_sets_cell_and_notebook_limits():
    assert grading_limits(10) == {"cell_timeout_s": 10.0, "notebook_timeout_s": 40.0}
    assert grading_limits(None) == {}
    with pytest.raises(PipelineError, match="positive"):
        grading_limits(0)


def test_check_cells_are_stripped_before_grading():
    from robocourse.exercises.notebook import build_notebook

    nb = build_notebook([ELEMENTARY_ROTATION.variant(seed=1)])
    count = len(nb.cells)
    strip_check_cells(nb)
    assert len(nb.cells) == count - 1
    assert all("check_in_kernel" not in cell.source for cell in nb.cells)


def test_scores_come_from_the_specs_with_partial_credit_and_named_mistakes():
    spec = ELEMENTARY_ROTATION.variant(seed=2).answers()[0]
    reference = spec.reference
    transposed = [list(row) for row in zip(*reference)]
    scored = score_answers({"R": spec}, {"R": {"value": transposed}})
    assert scored[0]["score"] == 0 and scored[0]["mistake"] == "transpose"
    scored = score_answers({"R": spec}, {"R": {"value": reference}})
    assert scored[0]["score"] == spec.points and scored[0]["feedback"] == "correct"
    scored = score_answers({"R": spec}, {"R": {"value": reference}}, status="timeout")
    assert scored[0]["score"] == spec.points  # a value read before the timeout still counts
    scored = score_answers({"R": spec}, {"R": {"error": "missing", "reason": "x"}}, status="timeout")
    assert scored[0]["score"] == 0 and "timeout" in scored[0]["feedback"]


def test_trajectory_answers_record_samples_and_the_band_for_the_feedback_plot():
    from robocourse.exercises.catalogue import load

    variant = load("trajectory-samples").variant(3)
    spec = next(s for s in variant.answers() if s.name == "q")
    samples = [x + 0.001 for x in spec.reference]
    detail = score_answers({"q": spec}, {"q": {"value": samples}})[0]["detail"]
    series = detail["series"]
    assert series["t"] == [float(t) for t in spec.options["times"]]
    assert [row[0] for row in series["student"]] == pytest.approx(samples)
    assert all(lo[0] < ref < hi[0] for lo, ref, hi in zip(series["lower"], spec.reference, series["upper"]))
    assert "reference" not in detail
    # An unreadable answer gets no plot, not an error.
    assert score_answers({"q": spec}, {"q": {"value": "text"}})[0]["detail"] == {}


def test_invalid_files_are_refused_without_a_kernel(tmp_path):
    cache = _SpecCache(None)
    for name, data in (
        ("nojson", b"{not json"),
        ("latin", b"\xff\xfe"),
        ("v3", json.dumps({"nbformat": 3}).encode()),
        ("path", b"/etc/shadow"),
    ):
        path = tmp_path / f"{name}.ipynb"
        path.write_bytes(data)
        item = _prepare(0, path, tmp_path, None, cache)
        assert item.status == "invalid-notebook" and item.notebook is None, (name, item.reason)
        assert "cannot read" not in item.reason  # the content is never taken for a path


def test_practice_notebooks_need_a_valid_signature_and_assigned_ones_a_manifest(tmp_path):
    from robocourse.exercises.notebook import build_notebook, write_notebook

    nb = build_notebook([ELEMENTARY_ROTATION.variant(seed=1)])
    nb.metadata["robocourse"]["variants"][0]["seed"] = 2
    item = _prepare(0, write_notebook(nb, tmp_path / "edited.ipynb"), tmp_path, None, _SpecCache(None))
    assert item.status == "tampered"
    nb = build_notebook(
        [ELEMENTARY_ROTATION.variant(seed=1)], student="s1", assignment="hw1", key="k" * 32, signed_with="course"
    )
    item = _prepare(1, write_notebook(nb, tmp_path / "assigned.ipynb"), tmp_path, None, _SpecCache(None))
    assert item.status == "needs-manifest" and "--assignment" in item.reason


def test_results_that_did_not_run_are_recorded_and_resumed(tmp_path):
    from robocourse.grader.gradebook import Gradebook

    (tmp_path / "broken.ipynb").write_text("{")
    db = tmp_path / "gb.sqlite"
    first = list(grade_submissions([tmp_path], db=db))
    second = list(grade_submissions([tmp_path], db=db))
    assert [r.status for r in first] == ["invalid-notebook"] and not first[0].already_graded
    assert [r.status for r in second] == ["invalid-notebook"] and second[0].already_graded
    with Gradebook(db) as gb:
        assert len(gb.submissions()) == 1


def test_summary_table_names_each_status_and_reason():
    results = [
        SubmissionResult("a/s1.ipynb", "s1", "hw1", [], "graded", score=2, max_score=2),
        SubmissionResult("a/s2.ipynb", "s2", "hw1", [], "timeout", "cell 3 ran too long", 0, 2),
        SubmissionResult("a/s3.ipynb", "s3", "hw1", [], "graded", score=1.5, max_score=2, already_graded=True),
    ]
    table = summary_table(results)
    assert "s2.ipynb: timeout: cell 3 ran too long" in table
    assert "(already graded)" in table and "1.5/2" in table
    assert "3 submissions (2 graded now, 1 already in the gradebook)" in table


def test_the_batch_streams_through_the_executor_in_bounded_windows(tmp_path):
    from robocourse.exercises.notebook import build_notebook, write_notebook
    from robocourse.grader.kernels.execute import ExecutionResult
    from robocourse.grader.kernels.executor import Executor

    class Recording(Executor):
        """Stands in for the sandboxed pool: says every answer is R = the identity."""

        def __init__(self):
            self.sizes = []

        def run(self, jobs):
            jobs = list(jobs)
            self.sizes.append(len(jobs))
            for job in jobs:
                assert all("check_in_kernel" not in cell["source"] for cell in job.notebook["cells"])
                identity = {"$array": {"dtype": "float", "shape": [3, 3], "data": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]}}
                yield (
                    job.key,
                    ExecutionResult(
                        "graded",
                        answers={"R": {"value": identity}},
                        cells=[{"index": 1, "seconds": 0.01, "error": None}],
                    ),
                )

    for seed in range(7):
        write_notebook(build_notebook([ELEMENTARY_ROTATION.variant(seed=seed)]), tmp_path / f"p{seed}.ipynb")
    executor = Recording()
    results = list(grade_submissions([tmp_path], db=tmp_path / "gb.sqlite", executor=executor, window_notebooks=3))
    assert executor.sizes == [3, 3, 1]
    assert len(results) == 7 and all(r.status == "graded" and r.max_score == 2 for r in results)
    # The identity is wrong for every drawn rotation: graded 0, recorded with its exercise.
    assert all(r.score == 0 for r in results)
    from robocourse.grader.gradebook import Gradebook

    with Gradebook(tmp_path / "gb.sqlite") as gb:
        rows = gb.submissions()
    assert len(rows) == 7 and {a["exercise"] for r in rows for a in r["answers"]} == {"rotation-elementary"}


def test_reference_reaches_the_feedback_only_when_the_assignment_says_so(tmp_path):
    from robocourse.assignments.assignment import AssignmentError, assign, init_course, read_assignment
    from robocourse.grader.feedback import render_page

    init_course(tmp_path)
    text = (tmp_path / "hw1.toml").read_text()
    assert 'feedback = "scores"' in text
    (tmp_path / "hw1.toml").write_text(text.replace('feedback = "scores"', 'feedback = "reference"'))
    manifest = assign(tmp_path / "hw1.toml", tmp_path / "roster.csv", tmp_path / "out")
    assert manifest["assignment"]["policy"]["feedback"] == "reference"
    (tmp_path / "bad.toml").write_text(text.replace('feedback = "scores"', 'feedback = "all"'))
    with pytest.raises(AssignmentError, match="'feedback' must be one of scores, reference"):
        read_assignment(tmp_path / "bad.toml")

    spec = ELEMENTARY_ROTATION.variant(seed=2).answers()[0]
    hidden = score_answers({"R": spec}, {"R": {"value": [[1, 0, 0]] * 3}})[0]
    shown = score_answers({"R": spec}, {"R": {"value": [[1, 0, 0]] * 3}}, reveal_reference=True)[0]
    assert "reference" not in hidden["detail"] and shown["detail"]["reference"] == spec.reference
    row = {
        "attempt": 1,
        "score": 0,
        "max_score": 2,
        "status": "graded",
        "reason": "",
        "answers": [{**shown, "detail": json.dumps(shown["detail"])}],
    }
    number = repr(spec.reference[0][1])[:6]
    assert number in render_page(row, {"id": "s1"}, {"id": "hw1", "reveal": "reference"})
    assert number not in render_page(row, {"id": "s1"}, {"id": "hw1", "reveal": "none"})


def test_a_run_that_failed_on_the_graders_side_is_graded_again(tmp_path):
    from robocourse.exercises.notebook import build_notebook, write_notebook
    from robocourse.grader.gradebook import Gradebook
    from robocourse.grader.kernels.execute import ExecutionResult
    from robocourse.grader.kernels.executor import Executor

    class Flaky(Executor):
        """No kernel starts on the first run; on the second, every answer is R = the identity."""

        def __init__(self, status):
            self.status, self.ran = status, 0

        def run(self, jobs):
            for job in jobs:
                self.ran += 1
                if self.status != "graded":
                    yield job.key, ExecutionResult(self.status, "the kernel did not start: zygote gone")
                    continue
                identity = {"$array": {"dtype": "float", "shape": [3, 3], "data": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]}}
                yield job.key, ExecutionResult("graded", answers={"R": {"value": identity}})

    write_notebook(build_notebook([ELEMENTARY_ROTATION.variant(seed=1)]), tmp_path / "p1.ipynb")
    db = tmp_path / "gb.sqlite"
    first = list(grade_submissions([tmp_path], db=db, executor=Flaky("sandbox-error")))
    retry = Flaky("graded")
    second = list(grade_submissions([tmp_path], db=db, executor=retry))
    third = list(grade_submissions([tmp_path], db=db, executor=retry))
    assert [r.status for r in first] == ["sandbox-error"]
    assert [r.status for r in second] == ["graded"] and not second[0].already_graded
    assert third[0].already_graded and retry.ran == 1  # a grade that stands is not rerun
    with Gradebook(db) as gb:
        rows = gb.submissions()
    assert [(r["status"], r["attempt"]) for r in rows] == [("graded", 1)]
