"""Run a batch of notebook executions through one interface, serially or on a local process pool.

An ``Executor`` takes ``ExecutionJob`` s and yields ``(key, ExecutionResult)`` as each one
finishes, in completion order. Every job gets a fresh sandboxed kernel; a kernel never
serves two submissions. Kernel start-up dominates the cost of a small notebook, so each
kernel is forked from a pre-imported zygote (``forkserver``; ``fork=False`` starts each with
bwrap instead) and each worker starts the *next* kernels while the current notebooks run
(``warm=True``).

``LocalExecutor(jobs=N)`` runs N worker processes (default: the cores this process may
use). A worker that dies (it should not: student code runs in kernels, not in workers)
costs only the job it held, which is reported as ``grader-error``; a job that overruns its
limits by a wide margin gets its worker killed (and with it the kernel) and is reported
as ``timeout``. Either way the batch goes on.

A distributed backend (Dask, ``executor_dask``) fits the same interface: it submits the
module-level ``run_job(job)`` (picklable, returns a JSON dict) for each job; each Dask
worker process forks its kernels from a zygote of its own.

>>> default_jobs() >= 1
True
"""

from __future__ import annotations

import asyncio
import contextlib
import multiprocessing
import os
import queue
import signal
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

from .execute import ExecutionResult, execute_notebook_async
from .sandbox import KernelSandbox, Limits, sandbox_unavailable_reason

WORKER_MEMORY_BYTES = 8 * 1024**3  # address space of one pool worker process


@dataclass(frozen=True)
class ExecutionJob:
    """One submission to run: a key of the caller's choosing, the notebook, what to extract."""

    key: str
    notebook: object  # a path, JSON text or a notebook dict (must be picklable)
    requests: list
    limits: dict | None = field(default=None)
    # The notebook is a dict this grader's load_notebook returned (the pipeline's): its
    # schema is not checked a second time.
    validated: bool = False


def default_jobs() -> int:
    """The number of cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _limits_key(limits) -> tuple:
    return tuple(sorted(Limits.from_mapping(limits).to_dict().items()))


def job_deadline(job: ExecutionJob, overrun_s: float) -> float:
    """Seconds after which a worker still on `job` is taken for lost (the executors' watchdog).

    Far beyond what the job's own limits allow (start-up, the notebook's hard backstop, and each
    answer's three encodings: after its cell, at the end, and the check), plus `overrun_s`.
    """
    limits = Limits.from_mapping(job.limits)
    return (
        limits.startup_timeout_s
        + limits.hard_backstop_s(limits.notebook_timeout_s)
        + 45
        + 3 * len(job.requests) * limits.answer_seconds
        + overrun_s
    )


def error_result(status: str, reason: str, job: ExecutionJob) -> ExecutionResult:
    """The result of a job no kernel finished: `status`, and every requested answer missing."""
    answers = {}
    for request in job.requests if isinstance(job.requests, list) else ():
        if isinstance(request, dict) and isinstance(request.get("name"), str):
            answers[request["name"]] = {"error": "missing", "reason": f"no answers: {status}"}
    return ExecutionResult(status, reason, answers=answers)


def new_sandbox(limits, *, allow_unsandboxed: bool = False, fork: bool = True) -> KernelSandbox:
    """A fresh sandbox for one job: forked from this process's zygote (``forkserver``) when
    ``fork`` and the sandbox is available, else started by bwrap (or unsandboxed, if allowed)."""
    if fork and sandbox_unavailable_reason() is None:
        from .forkserver import ForkedKernelSandbox

        return ForkedKernelSandbox(limits)
    return KernelSandbox(limits, allow_unsandboxed=allow_unsandboxed)


class _WarmKernels:
    """Spare kernels started (and handshaken) in the background, each for one future job."""

    def __init__(self, allow_unsandboxed: bool, spares: int, fork: bool = True):
        self.allow_unsandboxed, self.spares, self.fork = allow_unsandboxed, spares, fork
        self.pool: list[tuple[str, KernelSandbox, asyncio.Future]] = []  # (limits key, sandbox, ready task)

    def _launch(self, limits):
        sandbox = new_sandbox(limits, allow_unsandboxed=self.allow_unsandboxed, fork=self.fork)
        task = asyncio.ensure_future(sandbox.ready())
        task.add_done_callback(lambda done: done.cancelled() or done.exception())
        return (_limits_key(limits), sandbox, task)

    async def take(self, limits, upcoming: int = 1) -> KernelSandbox:
        """A sandbox for this job (a spare if one has its limits); top the spares up for
        at most ``upcoming`` further jobs."""
        wanted = _limits_key(limits)
        chosen = next((spare for spare in self.pool if spare[0] == wanted), None)
        if chosen is not None:
            self.pool.remove(chosen)
        else:
            chosen = self._launch(limits)
        for stale in [spare for spare in self.pool if spare[0] != wanted]:
            self.pool.remove(stale)
            await self._drop(stale)
        while len(self.pool) < min(self.spares, upcoming):
            self.pool.append(self._launch(limits))
        with contextlib.suppress(Exception):  # execute_notebook reports a sandbox that did not start
            await chosen[2]
        return chosen[1]

    async def _drop(self, spare) -> None:
        with contextlib.suppress(Exception):  # a spare that never started is closed all the same
            await spare[2]
        await spare[1].close()
        spare[1].remove_files()

    async def discard(self) -> None:
        pool, self.pool = self.pool, []
        for spare in pool:
            await self._drop(spare)


async def _run_one(job: ExecutionJob, kernels: _WarmKernels, upcoming: int = 0) -> ExecutionResult:
    try:
        limits = Limits.from_mapping(job.limits)
        sandbox = await kernels.take(limits, upcoming)
        result = await execute_notebook_async(
            job.notebook,
            job.requests,
            limits,
            allow_unsandboxed=kernels.allow_unsandboxed,
            sandbox=sandbox,
            validated=job.validated,
        )
        _account(job, result)
        return result
    except Exception as error:  # noqa: BLE001 - bad requests or limits, or a grader bug: one job
        return error_result("grader-error", f"{type(error).__name__}: {error}"[:500], job)


def _account(job: ExecutionJob, result: ExecutionResult) -> None:
    """With ROBOCOURSE_CPU_LOG set (benchmarks/grade_cpu.py), append each job's kernel CPU and
    its monitor's to that file, one JSON line per job, from whichever worker ran it."""
    path = os.environ.get("ROBOCOURSE_CPU_LOG")
    if not path:
        return
    import json

    record = {"key": job.key, "status": result.status, "kernel_cpu_seconds": result.kernel_cpu_seconds}
    record["monitor_cpu_seconds"] = result.monitor_cpu_seconds
    line = json.dumps(record) + "\n"
    try:
        descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600)
        try:
            os.write(descriptor, line.encode())
        finally:
            os.close(descriptor)
    except OSError:
        pass


