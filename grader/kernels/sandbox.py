"""Launch one fresh Jupyter kernel for one untrusted submission inside a bubblewrap sandbox.

The chain, run by the grader as root (docs/architecture.md, "Security model"):

    prlimit (memory, processes, file size, open files, CPU, no core dumps)
      -> bwrap as root: new pid, network, ipc, uts (and cgroup) namespaces, a new session,
         a read-only /usr and Python installation, size-capped tmpfs for the working
         directory, /tmp and /dev/shm, a scrubbed environment with one BLAS thread
        -> the monitor (zygote.py), pid 1 of the namespace: counts the CPU and memory of
           all the kernel's processes, ends the namespace past its budgets, reports
          -> setpriv: drop to a fresh unprivileged uid with no capabilities and no_new_privs
            -> python -m ipykernel_launcher

bwrap runs as root (not as the unprivileged uid) because the interpreter may live in a
directory the unprivileged uid cannot traverse (pyenv under /root here; a CI venv under a
0700 mkdtemp directory): root can bind it, and the files themselves are world-readable.
Each kernel gets its own random uid, so per-uid process accounting (RLIMIT_NPROC) of one
fork storm never starves another kernel of the batch. The kernel talks to the grader over
IPC sockets (TCP cannot cross the unshared network namespace; Unix sockets can) that it
creates on a 1 MiB tmpfs inside the sandbox; the monitor passes that directory's descriptor
to the grader, whose ``monitor.KernelRelay`` opens the sockets without following links and
caps every message (``monitor.py``). The connection file is bound read-only, so no host
directory is writable from inside: the kernel can fill only its own size-capped tmpfs
mounts, and its stdout/stderr log (RLIMIT_FSIZE).

Ending the monitor (or killing bwrap) kills the whole pid namespace, so nothing a
submission started, threads, children or fork storms, outlives its notebook.

Without bubblewrap (a student's own laptop, ``robocourse check``) the kernel can run
unsandboxed with ``allow_unsandboxed=True``: same limits where ``prlimit`` exists, a
scrubbed environment and a temporary working directory, but no isolation. Without that
explicit option a missing sandbox is an error, never a silent fallback.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from robocourse.errors import UserError

from .client import grader_client_class, kernel_context

if TYPE_CHECKING:
    from .monitor import KernelRelay, MonitorLink

MiB = 1024 * 1024

# Where the submission's files live inside the sandbox (a size-capped tmpfs).
SANDBOX_HOME = "/home/student"
# The kernel's IPC sockets, on a tiny tmpfs of their own; the grader reaches them through
# a descriptor of this directory its monitor passes, so no host directory is ever writable
# by the kernel and no path in it is resolved by the grader.
SOCKET_DIR = "/run/kernel"

# Random uids for kernels are drawn from this range: above any real account, below 2**31.
UID_BASE = 200_000
UID_SPAN = 1 << 22


class LimitsError(UserError, ValueError):
    """A resource limit is missing a sensible value."""


class SandboxUnavailableError(UserError, RuntimeError):
    """bubblewrap cannot isolate kernels here, and running unsandboxed was not allowed."""


class KernelStartError(RuntimeError):
    """A sandboxed kernel did not start or did not answer within the start-up timeout."""


@dataclass(frozen=True)
class Limits:
    """Resource limits for one submission; every field is enforced outside the kernel's control.

    >>> Limits().cell_timeout_s
    30.0
    >>> Limits.from_mapping({"memory_bytes": 1 << 30}).memory_bytes
    1073741824
    """

    cell_timeout_s: float = 30.0  # CPU time of one cell: all the submission's processes together
    notebook_timeout_s: float = 120.0  # CPU time of all cells (extraction: answer_seconds each + 5 s)
    startup_timeout_s: float = 60.0  # kernel start-up, wall time (not charged to the student)
    wall_factor: float = 3.0  # wall-clock backstop: wall_factor x the CPU limit + 10 s (x4 if starved)
    memory_bytes: int = 2 * 1024 * MiB  # RLIMIT_AS of every process of the kernel
    memory_total_bytes: int = 0  # resident memory of all its processes together; 0: memory_bytes
    processes: int = 32  # RLIMIT_NPROC for the kernel's own uid (threads count)
    file_size_bytes: int = 64 * MiB  # RLIMIT_FSIZE: largest file the kernel may write
    disk_bytes: int = 256 * MiB  # size of the working-directory tmpfs (and of /tmp)
    open_files: int = 256  # RLIMIT_NOFILE
    cpu_seconds: int = 0  # RLIMIT_CPU per process; 0 means notebook_timeout_s + 30
    output_bytes: int = 2 * MiB  # all output the cells send (streams, displays, errors)
    # Budgets of the answer wire (src/robocourse/wire): no answer here comes near them (the
    # comparison refuses more than 100,000 entries), and they bound what the grader parses.
    answer_bytes: int = 4 * MiB  # JSON size of one answer (all answers together: twice that)
    answer_elements: int = 200_000  # scalars in one answer
    answer_depth: int = 32  # nesting of lists / dicts in one answer
    answer_seconds: float = 10.0  # CPU time to encode one answer in the kernel (3x as wall time)
    log_bytes: int = 64 * 1024  # size of the execution log kept in the result

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise LimitsError(f"limit {field.name}={value!r} is not a number")
            if field.name in ("cpu_seconds", "memory_total_bytes") and value == 0:
                continue  # 0 = derived from notebook_timeout_s / memory_bytes
            if not value > 0:
                raise LimitsError(f"limit {field.name}={value!r} must be positive")

    @classmethod
    def from_mapping(cls, mapping: Limits | Mapping | None) -> Limits:
        """Limits from a dict of overrides; unknown keys are an error, not ignored."""
        if mapping is None:
            return cls()
        if isinstance(mapping, Limits):
            return mapping
        known = {field.name for field in dataclasses.fields(cls)}
        unknown = sorted(set(mapping) - known)
        if unknown:
            raise LimitsError(f"unknown limit(s) {unknown}; known limits are {sorted(known)}")
        return cls(**mapping)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def effective_cpu_seconds(self) -> int:
        return int(self.cpu_seconds or self.notebook_timeout_s + 30)

    @property
    def effective_memory_total_bytes(self) -> int:
        return int(self.memory_total_bytes or self.memory_bytes)

    def backstop_s(self, cpu_seconds: float) -> float:
        """Wall-clock time after which a step charged ``cpu_seconds`` of CPU is stopped if it
        is waiting (neither running nor ready to run) rather than starved."""
        return self.wall_factor * cpu_seconds + 10.0

    def hard_backstop_s(self, cpu_seconds: float) -> float:
        """Wall-clock time after which a step is stopped even while starved (grader-overload)."""
        return 4 * self.backstop_s(cpu_seconds)

    @property
    def message_bytes(self) -> int:
        """The largest kernel message (all its frames together) the grader receives."""
        return int(self.output_bytes + 4 * self.answer_bytes + 16 * MiB)


@lru_cache(maxsize=1)
def _probe_sandbox() -> str | None:
    """None when bubblewrap works here as root, else the reason it does not (cached per process)."""
    if sys.platform != "linux":
        return f"the sandbox needs Linux; this is {sys.platform}"
    if os.geteuid() != 0:
        return (
            "the sandbox needs root (it drops each kernel to its own unprivileged uid); "
            f"this process runs as uid {os.geteuid()}"
        )
    for tool in ("bwrap", "setpriv", "prlimit"):
        if shutil.which(tool) is None:
            hint = " (apt-get install bubblewrap)" if tool == "bwrap" else ""
            return f"'{tool}' is not on PATH{hint}"
    probe = _bwrap_prefix(system_binds(), uid=UID_BASE, disk_bytes=MiB) + ["/bin/true"]
    try:
        run = subprocess.run(probe, capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired) as error:
        return f"bubblewrap failed to start: {error}"
    if run.returncode != 0:
        return f"bubblewrap failed (exit {run.returncode}): {run.stderr.strip()[:300]}"
    return None


def sandbox_unavailable_reason() -> str | None:
    """Why kernels cannot be sandboxed on this machine, or None when they can."""
    return _probe_sandbox()


def require_sandbox() -> None:
    """Raise SandboxUnavailableError (naming the cause) unless sandboxed kernels work here."""
    reason = _probe_sandbox()
    if reason is not None:
        raise SandboxUnavailableError(
            f"cannot sandbox student code: {reason}. Graders must run as root with bubblewrap; "
            "a student checking their own notebook may pass allow_unsandboxed=True."
        )


def python_roots(python: str) -> list[str]:
    """Directories the kernel's interpreter needs: its venv and the installation behind it."""
    roots = {
        sys.prefix,
        sys.base_prefix,
        sys.exec_prefix,
        sys.base_exec_prefix,
        str(Path(python).parent.parent),
        str(Path(os.path.realpath(python)).parent.parent),
    }
    keep: list[str] = []
    for root in sorted(roots, key=len):
        root = os.path.normpath(root)
        if root in ("/", "/usr") or root.startswith("/usr/"):
            continue  # already bound with /usr
        if any(root == kept or root.startswith(kept + "/") for kept in keep):
            continue
        keep.append(root)
    return keep


