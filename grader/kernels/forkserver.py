"""Kernels forked from a pre-imported zygote: the fast way to start one fresh kernel per submission.

Starting a kernel costs a Python start-up and the imports of ipykernel, IPython and numpy:
about half a CPU-second, most of the cost of grading a small notebook. A ``Zygote`` pays
it once per grader process: it runs ``zygote.py`` in an outer bubblewrap sandbox (its own
pid, network, IPC and UTS namespaces, the read-only system view of ``sandbox.py``, root
inside with only the capabilities to build the next layer). For every submission it forks
a child that isolates itself before anything else runs (its own pid, mount, network, IPC
and UTS namespaces, fresh tmpfs mounts, limits, a fresh uid, no capabilities, see
``zygote.py``) and then serves its kernel (``kernel.py``, IPython's shell behind the Jupyter
protocol on one thread). A kernel still serves exactly one submission.

``ForkedKernelSandbox`` is a ``KernelSandbox`` whose kernel comes from the zygote: the
same interface (``ready``, ``kill_now``, ``close``, ``log_tail``, ``charge``, ``usage``), so
``execute.py`` and the executors use either. The grader holds a pidfd of each kernel's
monitor (passed by the zygote over SCM_RIGHTS), so it signals and watches exactly that
process, never a reused pid; the monitor is pid 1 of the kernel's namespace, so ending it
takes everything the kernel started along, and it reports the kernel's CPU at exit. Its
client's two channels (shell, iopub) speak ZMTP on the relay's connections (``zmtp.py``).
The zygote is the init of its own pid namespace: when it dies, however it dies, every
kernel dies with it. It exits when its channel closes, that is when the grader process
ends, even by SIGKILL (and bwrap --die-with-parent watches too, for a zygote started on
the main thread).

>>> DEFAULT_PRELOAD
('numpy',)
"""

from __future__ import annotations

import asyncio
import atexit
import contextlib
import functools
import hashlib
import json
import os
import queue
import secrets
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from robocourse.wire import encoder_source, wire_module_name

from .client import grader_client_class
from .sandbox import (
    SOCKET_DIR,
    KernelSandbox,
    KernelStartError,
    MiB,
    bind_args,
    environment_args,
    kernel_environment,
    python_roots,
    require_sandbox,
    scratch_mount_args,
    system_binds,
)

# Imported once in the zygote, so every kernel has them at no cost. sympy and matplotlib
# are left out: they cost the zygote's start-up more than a typical submission saves.
DEFAULT_PRELOAD = ("numpy",)
ZYGOTE_SOURCE = Path(__file__).with_name("zygote.py")
KERNEL_SOURCE = Path(__file__).with_name("kernel.py")  # the kernel each forked child serves
# After a kernel_info reply, how long an idle status may take on iopub before a request is
# sent again (iopub's subscription may reach the kernel after the kernel said idle).
IOPUB_GRACE_S = 0.03
_PORTS = {"shell_port": 1, "iopub_port": 2, "stdin_port": 3, "control_port": 4, "hb_port": 5}
# What the grader talks to a forked kernel over; the relay serves only these (the kernel binds
# all five, as the protocol has them).
GRADER_CHANNELS = ("shell", "iopub")
# CAP_KILL: a kernel's parent-death SIGKILL is sent as if by the dying zygote, with the
# permission checks of kill(2); without it a kernel (another uid) outlives its zygote.
# CAP_SYS_PTRACE: each kernel's monitor reads the proportional memory (smaps_rollup) of the
# kernel's processes, which are non-dumpable and of another uid. Neither the zygote nor a
# monitor ever runs student code; every kernel drops all capabilities before it starts.
_ZYGOTE_CAPS = (
    "CAP_SYS_ADMIN",
    "CAP_SETUID",
    "CAP_SETGID",
    "CAP_SETPCAP",
    "CAP_NET_ADMIN",
    "CAP_KILL",
    "CAP_SYS_PTRACE",
)


