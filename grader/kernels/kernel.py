"""The kernel a zygote forks for each submission: IPython's shell behind the Jupyter messaging
protocol, on one thread.

ipykernel, built for a person at a notebook, runs five threads (shell channel, control,
iopub, heartbeat, and a watcher of each captured file descriptor) and two zmq contexts; a
message hops between threads on its way in and out. For a grader that sends one request at
a time and waits for its reply, that cost more CPU than the student's cells: ~45 ms to bring
a forked kernel to its first cell and ~5 ms for each request, of which IPython's own
``run_cell`` is 0.4. This kernel serves the same protocol (what nbclient and our client use
of it) from one loop, with one more thread that only reads the pipes behind file
descriptors 1 and 2. The zygote compiles this file once (its source comes on the zygote's
command line, as the answer encoder's does) and each forked kernel calls ``serve``.

What a cell sees is IPython's: the zygote's ``ZMQInteractiveShell`` (ipykernel's display
publisher, display hook, ``%matplotlib inline``, tracebacks, ``!cmd``, magics, top-level
``await``), tied here to this kernel's sockets and session as ipykernel ties it to its own;
``tests/test_grader_kernel.py`` compares the outputs of both kernels cell by cell. What it
does not do, none of which a graded notebook can rely on:

- ``input()`` and ``getpass`` raise ``StdinNotImplementedError`` (the grader never answers
  an input request; ipykernel does the same for a client that says ``allow_stdin=False``);
- a GUI event loop (``%gui qt``) is refused; ``%matplotlib inline`` works as in Jupyter;
- widgets' comm messages are published, but nothing answers them;
- complete, inspect, history and debug requests get no reply; interrupt and shutdown are
  the grader's (it ends the kernel's namespace);
- only the grader's two channels, shell and iopub, are bound: the connection file's stdin,
  control and heartbeat ports lead nowhere.

Every stream message carries at most ``FLUSH_CHARS`` characters, and text waits at most
``FLUSH_SECONDS`` before it is sent, as ipykernel's streams do.
"""

from __future__ import annotations

import builtins
import getpass
import io
import json
import os
import signal
import sys
import time

FLUSH_CHARS = 64 * 1024
FLUSH_SECONDS = 0.2
PROTOCOL_VERSION = "5.3"
NO_INPUT = "raw_input was called, but this frontend does not support input requests."


class Stream(io.TextIOBase):
    """``sys.stdout`` or ``sys.stderr`` of the kernel: text goes out as ``stream`` messages.

    Written by the cell (``print``) and by ``Descriptors``' thread (what reached file
    descriptor 1 or 2 directly); a lock keeps the two apart."""

    encoding = "UTF-8"
    errors = "strict"

    def __init__(self, kernel, name: str, fd: int):
        import threading

        super().__init__()
        self._kernel, self._name, self._fd = kernel, name, fd
        self._parts: list[str] = []
        self._size, self._since = 0, 0.0
        self._parent: dict = {}
        self._lock = threading.RLock()

    @property
    def name(self) -> str:
        return self._name

    def writable(self) -> bool:
        return True

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:
        return self._fd

    def set_parent(self, parent) -> None:
        with self._lock:
            self.flush()
            self._parent = parent

    def write(self, text) -> int:
        if not isinstance(text, str):
            raise TypeError(f"write() argument must be str, not {type(text).__name__}")
        if not text:
            return 0
        with self._lock:
            if not self._parts:
                self._since = time.monotonic()
            self._parts.append(text)
            self._size += len(text)
            if self._size >= FLUSH_CHARS or time.monotonic() - self._since >= FLUSH_SECONDS:
                self.flush()
        return len(text)

    def flush(self) -> None:
        with self._lock:
            if not self._parts:
                return
            text, self._parts, self._size = "".join(self._parts), [], 0
            for start in range(0, len(text), FLUSH_CHARS):
                chunk = text[start : start + FLUSH_CHARS]
                self._kernel.publish("stream", {"name": self._name, "text": chunk}, self._parent)


class Descriptors:
    """File descriptors 1 and 2 as pipes, read into the streams (as ipykernel captures them):
    what a C library, ``os.write`` or a child process writes there is output like ``print``'s,
    under the same output cap. One thread waits on both pipes; ``drain`` reads what is there
    now (before a request's reply, so a cell's output comes before its end)."""

    def __init__(self, streams):
        import codecs
        import threading

        self._ends = {}
        for stream in streams:
            read_end, write_end = os.pipe2(os.O_CLOEXEC | os.O_NONBLOCK)
            os.set_blocking(write_end, True)  # a writer waits when the pipe is full, as with a terminal
            os.dup2(write_end, stream.fileno())
            os.close(write_end)
            self._ends[read_end] = (stream, codecs.getincrementaldecoder("utf-8")("replace"))
        self._lock = threading.Lock()
        threading.Thread(target=self._forward, name="robocourse-descriptors", daemon=True).start()

    def _forward(self) -> None:
        import select

        poller = select.poll()
        for fd in self._ends:
            poller.register(fd, select.POLLIN)
        watched = set(self._ends)
        while watched:
            poller.poll()
            for fd in self.drain():  # its every writer closed it (os.close(1)): nothing more comes
                if fd in watched:
                    poller.unregister(fd)
                    watched.discard(fd)

    def drain(self) -> list:
        """Read what the pipes hold now into the streams; the pipes found closed."""
        closed = []
        with self._lock:
            for fd, (stream, decoder) in self._ends.items():
                while True:
                    try:
                        data = os.read(fd, 1 << 16)
                    except BlockingIOError:
                        break
                    except OSError:  # the cell closed the pipe's descriptor itself
                        data = b""
                    if not data:
                        closed.append(fd)
                        break
                    stream.write(decoder.decode(data))
        return closed