def system_binds() -> list[str]:
    """Read-only system: /usr and the usual top-level symlinks into it (merged /usr)."""
    args = ["--ro-bind", "/usr", "/usr"]
    for name in ("bin", "sbin", "lib", "lib32", "lib64", "libx32"):
        path = Path("/") / name
        if path.is_symlink():
            args += ["--symlink", os.readlink(path), str(path)]
        elif path.is_dir():
            args += ["--ro-bind", str(path), str(path)]
    return args


def _ancestors(path: str) -> list[str]:
    parts = Path(path).parts[1:-1]
    return ["/" + "/".join(parts[: i + 1]) for i in range(len(parts))]


def bind_args(read_only=(), read_write=()) -> list[str]:
    """bwrap binds of host paths at the same place, their missing parents made traversable."""
    args, made = [], {"/tmp", "/dev", "/home", "/run", "/usr"}
    for path in list(read_only) + list(read_write):
        for ancestor in _ancestors(path):
            # bwrap running as root creates missing parents 0700; the kernel's uid must traverse them.
            if ancestor not in made:
                args += ["--perms", "0755", "--dir", ancestor]
                made.add(ancestor)
    for path in read_only:
        args += ["--ro-bind", path, path]
    for path in read_write:
        args += ["--bind", path, path]
    return args