def run_job(job: ExecutionJob, allow_unsandboxed: bool = False, fork: bool = True) -> dict:
    """Run one job in a fresh kernel and return its result as a JSON dict (the unit of work)."""

    async def main():
        kernels = _WarmKernels(allow_unsandboxed, spares=0, fork=fork)
        return (await _run_one(job, kernels)).to_dict()

    return asyncio.run(main())


class Executor(ABC):
    """Runs ExecutionJobs; ``run`` yields ``(key, ExecutionResult)`` in completion order."""

    @abstractmethod
    def run(self, jobs: Iterable[ExecutionJob]) -> Iterator[tuple[str, ExecutionResult]]:
        """Execute every job; yields as each finishes."""

    def close(self) -> None:  # noqa: B027 - a hook on purpose: an executor that holds nothing has nothing to do
        """Release workers and kernels."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SerialExecutor(Executor):
    """Jobs one after another in this process (``robocourse check``, tests), warm kernels on."""

    def __init__(self, *, allow_unsandboxed: bool = False, warm: bool = True, fork: bool = True):
        self.allow_unsandboxed, self.warm, self.fork = allow_unsandboxed, warm, fork

    def run(self, jobs):
        jobs = list(jobs)
        loop = asyncio.new_event_loop()
        kernels = None
        try:

            async def make():
                return _WarmKernels(self.allow_unsandboxed, spares=1 if self.warm else 0, fork=self.fork)

            kernels = loop.run_until_complete(make())
            for index, job in enumerate(jobs):
                upcoming = len(jobs) - index - 1
                result = loop.run_until_complete(_run_one(job, kernels, upcoming))
                yield job.key, result
        finally:
            if kernels is not None:
                loop.run_until_complete(kernels.discard())
            loop.close()


def _die_with_parent() -> None:
    """Linux: the kernel sends this worker SIGKILL when the grader process dies (even by SIGKILL),
    so no worker, and through bwrap --die-with-parent no kernel, outlives a killed batch."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    parent = multiprocessing.parent_process()
    if parent is not None and os.getppid() != parent.pid:  # it died before the call took effect
        os._exit(1)


def prestart(fork: bool = True) -> None:
    """Start this process's zygote now (it imports in the background) when kernels will be
    forked here or by this process's pool workers, so that the first kernel is ready sooner."""
    if fork and sandbox_unavailable_reason() is None:
        from .forkserver import ZygoteError, shared_zygote

        with contextlib.suppress(ZygoteError, OSError):
            shared_zygote()