class ZygoteError(KernelStartError):
    """The zygote did not start, died, or refused a request."""


def _zygote_command(python: str, fd: int, preload, die_with_parent: bool = True, known_modules=()) -> list[str]:
    """bwrap argv for the zygote: the kernels' read-only view, root with six capabilities."""
    # --as-pid-1: the zygote is its namespace's init, so when it dies, however it dies, the
    # kernel kills every process of the namespace: no kernel outlives its zygote.
    args = [
        "bwrap",
        "--unshare-pid",
        "--as-pid-1",
        "--unshare-ipc",
        "--unshare-net",
        "--unshare-uts",
        "--unshare-cgroup-try",
        "--new-session",
        "--cap-drop",
        "ALL",
    ]
    if die_with_parent:
        args.append("--die-with-parent")
    for capability in _ZYGOTE_CAPS:
        args += ["--cap-add", capability]
    # Its tmpfs mounts are mount points for each kernel's own; a kernel never writes the zygote's.
    args += ["--hostname", "sandbox"] + system_binds() + scratch_mount_args(MiB)
    args += [
        "--perms",
        "0755",
        "--dir",
        str(Path(SOCKET_DIR).parent),
        "--perms",
        "0755",
        "--dir",
        SOCKET_DIR,
        "--perms",
        "0755",
        "--dir",
        "/run/connection",
    ]
    args += bind_args(read_only=python_roots(python))
    args += ["--chdir", "/"] + environment_args(uid=0)
    source = ZYGOTE_SOURCE.read_text()
    # The answer encoder and the kernel go along as text: the zygote compiles them once for
    # all its kernels (it never imports robocourse).
    wire = [wire_module_name(), encoder_source()]
    kernel = KERNEL_SOURCE.read_text()
    return args + ["--", python, "-c", source, str(fd), ",".join(preload), ",".join(known_modules), *wire, kernel]


def _modules_cache(python: str) -> Path | None:
    """Where the list of modules a kernel imports is cached for this interpreter, the
    libraries it sees now (any install or removal changes a directory's mtime, so the key)
    and the zygote that probes them; None for an interpreter other than this one (its
    libraries are not ours to list)."""
    if os.path.realpath(python) != os.path.realpath(sys.executable):
        return None
    stamps = []
    for entry in sys.path:
        with contextlib.suppress(OSError):
            if os.path.isdir(entry):
                stamps.append((entry, os.stat(entry).st_mtime_ns))
    probe = hashlib.sha256(ZYGOTE_SOURCE.read_bytes() + KERNEL_SOURCE.read_bytes()).hexdigest()
    key = hashlib.sha256(json.dumps([os.path.realpath(python), sys.version, stamps, probe]).encode()).hexdigest()[:20]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "robocourse" / f"kernel-modules-{key}.json"


def _read_modules_cache(path: Path | None) -> list[str]:
    """The cached module names (plain dotted names only), or [] when there is none."""
    if path is None:
        return []
    try:
        names = json.loads(path.read_text())
    except (OSError, ValueError):
        return []
    if not isinstance(names, list):
        return []
    return [name for name in names if isinstance(name, str) and name.replace(".", "").replace("_", "").isalnum()]


MODULES_CACHES_KEPT = 8  # lists of other interpreters, library sets or zygotes kept beside a new one


def _write_modules_cache(path: Path | None, names) -> None:
    """Write the list, and drop all but the newest few lists of other keys: each virtual
    environment, install or version of the zygote has its own, and most are never used again."""
    if path is None or not isinstance(names, list):
        return
    with contextlib.suppress(OSError):
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(f".{path.name}.{os.getpid()}")
        partial.write_text(json.dumps(names))
        os.replace(partial, path)
        others = []
        for entry in path.parent.glob("kernel-modules-*.json"):
            if entry != path:
                with contextlib.suppress(OSError):
                    others.append((entry.stat().st_mtime_ns, entry))
        for _, stale in sorted(others, reverse=True)[MODULES_CACHES_KEPT:]:
            with contextlib.suppress(OSError):
                stale.unlink()


