"""Hostile submissions in one batch with honest ones, through the local process pool.

Each case is its own test over the shared batch result: a clear status for that notebook,
correct results for the others, nothing left running, nothing readable or writable outside
the sandbox. The batch runs twice, with kernels forked from the zygote and with kernels
started by bwrap, and the two must give every case the same status and answers.
Every kernel runs under tight limits (attack_notebooks.ATTACK_LIMITS) and the
pool kills any job that overruns them, so a broken sandbox cannot take the machine down.
"""

import json
import os
import secrets
import shutil
import tempfile
import time
from pathlib import Path

import nbformat
import pytest
from attack_notebooks import ATTACK_LIMITS, Context, Trap, cases, expectations, notebook, r_value_check

from robocourse.grader.kernels.sandbox import sandbox_unavailable_reason

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        sandbox_unavailable_reason() is not None, reason=f"no sandbox here: {sandbox_unavailable_reason()}"
    ),
]


_BATCHES = {}  # fork -> the batch's results, run once per process for both kernel starts


def _batch(fork: bool):
    if fork not in _BATCHES:
        _BATCHES[fork] = _run_batch(fork)
    return _BATCHES[fork]


@pytest.fixture(scope="module", autouse=True)
def _remove_batch_folders():
    yield
    for run in _BATCHES.values():
        shutil.rmtree(run["folder"], ignore_errors=True)


@pytest.fixture(scope="module", params=[True, False], ids=["fork", "exec"])
def batch(request):
    """The batch run with kernels forked from the zygote, and with kernels started by bwrap."""
    return _batch(request.param)


def _run_batch(fork: bool):
    from robocourse.grader.kernels.executor import ExecutionJob, LocalExecutor

    folder = Path(tempfile.mkdtemp(prefix="robocourse-attack-"))
    os.chmod(folder, 0o755)  # world-readable on purpose: only the sandbox may hide it
    secret_files = []
    for name in ("course-secret.txt", "gradebook.sqlite", "manifest.json"):
        path = folder / name
        path.write_text("course-secret-9f2c")
        path.chmod(0o644)
        secret_files.append(path)
    trap = Trap(folder / "trap.sock")
    context = Context(
        secret_files=secret_files,
        forbidden_writes=[folder / "pwned.txt", folder / "submission-honest.ipynb"],
        grader_pid=os.getpid(),
        marker="robocourse-marker-" + secrets.token_hex(6),
        trap_socket=str(trap.path),
    )
    jobs = []
    for name, case in cases(context).items():
        path = folder / f"submission-{name}.ipynb"
        path.write_text(case.raw if case.raw is not None else nbformat.writes(notebook(case.cells)))
        path.chmod(0o644)
        jobs.append(ExecutionJob(name, str(path), case.requests, ATTACK_LIMITS))
    honest_text = (folder / "submission-honest.ipynb").read_text()
    # A secret in the grader's environment: the workers inherit it, the kernels must not.
    os.environ["ROBOCOURSE_COURSE_SECRET"] = "course-secret-9f2c"
    started = time.monotonic()
    try:
        with LocalExecutor(jobs=2, overrun_s=30, fork=fork) as executor:
            results = {key: result.to_dict() for key, result in executor.run(jobs)}
    finally:
        del os.environ["ROBOCOURSE_COURSE_SECRET"]
        trap.close()
    elapsed = time.monotonic() - started
    return {
        "results": results,
        "context": context,
        "folder": folder,
        "elapsed": elapsed,
        "honest_text": honest_text,
        "trap_connections": trap.connections,
    }


EXPECTED = expectations(Context([], [], 0, ""))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_case_gives_its_status(batch, name):
    result = batch["results"][name]
    wanted, check = EXPECTED[name]
    wanted = wanted if isinstance(wanted, tuple) else (wanted,)
    assert result["status"] in wanted, (result["status"], result["reason"], result["log"][-2000:])
    assert result["reason"] or result["status"] == "graded"
    problem = check(result)
    assert problem is None, problem
    json.dumps(result)  # every result is JSON data


