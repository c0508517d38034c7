"""The answer wire (issue 12/15): budgets fixed before decoding, honest forms read as written,
a function refused where a derivation is asked for, feedback that never shows a type or a
repr, answers captured after their own cell, and raising cells reported.

The encoder is run in-process here (as the extraction cell runs it); the tests that need a
kernel run one honest notebook in the sandbox each.
"""

import doctest
import io
import json
import sqlite3
import sys
import tracemalloc

import numpy as np
import pytest
import sympy

from robocourse.exercises import kinds
from robocourse.grader.extract import (
    RESULT_MARKER,
    TooLargeError,
    assigning_cells,
    decode_value,
    extraction_code,
    merge_captured,
    parse_extraction_output,
    validate_requests,
)
from robocourse.grader.kernels.sandbox import Limits, sandbox_unavailable_reason
from robocourse.wire import decode as wire_decode
from robocourse.wire import encoder as wire_encoder

LIMITS = Limits(answer_elements=10_000, answer_bytes=200_000, answer_depth=8, answer_seconds=5)
needs_sandbox = pytest.mark.skipif(
    sandbox_unavailable_reason() is not None, reason=f"no sandbox here: {sandbox_unavailable_reason()}"
)


def run_encoder(namespace, requests, nonce="a" * 32, limits=LIMITS):
    code = extraction_code(requests, nonce, limits)
    captured, saved = io.StringIO(), sys.stdout
    sys.stdout = captured
    try:
        exec(code, dict(namespace))
    finally:
        sys.stdout = saved
    return captured.getvalue()


def extract(namespace, requests, limits=LIMITS):
    requests = validate_requests(requests)
    return parse_extraction_output(run_encoder(namespace, requests, limits=limits), "a" * 32, requests, limits)


def forged(answers, nonce="b" * 32):
    """The result line a kernel that forges its output could print."""
    payload = json.dumps({"answers": answers})
    return f"\n{RESULT_MARKER}{nonce}:{len(payload)}:{payload}\n"


SYMBOLIC = {"type": "symbolic", "symbols": ["t"], "points": [[0.2], [0.7]]}
TYPE_LEAKS = ("builtins.", "sympy.core", "numpy.", "object at 0x", "<class", "__main__", "Traceback")


