"""The grader's side of a kernel's monitor: CPU and memory accounting, a capped relay, cgroups.

Every sandboxed kernel (forked by the zygote or started by bwrap) runs under a monitor, pid 1
of its pid namespace (``zygote.py``: ``_monitor``). ``MonitorLink`` is the grader's end of
the monitor's channel: it charges a CPU budget before each cell, asks for the usage so far,
ends the namespace, and receives the report at exit (the kernel's total CPU seconds, and
whether the monitor killed it for CPU or memory).

``KernelRelay`` is the only way the grader reaches a kernel's sockets. The monitor opens the
kernel's socket directory (a tmpfs only the kernel and the monitor see) before the kernel
starts and passes that descriptor over its channel; the relay opens each socket below it
without following links (``O_PATH | O_NOFOLLOW``, checked to be a socket), once, before any
student code runs, and connects through ``/proc/self/fd``: no path the kernel can write is
ever resolved by the grader. For a forked kernel the grader's two channels speak ZMTP on
those connections themselves (``KernelRelay.connect``, ``zmtp.py``, which checks the same cap
on each frame's header). For a kernel bwrap started, the grader's zmq sockets connect to the
relay's own sockets in a private directory (``start``); on the way from the kernel, the relay
reads the ZMTP frame headers and stops the kernel the moment one message, all its frames
summed, passes the cap, before zmq has buffered it (zmq's own ``MAXMSGSIZE`` caps single
frames only).

``delegated_cgroup()`` finds a cgroup v2 subtree delegated to the grader (never on a machine
whose cgroups belong to the host); ``KernelCgroup`` gives one kernel its own cgroup in it.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import json
import os
import socket
import stat
import time

ZMTP_GREETING = 64
MAX_FRAMES = 1024  # frames of one message (a Jupyter message has about ten)
MAX_COMMAND = 64 * 1024  # a ZMTP command (READY, PING): metadata only
# A ZMTP 3 frame's flags: more frames follow, an eight-byte size, a command (not a message).
MORE, LONG, COMMAND = 0x01, 0x02, 0x04


class MonitorLink:
    """The grader's end of one kernel monitor's channel (SOCK_SEQPACKET, JSON messages)."""

    def __init__(self, sock: socket.socket):
        sock.setblocking(False)
        self.sock = sock
        self.started: dict | None = None  # {"event": "started", "pid": ...}
        self.final: dict | None = None  # {"event": "exit", "cpu": ..., "killed": ..., "code": ...}
        self.last: dict | None = None  # the latest usage reply
        self.sockets_fd: int | None = None  # the kernel's socket directory (O_PATH), from the monitor
        self.closed = False
        self._replies: collections.deque[dict] = collections.deque()
        self._lock = asyncio.Lock()

    def _take(self, data: bytes, fds) -> None:
        keep: int | None = None
        try:
            message = json.loads(data)
            if not isinstance(message, dict):
                raise ValueError("not an object")
        except ValueError:
            message = {}
        if message.get("event") == "started" and self.started is None:
            self.started = message
            if fds:
                keep = self.sockets_fd = fds[0]
        elif message.get("event") == "exit":
            self.final = message
        elif "reply" in message:
            self.last = message
            self._replies.append(message)
        for fd in fds:
            if fd != keep:
                os.close(fd)

    def drain(self) -> None:
        """Read every message that has arrived (never blocks)."""
        while not self.closed:
            try:
                data, fds, _, _ = socket.recv_fds(self.sock, 1 << 16, 2)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                self.closed = True
                return
            if not data:
                self.closed = True
                for fd in fds:
                    os.close(fd)
                return
            self._take(data, fds)

    async def _readable(self, timeout: float) -> None:
        loop = asyncio.get_running_loop()
        future = loop.create_future()
        fd = self.sock.fileno()
        loop.add_reader(fd, lambda: None if future.done() else future.set_result(None))
        try:
            async with asyncio.timeout(timeout):
                await future
        except TimeoutError:
            pass
        finally:
            loop.remove_reader(fd)

    async def wait_for(self, predicate, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while True:
            self.drain()
            if predicate():
                return True
            remaining = deadline - time.monotonic()
            if self.closed or remaining <= 0:
                return False
            await self._readable(remaining)

    def send(self, message: dict) -> bool:
        if self.closed:
            return False
        try:
            self.sock.send(json.dumps(message).encode())
            return True
        except OSError:
            return False

    async def request(self, message: dict, timeout: float = 10.0) -> dict | None:
        """Send a request and wait for its reply; None when the monitor is gone or too slow."""
        async with self._lock:
            self.drain()
            self._replies.clear()
            if not self.send(message):
                return None
            if not await self.wait_for(lambda: bool(self._replies), timeout):
                return None
            return self._replies.popleft()

    def cpu_seconds(self) -> float | None:
        """The kernel's CPU so far: the exit report's total, else the latest reply's."""
        self.drain()
        for message in (self.final, self.last):
            if message is not None and isinstance(message.get("cpu"), (int, float)):
                return float(message["cpu"])
        return None

    def close(self) -> None:
        self.sock.close()
        if self.sockets_fd is not None:
            os.close(self.sockets_fd)
            self.sockets_fd = None


