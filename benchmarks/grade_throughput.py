"""Throughput of the grader's sandboxed execution layer against plain serial nbclient.

Builds N small chapter-2-like submissions (numpy rotation-matrix answers), runs them through
``robocourse.grader.executor`` with ``--jobs`` workers (kernels forked from the zygote; then
again with every kernel started by bwrap, ``fork=False``, unless ``--no-exec``), then runs
the same notebooks one after another with plain nbclient (no sandbox, no extraction) in the
same process, and prints one JSON line: seconds per submission for each, the ratios
(``speedup`` is the target's: 7x), and whether both grader runs read the same answers.

    python benchmarks/grade_throughput.py --n 100 --jobs 2
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook


def chapter_two_notebook(index: int):
    """A submission in the shape the exercises produce: question, answer cells, some work."""
    angle = 10 + index % 70
    nb = new_notebook(metadata={"robocourse": {"exercises": ["rotation-basics"], "seed": index,
                                               "student": f"s{index:04d}", "signature": "bench"}})
    nb.cells = [
        new_markdown_cell(f"Rotate by {angle} degrees about z, then 30 degrees about x."),
        new_code_cell("import numpy as np"),
        new_code_cell("def rotz(t):\n    c, s = np.cos(t), np.sin(t)\n"
                      "    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])\n"
                      "def rotx(t):\n    c, s = np.cos(t), np.sin(t)\n"
                      "    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])"),
        new_code_cell(f"R = ...\nR = rotz(np.radians({angle})) @ rotx(np.radians(30))",
                      metadata={"robocourse": {"answer": "R"}}),
        new_code_cell("p = ...\np = R @ np.array([1.0, 2.0, 3.0])",
                      metadata={"robocourse": {"answer": "p"}}),
        new_code_cell("print(np.round(R, 3), np.linalg.det(R))"),
    ]
    return nb


REQUESTS = [{"name": "R", "encoding": {"type": "numeric"}},
            {"name": "p", "encoding": {"type": "numeric"}}]


def run_layer(paths, jobs: int, fork: bool) -> tuple[float, dict, dict]:
    """Seconds for the whole batch, the count of each status, and each submission's answers."""
    from robocourse.grader.executor import ExecutionJob, make_executor

    started = time.perf_counter()
    statuses, answers = {}, {}
    with make_executor(jobs, fork=fork) as executor:
        batch = [ExecutionJob(str(path), str(path), REQUESTS) for path in paths]
        for key, result in executor.run(batch):
            statuses[result.status] = statuses.get(result.status, 0) + 1
            answers[key] = (result.status, result.answers)
    return time.perf_counter() - started, statuses, answers


def run_baseline(paths) -> float:
    from nbclient import NotebookClient

    started = time.perf_counter()
    for path in paths:
        nb = nbformat.read(path, as_version=4)
        NotebookClient(nb, timeout=60, kernel_name="python3").execute()
    return time.perf_counter() - started


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100, help="number of submissions")
    parser.add_argument("--jobs", type=int, default=None, help="workers (default: cores)")
    parser.add_argument("--baseline-n", type=int, default=None,
                        help="run the baseline on only this many (it is slow); default all")
    parser.add_argument("--no-exec", action="store_true",
                        help="skip the bwrap-started (fork=False) run of the grader")
    args = parser.parse_args(argv)
    from robocourse.grader.executor import default_jobs

    jobs = args.jobs or default_jobs()
    with tempfile.TemporaryDirectory() as folder:
        paths = []
        for index in range(args.n):
            path = Path(folder) / f"submission-{index:04d}.ipynb"
            nbformat.write(chapter_two_notebook(index), path)
            paths.append(path)
        layer_seconds, statuses, forked = run_layer(paths, jobs, fork=True)
        exec_seconds = None
        if not args.no_exec:
            exec_seconds, _, started = run_layer(paths, jobs, fork=False)
        baseline_paths = paths[: args.baseline_n] if args.baseline_n else paths
        baseline_seconds = run_baseline(baseline_paths)
    layer = layer_seconds / len(paths)
    baseline = baseline_seconds / len(baseline_paths)
    figures = {"n": len(paths), "jobs": jobs, "statuses": statuses,
               "sandboxed_s_per_submission": round(layer, 4),
               "baseline_s_per_submission": round(baseline, 4),
               "speedup": round(baseline / layer, 2)}
    if exec_seconds is not None:
        figures["exec_s_per_submission"] = round(exec_seconds / len(paths), 4)
        figures["exec_speedup"] = round(baseline_seconds / len(baseline_paths)
                                        / (exec_seconds / len(paths)), 2)
        figures["answers_identical_to_exec"] = forked == started
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