def environment_args(uid: int) -> list[str]:
    """bwrap options that replace the whole environment by the kernel's."""
    args = ["--clearenv"]
    for name, value in kernel_environment(uid).items():
        args += ["--setenv", name, value]
    return args


def scratch_mount_args(size_bytes: int) -> list[str]:
    """bwrap options for a fresh /dev and /proc, and the size-capped tmpfs mounts a kernel
    writes in (/tmp, /dev/shm, its home); the zygote's own are only mount points for its kernels'."""
    args = ["--dev", "/dev", "--proc", "/proc"]
    for mount in ("/tmp", "/dev/shm", SANDBOX_HOME):
        args += ["--perms", "1777", "--size", str(int(size_bytes)), "--tmpfs", mount]
    return args


def _bwrap_prefix(
    system: list[str],
    *,
    uid: int,
    disk_bytes: int,
    read_only: Sequence[str] = (),
    read_write: Sequence[str] = (),
    monitor: list[str] | None = None,
) -> list[str]:
    """bwrap ... [monitor] setpriv ... argv prefix; the command to run follows it.

    ``monitor`` (the argv of zygote.py's monitor) runs as pid 1 of the namespace, root with
    CAP_KILL and CAP_SYS_PTRACE (to read the kernel's memory maps), and forks setpriv, which
    drops to the kernel's uid and clears every capability.
    """
    args = [
        "bwrap",
        "--unshare-ipc",
        "--unshare-pid",
        "--unshare-net",
        "--unshare-uts",
        "--unshare-cgroup-try",
        "--die-with-parent",
        "--new-session",
        # setpriv inside needs these three to drop to the kernel's uid; it then clears them.
        "--cap-drop",
        "ALL",
        "--cap-add",
        "CAP_SETUID",
        "--cap-add",
        "CAP_SETGID",
        "--cap-add",
        "CAP_SETPCAP",
        "--hostname",
        "sandbox",
    ]
    if monitor:
        args += ["--as-pid-1", "--cap-add", "CAP_KILL", "--cap-add", "CAP_SYS_PTRACE"]
    args += system + scratch_mount_args(disk_bytes)
    args += [
        "--perms",
        "0755",
        "--dir",
        str(Path(SOCKET_DIR).parent),
        "--perms",
        "1777",
        "--size",
        str(MiB),
        "--tmpfs",
        SOCKET_DIR,
    ]
    args += bind_args(read_only, read_write)
    args += ["--chdir", SANDBOX_HOME] + environment_args(uid)
    args += (
        ["--"]
        + list(monitor or [])
        + [
            "setpriv",
            f"--reuid={uid}",
            f"--regid={uid}",
            "--clear-groups",
            "--no-new-privs",
            "--inh-caps=-all",
            "--bounding-set=-all",
        ]
    )
    return args


