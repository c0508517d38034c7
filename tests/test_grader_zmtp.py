"""The grader's own ZMTP end (grader/kernels/zmtp.py) against real zmq sockets, as a forked
kernel binds them: a DEALER to a ROUTER (the shell), a SUB to a PUB (iopub), and the cap the
relay enforces, checked on a frame's header before its body is read."""

from __future__ import annotations

import asyncio
import queue
import socket
import time

import pytest

zmq = pytest.importorskip("zmq")

from robocourse.grader.kernels.monitor import MAX_FRAMES  # noqa: E402
from robocourse.grader.kernels.zmtp import GREETING, ZmtpStream, frame  # noqa: E402


def _bound(tmp_path, kind):
    context = zmq.Context()
    sock = context.socket(kind)
    sock.linger = 0
    path = str(tmp_path / f"kernel-{kind}")
    sock.bind(f"ipc://{path}")
    return context, sock, path


async def _stream(path, socket_type, cap=1 << 20):
    cuts = []
    stream = ZmtpStream(socket_type, cap, cuts.append)
    raw = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    raw.connect(path)
    raw.setblocking(False)
    await asyncio.get_running_loop().create_unix_connection(lambda: stream, sock=raw)
    return stream, cuts


async def _in_thread(function, *args):
    return await asyncio.get_running_loop().run_in_executor(None, function, *args)


def test_a_dealer_stream_talks_to_a_router_both_ways(tmp_path):
    context, router, path = _bound(tmp_path, zmq.ROUTER)

    async def main():
        stream, cuts = await _stream(path, b"DEALER")
        stream.send_multipart([b"<IDS|MSG>", b"sig", b"x" * 300, b"{}"])  # sent before the handshake ends
        routed = await _in_thread(router.recv_multipart)
        router.send_multipart([routed[0], b"<IDS|MSG>", b"reply", b"y" * 70000])
        reply = await stream.receive(5)
        stream.close()
        return routed, reply, cuts

    try:
        routed, reply, cuts = asyncio.run(main())
    finally:
        router.close()
        context.term()
    assert routed[1:] == [b"<IDS|MSG>", b"sig", b"x" * 300, b"{}"]  # the router added our routing id only
    assert reply == [b"<IDS|MSG>", b"reply", b"y" * 70000]
    assert cuts == []


def test_a_sub_stream_subscribes_and_receives_what_the_pub_publishes(tmp_path):
    context, pub, path = _bound(tmp_path, zmq.PUB)

    async def main():
        stream, _ = await _stream(path, b"SUB")
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:  # a PUB drops what it sends before the subscription arrives
            pub.send_multipart([b"kernel.x.status", b"<IDS|MSG>", b"idle"])
            try:
                return await stream.receive(0.05)
            except queue.Empty:
                continue
        raise AssertionError("nothing published reached the stream")

    try:
        message = asyncio.run(main())
    finally:
        pub.close()
        context.term()
    assert message == [b"kernel.x.status", b"<IDS|MSG>", b"idle"]


def _cuts_from_a_fake_kernel(tmp_path, data: bytes, cap: int = 1 << 20) -> list:
    """What the stream cut for, after a fake kernel on a plain Unix socket sent ``data``."""
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    path = str(tmp_path / "fake-kernel")
    server.bind(path)
    server.listen(1)

    async def main():
        stream, cuts = await _stream(path, b"DEALER", cap=cap)
        peer, _ = await _in_thread(server.accept)
        peer.sendall(data)
        await asyncio.wait_for(stream.closed, 5)
        peer.close()
        return cuts

    try:
        return asyncio.run(main())
    finally:
        server.close()


def test_a_message_over_the_cap_is_cut_on_its_header_before_its_body_arrives(tmp_path):
    # Two frames of one message: 600 bytes, then the header of 600 more; no body follows.
    data = GREETING + frame(b"\x05READY", command=True) + frame(b"a" * 600, more=True)
    data += bytes([0x02]) + (600).to_bytes(8, "big")
    assert _cuts_from_a_fake_kernel(tmp_path, data, cap=1000) == ["one message of the kernel passed 1000 bytes"]