def greeting_problem(greeting: bytes) -> str | None:
    """Why a peer's 64-byte greeting is not ZMTP 3, or None."""
    if greeting[0] != 0xFF or greeting[9] != 0x7F or greeting[10] < 3:
        return "the kernel did not speak ZMTP 3"
    return None


def frame_problem(flags: int, size: int | None, message: int, frames: int, cap: int, max_frames: int = MAX_FRAMES):
    """Why a frame from the kernel must cut the stream, or None, known from its header alone:
    ``flags`` (``size`` None while its size is unread), ``message`` and ``frames`` the bytes and
    frames of its message before it. The one rule of the relay and of ``zmtp.py``."""
    if flags & ~(MORE | LONG | COMMAND):
        return "the kernel sent a malformed frame"
    if size is None:
        return None
    if flags & COMMAND:
        return f"the kernel sent a protocol command of {size} bytes" if size > MAX_COMMAND else None
    if message + size > cap:
        return f"one message of the kernel passed {cap} bytes"
    if frames + 1 > max_frames:
        return f"one message of the kernel passed {max_frames} frames"
    return None


class FrameCounter:
    """Reads the ZMTP 3 frame headers of one direction of a stream and sums each message.

    ``feed(data)`` returns None, or why the stream must be cut: a message whose frames
    together pass ``cap`` bytes (known from a frame's header, before its body arrives), more
    than ``max_frames`` frames, an oversized command, or bytes that are not ZMTP 3.
    """

    def __init__(self, cap: int, max_frames: int = MAX_FRAMES):
        self.cap, self.max_frames = cap, max_frames
        self.state, self.need, self.header = "greeting", ZMTP_GREETING, bytearray()
        self.skip = self.flags = self.message = self.frames = 0

    def feed(self, data) -> str | None:
        view, index, end = memoryview(data), 0, len(data)
        while index < end:
            if self.skip:
                take = min(self.skip, end - index)
                self.skip -= take
                index += take
            elif self.state == "flags":
                self.flags = view[index]
                index += 1
                problem = frame_problem(self.flags, None, self.message, self.frames, self.cap, self.max_frames)
                if problem is not None:
                    return problem
                self.state, self.need = "size", 8 if self.flags & LONG else 1
            else:  # greeting or size: gather self.need bytes
                take = min(self.need, end - index)
                self.header += view[index : index + take]
                index += take
                self.need -= take
                if self.need:
                    continue
                header, self.header = bytes(self.header), bytearray()
                if self.state == "greeting":
                    problem = greeting_problem(header)
                    if problem is not None:
                        return problem
                    self.state = "flags"
                    continue
                size = int.from_bytes(header, "big")
                problem = frame_problem(self.flags, size, self.message, self.frames, self.cap, self.max_frames)
                if problem is not None:
                    return problem
                if not self.flags & COMMAND:
                    self.message += size
                    self.frames += 1
                    if not self.flags & MORE:  # the last frame of this message
                        self.message = self.frames = 0
                self.state, self.skip = "flags", size
        return None


