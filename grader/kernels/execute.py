"""Run one untrusted notebook in a fresh sandboxed kernel and return its answers as JSON data.

``execute_notebook(nb, requests, limits)`` validates the notebook, runs every code cell in a
new kernel (``sandbox.KernelSandbox``, or a ``forkserver.ForkedKernelSandbox`` the caller
passes) with nbclient under per-cell and per-notebook wall
time and a cap on all output, then runs the extraction cell of ``extract`` and reads back
exactly one nonce-tagged result. Whatever the notebook does, the outcome is an
``ExecutionResult`` with a status:

``graded``            the cells ran (some may have raised; see ``cells``) and answers were read
``invalid-notebook``  not JSON, too large, not nbformat v4, or not a valid notebook
``timeout``           a cell used more than ``cell_timeout_s`` of CPU (all the submission's
                      processes together) or all cells more than ``notebook_timeout_s``; or a
                      cell waited (asleep, not starved) past the much longer wall-clock backstop
``output-limit``      the cells sent more than ``output_bytes`` of output; the kernel was killed
``memory-limit``      the kernel died out of memory, or all its processes together held more than
                      ``memory_total_bytes`` (a MemoryError a cell survives is only a cell error)
``kernel-died``       the kernel process ended (``os._exit``, a segfault, a signal)
``extraction-failed`` the kernel gave no single valid result (it was replaced, forged or garbled)
``kernel-protocol-error`` the kernel's messages broke the Jupyter protocol (a patched ``json``)
``sandbox-error``     the kernel did not start
``grader-overload``   the wall-clock backstop fired while the kernel was ready to run but got
                      little CPU: the grading machine was too busy (graded again on the next run)

Time limits are charged in CPU seconds of the kernel's own processes, counted by its
monitor (``sandbox.KernelSandbox.charge``), so one submission's load is never charged to
another; each result carries ``kernel_cpu_seconds``, the CPU of everything it ran. A kernel
without a monitor (unsandboxed, a student's own ``check``) keeps wall-clock limits.

Nothing here knows robotics; reference answers and secrets never reach the kernel.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import json
import os
import re
import threading
import time
from dataclasses import asdict, dataclass, field

from robocourse.errors import UserError

from ..extract import (
    ENCODER_MISSING,
    ExtractionError,
    capture_code,
    capture_request,
    extraction_code,
    final_requests,
    max_result_chars,
    merge_captured,
    new_nonce,
    parse_extraction_output,
    validate_requests,
)

# What a run can end in, and which of those failed on the grader's side (graded again): status.py.
# re-exported: the statuses an execution can end in, and those the grader retries
from ..status import EXECUTION_STATUSES as STATUSES  # noqa: F401
from ..status import GRADER_SIDE_STATUSES  # noqa: F401
from .client import KernelProtocolError
from .sandbox import KernelSandbox, Limits

# The wall-clock backstop fired: the kernel counts as starved (grader-overload) when it was
# running or ready to run for at least this share of the wall time, else as waiting (timeout).
STARVED_SHARE = 0.5

NOTEBOOK_MAX_BYTES = 20 * 1024 * 1024
NOTEBOOK_MAX_CELLS = 2000
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
_MEMORY_SIGNS = ("MemoryError", "Cannot allocate memory", "bad_alloc", "out of memory", "Unable to allocate")


class InvalidNotebookError(UserError, ValueError):
    """A submission is not a gradable nbformat v4 notebook."""


@dataclass
class ExecutionResult:
    """What one execution produced; every field is JSON data (``to_dict`` / ``from_dict``)."""

    status: str
    reason: str = ""
    answers: dict = field(default_factory=dict)  # name -> {"value": ...} | {"error", "reason"}
    cells: list = field(default_factory=list)  # {"index", "seconds", "error": {...} | None}
    warnings: list = field(default_factory=list)
    log: str = ""
    metadata: dict = field(default_factory=dict)  # the notebook's "robocourse" metadata
    sandboxed: bool = True
    seconds: float = 0.0
    kernel_cpu_seconds: float = 0.0  # CPU of every process of the kernel (its monitor's count)
    monitor_cpu_seconds: float = 0.0  # the monitor's own CPU until its report (the sandbox's cost)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> ExecutionResult:
        return cls(**data)


class _Log:
    """An execution log that stops growing at its cap."""

    def __init__(self, cap: int):
        self.cap, self.size, self.full = cap, 0, False
        self.parts: list[str] = []

    def add(self, text: str) -> None:
        if self.full:
            return
        text = _ANSI.sub("", text)
        room = self.cap - self.size
        if len(text) > room:
            text, self.full = text[:room] + "\n[log truncated]\n", True
        self.parts.append(text)
        self.size += len(text)

    def text(self) -> str:
        return "".join(self.parts)


def load_notebook(nb, max_bytes: int = NOTEBOOK_MAX_BYTES, *, validated: bool = False):
    """A validated nbformat v4 NotebookNode (a private copy) from a path, JSON text or node.

    ``validated=True`` is for a notebook dict this grader has loaded with this function
    already (the pipeline reads each submission once): the schema check is not run twice.
    """
    import nbformat

    if isinstance(nb, (str, os.PathLike)) and not (isinstance(nb, str) and nb.lstrip().startswith("{")):
        try:
            size = os.path.getsize(nb)
        except OSError as error:
            raise InvalidNotebookError(f"cannot read the notebook: {error.strerror}") from None
        if size > max_bytes:
            raise InvalidNotebookError(f"the notebook file is {size} bytes; the limit is {max_bytes}")
        with open(nb, "rb") as handle:
            raw = handle.read(max_bytes + 1)
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise InvalidNotebookError("the notebook file is not UTF-8 text") from None
        data = _parse_json(text)
    elif isinstance(nb, str):
        if len(nb) > max_bytes:
            raise InvalidNotebookError(f"the notebook is {len(nb)} characters; the limit is {max_bytes}")
        data = _parse_json(nb)
    elif isinstance(nb, dict):
        data = nb  # nbformat.from_dict below copies every dict and list of it
    else:
        raise InvalidNotebookError(f"a notebook must be a path or a notebook, not {type(nb).__name__}")
    if not isinstance(data, dict):
        raise InvalidNotebookError("the notebook's JSON is not an object")
    version = data.get("nbformat")
    if version != 4:
        raise InvalidNotebookError(
            f"the notebook is nbformat {version!r}; only version 4 is graded (open it in a current Jupyter and save it)"
        )
    try:
        node = nbformat.from_dict(data)
        nbformat.v4.rwbase.rejoin_lines(node)  # sources saved as lists of lines become text
        if not validated:
            with _quiet_warnings():
                nbformat.validate(node)
    except Exception as error:  # noqa: BLE001 - nbformat raises several kinds for bad input
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise InvalidNotebookError(f"the notebook is not valid nbformat v4: {first}"[:300]) from None
    if len(node.cells) > NOTEBOOK_MAX_CELLS:
        raise InvalidNotebookError(f"the notebook has {len(node.cells)} cells; the limit is {NOTEBOOK_MAX_CELLS}")
    for cell in node.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None  # saved outputs are never trusted
    return node


def _parse_json(text: str):
    try:
        return json.loads(text)
    except RecursionError:
        raise InvalidNotebookError("the notebook's JSON is nested too deeply") from None
    except ValueError as error:
        raise InvalidNotebookError(f"the notebook is not JSON ({error})"[:300]) from None


class _quiet_warnings:
    def __enter__(self):
        import warnings

        self._catch = warnings.catch_warnings()
        self._catch.__enter__()
        warnings.simplefilter("ignore")

    def __exit__(self, *exc):
        return self._catch.__exit__(*exc)


def answer_cell_warnings(node, requests) -> list[str]:
    """Warnings for requested answers whose answer cell was deleted or duplicated."""
    counts: dict[str, int] = {}
    for cell in node.cells:
        meta = cell.get("metadata", {}).get("robocourse", {})
        name = meta.get("answer") if isinstance(meta, dict) else None
        if isinstance(name, str):
            counts[name] = counts.get(name, 0) + 1
    warnings = []
    for request in requests:
        name, count = request["name"], counts.get(request["name"], 0)
        if count == 0:
            warnings.append(
                f"the answer cell for {name} is missing; {name} is read from wherever the notebook defines it"
            )
        elif count > 1:
            warnings.append(f"{name} has {count} answer cells; the value after the last cell that ran is graded")
    return warnings


@functools.lru_cache(maxsize=1)  # one class per process: building a traitlets class costs ~1 ms
def _make_client_class():
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionComplete
    from nbclient.util import ensure_async

    class CappedClient(NotebookClient):
        """nbclient with a cap on all iopub traffic: past it the kernel is killed at once."""

        sandbox = None
        budget = 0
        limit_hit = None
        kernel_state = (None, None)  # (request id, "busy" | "idle") as the kernel last said

        async def _async_poll_output_msg(self, parent_msg_id, cell, cell_index):
            while True:
                msg = await ensure_async(self.kc.iopub_channel.get_msg(timeout=None))
                if self.limit_hit:
                    continue
                self.budget -= _message_size(msg)
                if self.budget < 0:
                    self.limit_hit = "output"
                    self.sandbox.kill_now()
                    continue
                if msg["parent_header"].get("msg_id") == parent_msg_id:
                    if msg.get("msg_type") == "status":  # the wall-clock backstop reads it
                        self.kernel_state = (parent_msg_id, msg["content"].get("execution_state"))
                    try:
                        self.process_message(msg, cell, cell_index)
                    except CellExecutionComplete:
                        return

    return CappedClient


def _message_size(msg) -> int:
    content = msg.get("content") or {}
    size = 200
    for key in ("text", "evalue", "ename"):
        value = content.get(key)
        if isinstance(value, str):
            size += len(value)
    for line in content.get("traceback") or ():
        size += len(line) if isinstance(line, str) else 100
    data = content.get("data")
    if isinstance(data, dict):
        for value in data.values():
            size += len(value) if isinstance(value, str) else len(json.dumps(value, default=str))
    for buffer in msg.get("buffers") or ():
        size += len(buffer)
    return size


def _cell_error(cell):
    for output in cell.get("outputs", ()):
        if output.get("output_type") == "error":
            return {"ename": str(output.get("ename", ""))[:200], "evalue": str(output.get("evalue", ""))[:1000]}
    return None


def _log_cell(log: _Log, index: int, cell, seconds: float) -> None:
    log.add(f"--- cell {index} ({seconds:.2f} s)\n")
    for output in cell.get("outputs", ()):
        kind = output.get("output_type")
        if kind == "stream":
            log.add(f"[{output.get('name')}] {output.get('text', '')[:4000]}")
        elif kind == "error":
            log.add("\n".join(output.get("traceback", ()))[-4000:] + "\n")
        elif kind in ("display_data", "execute_result"):
            text = output.get("data", {}).get("text/plain", "")
            log.add(f"[{kind}] {str(text)[:1000]}\n")


async def execute_notebook_async(
    nb,
    requests,
    limits=None,
    *,
    allow_unsandboxed: bool = False,
    sandbox: KernelSandbox | None = None,
    validated: bool = False,
) -> ExecutionResult:
    """Asynchronous ``execute_notebook``; ``sandbox`` may be a fresh, already started one;
    ``validated``: ``nb`` is a notebook dict ``load_notebook`` returned (see there)."""
    started = time.monotonic()
    limits = Limits.from_mapping(limits)
    requests = validate_requests(requests)
    try:
        node = load_notebook(nb, validated=validated and isinstance(nb, dict))
    except InvalidNotebookError as error:
        cpu = 0.0
        if sandbox is not None:
            await sandbox.close()
            sandbox.remove_files()
            cpu = sandbox.kernel_cpu_seconds or 0.0
        return ExecutionResult(
            "invalid-notebook",
            str(error),
            kernel_cpu_seconds=cpu,
            answers=_all_errors(requests, "missing", "the notebook was not run"),
            sandboxed=sandbox.sandboxed if sandbox else not allow_unsandboxed,
            seconds=time.monotonic() - started,
        )
    metadata = node.metadata.get("robocourse", {})
    if not isinstance(metadata, dict) or len(json.dumps(metadata, default=str)) > 64 * 1024:
        metadata = {}
    result = ExecutionResult(
        "graded",
        answers={},
        warnings=answer_cell_warnings(node, requests),
        metadata=json.loads(json.dumps(metadata, default=str)),
    )
    if sandbox is None:
        sandbox = KernelSandbox(limits, allow_unsandboxed=allow_unsandboxed)
    result.sandboxed = sandbox.sandboxed
    log = _Log(limits.log_bytes)
    try:
        await _run(node, requests, limits, sandbox, result, log)
    except Exception as error:  # noqa: BLE001 - a grader bug must cost one notebook, not the batch
        if _raised_by_messaging(error):
            result.status = "kernel-protocol-error"
            result.reason = (
                "the kernel broke the Jupyter protocol (did the notebook patch json "
                f"or the kernel?): {type(error).__name__}: {error}"
            )[:500]
        else:
            result.status = "grader-error"
            result.reason = f"the grader failed on this notebook: {type(error).__name__}: {error}"[:500]
    finally:
        await sandbox.close()
        result.kernel_cpu_seconds = round(sandbox.kernel_cpu_seconds or 0.0, 4)
        result.monitor_cpu_seconds = round(sandbox.monitor_cpu_seconds or 0.0, 4)
        if result.status in ("kernel-died", "sandbox-error"):
            tail = sandbox.log_tail()
            if any(sign in tail for sign in _MEMORY_SIGNS) and result.status == "kernel-died":
                result.status = "memory-limit"
                result.reason = f"the kernel ran out of memory (limit {limits.memory_bytes} bytes) and died"
            log.add("--- kernel process log (tail)\n" + tail[-4000:])
        sandbox.remove_files()
    result.log = log.text()
    if not result.answers:
        result.answers = _all_errors(requests, "missing", f"no answers: {result.status}")
    result.seconds = time.monotonic() - started
    return result


def _raised_by_messaging(error: BaseException) -> bool:
    """Whether an exception came out of reading the kernel's messages (the grader's channels,
    jupyter_client or zmq)."""
    import traceback

    if isinstance(error, KernelProtocolError):
        return True
    frames = traceback.extract_tb(error.__traceback__)
    return bool(frames) and any(
        ("jupyter_client" in frame.filename or "/zmq/" in frame.filename) for frame in frames[-3:]
    )


def _all_errors(requests, code, reason):
    return {request["name"]: {"error": code, "reason": reason} for request in requests}


class _Meter:
    """What the current step was charged (its kind, CPU budget, the usage when it began), and
    the wall-clock backstop's verdict if it stopped the kernel."""

    def __init__(self, sandbox, limits):
        self.sandbox, self.limits = sandbox, limits
        self.monitored = sandbox.monitor is not None
        self.kind, self.budget, self.first_cpu = "cell", limits.cell_timeout_s, None
        self.start = self.started_at = self.last_cpu = self.pending = None
        self.notebook_started_at = self.notebook_start = None
        self.verdict = None  # (status, reason) when the backstop stopped the kernel

    async def begin(self, kind: str, budget: float) -> None:
        """Charge the next step (one round trip); the reply also ends the step before it."""
        previous, pending, self.pending = self.start, self.pending, None
        self.kind, self.budget = kind, budget
        self.started_at = time.monotonic()
        self.start = await self.sandbox.charge(budget) if self.monitored else None
        if self.start is not None:
            self.last_cpu = self.start["cpu"]
            if self.first_cpu is None:
                self.first_cpu = self.start["cpu"]
            if pending is not None and previous is not None:
                pending["cpu_seconds"] = round(self.start["cpu"] - previous["cpu"], 4)
        if kind == "cell" and self.notebook_started_at is None:
            self.notebook_started_at, self.notebook_start = self.started_at, self.start

    def cell_budget(self) -> tuple[str, float]:
        """The next cell's CPU budget: the cell limit, or what is left of the notebook's."""
        used = 0.0
        if self.first_cpu is not None and self.last_cpu is not None:
            used = self.last_cpu - self.first_cpu
        left = self.limits.notebook_timeout_s - used
        if left < self.limits.cell_timeout_s:
            return "notebook", max(0.05, left)
        return "cell", self.limits.cell_timeout_s

    async def spent(self):
        """(CPU seconds, run-queue wait seconds, wall seconds) since the step began."""
        wall = time.monotonic() - (self.started_at or time.monotonic())
        now = await self.sandbox.usage() if self.monitored else None
        if now is None or self.start is None:
            return None, None, wall
        self.last_cpu = now["cpu"]
        return now["cpu"] - self.start["cpu"], now["wait"] - self.start["wait"], wall


