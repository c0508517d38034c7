"""The grader's end of a kernel's channels: jupyter_client's asyncio client, narrowed.

Both kernel starts (``sandbox.KernelSandbox``, bwrap; ``forkserver.ForkedKernelSandbox``,
forked) connect with ``grader_client_class()``; its session is a ``grader_session_class()``.
What differs from jupyter_client is what the grader never needs: header dates are left as
strings, and a message that already waits is taken without a poll. A message that cannot be
read as a Jupyter message raises ``KernelProtocolError`` (``execute`` records the notebook as
``kernel-protocol-error``: a patched ``json`` in the kernel, say).
"""

from __future__ import annotations

from functools import lru_cache


class KernelProtocolError(RuntimeError):
    """A kernel sent a message the grader could not read as a Jupyter message."""


@lru_cache(maxsize=1)  # one class per process (traitlets classes cost to build)
def grader_session_class():
    """jupyter_client's ``Session`` for the grader's end of a kernel's channels.

    It reads a message as jupyter_client does (the signature checked, replays refused), but
    leaves the dates of its headers as the strings they arrived as: nothing in the grader
    reads them, and turning each into a ``datetime`` walks both headers with a regex and
    dateutil, for every message. A message it cannot read raises ``KernelProtocolError``.
    """
    from hmac import compare_digest

    from jupyter_client.session import Session

    class GraderSession(Session):
        def deserialize(self, msg_list, content=True, copy=True):
            try:
                return self._deserialize(msg_list, content, copy)
            except Exception as error:  # noqa: BLE001 - whatever the kernel's bytes broke
                raise KernelProtocolError(f"{type(error).__name__}: {error}") from None

        def _deserialize(self, msg_list, content, copy):
            if not copy:  # pyzmq frames: the first five are read here, so make them bytes
                msg_list = [bytes(frame.bytes) for frame in msg_list[:5]] + list(msg_list[5:])
            if len(msg_list) < 5:
                raise TypeError("malformed message, must have at least 5 elements")
            if self.auth is not None:
                signature = msg_list[0]
                if not signature:
                    raise ValueError("Unsigned Message")
                if signature in self.digest_history:
                    raise ValueError(f"Duplicate Signature: {signature!r}")
                if content:
                    self._add_digest(signature)
                if not compare_digest(signature, self.sign(msg_list[1:5])):
                    raise ValueError(f"Invalid Signature: {signature!r}")
            header = self.unpack(msg_list[1])
            return {
                "header": header,
                "msg_id": header["msg_id"],
                "msg_type": header["msg_type"],
                "parent_header": self.unpack(msg_list[2]),
                "metadata": self.unpack(msg_list[3]),
                "content": self.unpack(msg_list[4]) if content else msg_list[4],
                "buffers": [memoryview(part) for part in msg_list[5:]],
            }

    return GraderSession


@lru_cache(maxsize=1)
def grader_client_class():
    """jupyter_client's asyncio kernel client for the grader's end of a kernel's channels, whose
    ``get_msg`` takes a message that is already waiting at once.

    jupyter_client's ``get_msg`` polls the socket (a poller, its futures and timer) and then
    receives (another future), even when the kernel's messages wait in a queue, as they do
    while a worker serves its other notebook. Only when none waits does it go that way here.
    Either way a message is taken without suspending, so a reader that is cancelled (nbclient
    cancels its output reader) never loses one.
    """
    import zmq
    from jupyter_client.asynchronous import AsyncKernelClient
    from jupyter_client.channels import AsyncZMQSocketChannel
    from traitlets import Type

    class GraderChannel(AsyncZMQSocketChannel):
        _plain = None  # the same zmq socket seen without asyncio: a waiting message is taken with it

        async def get_msg(self, timeout=None):
            if self._plain is None:
                self._plain = zmq.Socket.shadow(self.socket.underlying)
            try:
                frames = self._plain.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                return await super().get_msg(timeout)
            _, message = self.session.feed_identities(frames)
            return self.session.deserialize(message)

    class GraderKernelClient(AsyncKernelClient):
        shell_channel_class = Type(GraderChannel)
        iopub_channel_class = Type(GraderChannel)

    return GraderKernelClient