@pytest.mark.parametrize("module", [wire_decode, wire_encoder])
def test_doctests_of_the_wire_modules(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


# ------------------------------------------------------------------ budgets before decoding

BOMBS = {
    "zero-size-huge-first-dimension": {"$array": {"dtype": "float", "shape": [10**18, 0], "data": []}},
    "zero-size-huge-last-dimension": {"$array": {"dtype": "int", "shape": [0, 10**18], "data": []}},
    "many-dimensions": {"$array": {"dtype": "float", "shape": [1] * 40, "data": [1.0]}},
    "product-over-budget": {"$array": {"dtype": "float", "shape": [10**5, 10**5, 0], "data": []}},
    "wide-list": [[]] * 12_000,  # over the elements, within the message's tokens
    "deep-list": json.loads("[" * 30 + "]" * 30),
    "long-text": "x" * 100_000,
    "nested-object-array": {
        "$array": {
            "dtype": "object",
            "shape": [2],
            "data": [{"$array": {"dtype": "float", "shape": [0, 10**17], "data": []}}, 1.0],
        }
    },
}


@pytest.mark.parametrize("name", sorted(BOMBS))
def test_a_value_over_budget_is_too_large_for_that_answer_only(name):
    requests = validate_requests([{"name": "bomb"}, {"name": "R"}])
    line = forged({"bomb": {"value": BOMBS[name]}, "R": {"value": [[1.0, 0.0], [0.0, 1.0]]}})
    tracemalloc.start()
    try:
        answers = parse_extraction_output(line, "b" * 32, requests, LIMITS)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert answers["bomb"]["error"] == "too-large", answers["bomb"]
    assert answers["R"] == {"value": [[1.0, 0.0], [0.0, 1.0]]}
    assert peak < 50 * 2**20
    result = kinds.compare("matrix", answers["bomb"], [[1, 0], [0, 1]])
    assert result.fraction == 0 and result.mistake == "too-large" and "too large" in result.feedback


@pytest.mark.parametrize("name", sorted(BOMBS))
def test_the_comparison_layer_refuses_bombs_given_to_it_directly(name):
    result = kinds.compare("matrix", BOMBS[name], [[1, 0], [0, 1]])
    assert result.fraction == 0 and result.mistake in ("too-large", "shape"), result


def test_zero_size_array_within_budget_is_still_read():
    value = decode_value({"$array": {"dtype": "float", "shape": [3, 0], "data": []}}, LIMITS)
    assert value.shape == (3, 0)
    with pytest.raises(TooLargeError):
        decode_value({"$array": {"dtype": "float", "shape": [3, 0, 10**9], "data": []}}, LIMITS)


def test_a_forged_message_with_too_many_values_is_not_parsed():
    requests = validate_requests([{"name": "R"}])
    tokens = "[" + ",".join(["[]"] * 200_000) + "]"  # within the characters, far over the tokens
    line = forged({"R": {"value": json.loads(tokens)}})
    with pytest.raises(wire_decode.ExtractionError, match="more values"):
        parse_extraction_output(line, "b" * 32, requests, Limits(answer_elements=10_000))


def test_the_encoder_refuses_over_budget_values_in_the_kernel_too():
    answers = extract(
        {"shape": np.empty((10**18, 0)), "fine": np.eye(2), "text": "y" * 70_000},
        [{"name": "shape"}, {"name": "fine"}, {"name": "text"}],
        limits=Limits(answer_bytes=1 << 20, answer_elements=10_000, answer_depth=8),
    )
    assert answers["shape"]["error"] == "too-large" and answers["text"]["error"] == "too-large"
    assert "value" in answers["fine"]
    assert "too large" in answers["shape"]["feedback"]


def test_answers_share_the_message_budget():
    limits = Limits(answer_elements=1000, answer_bytes=8000, answer_depth=8)
    # Each alone fits its per-answer budget; together they pass the message's.
    values = {f"a{i}": np.zeros(900) for i in range(6)}
    answers = extract(values, [{"name": n} for n in values], limits=limits)
    sizes = ["value" in answers[n] for n in values]
    assert sizes[0] and not all(sizes)
    assert all(answers[n]["error"] == "too-large" for n, ok in zip(values, sizes) if not ok)


# ------------------------------------------------------------------ honest forms


def test_complex_array_with_zero_imaginary_parts_is_read_as_real():
    roots = np.roots([1.0, -3.0, 2.0]).astype(complex)  # what np.roots gives beside complex roots
    answers = extract(
        {"r": roots, "e": np.linalg.eig(np.diag([2.0, 1.0]))[0].astype(complex), "z": np.array([1 + 1e-3j, 2.0])},
        [{"name": "r"}, {"name": "e"}, {"name": "z"}],
    )
    assert kinds.compare("vector", answers["r"], sorted(np.roots([1, -3, 2]), reverse=True)).correct
    assert kinds.compare("vector", answers["e"], [2.0, 1.0]).correct
    assert kinds.compare("vector", answers["z"], [1.0, 2.0]).mistake == "complex"
    assert kinds.compare("scalar", {"$complex": [0.5, 0.0]}, 0.5).correct


def test_sympy_list_of_lists_and_object_array_are_read_as_the_matrix():
    t = sympy.Symbol("t")
    reference = "Matrix([[cos(t), -sin(t)], [sin(t), cos(t)]])"
    rows = [[sympy.cos(t), -sympy.sin(t)], [sympy.sin(t), sympy.cos(t)]]
    array = np.array(rows, dtype=object)
    column = [sympy.cos(t), sympy.sin(t)]
    answers = extract(
        {"rows": rows, "array": array, "column": column, "matrix": sympy.Matrix(rows)},
        [{"name": n, "encoding": SYMBOLIC} for n in ("rows", "array", "column", "matrix")],
    )
    options = {"symbols": ["t"], "points": SYMBOLIC["points"]}
    for name in ("rows", "array", "matrix"):
        assert kinds.compare("symbolic", answers[name], reference, options).correct, (name, answers[name])
    assert kinds.compare("symbolic", answers["column"], "Matrix([cos(t), sin(t)])", options).correct


def test_a_numeric_function_does_not_earn_a_derivations_marks():
    import math

    answers = extract(
        {"f": lambda t: math.sin(t) * t, "g": np.vectorize(lambda t: t)},
        [{"name": "f", "encoding": SYMBOLIC}, {"name": "g", "encoding": SYMBOLIC}],
    )
    options = {"symbols": ["t"], "points": SYMBOLIC["points"]}
    for name in ("f", "g"):
        assert answers[name]["error"] == "wrong-type", answers[name]
        result = kinds.compare("symbolic", answers[name], "t*sin(t)", options)
        assert result.fraction == 0 and result.mistake == "wrong-type"
        assert "sympy expression" in result.feedback and "not def or lambda" in result.feedback
    # Where the question asks for a function, a function is what is evaluated.
    allowed = extract({"f": lambda t: math.sin(t) * t}, [{"name": "f", "encoding": {**SYMBOLIC, "function": True}}])
    assert kinds.compare("symbolic", allowed["f"], "t*sin(t)", options).correct
    assert kinds.get_kind("symbolic").encoding({**options, "function": True})["function"] is True


def test_the_answer_cell_comment_says_a_sympy_expression_is_expected():
    from robocourse.exercises.notebook import build_notebook
    from robocourse.exercises.rotations import SYMBOLIC_COMPOSITION as ex

    nb = build_notebook([ex.variant(seed=1)])
    sources = [c.source for c in nb.cells if "answer" in c.metadata.get("robocourse", {})]
    assert sources and all("not as a Python function" in s for s in sources)


class _Odd:
    def __repr__(self):
        return "<_Odd object at 0xdeadbeef>"


ODD_VALUES = {
    "obj": _Odd(),
    "expr": sympy.Symbol("theta") * 2,
    "func": len,
    "text": "0.5",
    "none": None,
    "strings": np.array(["a", "b"]),
    "flags": np.array([True, False]),
    "d": {"a": 1},
    "bigint": 2**2000,
    "nested": [[1, 2], [3]],
}


@pytest.mark.parametrize(
    "kind,reference,options",
    [
        ("scalar", 1.0, {}),
        ("matrix", [[1.0, 0.0], [0.0, 1.0]], {}),
        ("symbolic", "t", {"symbols": ["t"], "points": SYMBOLIC["points"]}),
    ],
)
def test_feedback_never_shows_a_type_path_or_a_repr(kind, reference, options):
    encoding = SYMBOLIC if kind == "symbolic" else {"type": "numeric"}
    answers = extract(ODD_VALUES, [{"name": n, "encoding": encoding} for n in ODD_VALUES])
    for name, entry in answers.items():
        result = kinds.compare(kind, entry, reference, options)
        assert result.fraction == 0, (name, result)
        assert not any(leak in result.feedback for leak in TYPE_LEAKS), (name, result.feedback)
        assert "0xdeadbeef" not in result.feedback and "_Odd" not in result.feedback, (name, result.feedback)
    # The instructor's reason keeps what the value was.
    assert "_Odd" in answers["obj"]["reason"]


# ------------------------------------------------------------------ capture after the answer cell


def test_merge_keeps_the_answer_cells_value_and_says_so():
    final = {
        "q": {"value": [[1.0]]},
        "p": {"value": 2.0},
        "s": {"value": 3.0},
        "u": {"error": "unanswered", "reason": "..."},
    }
    captured = {
        "q": {"cell": 3, "entry": {"value": [0.5, 0.25]}},
        "p": {"cell": 5, "entry": {"error": "unanswered", "reason": "placeholder"}},
        "s": {"cell": 6, "entry": {"value": 3.0}},
    }
    sources = [
        (3, "q = np.array([0.5, 0.25])"),
        (4, "x = q"),
        (5, "p = ..."),
        (6, "s = 3.0"),
        (9, "q = sp.Matrix([theta1, theta2])"),
        (11, "p = 2.0"),
    ]
    merged = merge_captured(final, captured, sources)
    assert merged["q"]["value"] == [0.5, 0.25]
    assert merged["q"]["note"] == "`q` was reassigned in cell 10; the value from its answer cell (cell 4) was graded"
    assert merged["p"] == {"value": 2.0}  # the placeholder was left: the later value counts
    assert merged["s"] == {"value": 3.0} and merged["u"]["error"] == "unanswered"
    result = kinds.compare("vector", merged["q"], [0.5, 0.25])
    assert result.correct


def test_a_captured_answer_is_sent_again_as_its_digest_only():
    from robocourse.grader.extract import capture_request, final_requests

    requests = validate_requests([{"name": "q"}, {"name": "p"}])
    big = np.linspace(0, 1, 5000)
    capture = validate_requests([capture_request(requests[0])])
    taken = parse_extraction_output(run_encoder({"q": big}, capture), "a" * 32, capture, LIMITS)["q"]
    assert "value" in taken and len(taken["digest"]) == 64
    captured = {"q": {"cell": 2, "entry": taken}}
    final = validate_requests(final_requests(requests, captured))
    assert final[0]["digest"] == "only" and "digest" not in final[1]
    for q, changed in ((big, False), (big + 1, True)):
        text = run_encoder({"q": q, "p": 1.5}, final)
        assert len(text) < 1000  # the large answer is not sent twice
        answers = parse_extraction_output(text, "a" * 32, final, LIMITS)
        merged = merge_captured(answers, captured, [(2, "q = ..."), (7, "q = q + 1")])
        assert merged["p"] == {"value": 1.5} and "digest" not in merged["q"]
        assert merged["q"]["value"] is taken["value"]
        assert ("note" in merged["q"]) is changed
    assert "cell 8" in merged["q"]["note"]


def test_assigning_cells_reads_sources_without_running_them():
    cells = [
        (1, "%matplotlib inline"),
        (2, "q, r = 1, 2"),
        (3, "import q"),
        (4, "def q(): pass"),
        (5, "print(q)"),
        (6, "[" * 5000),
        (7, "q += 1"),
    ]
    assert assigning_cells(cells, "q") == [2, 3, 4, 7]


def _ik_notebook(answer_source, later_source):
    from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

    nb = new_notebook()
    nb.cells = [
        new_markdown_cell("IK"),
        new_code_cell("import numpy as np\nimport sympy as sp"),
        new_code_cell(answer_source, metadata={"robocourse": {"answer": "q"}}),
        new_code_cell("theta1, theta2 = sp.symbols('theta1 theta2')"),
        new_code_cell(later_source),
        new_code_cell("y = undefined_name + 1"),
        new_code_cell("z = 1 / 0"),
        new_code_cell("w = ...\nw = 2.5", metadata={"robocourse": {"answer": "w"}}),
    ]
    return nb


@needs_sandbox
def test_a_name_reused_later_keeps_its_answer_cells_value():
    from robocourse.grader.kernels.execute import execute_notebook

    nb = _ik_notebook("q = np.array([0.5, -1.2])", "q = sp.Matrix([theta1, theta2])")
    result = execute_notebook(nb, [{"name": "q"}, {"name": "w"}])
    assert result.status == "graded", result.reason
    assert decode_value(result.answers["q"]["value"]).tolist() == [0.5, -1.2]
    assert result.answers["q"]["note"] == (
        "`q` was reassigned in cell 5; the value from its answer cell (cell 3) was graded"
    )
    assert result.answers["w"] == {"value": 2.5}
    raised = [(c["index"], c["error"]["ename"]) for c in result.cells if c["error"]]
    assert raised == [(5, "NameError"), (6, "ZeroDivisionError")]
    # The placeholder left in the answer cell, the name set later: the later value is graded.
    nb = _ik_notebook("q = ...", "q = np.array([0.5, -1.2])")
    result = execute_notebook(nb, [{"name": "q"}])
    assert decode_value(result.answers["q"]["value"]).tolist() == [0.5, -1.2]
    assert "note" not in result.answers["q"]


@needs_sandbox
def test_only_answer_cells_followed_by_code_are_captured(monkeypatch):
    """After the last code cell nothing of the student's runs before the extraction, which reads
    the same values: that cell's answer (w) is not captured apart, q after its own cell is."""
    from robocourse.grader.kernels import execute

    captured = []
    real = execute.capture_code

    def counting(request, *args, **kwargs):
        captured.append(request["name"])
        return real(request, *args, **kwargs)

    monkeypatch.setattr(execute, "capture_code", counting)
    nb = _ik_notebook("q = np.array([0.5, -1.2])", "q = sp.Matrix([theta1, theta2])")
    result = execute.execute_notebook(nb, [{"name": "q"}, {"name": "w"}])
    assert captured == ["q"]
    assert decode_value(result.answers["q"]["value"]).tolist() == [0.5, -1.2]
    assert result.answers["w"] == {"value": 2.5}


# ------------------------------------------------------------------ raising cells reported


def test_raising_cells_reach_the_result_the_table_the_gradebook_and_the_page(tmp_path):
    from robocourse.grader.feedback import render_page
    from robocourse.grader.gradebook import Gradebook, SubmissionRecord
    from robocourse.grader.pipeline import SubmissionResult, cell_errors, summary_table

    cells = [
        {"index": 1, "seconds": 0.1, "error": None},
        {"index": 5, "seconds": 0.1, "error": {"ename": "NameError", "evalue": "name 'x' is not defined\nsecond line"}},
    ]
    raised = cell_errors(cells)
    assert raised == [{"cell": 6, "exception": "NameError", "message": "name 'x' is not defined"}]
    result = SubmissionResult("s1.ipynb", "s1", "hw1", [], "graded", cell_errors=raised)
    assert result.to_dict()["cell_errors"] == raised
    assert "s1.ipynb: cell 6 raised NameError: name 'x' is not defined" in summary_table([result])
    with Gradebook(tmp_path / "g.sqlite") as gb:
        gb.record(SubmissionRecord("s1", "hw1", "s1.ipynb", "abc", "graded", cell_errors=tuple(raised)))
        row = gb.final_results()[0]
        assert json.loads(row["cell_errors"]) == raised
        page = render_page(row, {"id": "s1", "name": ""}, gb.assignments()[0])
    assert "cell 6 raised NameError: name &#x27;x&#x27; is not defined" in page


def test_a_gradebook_written_before_the_column_gains_it(tmp_path):
    from robocourse.grader.gradebook import _SCHEMA, Gradebook, SubmissionRecord

    path = tmp_path / "old.sqlite"
    old = sqlite3.connect(path)
    old.executescript(_SCHEMA.replace("    cell_errors TEXT NOT NULL DEFAULT '[]',\n", ""))
    old.execute("INSERT INTO meta VALUES ('schema', '1')")
    old.execute("INSERT INTO students (id) VALUES ('s0')")
    old.execute("INSERT INTO assignments (id) VALUES ('hw1')")
    old.execute(
        "INSERT INTO submissions (student_id, assignment_id, attempt, path, content_hash, graded_at, "
        "status) VALUES ('s0', 'hw1', 1, 'a.ipynb', 'h0', 0, 'graded')"
    )
    old.commit()
    old.close()
    with Gradebook(path) as gb:
        gb.record(
            SubmissionRecord(
                "s1",
                "hw1",
                "s1.ipynb",
                "h1",
                "graded",
                cell_errors=({"cell": 2, "exception": "KeyError", "message": "'a'"},),
            )
        )
        rows = {r["student_id"]: r for r in gb.submissions()}
    assert rows["s0"]["cell_errors"] == "[]"
    assert json.loads(rows["s1"]["cell_errors"])[0]["exception"] == "KeyError"