async def _watch_wall(meter, sandbox, limits, current, client=None, step: float = 1.0) -> None:
    """The wall-clock backstop of a monitored kernel, for each step and for the whole notebook.

    Past ``backstop_s`` of its CPU budget a step (a cell, the notebook, the extraction) is
    judged over the time since it was last looked at: a kernel that was neither running nor
    ready to run for most of it while it said it was busy with the step's request is waiting
    (a sleep, an input that never comes), and stopped as the student's ``timeout``; a kernel
    that was ready but got no CPU, or that was idle because the request or its reply was
    still on the grader's side, is starved by the machine and given more time, up to
    ``hard_backstop_s``, then stopped as ``grader-overload`` (graded again on the next run).
    CPU budgets themselves are the monitor's to enforce.
    """
    marks: dict = {}  # step key -> (wall, cpu + wait) when last looked at

    def steps():
        yield ("step", meter.started_at, meter.start, meter.budget, meter.kind)
        if meter.kind in ("cell", "notebook") and meter.notebook_started_at is not None:
            yield ("notebook", meter.notebook_started_at, meter.notebook_start, limits.notebook_timeout_s, "notebook")

    while meter.verdict is None:
        await asyncio.sleep(step)
        now = time.monotonic()
        due = [
            item
            for item in steps()
            if item[1] is not None and item[2] is not None and now - item[1] > limits.backstop_s(item[3])
        ]
        if not due:
            continue
        usage = await sandbox.usage()
        if usage is None:
            continue  # the kernel is ending; its death is reported elsewhere
        for key, began, start, budget, kind in due:
            demand = usage["cpu"] + usage["wait"]
            mark = marks.get((key, began), (began, start["cpu"] + start["wait"]))
            marks[(key, began)] = (now, demand)
            window = now - mark[0]
            what = {
                "cell": f"cell {current[0]}",
                "notebook": f"the notebook (in cell {current[0]})",
                "extraction": "reading the answers",
                "capture": f"reading the answer of cell {current[0]}",
            }.get(kind, f"cell {current[0]}")
            cpu = usage["cpu"] - start["cpu"]
            busy = client is None or client.kernel_state[1] == "busy"
            if window > 0 and busy and demand - mark[1] < STARVED_SHARE * window:
                meter.verdict = (
                    "timeout",
                    (
                        f"{what} did not finish within {now - began:.0f} s of wall time; it used "
                        f"{cpu:.1f} of its {budget:g} CPU-s and was waiting (a sleep, an input, a lock) "
                        "rather than computing"
                    ),
                )
            elif now - began > limits.hard_backstop_s(budget):
                meter.verdict = (
                    "grader-overload",
                    (
                        f"the grading machine was too busy: {what} had {now - began:.0f} s of wall "
                        f"time but got only {cpu:.1f} of its {budget:g} CPU-s; it is graded again "
                        "on the next run"
                    ),
                )
            if meter.verdict is not None:
                sandbox.kill_now()
                return