class _RelaySide(asyncio.Protocol):
    """One end of a relayed connection (the grader's zmq socket, or the kernel's): what it receives
    goes to its peer's transport. The kernel's end counts frames first and cuts the connection
    before forwarding the data that passes the cap. A full write buffer on one end pauses
    reading on the other, so neither end can make the relay buffer without bound."""

    def __init__(self, done, counter: FrameCounter | None = None, relay=None):
        self.done, self.counter, self.relay = done, counter, relay
        self.peer: _RelaySide | None = None
        self.transport: asyncio.Transport | None = None

    def connection_made(self, transport) -> None:
        self.transport = transport
        transport.pause_reading()  # until both ends are connected (KernelRelay._serve)

    def data_received(self, data: bytes) -> None:
        peer = self.peer
        if peer is None or peer.transport is None or self.done.done():
            return
        if self.counter is not None:
            self.relay.bytes_from_kernel += len(data)
            problem = self.counter.feed(data)
            if problem is not None:
                self.relay._cut(problem)
                self._finish()
                return
        peer.transport.write(data)

    def pause_writing(self) -> None:
        if self.peer is not None and self.peer.transport is not None:
            self.peer.transport.pause_reading()

    def resume_writing(self) -> None:
        if self.peer is not None and self.peer.transport is not None:
            self.peer.transport.resume_reading()

    def eof_received(self) -> bool:
        self._finish()
        return False

    def connection_lost(self, exc) -> None:
        self._finish()

    def _finish(self) -> None:
        if not self.done.done():
            self.done.set_result(None)