def kernel_environment(uid: int | None = None, home: str = SANDBOX_HOME) -> dict[str, str]:
    """The whole environment of a kernel: nothing of the grader's, one BLAS thread."""
    bin_dir = str(Path(sys.executable).parent)
    environment = {
        "HOME": home,
        "USER": "student",
        "LOGNAME": "student",
        "LANG": "C.UTF-8",
        "PATH": f"{bin_dir}:/usr/local/bin:/usr/bin:/bin",
        "TMPDIR": "/tmp" if uid is not None else tempfile.gettempdir(),
        "PYTHONDONTWRITEBYTECODE": "1",
        "PYTHONNOUSERSITE": "1",
        "MPLBACKEND": "module://matplotlib_inline.backend_inline",
        "JUPYTER_PLATFORM_DIRS": "1",
        # The notebook's own check cell (robocourse.grader.check) is a no-op in a grading kernel.
        "ROBOCOURSE_GRADING": "1",
    }
    for name in (
        "OPENBLAS_NUM_THREADS",
        "OMP_NUM_THREADS",
        "MKL_NUM_THREADS",
        "NUMEXPR_NUM_THREADS",
        "VECLIB_MAXIMUM_THREADS",
        "BLIS_NUM_THREADS",
    ):
        environment[name] = "1"
    return environment


def _prlimit_prefix(limits: Limits) -> list[str]:
    if shutil.which("prlimit") is None:
        return []
    return [
        "prlimit",
        f"--as={int(limits.memory_bytes)}",
        f"--nproc={int(limits.processes)}",
        f"--fsize={int(limits.file_size_bytes)}",
        f"--nofile={int(limits.open_files)}",
        f"--cpu={limits.effective_cpu_seconds}",
        "--core=0",
        "--",
    ]


async def _sandbox_child(process, timeout: float = 10.0) -> int:
    """The host pid of bwrap's first process inside the new namespaces (it holds the mounts)."""
    children = Path(f"/proc/{process.pid}/task/{process.pid}/children")
    deadline = asyncio.get_running_loop().time() + timeout
    while True:
        try:
            pids = children.read_text().split()
        except OSError:
            pids = []
        if pids:
            return int(pids[0])
        if process.poll() is not None:
            raise KernelStartError(f"bwrap exited with code {process.returncode} before the kernel started")
        if asyncio.get_running_loop().time() > deadline:
            raise KernelStartError(f"bwrap did not start the sandbox within {timeout} s")
        await asyncio.sleep(0.005)