async def _run(node, requests, limits, sandbox, result, log) -> None:
    try:
        manager, client_connection = await sandbox.ready()
    except Exception as error:  # noqa: BLE001 - any start-up failure is a sandbox error
        result.status, result.reason = "sandbox-error", f"the kernel did not start: {error}"[:500]
        return
    meter = _Meter(sandbox, limits)
    # With a monitor, cells are charged in CPU time; the wall clock is only a backstop
    # (_watch_wall), and nbclient's own timeout the last resort behind it.
    cell_wall = limits.hard_backstop_s(limits.cell_timeout_s) + 30 if meter.monitored else limits.cell_timeout_s
    client = _make_client_class()(
        node,
        km=manager,
        timeout=max(1, int(cell_wall)),
        allow_errors=True,
        record_timing=False,
        iopub_timeout=2,
        raise_on_iopub_timeout=False,
        shutdown_kernel="immediate",
        store_widget_state=False,
    )
    client.kc, client.sandbox, client.budget = client_connection, sandbox, limits.output_bytes
    # As in nbclient's own kernels: no one answers an input request, so input() raises
    # StdinNotImplementedError at once instead of waiting out the cell's backstop.
    client_connection.allow_stdin = False
    client.reset_execution_trackers()
    current = [None]
    capture = _answer_capture(node, requests, limits, client)
    answer_names = {request["name"] for request in requests}
    # After the notebook's last code cell nothing of the student's runs before the extraction,
    # which reads the same values: that cell's answers need no capture of their own.
    last = max((i for i, c in enumerate(node.cells) if c.cell_type == "code" and c.source.strip()), default=-1)

    async def run_cells():
        for index, cell in enumerate(node.cells):
            if cell.cell_type != "code" or not cell.source.strip():
                continue
            current[0] = index
            if meter.monitored:
                await meter.begin(*meter.cell_budget())
            begin = time.monotonic()
            await client.async_execute_cell(cell, index, store_history=False)
            seconds = time.monotonic() - begin
            entry = {"index": index, "seconds": round(seconds, 4), "error": _cell_error(cell)}
            meter.pending = entry  # its CPU is known when the next step is charged
            result.cells.append(entry)
            _log_cell(log, index, cell, seconds)
            cell.outputs = []  # logged; drop them so memory stays bounded
            if index == last:
                continue
            meta = cell.get("metadata", {}).get("robocourse", {})
            if meter.monitored and isinstance(meta, dict) and meta.get("answer") in answer_names:
                await meter.begin("capture", limits.answer_seconds + 5)
            await capture(cell, index)

    watches = [asyncio.ensure_future(_watch_oversized_output(client, sandbox, client_connection))]
    if meter.monitored:
        watches.append(asyncio.ensure_future(_watch_wall(meter, sandbox, limits, current, client)))
    try:
        await _run_watched(node, requests, limits, client, sandbox, result, log, run_cells, current, meter)
    finally:
        for watch in watches:
            watch.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):  # the watch is best effort
                await watch


