"""The grader's end of a forked kernel's two channels, spoken in ZMTP itself.

A forked kernel (``kernel.py``) binds a ROUTER socket for its shell and a PUB socket for its
iopub in its socket directory. The grader reaches them only through ``KernelRelay``, which
opens each socket by descriptor, never by a path the kernel could change. Here the grader
speaks ZMTP 3.0 (the wire protocol of zmq's sockets, NULL mechanism) on the connection the
relay opens: as a DEALER to the shell and a SUB to iopub. The relay's cap (one message, all
its frames summed) is checked as the frame headers arrive, before a body is buffered, and the
kernel is cut off past it, as the relay does on the bwrap path; there, ipykernel's five
channels go through the relay to zmq sockets of the grader's, one more hop and an I/O thread.

``ZmtpStream`` is one connection (an asyncio protocol); ``ZmtpChannel`` is what
jupyter_client and nbclient call a channel (``get_msg``, ``send``, ``msg_ready``), built on
one stream, connecting (and waiting for the kernel to bind) when it is started.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import queue
from typing import Any

from .client import KernelProtocolError
from .monitor import COMMAND, LONG, MORE, frame_problem, greeting_problem

# Signature, version 3.0, the NULL mechanism, as-server 0, filler (ZMTP 3.0, RFC 23).
GREETING = b"\xff" + bytes(8) + b"\x7f" + bytes([3, 0]) + b"NULL".ljust(20, b"\0") + b"\0" + bytes(31)
# Past either, reading pauses until the grader has taken half (the kernel's sends then wait,
# or its PUB socket drops, as with zmq's receive high-water mark): what a kernel makes the grader
# hold is this plus the one message being read (at most the cap).
QUEUED_MESSAGES, QUEUED_BYTES = 1000, 1 << 20


def frame(body: bytes, *, more: bool = False, command: bool = False) -> bytes:
    """One ZMTP frame: flags, size (one byte, or eight for a long frame), body."""
    flags = (MORE if more else 0) | (COMMAND if command else 0)
    if len(body) > 255:
        return bytes([flags | LONG]) + len(body).to_bytes(8, "big") + body
    return bytes([flags, len(body)]) + body


def ready_command(socket_type: bytes) -> bytes:
    """The NULL mechanism's READY command with the socket's type (its only property here)."""
    name, value = b"Socket-Type", socket_type
    body = b"\x05READY" + bytes([len(name)]) + name + len(value).to_bytes(4, "big") + value
    return frame(body, command=True)


class ZmtpStream(asyncio.Protocol):
    """One ZMTP connection to a kernel's socket: the handshake, whole messages in, messages out.

    ``on_cut(reason)`` is called (and the connection closed) when the kernel sends what the
    relay would cut: a message above ``cap`` bytes or ``MAX_FRAMES`` frames, a command above
    ``MAX_COMMAND`` bytes, or bytes that are not ZMTP 3.
    """

    def __init__(self, socket_type: bytes, cap: int, on_cut):
        self.socket_type, self.cap, self.on_cut = socket_type, int(cap), on_cut
        self.transport: Any = None  # the asyncio transport, once connected
        self.messages: collections.deque = collections.deque()
        self.queued_bytes = 0
        self.problem: str | None = None
        self._buffer = bytearray()
        self._greeted = self._ready = self._paused = False
        self._frames: list[bytes] = []
        self._size = 0
        self._unsent: list[bytes] = []  # sent before the handshake is done: written then
        self._waiter: asyncio.Future | None = None
        self.closed = asyncio.get_running_loop().create_future()

    # ---- asyncio.Protocol ---------------------------------------------------------------

    def connection_made(self, transport) -> None:
        self.transport = transport
        transport.write(GREETING)

    def data_received(self, data: bytes) -> None:
        if self.problem is not None:
            return
        self._buffer += data
        problem = self._parse()
        if problem is not None:
            self._cut(problem)
        self._wake()

    def eof_received(self) -> bool:
        return False  # close

    def connection_lost(self, exc) -> None:
        if not self.closed.done():
            self.closed.set_result(None)
        self._wake()

    # ---- reading ------------------------------------------------------------------------

    def _parse(self) -> str | None:
        buffer, position = self._buffer, 0
        try:
            while True:
                available = len(buffer) - position
                if not self._greeted:
                    if available < len(GREETING):
                        return None
                    greeting = bytes(buffer[position : position + len(GREETING)])
                    position += len(GREETING)
                    problem = greeting_problem(greeting)
                    if problem is not None:
                        return problem
                    self._greeted = True
                    self.transport.write(ready_command(self.socket_type))
                    continue
                if available < 2:
                    return None
                flags = buffer[position]
                problem = frame_problem(flags, None, self._size, len(self._frames), self.cap)
                if problem is not None:
                    return problem
                if flags & LONG:
                    if available < 9:
                        return None
                    size, head = int.from_bytes(buffer[position + 1 : position + 9], "big"), 9
                else:
                    size, head = buffer[position + 1], 2
                # On the header, before the body is buffered.
                problem = frame_problem(flags, size, self._size, len(self._frames), self.cap)
                if problem is not None:
                    return problem
                if available < head + size:
                    return None
                body = bytes(buffer[position + head : position + head + size])
                position += head + size
                if flags & COMMAND:
                    self._command(body)
                elif not self._ready:
                    return "the kernel sent a message before its handshake"
                else:
                    self._frames.append(body)
                    self._size += size
                    if not flags & MORE:
                        self._deliver()
        finally:
            del buffer[:position]

    def _command(self, body: bytes) -> None:
        name = body[1 : 1 + body[0]] if body else b""
        if name == b"READY" and not self._ready:
            self._ready = True
            if self.socket_type == b"SUB":
                self.transport.write(frame(b"\x01"))  # subscribe to every topic (ZMTP 3.0's form)
            for data in self._unsent:
                self.transport.write(data)
            self._unsent = []
        # Other commands (PING, ERROR, SUBSCRIBE) are not part of this exchange: ignored.

    def _deliver(self) -> None:
        self.messages.append(self._frames)
        self.queued_bytes += self._size
        self._frames, self._size = [], 0
        if not self._paused and (len(self.messages) >= QUEUED_MESSAGES or self.queued_bytes > QUEUED_BYTES):
            self._paused = True
            self.transport.pause_reading()

    def _cut(self, problem: str) -> None:
        self.problem = problem
        if self.transport is not None:
            self.transport.abort()
        with contextlib.suppress(Exception):  # the cut itself must happen
            self.on_cut(problem)

    def _wake(self) -> None:
        if self._waiter is not None:
            _settle(self._waiter)

    async def receive(self, timeout: float | None) -> list[bytes]:
        """The next whole message (its frames); ``queue.Empty`` when none comes in ``timeout``
        seconds (``None``: wait for ever). A closed connection with nothing left waits out the
        timeout, as a zmq socket whose peer is gone does. Before the connection is made it
        waits as well (messages come only after it).

        The wait is one future, woken by a message, the connection's end or the timer, and
        awaited directly: a cancellation always ends it. (Python 3.11's ``asyncio.wait_for``
        returns the result of a wait that ended in the same turn of the loop as the caller's
        cancellation and loses the cancellation; a reader cancelled so read on for ever.)
        """
        loop = asyncio.get_running_loop()
        deadline = None if timeout is None else loop.time() + timeout
        while not self.messages:
            left = None if deadline is None else deadline - loop.time()
            if left is not None and left <= 0:
                raise queue.Empty
            waiter = loop.create_future()
            if not self.closed.done():
                self._waiter = waiter  # woken by a message or by the connection's end
            timer = None if left is None else loop.call_later(left, _settle, waiter)
            try:
                await waiter
            finally:
                self._waiter = None
                if timer is not None:
                    timer.cancel()
        frames = self.messages.popleft()
        self.queued_bytes -= sum(len(part) for part in frames)
        if self._paused and len(self.messages) < QUEUED_MESSAGES // 2 and self.queued_bytes <= QUEUED_BYTES // 2:
            self._paused = False
            self.transport.resume_reading()
        return frames

    # ---- writing ------------------------------------------------------------------------

    def send_multipart(self, parts, flags: int = 0, copy: bool = True) -> None:
        """Queue one message (zmq's signature, as jupyter_client's Session calls it)."""
        last = len(parts) - 1
        data = b"".join(frame(bytes(part), more=index < last) for index, part in enumerate(parts))
        if self.closed.done():
            return  # a closed connection drops what is sent, as a disconnected zmq socket would
        if self._ready:
            self.transport.write(data)
        else:
            self._unsent.append(data)

    def close(self) -> None:
        if self.transport is not None:
            self.transport.abort()
        elif not self.closed.done():
            self.closed.set_result(None)  # closed before it was connected: nothing more comes


def _settle(future: asyncio.Future) -> None:
    if not future.done():
        future.set_result(None)


class ZmtpChannel:
    """A jupyter_client channel on a ``ZmtpStream`` to one of the kernel's sockets.

    ``start()`` makes the stream and a task that asks the relay for a connection to the
    kernel's socket until the kernel has bound it. Messages sent before then wait in the stream
    for its handshake; ``get_msg`` waits for the connection first.
    """

    def __init__(self, session, relay, port: int, socket_type: bytes, cap: int, on_cut):
        self.session, self.relay, self.port = session, relay, port
        self.stream: ZmtpStream | None = None
        self._socket_type, self._cap, self._on_cut = socket_type, cap, on_cut
        self._task: asyncio.Task | None = None

    def start(self) -> ZmtpStream:
        if self.stream is None:
            self.stream = ZmtpStream(self._socket_type, self._cap, self._on_cut)
            self._task = asyncio.ensure_future(self._connect(self.stream))
        return self.stream

    async def _connect(self, stream: ZmtpStream) -> None:
        loop = asyncio.get_running_loop()
        while True:
            upstream = await self.relay.connect(self.port)
            if upstream is not None:
                break
            await asyncio.sleep(0.005)  # not bound yet (zmq connects again after 0.1 s)
        try:
            await loop.create_unix_connection(lambda: stream, sock=upstream)
        except BaseException:
            upstream.close()
            raise

    async def _connected(self, timeout: float | None) -> ZmtpStream:
        """The stream, once connected; ``queue.Empty`` if that takes over ``timeout`` seconds."""
        stream = self.start()
        assert self._task is not None
        if not self._task.done():
            # asyncio.wait, not wait_for: it never cancels the connection, nor loses a cancellation.
            done, _ = await asyncio.wait({self._task}, timeout=timeout)
            if not done:
                raise queue.Empty
        self._task.result()  # the connection's failure, if it failed
        return stream

    async def get_msg(self, timeout: float | None = None) -> dict:
        loop = asyncio.get_running_loop()
        deadline = None if timeout is None else loop.time() + timeout
        stream = await self._connected(timeout)
        left = None if deadline is None else max(0.0, deadline - loop.time())
        frames = await stream.receive(left)
        try:
            _, message = self.session.feed_identities(frames)
            return self.session.deserialize(message)
        except Exception as error:  # noqa: BLE001 - whatever the kernel's bytes broke
            raise KernelProtocolError(f"{type(error).__name__}: {error}") from None

    async def get_msgs(self) -> list[dict]:
        messages: list[dict] = []
        while self.stream is not None and self.stream.messages:
            messages.append(await self.get_msg(timeout=0))
        return messages

    async def msg_ready(self) -> bool:
        return self.stream is not None and bool(self.stream.messages)

    def send_multipart(self, parts, flags: int = 0, copy: bool = True) -> None:
        self.start().send_multipart(parts)

    def send(self, msg: dict) -> None:
        self.session.send(self, msg)

    async def disconnected(self) -> None:
        """Return when the connection to the kernel is lost (after it was made)."""
        stream = await self._connected(None)
        await stream.closed

    def is_alive(self) -> bool:
        return self.stream is not None and not self.stream.closed.done()

    def stop(self) -> None:
        self.close()

    def close(self) -> None:
        if self._task is not None and not self._task.done():
            self._task.cancel()
        if self.stream is not None:
            self.stream.close()