def _zygote_channel(fork: bool):
    """A channel to this process's zygote for a new pool worker, or None (the worker then
    starts a zygote of its own, as it does when this one stops)."""
    if not fork or sandbox_unavailable_reason() is not None:
        return None
    from .forkserver import ZygoteError, shared_zygote

    try:
        return shared_zygote().attach_channel()
    except (ZygoteError, OSError):
        return None


def _worker_main(
    worker_id: int, inbox, outbox, allow_unsandboxed: bool, spares: int, fork: bool = True, zygote=None
) -> None:
    """A pool worker: run the jobs of its inbox concurrently (the main process sends at most
    ``per_worker`` at a time) and put ``(worker_id, key, result dict)`` on the outbox.
    ``zygote`` is a channel to the grading run's zygote (``Zygote.attach_channel``)."""
    _die_with_parent()
    if zygote is not None:
        from .forkserver import attach_shared_zygote

        attach_shared_zygote(zygote)

    try:
        import resource

        # A kernel could flood a worker with huge zmq messages; bound the worker's own memory
        # (soft limit only: each kernel's prlimit sets its own) so that it dies alone.
        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        if hard == resource.RLIM_INFINITY or hard > WORKER_MEMORY_BYTES:
            resource.setrlimit(resource.RLIMIT_AS, (WORKER_MEMORY_BYTES, hard))
    except (ImportError, ValueError, OSError):
        pass

    async def main():
        loop = asyncio.get_running_loop()
        kernels = _WarmKernels(allow_unsandboxed, spares, fork)
        running = set()

        async def handle(job, upcoming):
            try:
                result = (await _run_one(job, kernels, upcoming)).to_dict()
            except Exception as error:  # noqa: BLE001 - report, keep the worker alive
                result = error_result("grader-error", f"{type(error).__name__}: {error}"[:500], job).to_dict()
            outbox.put((worker_id, job.key, result))

        try:
            while True:
                message = await loop.run_in_executor(None, inbox.get)
                if message is None:
                    break
                job, upcoming = message
                task = asyncio.ensure_future(handle(job, upcoming))
                running.add(task)
                task.add_done_callback(running.discard)
            if running:
                await asyncio.gather(*running, return_exceptions=True)
        finally:
            await kernels.discard()
            forkserver = sys.modules.get(f"{__package__}.forkserver")
            if forkserver is not None:
                forkserver.close_zygotes()

    asyncio.run(main())


def _worker_context():
    """How a pool worker starts: forked from this process when no other thread runs here (the
    CLI's case: the workers are started before the first job is queued), spawned otherwise.

    A forked worker starts with what this process has imported and built: the kernel client
    classes (``prepare_worker_imports``), nbformat's compiled schema, the sandbox probe. A
    spawned one pays a new interpreter and all of that again, about 0.3 CPU-s a worker. A fork
    beside another Python thread could copy a lock that thread holds, so then a worker is
    spawned. (numpy's OpenBLAS keeps idle threads of its own; its fork handler resets its pool
    in the child, the case multiprocessing's fork start has always met.)
    """
    import threading

    if threading.active_count() == 1 and "fork" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context("spawn")


def prepare_worker_imports() -> None:
    """Import and build here what every worker needs for its first kernel (a forked worker
    inherits it)."""
    from .execute import _make_client_class as notebook_client_class
    from .forkserver import _make_client_class as kernel_client_class

    notebook_client_class()
    kernel_client_class()