async def _watch_oversized_output(client, sandbox, connection) -> None:
    """Stop a kernel whose one output message was too large for the grader to receive.

    zmq drops a message above MAXMSGSIZE and disconnects the kernel's iopub socket, so the
    output budget never sees it (ipykernel gathers 0.2 s of prints into one message: a
    print loop makes messages of tens of MB). A disconnect while the kernel still lives
    means exactly that: an output limit.
    """
    await connection.iopub_channel.disconnected()  # client.py (zmq) or zmtp.py (a forked kernel's)
    await _output_limit_if_alive(client, sandbox)


async def _output_limit_if_alive(client, sandbox) -> None:
    """iopub was cut while the kernel lives: an output limit (a dying kernel closes its
    sockets before it is reaped, so it gets a second to be gone first)."""
    for _ in range(10):
        await asyncio.sleep(0.1)
        if not sandbox.is_alive():
            return
    if not client.limit_hit:
        client.limit_hit = "output"
        sandbox.kill_now()


async def _run_watched(node, requests, limits, client, sandbox, result, log, run_cells, current, meter):
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    notebook_wall = (
        limits.hard_backstop_s(limits.notebook_timeout_s) + 30 if meter.monitored else limits.notebook_timeout_s
    )
    try:
        async with asyncio.timeout(notebook_wall):
            await run_cells()
    except CellTimeoutError:
        if meter.monitored:
            await _backstop(result, meter, f"cell {current[0]}")
        else:
            result.status = "timeout"
            result.reason = f"cell {current[0]} ran longer than {limits.cell_timeout_s} s"
        return
    except TimeoutError:
        if meter.monitored:
            await _backstop(result, meter, f"the notebook (in cell {current[0]})")
        else:
            result.status = "timeout"
            result.reason = f"the notebook ran longer than {limits.notebook_timeout_s} s (in cell {current[0]})"
        return
    except DeadKernelError:
        _kernel_death(result, client, limits, current[0], sandbox, meter)
        return
    if client.limit_hit or sandbox.limit_hit:
        _kernel_death(result, client, limits, current[0], sandbox, meter)
        return
    await _extract(node, requests, limits, client, sandbox, result, log, meter)