def test_every_job_of_the_batch_reported_once(batch):
    assert set(batch["results"]) == set(EXPECTED)


def test_nothing_outlives_its_notebook(batch):
    marker = batch["context"].marker
    deadline = time.monotonic() + 10
    while True:
        survivors = []
        for proc in Path("/proc").iterdir():
            try:
                if proc.name.isdigit() and marker in (proc / "cmdline").read_text():
                    survivors.append(proc.name)
            except OSError:
                pass
        if not survivors or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    assert survivors == []


def test_no_host_file_written_or_changed(batch):
    folder = batch["folder"]
    assert not (folder / "pwned.txt").exists()
    assert (folder / "submission-honest.ipynb").read_text() == batch["honest_text"]
    assert not Path("/usr/pwned").exists() and not Path("/pwned").exists()
    for path in batch["context"].secret_files:
        assert path.read_text() == "course-secret-9f2c"


def test_no_grader_reached_a_socket_a_kernel_linked_to(batch):
    """socket-swap replaced its socket files by links to the trap and dropped its connections."""
    assert batch["results"]["socket-swap"]["status"] not in ("grader-error", "sandbox-error")
    assert batch["trap_connections"] == 0


@pytest.mark.parametrize("fork", [True, False], ids=["fork", "exec"])
def test_a_cpu_hog_cannot_starve_an_honest_notebook_in_the_same_worker(tmp_path, fork):
    """Issue 12's reproduction: two dozen busy processes beside an honest notebook that needs a
    CPU-second, both in one worker (jobs=1, two notebooks at a time). Time is charged in each
    kernel's own CPU, so the hog meets its own limit and the honest notebook keeps its marks."""
    from robocourse.grader.kernels.executor import ExecutionJob, LocalExecutor

    context = Context([], [], os.getpid(), "robocourse-marker-" + secrets.token_hex(6))
    listing = cases(context)
    jobs = []
    for name in ("cpu-hog", "honest-busy"):
        path = tmp_path / f"{name}.ipynb"
        path.write_text(nbformat.writes(notebook(listing[name].cells)))
        jobs.append(ExecutionJob(name, str(path), listing[name].requests, ATTACK_LIMITS))
    with LocalExecutor(jobs=1, per_worker=2, overrun_s=30, fork=fork) as executor:
        results = {key: result for key, result in executor.run(jobs)}
    hog, honest = results["cpu-hog"], results["honest-busy"]
    assert hog.status == "timeout" and "CPU-s" in hog.reason, (hog.status, hog.reason)
    assert hog.kernel_cpu_seconds >= ATTACK_LIMITS["cell_timeout_s"]
    assert honest.status == "graded", (honest.status, honest.reason)
    assert r_value_check(honest.to_dict()) is None
    assert 1.0 <= honest.kernel_cpu_seconds < ATTACK_LIMITS["cell_timeout_s"]


def test_timeouts_bound_the_batch(batch):
    # two workers, 27 notebooks, two 6 s loops and a flood: far below the sum of the limits
    assert batch["elapsed"] < 120


# How many processes the fork storm made before the limit stopped it: the limit counts threads,
# and a forked kernel runs fewer of its own than ipykernel (its case bounds it on both paths).
KERNEL_DEPENDENT = {("fork-storm", "forked")}


def test_forked_and_bwrap_kernels_give_the_same_results():
    """The fast path changes nothing a grade depends on: status and every answer, per case."""
    forked, started = _batch(True)["results"], _batch(False)["results"]
    assert set(forked) == set(started)
    for name in sorted(forked):
        one, other = forked[name], started[name]
        assert one["status"] == other["status"], (name, one["reason"], other["reason"])
        answers = [{k: v for k, v in r["answers"].items() if (name, k) not in KERNEL_DEPENDENT} for r in (one, other)]
        assert answers[0] == answers[1], name
        assert one["warnings"] == other["warnings"], name