def _pid_of(pidfd: int) -> int:
    """The pid (in this process's namespace) of the process a pidfd refers to; -1 once it is gone."""
    with open(f"/proc/self/fdinfo/{pidfd}") as handle:
        for line in handle:
            if line.startswith("Pid:"):
                return int(line.split()[1])
    raise ZygoteError("the kernel's pidfd names no process")


class Zygote:
    """One zygote process and its request channel; thread-safe, requests are serialised."""

    def __init__(self, python: str | None = None, preload=DEFAULT_PRELOAD, startup_timeout_s: float = 60.0):
        require_sandbox()
        self.python = python or sys.executable
        self.preload = tuple(preload)
        self._lock = threading.Lock()
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 - the zygote's log, for its lifetime: close() closes it
        # The zygote exits when its channel closes, that is when this process ends, however it
        # ends. bwrap's --die-with-parent adds a second watch, but it follows the thread that
        # started bwrap, so only the main thread (long-lived by definition) asks for it.
        on_main_thread = threading.current_thread() is threading.main_thread()
        self._modules_cache = _modules_cache(self.python)
        self._known_modules = _read_modules_cache(self._modules_cache)
        try:
            self.process = subprocess.Popen(
                _zygote_command(self.python, theirs.fileno(), self.preload, on_main_thread, self._known_modules),
                pass_fds=[theirs.fileno()],
                stdin=subprocess.DEVNULL,
                stdout=self._log,
                stderr=subprocess.STDOUT,
            )
        finally:
            theirs.close()
        self._channel = ours
        self._startup_timeout_s = startup_timeout_s
        self._retired = False
        self.preloaded = None
        self.wire: str | None = None  # the encoder module its kernels start with (its ping says)

    def _request(self, message: dict, fds=(), timeout: float = 30.0):
        with self._lock:
            if not self.alive():
                raise ZygoteError(f"the kernel zygote has stopped{self._stopped_how()}")
            try:
                socket.send_fds(self._channel, [json.dumps(message).encode()], list(fds))
                ready, _, _ = select.select([self._channel], [], [], timeout)
                if not ready:
                    # A late reply would answer the next request (a pidfd for the wrong
                    # kernel): this zygote is done; shared_zygote() starts a new one.
                    self._retire()
                    raise ZygoteError(f"the kernel zygote did not answer within {timeout} s")
                data, received, _, _ = socket.recv_fds(self._channel, 1 << 16, 2)
            except OSError as error:
                self._retire()
                raise ZygoteError(f"the kernel zygote is unreachable: {error}{self._log_hint()}") from None
        if not data:
            for fd in received:
                os.close(fd)
            raise ZygoteError(f"the kernel zygote closed its channel{self._log_hint()}")
        reply = json.loads(data)
        if not reply.get("ok"):
            for fd in received:
                os.close(fd)
            raise ZygoteError(f"the kernel zygote refused: {reply.get('error')}")
        return reply, received

    def _stopped_how(self) -> str:
        return f" (exit code {self.process.poll()}){self._log_hint()}"

    def _log_hint(self) -> str:
        try:
            self._log.seek(0)
            tail = self._log.read()[-600:].decode("utf-8", "replace").strip()
        except (OSError, ValueError):
            return ""
        return f": {tail}" if tail else ""

    def wait_ready(self) -> None:
        """Block until the zygote has imported everything (the first request waits anyway)."""
        if self.preloaded is None:
            reply, _ = self._request({"op": "ping"}, timeout=self._startup_timeout_s)
            self.preloaded = reply.get("preloaded", [])
            self.wire = reply.get("wire")
            modules = reply.get("kernel_modules")
            if isinstance(modules, list) and modules != self._known_modules:
                _write_modules_cache(self._modules_cache, modules)

    def attach_channel(self) -> socket.socket:
        """A new channel to this zygote, for another process of this grading run (a pool
        worker): it forks kernels as this process does, and its requests never mix with
        ours. No reply is awaited, so this never waits for the zygote's imports."""
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        try:
            with self._lock:
                if not self.alive():
                    raise ZygoteError("the kernel zygote has stopped")
                socket.send_fds(self._channel, [json.dumps({"op": "attach"}).encode()], [theirs.fileno()])
        except OSError as error:
            ours.close()
            raise ZygoteError(f"the kernel zygote is unreachable: {error}") from None
        except BaseException:
            ours.close()
            raise
        finally:
            theirs.close()
        return ours

    def alive(self) -> bool:
        return not self._retired and self.process.poll() is None

    def _retire(self) -> None:
        self._retired = True
        if self.process.poll() is None:
            self.process.kill()

    def spawn(self, *, uid: int, limits, connection: dict, log_fd: int, channel_fd: int, monitor: dict) -> int:
        """Fork a kernel for one submission; returns a pidfd of its monitor (pid 1 of its
        namespace; the caller closes it). ``channel_fd`` is the monitor's end of its channel."""
        self.wait_ready()
        request = {
            "op": "spawn",
            "uid": uid,
            "connection": connection,
            "env": kernel_environment(uid),
            "keep": python_roots(self.python),
            "limits": dict(limits.to_dict(), cpu_seconds=limits.effective_cpu_seconds),
            "monitor": monitor,
        }
        _, fds = self._request(request, [log_fd, channel_fd])
        if len(fds) != 1:
            for fd in fds:
                os.close(fd)
            raise ZygoteError("the kernel zygote sent no process handle")
        return fds[0]

    def close(self) -> None:
        """Stop the zygote; its pid namespace, and every kernel still in it, goes with it.

        Closing its channel first lets it exit on its own, so that bwrap reaps it and this
        process reaps bwrap: the CPU of the zygote and of every kernel it reaped (through
        their monitors) then reaches this process's RUSAGE_CHILDREN. A zygote that does not
        exit within two seconds is killed.
        """
        self._channel.close()
        if self.process.poll() is None:
            try:
                self.process.wait(timeout=2)
            except subprocess.TimeoutExpired:
                self.process.kill()
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(timeout=10)
        self._log.close()