async def _backstop(result, meter, what: str) -> None:
    """The wall clock ran out before the CPU budget: starved (the grader's side) or waiting."""
    cpu, wait, wall = await meter.spent()
    if cpu is None:
        result.status = "grader-overload"
        result.reason = (
            f"{what} did not finish within {wall:.0f} s of wall time and its CPU use "
            "could not be read; it is graded again on the next run"
        )
    elif cpu + wait >= STARVED_SHARE * wall:
        result.status = "grader-overload"
        result.reason = (
            f"the grading machine was too busy: {what} had {wall:.0f} s of wall time "
            f"but got only {cpu:.1f} CPU-s of the {meter.budget:g} it may use; it is "
            "graded again on the next run"
        )
    else:
        result.status = "timeout"
        result.reason = (
            f"{what} did not finish within {wall:.0f} s of wall time; it used only "
            f"{cpu:.1f} CPU-s, so it was waiting (sleep, input, a lock) rather than "
            "computing"
        )


def _kernel_death(result, client, limits, index, sandbox, meter=None) -> None:
    report = sandbox.exit_report() or {}
    killed = report.get("killed")
    if meter is not None and meter.verdict is not None:
        result.status, result.reason = meter.verdict
    elif sandbox.limit_hit == "message":
        result.status = "output-limit"
        result.reason = (
            f"cell {index} sent a message larger than {limits.message_bytes} bytes "
            f"({sandbox.limit_reason}); the kernel was stopped"
        )
    elif client.limit_hit == "output":
        result.status = "output-limit"
        result.reason = f"cell {index} sent more than {limits.output_bytes} bytes of output; the kernel was stopped"
    elif client.limit_hit == "result":
        result.status = "extraction-failed"
        result.reason = "the extraction printed more than its size limit; the kernel was stopped"
    elif killed == "cpu" and meter is not None and meter.kind in ("capture", "extraction"):
        result.status = "extraction-failed"
        result.reason = (
            f"reading the answers (after cell {index}) used more than {meter.budget:g} CPU-s; the kernel was stopped"
        )
    elif killed == "cpu":
        result.status = "timeout"
        if meter is not None and meter.kind == "notebook":
            result.reason = (
                f"the notebook used more than {limits.notebook_timeout_s:g} CPU-s "
                f"(all its processes together; in cell {index}); the kernel was stopped"
            )
        else:
            result.reason = (
                f"cell {index} used more than {limits.cell_timeout_s:g} CPU-s (all "
                "its processes together); the kernel was stopped"
            )
    elif killed == "memory":
        result.status = "memory-limit"
        result.reason = (
            f"the notebook's processes together held more than "
            f"{limits.effective_memory_total_bytes} bytes of memory (in cell {index}); "
            "the kernel was stopped"
        )
    else:
        result.status = "kernel-died"
        result.reason = f"the kernel died while running cell {index} (os._exit, a crash or a signal)"