@pytest.mark.parametrize(
    "data, reason",
    [
        (b"GET / HTTP/1.1\r\n" + bytes(64), "the kernel did not speak ZMTP 3"),
        (GREETING + bytes([0x40, 1, 0]), "the kernel sent a malformed frame"),
        (GREETING + frame(b"early"), "the kernel sent a message before its handshake"),
        (
            GREETING + frame(b"\x05READY", command=True) + frame(b"", more=True) * (MAX_FRAMES + 1),
            f"one message of the kernel passed {MAX_FRAMES} frames",
        ),
    ],
    ids=["not-zmtp", "bad-flags", "before-handshake", "too-many-frames"],
)
def test_bytes_the_relay_would_cut_cut_the_stream(tmp_path, data, reason):
    assert _cuts_from_a_fake_kernel(tmp_path, data) == [reason]


def test_a_closed_stream_waits_out_a_timeout_as_a_zmq_socket_does(tmp_path):
    context, router, path = _bound(tmp_path, zmq.ROUTER)

    async def main():
        stream, _ = await _stream(path, b"DEALER")
        stream.close()
        await asyncio.wait_for(stream.closed, 5)
        started = time.monotonic()
        with pytest.raises(queue.Empty):
            await stream.receive(0.2)
        return time.monotonic() - started

    try:
        waited = asyncio.run(main())
    finally:
        router.close()
        context.term()
    # Not at once: callers that poll in a loop (nbclient's reply wait) would spin.
    assert waited >= 0.15


class _Transport:
    """What a stream writes to, with nothing behind it (the tests feed it bytes themselves)."""

    def __init__(self):
        self.written = bytearray()

    def write(self, data):
        self.written += data

    def pause_reading(self):
        pass

    def resume_reading(self):
        pass

    def abort(self):
        pass


def test_a_receive_cancelled_as_its_message_arrives_stays_cancelled():
    # Python 3.11's asyncio.wait_for returns the result of a wait that ended in the same turn of
    # the loop as the caller's cancellation, and the cancellation is lost: a grader's reader task,
    # cancelled at the end of the kernel's handshake, then read on for ever and the handshake
    # waited for it for ever (seen in a grading run of 100 notebooks). Whichever turn the
    # cancellation lands in, an accepted one must end the receive.
    async def main():
        outcomes = []
        for turns in range(6):
            stream = ZmtpStream(b"DEALER", 1 << 20, lambda problem: None)
            stream.connection_made(_Transport())
            stream.data_received(GREETING + frame(b"\x05READY", command=True))
            task = asyncio.ensure_future(stream.receive(5))
            await asyncio.sleep(0)  # the receive waits
            stream.data_received(frame(b"message"))
            for _ in range(turns):
                await asyncio.sleep(0)
            accepted = task.cancel()
            done, _ = await asyncio.wait({task}, timeout=2)
            assert task in done, f"the receive outlived its cancellation ({turns} turns)"
            outcomes.append((turns, accepted, task.cancelled()))
        return outcomes

    for turns, accepted, cancelled in asyncio.run(main()):
        assert cancelled == accepted, f"a cancellation {turns} turns after the message was lost"


class _Relay:
    """A relay whose kernel has not bound its socket for the first ``misses`` asks."""

    def __init__(self, upstream, misses: int):
        self.upstream, self.misses, self.asked = upstream, misses, 0

    async def connect(self, port):
        self.asked += 1
        return None if self.asked <= self.misses else self.upstream


def test_a_channel_keeps_what_is_sent_before_the_kernel_binds_and_sends_it_after_the_handshake():
    from robocourse.grader.kernels.zmtp import ZmtpChannel, ready_command

    ours, kernel = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    ours.setblocking(False)
    message = [b"<IDS|MSG>", b"sig", b"h" * 300, b"{}"]

    async def main():
        relay = _Relay(ours, misses=3)
        channel = ZmtpChannel(None, relay, 1, b"DEALER", 1 << 20, lambda problem: None)
        channel.send_multipart(message)  # before start(): the channel starts, the stream keeps it
        assert channel.is_alive()
        greeting = await _in_thread(kernel.recv, len(GREETING))
        kernel.sendall(GREETING + frame(b"\x05READY", command=True))
        expected = ready_command(b"DEALER") + b"".join(
            frame(part, more=index < len(message) - 1) for index, part in enumerate(message)
        )
        received = b""
        while len(received) < len(expected):
            received += await _in_thread(kernel.recv, 1 << 16)
        channel.close()
        return greeting, received, expected, relay.asked

    try:
        greeting, received, expected, asked = asyncio.run(main())
    finally:
        kernel.close()
    assert greeting == GREETING
    assert received == expected  # its READY, then the message, once
    assert asked == 4  # asked again until the socket was there