class KernelSandbox:
    """One fresh kernel in its own sandbox, for exactly one submission, then thrown away.

    ``await sandbox.start()`` launches the kernel and returns its (started) kernel manager;
    ``await sandbox.close()`` kills the kernel and everything it started and removes the
    connection directory. A sandbox refuses a second ``start``: kernels are never reused.

    A sandboxed kernel runs under a monitor (pid 1 of its namespace, ``zygote.py``) that
    counts the CPU of all its processes and their memory together: ``charge(seconds)``
    gives the next step a CPU budget, ``usage()`` reads the figures, ``exit_report()`` is
    the monitor's last word (total CPU, and whether it killed the kernel for CPU or memory).
    The grader reaches the kernel's sockets only through a ``monitor.KernelRelay``.
    """

    def __init__(
        self, limits: Limits | dict | None = None, *, allow_unsandboxed: bool = False, python: str | None = None
    ):
        self.limits = Limits.from_mapping(limits)
        self.python = python or sys.executable
        reason = _probe_sandbox()
        if reason is not None and not allow_unsandboxed:
            require_sandbox()
        self.sandboxed = reason is None
        self.uid: int | None = UID_BASE + secrets.randbelow(UID_SPAN) if self.sandboxed else None
        self.kernel_manager = None
        self.client = None
        self.monitor: MonitorLink | None = None  # the monitor of a sandboxed kernel
        self.relay: KernelRelay | None = None
        self.limit_hit: str | None = None  # why the grader's side stopped the kernel ("message")
        self.limit_reason = ""
        self._cgroup: str | None = None  # its own cgroup, where a delegated subtree exists
        self._monitor_fd = 3
        self._ready = None
        self._context = None
        self._base: str | None = None  # the kernel's folder on the host, made by start()
        self._log_file = None
        self._started = False

    @property
    def base_dir(self) -> str | None:
        return self._base

    @property
    def wire_preloaded(self) -> bool:
        """Whether the kernel starts with the answer encoder compiled (a zygote's kernel):
        then extraction and capture cells carry none of its source."""
        return False

    def monitor_config(self) -> dict:
        """What the monitor enforces until the grader charges the first cell."""
        return {
            "cpu_budget": float(self.limits.startup_timeout_s),
            "memory_total_bytes": self.limits.effective_memory_total_bytes,
            "hold": self._cgroup is not None,
        }

    def command(self) -> list[str]:
        """The kernel's full argv (with jupyter's {connection_file} placeholder)."""
        kernel = [self.python, "-m", "ipykernel_launcher", "-f", "{connection_file}", "--HistoryManager.enabled=False"]
        if not self.sandboxed:
            return _prlimit_prefix(self.limits) + kernel
        from .forkserver import ZYGOTE_SOURCE

        assert self.uid is not None  # a sandboxed kernel has its own uid
        monitor = [
            self.python,
            "-c",
            ZYGOTE_SOURCE.read_text(),
            "--monitor",
            str(self._monitor_fd),
            json.dumps(self.monitor_config()),
            "--",
        ]
        prefix = _bwrap_prefix(
            system_binds(),
            uid=self.uid,
            disk_bytes=self.limits.disk_bytes,
            read_only=python_roots(self.python) + [self._connection_dir],
            monitor=monitor,
        )
        return _prlimit_prefix(self.limits) + prefix + kernel

    @property
    def _connection_dir(self) -> str:
        return self._path("connection")

    def _path(self, name: str) -> str:
        """A file or folder in the kernel's folder on the host (which start() makes first)."""
        assert self._base is not None, "the sandbox has not started"
        return os.path.join(self._base, name)

    def _zmq_context(self):
        self._context = kernel_context(self.limits.message_bytes)
        return self._context

    def _prepare_cgroup(self) -> None:
        from .monitor import kernel_cgroups

        cgroups = kernel_cgroups() if self.sandboxed else None
        if cgroups is not None:
            self._cgroup = cgroups.create(
                f"kernel-{self.uid}-{secrets.token_hex(4)}",
                cpus=1.0,
                memory_bytes=self.limits.effective_memory_total_bytes,
                processes=self.limits.processes + 8,
            )

    async def _attach_monitor(self, ours, host_pid: int, ports=(1, 2, 3, 4, 5), listen: bool = True) -> None:
        """Wait for the monitor's start (moving it into the kernel's cgroup first), then open
        the relay to the kernel's sockets of ``ports`` (a started kernel's manager uses all
        five, through the relay's sockets for zmq; a forked kernel's client only its shell
        and iopub, on connections the relay opens for it, ``listen=False``)."""
        from .monitor import KernelRelay, MonitorLink

        monitor = self.monitor = MonitorLink(ours)
        if self._cgroup is not None:
            from .monitor import KernelCgroups

            KernelCgroups.add(self._cgroup, host_pid)
            monitor.send({"op": "go"})
        if not await monitor.wait_for(lambda: monitor.started is not None, self.limits.startup_timeout_s):
            raise KernelStartError("the kernel's monitor did not start (see the kernel's log)")
        if monitor.sockets_fd is None:
            raise KernelStartError("the kernel's monitor sent no socket directory")
        relay = self.relay = KernelRelay(
            monitor.sockets_fd,
            tuple(ports),
            self.limits.message_bytes,
            self._path("relay"),
            self._message_cut,
        )
        if listen:
            await relay.start()

    def _message_cut(self, problem: str) -> None:
        if self.limit_hit is None:
            self.limit_hit, self.limit_reason = "message", problem
        self.kill_now()

    async def start(self):
        """Launch the kernel; returns its AsyncKernelManager once the process runs."""
        if self._started:
            raise RuntimeError("a KernelSandbox starts one kernel only; make a new one")
        self._started = True
        from jupyter_client import AsyncKernelManager
        from jupyter_client.kernelspec import KernelSpec

        self._base = tempfile.mkdtemp(prefix="robocourse-kernel-")
        os.makedirs(self._connection_dir, mode=0o700)
        work_dir = None
        if self.sandboxed:
            os.chmod(self._connection_dir, 0o711)  # the base dir above it stays 0700 root
        else:
            work_dir = os.path.join(self._base, "work")
            os.makedirs(work_dir, mode=0o700)
        manager = AsyncKernelManager(transport="ipc", context=self._zmq_context())
        manager.client_factory = grader_client_class()
        manager.connection_file = os.path.join(self._connection_dir, "kernel.json")
        manager.ip = SOCKET_DIR + "/ipc" if self.sandboxed else os.path.join(self._connection_dir, "ipc")
        ours = theirs = None
        extra = {}
        if self.sandboxed:
            self._prepare_cgroup()
            ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
            self._monitor_fd = theirs.fileno()
            extra["pass_fds"] = (theirs.fileno(),)
        manager._kernel_spec = KernelSpec(
            argv=self.command(),
            display_name="robocourse sandbox",
            language="python",
            interrupt_mode="message",
            env={},
            metadata={},
        )
        manager.write_connection_file()
        if self.sandboxed:
            os.chown(manager.connection_file, self.uid, self.uid)
        self._log_file = open(os.path.join(self._base, "kernel.log"), "wb")  # noqa: SIM115 - closed with the kernel
        self.kernel_manager = manager
        environment = os.environ.copy() if self.sandboxed else kernel_environment(None, home=work_dir)
        try:
            await manager.start_kernel(
                env=environment, cwd=work_dir or self._base, stdout=self._log_file, stderr=subprocess.STDOUT, **extra
            )
        finally:
            if theirs is not None:
                theirs.close()
        if self.sandboxed:
            monitor_pid = await _sandbox_child(manager.provisioner.process)
            await self._attach_monitor(ours, monitor_pid)
            # From here on the grader talks to the kernel through the relay only.
            manager.ip = self.relay.ip
            if getattr(manager, "_control_socket", None) is not None:
                manager._control_socket.close(linger=0)
                manager._control_socket = None
                manager._connect_control_socket()
        return manager

    async def ready(self):
        """Start the kernel if needed and wait until it answers; returns (manager, client).

        A warm spare runs this ahead of need, so the submission does not wait for the
        kernel's start-up handshake. Safe to await more than once.
        """
        if self._ready is None:
            self._ready = asyncio.ensure_future(self._start_and_connect())
        return await asyncio.shield(self._ready)

    async def _start_and_connect(self):
        manager = self.kernel_manager or await self.start()
        client = manager.client()
        client.start_channels()
        self.client = client
        await client.wait_for_ready(timeout=self.limits.startup_timeout_s)
        if self.relay is not None:
            # The kernel answered on every channel it was asked on; whatever it does from now
            # on, the grader opens nothing more in its directory.
            deadline = asyncio.get_running_loop().time() + 5
            while not self.relay.ready() and asyncio.get_running_loop().time() < deadline:
                await asyncio.sleep(0.01)
            self.relay.freeze()
        return manager, client

    # ---- the monitor's figures --------------------------------------------------------

    async def charge(self, cpu_seconds: float) -> dict | None:
        """Give the next step ``cpu_seconds`` of CPU (all the kernel's processes together);
        returns the usage so far ({"cpu", "wait", "memory", "processes"}), None unmonitored."""
        if self.monitor is None:
            return None
        return await self.monitor.request({"op": "charge", "cpu_seconds": float(cpu_seconds)})

    async def usage(self) -> dict | None:
        if self.monitor is None:
            return None
        return await self.monitor.request({"op": "usage"})

    def exit_report(self) -> dict | None:
        """The monitor's report at exit (once the kernel is gone), else None."""
        if self.monitor is None:
            return None
        self.monitor.drain()
        return self.monitor.final

    @property
    def kernel_cpu_seconds(self) -> float | None:
        """CPU seconds of everything the kernel ran (known at exit), None unmonitored."""
        return None if self.monitor is None else self.monitor.cpu_seconds()

    @property
    def monitor_cpu_seconds(self) -> float | None:
        """CPU seconds of the monitor itself until its exit report, None before it or unmonitored."""
        report = self.exit_report()
        value = None if report is None else report.get("monitor_cpu")
        return float(value) if isinstance(value, (int, float)) else None

    def log_tail(self) -> str:
        """The last log_bytes of the kernel process's own stdout/stderr."""
        if self._base is None:
            return ""
        path = os.path.join(self._base, "kernel.log")
        try:
            with open(path, "rb") as log:
                log.seek(0, os.SEEK_END)
                size = log.tell()
                log.seek(max(0, size - self.limits.log_bytes))
                return log.read().decode("utf-8", "replace")
        except OSError:
            return ""

    def is_alive(self) -> bool:
        process = getattr(getattr(self.kernel_manager, "provisioner", None), "process", None)
        return process is not None and process.poll() is None

    def kill_now(self) -> None:
        """Kill the kernel at once (synchronous; safe from any callback).

        A monitored kernel is ended by its monitor (which then reports its CPU); the
        process itself is killed too if the monitor has not ended within two seconds.
        """
        if self.monitor is not None and self.monitor.send({"op": "kill"}):
            try:
                asyncio.get_running_loop().call_later(2.0, self._hard_kill)
                return
            except RuntimeError:
                pass
        self._hard_kill()

    def _hard_kill(self) -> None:
        process = getattr(getattr(self.kernel_manager, "provisioner", None), "process", None)
        if process is not None and process.poll() is None:
            try:
                if self.sandboxed:
                    process.kill()  # bwrap: its death takes the pid namespace down
                else:
                    os.killpg(process.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    async def _end_monitored(self) -> None:
        """Ask the monitor to end the namespace and wait (briefly) for its report."""
        if self.monitor is None:
            return
        if self.monitor.final is None and not self.monitor.closed:
            self.monitor.send({"op": "kill"})
            await self.monitor.wait_for(lambda: self.monitor.final is not None, 3.0)
        # Let the monitor exit on its own after its report, so that its parent reaps it and
        # its CPU (the kernel's, counted where it was reaped) goes on up to the grader.
        deadline = asyncio.get_running_loop().time() + 3.0
        while self.is_alive() and asyncio.get_running_loop().time() < deadline:
            await asyncio.sleep(0.01)
        self._hard_kill()

    async def _close_common(self) -> None:
        if self._ready is not None and not self._ready.done():
            self._ready.cancel()
        client, self.client = self.client, None
        if client is not None:
            with contextlib.suppress(Exception):  # the channels of a kernel being closed: best effort
                client.stop_channels()
        if self.relay is not None:
            await self.relay.close()

    async def close(self) -> None:
        """Kill the kernel and everything it started; remove its files. Idempotent."""
        await self._end_monitored()
        self._hard_kill()
        await self._close_common()
        manager, self.kernel_manager = self.kernel_manager, None
        if manager is not None:
            with contextlib.suppress(Exception):  # the kernel is already dead; only cleanup failed
                async with asyncio.timeout(10):
                    await manager.shutdown_kernel(now=True)
            process = getattr(getattr(manager, "provisioner", None), "process", None)
            if process is not None:
                with contextlib.suppress(Exception):  # a process already reaped or refusing to die: closing goes on
                    process.wait(timeout=5)
        self._finish_close()

    def _finish_close(self) -> None:
        if self._context is not None:
            self._context.destroy(linger=0)
            self._context = None
        if self._log_file is not None:
            self._log_file.close()
            self._log_file = None
        if self.monitor is not None:
            self.monitor.drain()
            self.monitor.sock.close()
            if self.monitor.sockets_fd is not None:
                os.close(self.monitor.sockets_fd)
                self.monitor.sockets_fd = None
        if self._cgroup is not None:
            from .monitor import KernelCgroups

            KernelCgroups.remove(self._cgroup)
            self._cgroup = None

    def remove_files(self) -> None:
        if self._base is not None:
            shutil.rmtree(self._base, ignore_errors=True)
            self._base = None