async def _extract(node, requests, limits, client, sandbox, result, log, meter=None) -> None:
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    if not requests:
        return
    requests = final_requests(requests, client.captured)  # captured answers: their digests only
    budget = 3 * len(requests) * limits.answer_seconds + 15  # wall clock; the kernel's own limit is CPU
    cpu_budget = len(requests) * limits.answer_seconds + 5
    if meter is not None and meter.monitored:
        await meter.begin("extraction", cpu_budget)
        budget = max(budget, limits.hard_backstop_s(cpu_budget))
    # A zygote's kernel has the encoder compiled already; one whose code removed it from
    # sys.modules is sent the encoder's source, as any other kernel is.
    for preloaded in (True, False) if sandbox.wire_preloaded else (False,):
        try:
            cell, nonce = await _run_extraction(node, requests, limits, client, budget, preloaded)
        except (TimeoutError, CellTimeoutError):
            result.status, result.reason = "extraction-failed", f"reading the answers took longer than {budget:.0f} s"
            return
        except DeadKernelError:
            _extraction_death(result, client, limits, sandbox, meter, cpu_budget)
            return
        error = _cell_error(cell)
        if not (preloaded and error and error["ename"] == "RuntimeError" and ENCODER_MISSING in error["evalue"]):
            break
        node.cells.pop()  # that attempt read nothing; the next one carries the source
    stdout = "".join(
        output.get("text", "")
        for output in cell.outputs
        if output.get("output_type") == "stream" and output.get("name") == "stdout"
    )
    try:
        result.answers = merge_captured(
            parse_extraction_output(stdout, nonce, requests, limits), client.captured, _code_sources(node)
        )
        client.captured = {}
    except ExtractionError as problem:
        result.status, result.reason = "extraction-failed", str(problem)
        if error:
            result.reason += f" (the extraction cell raised {error['ename']}: {error['evalue']})"[:300]