class KernelRelay:
    """The grader's zmq sockets talk to these; each connection is relayed to the kernel's socket.

    ``sockets_fd`` is the kernel's socket directory, opened by the monitor; ``ports`` the
    port numbers of the connection (the kernel's sockets are ``ipc-<port>``). ``freeze()``
    (called once the kernel has answered, before any cell) stops every further lookup: a
    reconnection reuses the socket found first. ``on_cut(reason)`` is called when a message
    is over the cap.
    """

    def __init__(self, sockets_fd: int, ports, cap: int, directory: str, on_cut):
        self.ports, self.cap, self.on_cut = list(ports), int(cap), on_cut
        self.directory = directory
        self.ip = os.path.join(directory, "ipc")
        self._dir_fd: int | None = os.dup(sockets_fd)
        self._targets: dict[int, int] = {}  # port -> O_PATH descriptor of the kernel's socket
        self._servers: list[socket.socket] = []
        self._tasks: set[asyncio.Task] = set()
        self.problem: str | None = None
        self.bytes_from_kernel = 0

    async def start(self) -> None:
        loop = asyncio.get_running_loop()
        os.makedirs(self.directory, mode=0o700, exist_ok=True)
        for port in self.ports:
            server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            server.bind(f"{self.ip}-{port}")
            server.listen(8)
            server.setblocking(False)
            self._servers.append(server)
            self._spawn(self._accept(loop, server, port))

    def _spawn(self, coroutine):
        task = asyncio.ensure_future(coroutine)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    def _target(self, port: int) -> int | None:
        fd = self._targets.get(port)
        if fd is not None or self._dir_fd is None:
            return fd
        try:
            fd = os.open(f"ipc-{port}", os.O_PATH | os.O_NOFOLLOW | os.O_CLOEXEC, dir_fd=self._dir_fd)
        except OSError:
            return None  # not bound yet: zmq connects again shortly
        if not stat.S_ISSOCK(os.fstat(fd).st_mode):  # a link (O_NOFOLLOW opened the link itself)
            os.close(fd)
            return None
        self._targets[port] = fd
        return fd

    def ready(self) -> bool:
        return all(self._target(port) is not None for port in self.ports)

    def freeze(self) -> None:
        """Resolve nothing more in the kernel's directory (student code may run from now on)."""
        if self._dir_fd is not None:
            os.close(self._dir_fd)
            self._dir_fd = None

    async def _accept(self, loop, server, port):
        while True:
            client, _ = await loop.sock_accept(server)
            client.setblocking(False)
            if self.problem is not None:
                client.close()
                continue
            self._spawn(self._serve(loop, client, port))

    async def _serve(self, loop, client, port):
        try:
            upstream = await self._connect(loop, port)
        except (OSError, asyncio.CancelledError):
            upstream = None
        if upstream is None:
            client.close()
            return
        done = loop.create_future()
        grader_side = _RelaySide(done)
        kernel_side = _RelaySide(done, counter=FrameCounter(self.cap), relay=self)
        grader_side.peer, kernel_side.peer = kernel_side, grader_side
        try:
            await loop.connect_accepted_socket(lambda: grader_side, sock=client)
            await loop.create_unix_connection(lambda: kernel_side, sock=upstream)
            grader_side.transport.resume_reading()
            kernel_side.transport.resume_reading()
            await done
        except (OSError, asyncio.CancelledError):
            pass
        finally:
            for side, sock in ((grader_side, client), (kernel_side, upstream)):
                if side.transport is not None:
                    side.transport.abort()
                else:
                    sock.close()

    async def connect(self, port: int) -> socket.socket | None:
        """A connection of the grader's own to the kernel's socket of ``port`` (``zmtp.py``),
        or None while the kernel has not bound it; after ``freeze()`` only a socket found
        before is connected to."""
        return await self._connect(asyncio.get_running_loop(), port)

    async def _connect(self, loop, port: int) -> socket.socket | None:
        """A socket connected to the kernel's socket of `port`, or None (not there yet, or refused)."""
        target = self._target(port)
        if target is None:
            return None
        upstream = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            upstream.setblocking(False)
            await loop.sock_connect(upstream, f"/proc/self/fd/{target}")
        except OSError:
            upstream.close()
            return None
        except BaseException:  # cancelled while it connected
            upstream.close()
            raise
        return upstream

    def _cut(self, problem: str) -> None:
        if self.problem is None:
            self.problem = problem
            with contextlib.suppress(Exception):  # the cut itself must happen
                self.on_cut(problem)

    async def close(self) -> None:
        tasks = list(self._tasks)
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        for server in self._servers:
            server.close()
        self._servers = []
        for fd in self._targets.values():
            os.close(fd)
        self._targets = {}
        self.freeze()


# ---- cgroup v2 delegation ---------------------------------------------------------------

CGROUP_ROOT = "/sys/fs/cgroup"
CGROUP_ENV = "ROBOCOURSE_CGROUP"
_CONTROLLERS = ("cpu", "memory", "pids")


def _own_cgroup() -> str | None:
    try:
        with open("/proc/self/cgroup") as handle:
            for line in handle:
                if line.startswith("0::"):
                    return line[3:].strip()
    except OSError:
        pass
    return None


def _is_cgroup2(path: str) -> bool:
    try:
        with open("/proc/self/mounts") as handle:
            return any(line.split()[1] == path and line.split()[2] == "cgroup2" for line in handle)
    except (OSError, IndexError):
        return False