class AttachedZygote(Zygote):
    """A channel to a zygote another process of this grading run started (``attach_channel``):
    a pool worker forks its kernels there instead of starting a zygote of its own. The zygote
    (and every kernel) belongs to that process: closing this only drops the channel."""

    def __init__(self, channel: socket.socket, python: str | None = None, preload=DEFAULT_PRELOAD):
        self.python = python or sys.executable
        self.preload = tuple(preload)
        self._lock = threading.Lock()
        self._channel = channel
        self._startup_timeout_s = 60.0
        self._retired = False
        self.preloaded = None
        self.wire = None
        self._modules_cache, self._known_modules = None, []
        # no `process`: the zygote is the starting process's; every method that would use it is overridden

    def alive(self) -> bool:
        fd = self._channel.fileno()
        if self._retired or fd < 0:
            return False
        # A hang-up, not readability: another thread's reply may be waiting to be read.
        poller = select.poll()
        poller.register(fd, select.POLLHUP)
        return not any(events & (select.POLLHUP | select.POLLERR | select.POLLNVAL) for _, events in poller.poll(0))

    def _retire(self) -> None:
        self._retired = True

    def _log_hint(self) -> str:
        return ""  # the zygote's log is its owner's

    def _stopped_how(self) -> str:
        return " (it belongs to the process that started the grading run)"

    def close(self) -> None:
        self._retired = True
        self._channel.close()


_zygotes: dict[tuple, Zygote] = {}
_zygotes_lock = threading.Lock()
_closing_registered = False
_parents: list[Zygote] = []  # in a forked child: the parent's zygotes, kept only so nothing closes them