async def _run_extraction(node, requests, limits, client, budget, preloaded):
    """Run one extraction cell (appended to the notebook) under a fresh nonce; (the cell, the nonce)."""
    nonce = new_nonce()
    cell = _grader_cell(extraction_code(requests, nonce, limits, preloaded=preloaded))
    node.cells.append(cell)
    client.timeout = int(budget) + 1
    client.budget = max_result_chars(requests, limits)
    client.limit_hit = None
    async with asyncio.timeout(budget + 5):
        await client.async_execute_cell(cell, len(node.cells) - 1, store_history=False)
    return cell, nonce


def _grader_cell(source: str):
    """A code cell of the grader's own (a capture, the extraction), as ``nbformat.v4.new_code_cell``
    makes one but without checking it against the notebook schema every time: its fields are ours."""
    from nbformat import NotebookNode

    return NotebookNode(cell_type="code", execution_count=None, metadata=NotebookNode(), outputs=[], source=source)


def _extraction_death(result, client, limits, sandbox, meter, cpu_budget) -> None:
    if client.limit_hit or sandbox.limit_hit:
        client.limit_hit = "result"
    report = sandbox.exit_report() or {}
    _kernel_death(result, client, limits, "extraction", sandbox, meter)
    if meter is not None and meter.verdict is not None:
        if result.status == "timeout":
            result.status = "extraction-failed"
    elif report.get("killed") == "cpu":
        result.status = "extraction-failed"
        result.reason = f"reading the answers used more than {cpu_budget:g} CPU-s"
    elif result.status == "kernel-died":
        result.status = "extraction-failed"
        result.reason = "the kernel died while the answers were read"