def cgroup_delegation() -> tuple[str | None, str]:
    """(the delegated cgroup v2 directory, "") or (None, why there is none).

    A subtree counts as delegated only when all hold: /sys/fs/cgroup is a cgroup2 mount;
    the directory is named by ROBOCOURSE_CGROUP, or it is this process's own cgroup and
    systemd marked it delegated (``Delegate=yes`` sets the ``trusted.delegate`` attribute);
    it is not the root of the hierarchy; this process may write it; and it offers the cpu,
    memory and pids controllers. Nothing is created or changed to find out.
    """
    if not _is_cgroup2(CGROUP_ROOT):
        return None, f"{CGROUP_ROOT} is not a cgroup2 mount"
    named = os.environ.get(CGROUP_ENV)
    if named:
        path = os.path.realpath(os.path.join(CGROUP_ROOT, named.lstrip("/")))
        how = f"named by {CGROUP_ENV}"
    else:
        own = _own_cgroup()
        if own is None:
            return None, "this process has no cgroup v2 membership"
        path = os.path.realpath(os.path.join(CGROUP_ROOT, own.lstrip("/")))
        try:
            marker = os.getxattr(path, "trusted.delegate")
        except OSError:
            marker = b""
        if marker.strip() != b"1":
            return None, (
                f"this process's cgroup {own!r} is not delegated to it (no systemd "
                f"Delegate=yes marker, and {CGROUP_ENV} is not set)"
            )
        how = "delegated by systemd"
    if os.path.normpath(path) == CGROUP_ROOT or not path.startswith(CGROUP_ROOT + "/"):
        return None, f"refusing the root of the cgroup hierarchy ({how})"
    if not os.path.isdir(path) or not os.access(path, os.W_OK):
        return None, f"{path} ({how}) is not a directory this process may write"
    try:
        with open(os.path.join(path, "cgroup.controllers")) as handle:
            available = handle.read().split()
    except OSError as error:
        return None, f"cannot read {path}/cgroup.controllers: {error.strerror}"
    missing = [name for name in _CONTROLLERS if name not in available]
    if missing:
        return None, f"{path} ({how}) lacks the controllers {missing}"
    return path, ""


class KernelCgroups:
    """Per-kernel cgroups below a delegated subtree (prepared once per process).

    cgroup v2 lets a cgroup with controllers enabled for its children hold no processes of
    its own, so the grader first moves itself into a leaf ``grader-<pid>``, enables the
    controllers in the subtree, and creates ``kernel-<uid>`` beside it for each kernel.
    """

    def __init__(self, root: str):
        self.root = root
        # Worker processes start in the leaf below: tell them where the delegated root is.
        os.environ[CGROUP_ENV] = os.path.relpath(root, CGROUP_ROOT)
        leaf = os.path.join(root, f"grader-{os.getpid()}")
        os.makedirs(leaf, exist_ok=True)
        with open(os.path.join(leaf, "cgroup.procs"), "w") as handle:
            handle.write(str(os.getpid()))
        with open(os.path.join(root, "cgroup.subtree_control"), "w") as handle:
            handle.write(" ".join(f"+{name}" for name in _CONTROLLERS))

    def create(self, name: str, *, cpus: float, memory_bytes: int, processes: int) -> str:
        path = os.path.join(self.root, name)
        os.mkdir(path)
        period = 100_000
        for file, value in (
            ("cpu.max", f"{int(cpus * period)} {period}"),
            ("memory.max", str(int(memory_bytes))),
            ("memory.swap.max", "0"),
            ("pids.max", str(int(processes))),
        ):
            try:
                with open(os.path.join(path, file), "w") as handle:
                    handle.write(value)
            except FileNotFoundError:
                if file != "memory.swap.max":  # absent without swap accounting
                    raise
        return path

    @staticmethod
    def add(path: str, pid: int) -> None:
        with open(os.path.join(path, "cgroup.procs"), "w") as handle:
            handle.write(str(pid))

    @staticmethod
    def remove(path: str) -> None:
        for _ in range(50):  # the kernel's processes leave the cgroup as they are reaped
            try:
                os.rmdir(path)
                return
            except FileNotFoundError:
                return
            except OSError:
                time.sleep(0.02)


_cgroups = None
_cgroups_checked = False


def kernel_cgroups() -> KernelCgroups | None:
    """This process's per-kernel cgroup maker, or None without a delegated subtree."""
    global _cgroups, _cgroups_checked
    if not _cgroups_checked:
        _cgroups_checked = True
        root, _ = cgroup_delegation()
        if root is not None:
            try:
                _cgroups = KernelCgroups(root)
            except OSError:
                _cgroups = None
    return _cgroups