def _forget_parent_zygotes() -> None:
    """In a forked child (a pool worker): the zygotes here are the parent's. Drop this copy of
    their channels (the parent keeps its own, so nothing reaches them) and stop nothing."""
    global _zygotes_lock
    _zygotes_lock = threading.Lock()
    for zygote in _zygotes.values():
        zygote._retired = True
        with contextlib.suppress(OSError):
            zygote._channel.close()
        _parents.append(zygote)
    _zygotes.clear()


os.register_at_fork(after_in_child=_forget_parent_zygotes)


def attach_shared_zygote(channel: socket.socket, python: str | None = None, preload=DEFAULT_PRELOAD) -> None:
    """Make a channel from ``Zygote.attach_channel`` this process's zygote for ``python``."""
    key = (python or sys.executable, tuple(preload))
    with _zygotes_lock:
        old = _zygotes.get(key)
        _zygotes[key] = AttachedZygote(channel, key[0], key[1])
    if old is not None:
        old.close()


def shared_zygote(python: str | None = None, preload=DEFAULT_PRELOAD) -> Zygote:
    """This process's zygote for ``python`` (started on first use, restarted if it died)."""
    key = (python or sys.executable, tuple(preload))
    with _zygotes_lock:
        zygote = _zygotes.get(key)
        if zygote is None or not zygote.alive():
            if zygote is not None:
                zygote.close()
            zygote = _zygotes[key] = Zygote(key[0], key[1])
            _close_at_exit()
        return zygote


def _close_at_exit() -> None:
    """Stop this process's zygotes when it exits, and reap them: their CPU (and that of every
    kernel they reaped) then reaches this process's parent, as a kernel's must."""
    global _closing_registered
    if not _closing_registered:
        _closing_registered = True
        atexit.register(close_zygotes)


def close_zygotes() -> None:
    """Stop every zygote of this process (pool workers call this on the way out)."""
    with _zygotes_lock:
        zygotes = list(_zygotes.values())
        _zygotes.clear()
    for zygote in zygotes:
        zygote.close()


async def _handshake(client, timeout=None):
    """Wait until the kernel answers on shell and on iopub, with no fixed waits: a reply to one
    of our kernel_info requests, and the idle status of one of them on iopub (so iopub is
    connected and what the kernel published before is behind us). Returns the reply.

    jupyter_client's own wait polls liveness first, then flushes iopub until 0.2 s pass in
    silence: most of a forked kernel's start-up latency. Here a request is sent again when
    its reply came but no idle status followed (iopub's subscription reached the kernel after
    it said idle), and any of the requests' idle statuses counts, so a slow machine never
    makes the wait chase its own requests. A kernel found dead (exit 70 in its set-up) ends
    the wait at once through its pidfd.
    """
    loop = asyncio.get_running_loop()
    deadline = loop.time() + (float("inf") if timeout is None else timeout)
    sent = set()
    found = {}

    async def read(channel, key, wanted):
        while True:
            # No timeout: a ZMTP channel (zmtp.py) misses no wake-up, and the handshake ends a
            # reader by cancelling it.
            msg = await channel.get_msg()
            if msg.get("parent_header", {}).get("msg_id") in sent and wanted(msg):
                found.setdefault(key, msg)

    readers = [
        asyncio.ensure_future(read(client.shell_channel, "reply", lambda m: m["msg_type"] == "kernel_info_reply")),
        asyncio.ensure_future(
            read(
                client.iopub_channel,
                "idle",
                lambda m: m["msg_type"] == "status" and m["content"].get("execution_state") == "idle",
            )
        ),
    ]
    try:
        resend_at = 0.0
        while not ("reply" in found and "idle" in found):
            now = loop.time()
            if not client._sandbox.is_alive():
                raise RuntimeError("the kernel died before it answered (see its log)")
            if now > deadline:
                raise RuntimeError(f"the kernel did not answer within {timeout} s")
            for reader in readers:
                if reader.done():
                    reader.result()  # a reader only ends by raising: let it
            if now >= resend_at:
                sent.add(client.kernel_info())
                # Before the first reply the kernel is starting: be patient. After it, the
                # missing idle status means iopub joined late: ask again soon.
                resend_at = now + (IOPUB_GRACE_S if "reply" in found else 1.0)
            elif "reply" in found:
                resend_at = min(resend_at, found.setdefault("reply_at", now) + IOPUB_GRACE_S)
            await asyncio.wait(readers, timeout=0.01 if "reply" in found else 0.05)
    finally:
        for reader in readers:
            reader.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await reader
    client._handle_kernel_info_reply(found["reply"])
    return found["reply"]