class LocalExecutor(Executor):
    """A pool of ``jobs`` worker processes on this machine (default: one per core).

    Each worker runs up to ``per_worker`` notebooks at once and keeps as many spare
    kernels starting: a notebook mostly waits on its kernel, so two per core keep the
    cores busy. ``overrun_s`` is how far past a job's own limits its worker is killed.
    Workers are forked, or spawned when other threads run here (``_worker_context``), so a
    script that uses the pool needs the usual ``if __name__ == "__main__":`` guard.
    """

    def __init__(
        self,
        jobs: int | None = None,
        *,
        allow_unsandboxed: bool = False,
        warm: bool = True,
        per_worker: int = 2,
        overrun_s: float = 60.0,
        fork: bool = True,
    ):
        self.jobs = default_jobs() if jobs is None else int(jobs)
        if self.jobs < 1:
            raise ValueError(f"jobs={jobs} must be at least 1")
        if per_worker < 1:
            raise ValueError(f"per_worker={per_worker} must be at least 1")
        if not allow_unsandboxed:
            from .sandbox import require_sandbox

            require_sandbox()  # fail here, loudly, not once per job in the workers
        self.allow_unsandboxed, self.overrun_s, self.fork = allow_unsandboxed, overrun_s, fork
        self.per_worker, self.spares = per_worker, per_worker if warm else 0
        self._context = multiprocessing.get_context("spawn")  # the queues'; a worker's: _worker_context
        self._outbox = self._context.Queue()
        self._workers: dict[int, tuple] = {}  # worker id -> (process, inbox)
        self._next_id = 0

    def _spawn(self) -> int:
        worker_id, self._next_id = self._next_id, self._next_id + 1
        inbox = self._context.Queue()
        # One zygote for the whole run (this process's): each worker forks its kernels
        # there over a channel of its own, instead of paying a zygote's start-up itself.
        zygote = _zygote_channel(self.fork)
        context = _worker_context()
        if context.get_start_method() == "fork":
            prepare_worker_imports()
        process = context.Process(
            target=_worker_main,
            name=f"robocourse-grader-{worker_id}",
            daemon=True,
            args=(worker_id, inbox, self._outbox, self.allow_unsandboxed, self.spares, self.fork, zygote),
        )
        try:
            process.start()
        finally:
            if zygote is not None:
                zygote.close()  # the worker has its own copy now
        self._workers[worker_id] = (process, inbox)
        return worker_id

    def _retire(self, worker_id: int, kill: bool) -> None:
        process, inbox = self._workers.pop(worker_id)
        if kill:
            process.kill()
        else:
            inbox.put(None)
        process.join(timeout=10)
        if process.is_alive():
            process.kill()
            process.join(timeout=5)

    def _deadline(self, job: ExecutionJob) -> float:
        return job_deadline(job, self.overrun_s)

    def run(self, jobs):
        pending = list(jobs)
        keys = [job.key for job in pending]
        if len(set(keys)) != len(keys):
            twice = sorted({key for key in keys if keys.count(key) > 1})[:5]
            raise ValueError(f"job keys must be unique in a batch; repeated: {twice}")
        pending.reverse()
        while len(self._workers) < min(self.jobs, max(1, -(-len(pending) // self.per_worker))):
            self._spawn()
        running = {worker_id: {} for worker_id in self._workers}  # worker -> key -> (job, start)
        self._deaths_in_a_row = 0
        while pending or any(running.values()):
            for worker_id in sorted(running, key=lambda w: len(running[w])):
                while pending and len(running[worker_id]) < self.per_worker:
                    job = pending.pop()
                    # Tell the worker how many jobs are still to come, so it warms no more
                    # spare kernels than will be used.
                    self._workers[worker_id][1].put((job, len(pending)))
                    running[worker_id][job.key] = (job, time.monotonic())
            try:
                worker_id, key, result = self._outbox.get(timeout=0.5)
            except queue.Empty:
                yield from self._check_workers(running)
                continue
            if worker_id in running and key in running[worker_id]:
                del running[worker_id][key]
                self._deaths_in_a_row = 0
                yield key, ExecutionResult.from_dict(result)

    def _check_workers(self, running):
        now = time.monotonic()
        for worker_id in list(running):
            process, _ = self._workers[worker_id]
            if not process.is_alive():
                status, reason = (
                    "grader-error",
                    (f"the grader worker died (exit code {process.exitcode}) while running this job"),
                )
                lost = list(running[worker_id].values())
            else:
                late = [
                    (job, started)
                    for job, started in running[worker_id].values()
                    if now - started > self._deadline(job)
                ]
                if not late:
                    continue
                status, reason = (
                    "timeout",
                    (f"the job overran its limits by more than {self.overrun_s:.0f} s; its worker was stopped"),
                )
                lost = late
            others = [job for job, _ in running[worker_id].values() if all(job is not gone for gone, _ in lost)]
            del running[worker_id]
            self._retire(worker_id, kill=True)
            self._deaths_in_a_row += 1
            if self._deaths_in_a_row > 3 * self.jobs:
                raise RuntimeError(
                    "grader workers keep dying before finishing any job; "
                    f"the last one exited with code {process.exitcode}"
                )
            replacement = self._spawn()
            running[replacement] = {}
            for job, _ in lost:
                yield job.key, error_result(status, reason, job)
            for job in others:  # innocent jobs of a killed worker run again elsewhere
                self._workers[replacement][1].put((job, 0))
                running[replacement][job.key] = (job, time.monotonic())

    def close(self) -> None:
        for worker_id in list(self._workers):
            self._retire(worker_id, kill=False)


def make_executor(jobs: int | None = None, *, allow_unsandboxed: bool = False, fork: bool = True) -> Executor:
    """The executor for ``--jobs N``: serial in-process for 1, else a local process pool.
    ``fork=False`` starts every kernel with bwrap instead of forking it from the zygote."""
    if jobs == 1:
        if not allow_unsandboxed:
            from .sandbox import require_sandbox

            require_sandbox()
        return SerialExecutor(allow_unsandboxed=allow_unsandboxed, fork=fork)
    return LocalExecutor(jobs, allow_unsandboxed=allow_unsandboxed, fork=fork)