def _answer_capture(node, requests, limits, client):
    """The step the cell loop runs after each cell but the last: right after an answer cell, encode
    that answer (after the last code cell, the extraction reads the same values).

    The same encoder and protocol as the final extraction (``extract.capture_code``, its own
    nonce), so a name the notebook reuses later (``q`` for the next question's notation)
    does not change the graded answer; ``extract.merge_captured`` chooses between the two.
    Its output is not charged to the cells' output budget; a capture that overruns its own
    stops the kernel like an extraction that does. A capture that yields no valid result is
    ignored: the value after the last cell is graded then.
    """
    from nbclient.exceptions import DeadKernelError

    wanted = {request["name"]: request for request in requests}
    client.captured = {}

    async def capture(cell, index) -> None:
        meta = cell.get("metadata", {}).get("robocourse", {})
        name = meta.get("answer") if isinstance(meta, dict) else None
        if not isinstance(name, str) or name not in wanted or client.limit_hit:
            return
        nonce = new_nonce()
        step = _grader_cell(capture_code(wanted[name], nonce, limits, preloaded=client.sandbox.wire_preloaded))
        node.cells.append(step)
        saved = client.timeout, client.budget
        client.timeout = int(3 * limits.answer_seconds + 15) + 1  # wall clock; the kernel's limit is CPU
        client.budget = max_result_chars([wanted[name]], limits)
        try:
            await client.async_execute_cell(step, len(node.cells) - 1, store_history=False)
        except DeadKernelError:
            if client.limit_hit:
                client.limit_hit = "result"  # the capture overran: as an extraction that does
            raise
        finally:
            node.cells.pop()
            client.timeout, client.budget = saved
        if client.limit_hit:
            client.limit_hit = "result"
            return
        stdout = "".join(
            output.get("text", "")
            for output in step.outputs
            if output.get("output_type") == "stream" and output.get("name") == "stdout"
        )
        try:
            entry = parse_extraction_output(stdout, nonce, [capture_request(wanted[name])], limits)[name]
        except ExtractionError:
            return
        client.captured[name] = {"cell": index, "entry": entry}

    return capture


def _code_sources(node) -> list:
    """(index, source) of the notebook's own code cells (not the grader's extraction cell)."""
    return [(index, cell.source) for index, cell in enumerate(node.cells[:-1]) if cell.cell_type == "code"]


def execute_notebook(nb, requests, limits=None, *, allow_unsandboxed: bool = False) -> ExecutionResult:
    """Run a submission in a fresh sandboxed kernel and read its answers (see module docstring).

    ``nb`` is a path, JSON text or NotebookNode; ``requests`` a list of
    ``{"name": str, "encoding": {"type": "numeric"} | {"type": "symbolic", "symbols": [...],
    "points": [[...], ...]}}``; ``limits`` a ``Limits`` or a dict of overrides.
    ``allow_unsandboxed=True`` is for a student's own ``check`` on a machine without
    bubblewrap; otherwise a missing sandbox raises ``SandboxUnavailableError``.
    """
    coroutine = execute_notebook_async(nb, requests, limits, allow_unsandboxed=allow_unsandboxed)
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return asyncio.run(coroutine)
    # Called from inside an event loop (a Jupyter cell): run on a private loop in a thread.
    box = {}

    def runner():
        try:
            box["result"] = asyncio.run(coroutine)
        except BaseException as error:  # noqa: BLE001 - re-raised in the caller's thread
            box["error"] = error

    thread = threading.Thread(target=runner)
    thread.start()
    thread.join()
    if "error" in box:
        raise box["error"]
    return box["result"]