@functools.lru_cache(maxsize=1)  # one class per process: building a traitlets class costs ~1 ms
def _make_client_class():
    class PidfdKernelClient(grader_client_class()):
        """A kernel client that knows its kernel is alive from the kernel's pidfd."""

        def __init__(self, sandbox, **kwargs):
            super().__init__(**kwargs)
            self._sandbox = sandbox

        async def is_alive(self) -> bool:
            return self._sandbox.is_alive()

        _async_is_alive = is_alive

        def start_channels(self, shell=True, iopub=True, stdin=False, hb=False, control=False):
            # The grader's channels (GRADER_CHANNELS), the only two a forked kernel binds:
            # replies and outputs. No input is ever answered; interrupt and shutdown end the
            # namespace (_Manager); liveness comes from the pidfd, not a heartbeat.
            self.allow_stdin = False
            if iopub:
                self.iopub_channel.start()
            if shell:
                self.shell_channel.start()

        # Both channels speak ZMTP themselves on the relay's connection (zmtp.py): no zmq
        # socket of the grader's, no I/O thread, one hop.
        @property
        def shell_channel(self):
            if self._shell_channel is None:
                self._shell_channel = self._sandbox.kernel_channel("shell", self.session)
            return self._shell_channel

        @property
        def iopub_channel(self):
            if self._iopub_channel is None:
                self._iopub_channel = self._sandbox.kernel_channel("iopub", self.session)
            return self._iopub_channel

        async def wait_for_ready(self, timeout=None):
            return await _handshake(self, timeout)

        async def execute_interactive(self, code, silent=False, store_history=True, user_expressions=None,
                                      allow_stdin=None, stop_on_error=True, timeout=None, output_hook=None,
                                      stdin_hook=None):  # fmt: skip
            """jupyter_client's, on these channels (its own polls zmq sockets); no input."""
            msg_id = self.execute(code, silent, store_history, user_expressions, False, stop_on_error)
            output_hook = output_hook or self._output_hook_default
            deadline = None if timeout is None else time.monotonic() + timeout

            async def next_of(channel, what):
                while True:
                    left = None if deadline is None else max(0.0, deadline - time.monotonic())
                    try:
                        msg = await channel.get_msg(timeout=left)
                    except queue.Empty:
                        raise TimeoutError(f"Timeout waiting for {what}") from None
                    if msg["parent_header"].get("msg_id") == msg_id:
                        return msg

            while True:
                msg = await next_of(self.iopub_channel, "output")
                output_hook(msg)
                if msg["header"]["msg_type"] == "status" and msg["content"]["execution_state"] == "idle":
                    return await next_of(self.shell_channel, "reply")

    return PidfdKernelClient


class _Manager:
    """The small part of a KernelManager that nbclient and ``KernelSandbox`` use."""

    def __init__(self, sandbox: ForkedKernelSandbox, client):
        self._sandbox, self._client = sandbox, client
        self.has_kernel = True

    def client(self):
        return self._client

    async def is_alive(self) -> bool:
        return self._sandbox.is_alive()

    async def interrupt_kernel(self) -> None:
        self._sandbox.kill_now()

    async def shutdown_kernel(self, now: bool = False, restart: bool = False) -> None:
        self._sandbox.kill_now()

    async def cleanup_resources(self, restart: bool = False) -> None:
        return None


