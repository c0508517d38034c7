"""Submissions as files: validation of what is not a gradable notebook, answer-cell warnings,
and honest notebooks through the executor, each in a fresh kernel."""

import json

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from robocourse.grader.extract import decode_value
from robocourse.grader.kernels.execute import (
    InvalidNotebookError,
    answer_cell_warnings,
    execute_notebook,
    load_notebook,
)
from robocourse.grader.kernels.executor import ExecutionJob, SerialExecutor, make_executor
from robocourse.grader.kernels.sandbox import sandbox_unavailable_reason

needs_sandbox = pytest.mark.skipif(
    sandbox_unavailable_reason() is not None, reason=f"no sandbox here: {sandbox_unavailable_reason()}"
)


def honest(answer_source="R = np.eye(3)"):
    nb = new_notebook(metadata={"robocourse": {"exercises": ["rotation-basics"], "seed": 3}})
    nb.cells = [
        new_markdown_cell("Question"),
        new_code_cell("import numpy as np"),
        new_code_cell("R = ...\n" + answer_source, metadata={"robocourse": {"answer": "R"}}),
    ]
    return nb


@pytest.mark.parametrize(
    "text, message",
    [
        ("not json at all", "not JSON"),
        (nbformat.writes(honest())[:150], "not JSON"),
        (json.dumps({"nbformat": 3, "nbformat_minor": 0, "worksheets": []}), "nbformat 3"),
        (json.dumps({"nbformat": 4, "nbformat_minor": 5, "cells": "nope", "metadata": {}}), "not valid"),
        ("[" * 100_000 + "]" * 100_000, "nested too deeply|not JSON"),
        (json.dumps([1, 2]), "not an object"),
    ],
)
def test_files_that_are_not_notebooks_are_refused(tmp_path, text, message):
    path = tmp_path / "submission.ipynb"
    path.write_text(text)
    with pytest.raises(InvalidNotebookError, match=message):
        load_notebook(path)


def test_oversized_file_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "big.ipynb"
    path.write_bytes(b" " * 2048)
    with pytest.raises(InvalidNotebookError, match="2048 bytes"):
        load_notebook(path, max_bytes=1024)


def test_saved_outputs_are_dropped_and_sources_joined(tmp_path):
    nb = honest()
    nb.cells[1].outputs = [nbformat.v4.new_output("stream", text="@@robocourse-result:forged")]
    data = json.loads(nbformat.writes(nb))
    data["cells"][2]["source"] = ["R = ...\n", "R = 1"]
    node = load_notebook(json.dumps(data))
    assert node.cells[1].outputs == [] and node.cells[2].source == "R = ...\nR = 1"


def test_a_loaded_notebook_is_a_private_copy_of_the_dict_it_came_from():
    nb = honest()
    nb.cells[1].outputs = [nbformat.v4.new_output("stream", text="saved")]
    data = json.loads(nbformat.writes(nb))
    data["cells"][2]["source"] = ["R = ...\n", "R = 1"]
    before = json.dumps(data, sort_keys=True)
    node = load_notebook(data)
    node.cells[2].metadata["changed"] = True
    node.metadata["changed"] = True
    assert node.cells[1].outputs == [] and node.cells[2].source == "R = ...\nR = 1"
    assert json.dumps(data, sort_keys=True) == before  # the caller's dict is as it was


def test_deleted_and_duplicated_answer_cells_are_named():
    nb = honest()
    nb.cells.append(nbformat.v4.new_code_cell("R = 2", metadata={"robocourse": {"answer": "R"}}))
    warnings = answer_cell_warnings(nb, [{"name": "R"}, {"name": "p"}])
    assert any("R has 2 answer cells" in text for text in warnings)
    assert any("answer cell for p is missing" in text for text in warnings)


@needs_sandbox
def test_honest_notebook_and_symbolic_answer_in_one_run():
    nb = honest()
    nb.cells.append(
        new_code_cell(
            "import sympy as sp\nq1 = sp.Symbol('q1')\nc = ...\nc = sp.cos(q1)**2 + sp.sin(q1)**2",
            metadata={"robocourse": {"answer": "c"}},
        )
    )
    requests = [
        {"name": "R", "encoding": {"type": "numeric"}},
        {"name": "c", "encoding": {"type": "symbolic", "symbols": ["q1"], "points": [[0.3], [2.0]]}},
    ]
    result = execute_notebook(nb, requests)
    assert result.status == "graded", result.reason
    assert (decode_value(result.answers["R"]["value"]) == __import__("numpy").eye(3)).all()
    assert result.answers["c"]["value"] == pytest.approx([1.0, 1.0])
    assert result.metadata == {"exercises": ["rotation-basics"], "seed": 3}
    assert [cell["index"] for cell in result.cells] == [1, 2, 3]
    json.dumps(result.to_dict())


@needs_sandbox
def test_a_call_to_input_raises_at_once_and_the_answers_after_it_are_read():
    """No one types into a grading kernel: input() fails in its own cell, as under nbclient, and
    the notebook runs on (it used to wait out the cell's wall-clock backstop, then time out)."""
    nb = honest()
    nb.cells.insert(2, new_code_cell("name = input('your name? ')"))
    result = execute_notebook(nb, [{"name": "R", "encoding": {"type": "numeric"}}])
    assert result.status == "graded", result.reason
    assert result.cells[1]["error"]["ename"] == "StdinNotImplementedError"
    assert (decode_value(result.answers["R"]["value"]) == __import__("numpy").eye(3)).all()


@pytest.mark.slow
@needs_sandbox
def test_each_submission_gets_a_fresh_kernel():
    first = honest("import builtins\nbuiltins.leak = 1\nR = 1")
    second = honest("R = leak")
    requests = [{"name": "R", "encoding": {"type": "numeric"}}]
    jobs = [ExecutionJob("first", first, requests), ExecutionJob("second", second, requests)]
    results = dict(SerialExecutor().run(jobs))
    assert results["first"].answers["R"] == {"value": 1}
    assert results["second"].status == "graded"
    assert results["second"].cells[-1]["error"]["ename"] == "NameError"
    assert results["second"].answers["R"]["error"] == "unanswered"


@pytest.mark.slow
@needs_sandbox
def test_bad_request_costs_only_its_job():
    requests = [{"name": "R", "encoding": {"type": "numeric"}}]
    jobs = [ExecutionJob("bad", honest(), [{"name": "not a name"}]), ExecutionJob("good", honest(), requests)]
    with make_executor(2) as executor:
        results = dict(executor.run(jobs))
    assert results["bad"].status == "grader-error" and "identifier" in results["bad"].reason
    assert results["good"].status == "graded"