def _no_input(*_args, **_kwargs):
    from IPython.core.error import StdinNotImplementedError

    raise StdinNotImplementedError(NO_INPUT)


def _enable_gui(shell):
    """The shell's ``enable_gui`` (``%matplotlib inline``, ``%gui``): no GUI event loop here."""

    def enable_gui(gui=None) -> None:
        if gui not in (None, "inline"):
            from IPython.core.error import UsageError

            raise UsageError(f"a grading kernel has no {gui} event loop; figures show with %matplotlib inline")
        shell.active_eventloop = gui

    return enable_gui


def _locked(sock):
    """``sock`` (a zmq socket) as one whose sends are serialised by a lock: zmq sockets are not
    thread-safe, and a lock makes their use from two threads safe."""
    import threading

    import zmq

    class LockedSocket(zmq.Socket):
        _send_lock = None

        def send_multipart(self, *args, **kwargs):
            with self._send_lock:
                return super().send_multipart(*args, **kwargs)

        def send(self, *args, **kwargs):
            with self._send_lock:
                return super().send(*args, **kwargs)

    locked = LockedSocket.shadow(sock.underlying)
    locked._send_lock = threading.RLock()
    return locked


class Kernel:
    """One kernel: its sockets, its session, the shell; ``run`` serves until told to stop."""

    eventloop = None  # no GUI event loop integration (the shell looks for one on exit)

    def __init__(self, connection: dict, shell):
        import zmq
        from jupyter_client.session import Session

        self.ident = "robocourse"
        self.session = Session(key=connection["key"].encode(), signature_scheme=connection["signature_scheme"])
        self.context = zmq.Context()
        self.sockets = {}
        # The grader's two channels only: it never answers input, it interrupts and shuts down
        # by ending the namespace, and a kernel's pidfd tells it the kernel lives, so the
        # connection file's stdin, control and heartbeat ports are left unbound (three sockets
        # and their listeners fewer in every kernel).
        for name, kind in (("shell", zmq.ROUTER), ("iopub", zmq.PUB)):
            sock = self.context.socket(kind)
            sock.linger = 1000
            sock.bind(f"{connection['transport']}://{connection['ip']}-{connection[name + '_port']}")
            self.sockets[name] = sock
        # Two threads publish (the cell's, and the descriptors' through the streams): every
        # send on iopub, the shell's displays and errors included, takes one lock.
        self.iopub_socket = _locked(self.sockets["iopub"])
        self.execution_count = 0
        self.shell = shell
        self._tie(shell)
        self.language_info = {
            "name": "python",
            "version": sys.version.split()[0],
            "mimetype": "text/x-python",
            "codemirror_mode": {"name": "ipython", "version": sys.version_info[0]},
            "pygments_lexer": "ipython3",
            "nbconvert_exporter": "python",
            "file_extension": ".py",
        }

    def _topic(self, name: str) -> bytes:
        return f"kernel.{self.ident}.{name}".encode()

    def _tie(self, shell) -> None:
        """Bind the shell's output to this kernel, as ipykernel's kernel binds its own."""
        shell.kernel = self
        shell.profile_dir = profile_dir()
        shell.init_environment()  # TERM, CLICOLOR, PAGER, GIT_PAGER, as ipykernel sets them
        for part, topic in ((shell.displayhook, "execute_result"), (shell.display_pub, "display_data")):
            part.session, part.pub_socket, part.topic = self.session, self.iopub_socket, self._topic(topic)
        shell.enable_gui = _enable_gui(shell)  # ipykernel's looks for ipykernel's kernel
        self.streams = (Stream(self, "stdout", 1), Stream(self, "stderr", 2))
        sys.stdout, sys.stderr = self.streams
        self.descriptors = Descriptors(self.streams)
        builtins.input = _no_input
        getpass.getpass = _no_input
        self._comms()

    def _comms(self) -> None:
        """Widgets' comms publish on iopub (ipykernel's, once imported, would look for its own kernel)."""
        try:
            import comm
            from comm.base_comm import BaseComm
        except ImportError:
            return
        kernel = self

        class KernelComm(BaseComm):
            def publish_msg(self, msg_type, data=None, metadata=None, buffers=None, **keys):
                content = dict(data=data or {}, comm_id=self.comm_id, **keys)
                kernel.publish(msg_type, content, kernel.shell.parent_header, metadata=metadata, buffers=buffers)

        comm.create_comm = KernelComm

    def get_parent(self, channel: str = "shell") -> dict:
        """The request being served (ipykernel's ``Kernel.get_parent``), for code that publishes
        on the kernel's own socket."""
        return self.shell.parent_header

    def publish(self, msg_type: str, content: dict, parent, *, metadata=None, buffers=None) -> None:
        self.session.send(
            self.iopub_socket,
            msg_type,
            content,
            parent,
            ident=self._topic(msg_type),
            metadata=metadata,
            buffers=buffers,
        )

    def run(self) -> None:
        """Serve shell requests until a shutdown request or ``exit()``."""
        shell = self.sockets["shell"]
        while self._handle(shell):
            pass

    def _handle(self, sock) -> bool:
        """Answer one message of a ROUTER socket; False when the kernel is to stop."""
        frames = sock.recv_multipart(copy=False)
        try:
            idents, rest = self.session.feed_identities(frames, copy=False)
            msg = self.session.deserialize(rest, content=True, copy=False)
        except Exception:  # noqa: BLE001 - a message that is not ours (bad signature, garbage) is dropped
            return True
        msg_type = msg["header"].get("msg_type")
        if msg_type == "execute_request" and sock is self.sockets["shell"]:
            self._busy(msg)
            try:
                self._execute(sock, idents, msg)
            finally:
                self._idle(msg)
            return not self.shell.exit_now
        if msg_type == "kernel_info_request":
            self._busy(msg)
            self.session.send(sock, "kernel_info_reply", self.kernel_info(), msg, idents)
            self._idle(msg)
        elif msg_type == "shutdown_request":
            restart = bool(msg["content"].get("restart", False))
            self.session.send(sock, "shutdown_reply", {"status": "ok", "restart": restart}, msg, idents)
            return False
        elif msg_type == "interrupt_request":
            self.session.send(sock, "interrupt_reply", {"status": "ok"}, msg, idents)
        return True

    def _busy(self, msg) -> None:
        self.publish("status", {"execution_state": "busy"}, msg)

    def flush_output(self) -> None:
        """Send every output the request made: what waits in the pipes and in the streams."""
        self.descriptors.drain()
        for stream in self.streams:
            stream.flush()

    def _idle(self, msg) -> None:
        self.flush_output()
        self.publish("status", {"execution_state": "idle"}, msg)

    def kernel_info(self) -> dict:
        import IPython

        return {
            "status": "ok",
            "protocol_version": PROTOCOL_VERSION,
            "implementation": "ipython",
            "implementation_version": IPython.__version__,
            "language_info": self.language_info,
            "banner": self.shell.banner,
            "help_links": [],
            "supported_features": [],
        }

    def _execute(self, sock, idents, msg) -> None:
        """Run one cell as ipykernel's ``execute_request`` and ``do_execute`` do."""
        content, shell = msg["content"], self.shell
        code = content.get("code", "")
        silent = bool(content.get("silent", False))
        store_history = bool(content.get("store_history", not silent))
        from jupyter_client.session import utcnow

        started = utcnow()
        if not silent:
            self.execution_count += 1
            self.publish("execute_input", {"code": code, "execution_count": self.execution_count}, msg)
        shell.set_parent(msg)
        for stream in self.streams:
            stream.set_parent(msg)
        # A SIGINT is a KeyboardInterrupt in a cell and ignored between requests, as in ipykernel.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            result = shell.run_cell(code, store_history=store_history, silent=silent)
        finally:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        self.flush_output()  # before the reply, as a cell's output comes before its end
        error = result.error_before_exec if result.error_before_exec is not None else result.error_in_exec
        reply = {"execution_count": shell.execution_count - 1}
        if result.success and not getattr(shell, "_last_traceback_during_displayhook", False):
            reply["status"] = "ok"
            reply["user_expressions"] = shell.user_expressions(content.get("user_expressions") or {})
        else:
            reply.update(
                status="error",
                traceback=shell._last_traceback or [],
                ename=type(error).__name__,
                evalue=str(error),
                user_expressions={},
            )
        reply["payload"] = shell.payload_manager.read_payload()
        shell.payload_manager.clear_payload()
        from ipykernel.jsonutil import json_clean

        metadata = {"started": started, "dependencies_met": True, "engine": self.session.session}
        metadata["status"] = reply["status"]
        self.session.send(sock, "execute_reply", json_clean(reply), msg, idents, metadata=metadata)


def profile_dir():
    """The IPython profile a started kernel would have: ``~/.ipython/profile_default``."""
    from IPython.core.profiledir import ProfileDir
    from IPython.paths import get_ipython_dir

    return ProfileDir.create_profile_dir_by_name(get_ipython_dir(), "default")


def serve(connection_file: str, shell) -> int:
    """Run a kernel on the connection file's sockets with ``shell`` (the zygote's, unconnected);
    returns the process's exit code."""
    with open(connection_file) as handle:
        connection = json.load(handle)
    kernel = Kernel(connection, shell)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        kernel.run()
    finally:
        kernel.flush_output()
    return 0