class ForkedKernelSandbox(KernelSandbox):
    """A ``KernelSandbox`` whose kernel is forked by the zygote instead of started by bwrap."""

    def __init__(self, limits=None, *, python: str | None = None, zygote: Zygote | None = None):
        super().__init__(limits, allow_unsandboxed=False, python=python)
        self._zygote = zygote
        self._pidfd = None
        self.pid = None
        self._wire_preloaded = False  # known once its zygote has said what it compiled

    def command(self) -> list[str]:
        raise NotImplementedError("a forked kernel has no command line; see zygote.py")

    @property
    def wire_preloaded(self) -> bool:
        return self._wire_preloaded

    async def start(self):
        if self._started:
            raise RuntimeError("a KernelSandbox starts one kernel only; make a new one")
        self._started = True
        zygote = self._zygote or shared_zygote(self.python)
        self._base = tempfile.mkdtemp(prefix="robocourse-kernel-")
        self._log_file = open(os.path.join(self._base, "kernel.log"), "wb")  # noqa: SIM115 - closed with the kernel
        connection = dict(_PORTS, key=secrets.token_hex(32), signature_scheme="hmac-sha256", kernel_name="robocourse")
        if zygote.preloaded is None:  # the zygote's first imports: off the event loop
            await asyncio.get_running_loop().run_in_executor(None, zygote.wait_ready)
        self._wire_preloaded = zygote.wire is not None and zygote.wire == wire_module_name()
        self._prepare_cgroup()
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        try:
            # Off the event loop: a zygote slow to answer (a loaded machine) must not stall
            # the other notebooks this process runs.
            self._pidfd = await asyncio.get_running_loop().run_in_executor(
                None,
                lambda: zygote.spawn(
                    uid=self.uid,
                    limits=self.limits,
                    connection=connection,
                    log_fd=self._log_file.fileno(),
                    channel_fd=theirs.fileno(),
                    monitor=self.monitor_config(),
                ),
            )
        except BaseException:
            ours.close()
            raise
        finally:
            theirs.close()
        self.pid = _pid_of(self._pidfd)
        await self._attach_monitor(
            ours, self.pid, ports=[_PORTS[f"{name}_port"] for name in GRADER_CHANNELS], listen=False
        )
        client = _make_client_class()(self)
        client.load_connection_info(dict(connection, transport="ipc", ip=self.relay.ip))
        self.kernel_manager = _Manager(self, client)
        return self.kernel_manager

    def kernel_channel(self, name: str, session):
        """The grader's ``name`` channel ("shell" or "iopub") to this kernel (``zmtp.py``)."""
        from .zmtp import ZmtpChannel

        kind = {"shell": b"DEALER", "iopub": b"SUB"}[name]
        port = _PORTS[f"{name}_port"]
        return ZmtpChannel(session, self.relay, port, kind, self.limits.message_bytes, self._message_cut)

    def is_alive(self) -> bool:
        if self._pidfd is None:
            return False
        readable, _, _ = select.select([self._pidfd], [], [], 0)
        return not readable  # a pidfd becomes readable when its process exits

    def _hard_kill(self) -> None:
        if self._pidfd is not None and self.is_alive():
            with contextlib.suppress(ProcessLookupError):
                signal.pidfd_send_signal(self._pidfd, signal.SIGKILL)  # the namespace goes with it

    async def close(self) -> None:
        await self._end_monitored()
        self._hard_kill()
        await self._close_common()
        self.kernel_manager = None
        if self._pidfd is not None:
            # pid 1 of its namespace is dead; wait (briefly) until the kernel has released it all.
            select.select([self._pidfd], [], [], 5)
            os.close(self._pidfd)
            self._pidfd = None
        self._finish_close()
