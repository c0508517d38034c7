"""The grader's end of a kernel's channels: jupyter_client's asyncio client, narrowed.

Both kernel starts (``sandbox.KernelSandbox``, bwrap; ``forkserver.ForkedKernelSandbox``,
forked) connect with ``grader_client_class()``; a forked kernel's client replaces the two
channels with ZMTP ones of its own (``zmtp.py``). The zmq channels here, the bwrap path's,
differ from jupyter_client's in four ways: a message that already waits is taken without a
poll, a wait polls in steps (``patiently``: pyzmq's poll can miss a wake-up), a message that
cannot be read as a Jupyter message raises ``KernelProtocolError`` (``execute`` records the
notebook as ``kernel-protocol-error``: a patched ``json`` in the kernel, say), and
``disconnected()`` returns when the kernel's end goes (as ``zmtp.py``'s does). Their sockets
come from ``kernel_context``: one libzmq context per process, seen by
each kernel through a view of its own.
"""

from __future__ import annotations

import os
from functools import cache, lru_cache


class KernelProtocolError(RuntimeError):
    """A kernel sent a message the grader could not read as a Jupyter message."""


@lru_cache(maxsize=1)  # one class per process (traitlets classes cost to build)
def grader_client_class():
    """jupyter_client's asyncio kernel client with the grader's channels.

    jupyter_client's ``get_msg`` polls the socket (a poller, its futures and timer) and then
    receives (another future), even when the kernel's messages wait in a queue, as they do
    while a worker serves its other notebook; here a waiting message is taken at once, and
    only when none waits is the socket polled. Either way a message is taken without
    suspending in between, so a reader that is cancelled (nbclient cancels its output reader)
    never loses one. Stopping stops the channels that were started, and no others.
    """
    import contextlib
    import queue

    import zmq
    from jupyter_client.asynchronous import AsyncKernelClient
    from jupyter_client.channels import AsyncZMQSocketChannel
    from traitlets import Type

    class GraderChannel(AsyncZMQSocketChannel):
        _plain = None  # the same zmq socket seen without asyncio: a waiting message is taken with it
        _robocourse_patient = True  # it waits in steps itself (tolerate_lost_wakeups leaves it)

        async def get_msg(self, timeout=None):
            return await patiently(self._get_msg_once, timeout)

        async def _get_msg_once(self, timeout=None):
            if self._plain is None:
                self._plain = zmq.Socket.shadow(self.socket.underlying)
            try:
                frames = self._plain.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                if not await self.socket.poll(None if timeout is None else int(timeout * 1000)):
                    raise queue.Empty from None
                frames = await self.socket.recv_multipart()  # at once: the poll found it there
            try:
                _, message = self.session.feed_identities(frames)
                return self.session.deserialize(message)
            except Exception as error:  # noqa: BLE001 - whatever the kernel's bytes broke
                raise KernelProtocolError(f"{type(error).__name__}: {error}") from None

        async def disconnected(self) -> None:
            """Return when the kernel's end of this socket disconnects (zmq drops a frame above
            MAXMSGSIZE by disconnecting, so the grader never receives it)."""
            from zmq.utils.monitor import parse_monitor_message

            monitor = self.socket.get_monitor_socket(zmq.EVENT_DISCONNECTED)
            try:
                while parse_monitor_message(await monitor.recv_multipart())["event"] != zmq.EVENT_DISCONNECTED:
                    pass
            finally:
                with contextlib.suppress(zmq.ZMQError):
                    self.socket.disable_monitor()
                monitor.close(linger=0)

    class GraderKernelClient(AsyncKernelClient):
        shell_channel_class = Type(GraderChannel)
        iopub_channel_class = Type(GraderChannel)

        def stop_channels(self) -> None:
            # jupyter_client's asks each of the five channels whether it runs, and asking
            # makes one that was never started: three sockets, connected, for nothing.
            for name in ("_shell_channel", "_iopub_channel", "_stdin_channel", "_hb_channel", "_control_channel"):
                channel = getattr(self, name)
                if channel is not None and channel.is_alive():
                    channel.stop()
            if self._created_context and not self.context.closed:
                self.context.destroy(linger=100)

    return GraderKernelClient


LOST_WAKEUP_STEP_S = 0.5


async def patiently(get_msg, timeout: float | None, step: float = LOST_WAKEUP_STEP_S):
    """``get_msg(timeout=...)`` of a zmq channel, asked again every ``step`` s until ``timeout``.

    pyzmq's asyncio poll can miss the wake-up of a message that has arrived (seen under load
    with ipywidgets in a cell: the execute_reply waited for the whole cell timeout, then was
    found, cf. jupyter/nbclient#312); a poll that times out checks the socket once more, so
    short polls bound such a stall to ``step``. Timeouts keep their meaning. (A forked kernel's
    ZMTP channels, ``zmtp.py``, wait on one future of their own and need none of this.)
    """
    import queue
    import time

    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        wait = step if deadline is None else max(0.0, min(step, deadline - time.monotonic()))
        try:
            return await get_msg(timeout=wait)
        except queue.Empty:
            if deadline is not None and time.monotonic() >= deadline:
                raise


def tolerate_lost_wakeups(kernel_client, step: float = LOST_WAKEUP_STEP_S) -> None:
    """Make the shell and iopub channels of any jupyter kernel client (plain nbclient's too) wait
    ``patiently``; the grader's own zmq channels (``GraderChannel``) already do."""
    for name in ("shell_channel", "iopub_channel"):
        channel = getattr(kernel_client, name)
        if getattr(channel, "_robocourse_patient", False):
            continue

        async def patient_get_msg(timeout=None, *, _get_msg=channel.get_msg):
            return await patiently(_get_msg, timeout, step)

        channel.get_msg = patient_get_msg
        channel._robocourse_patient = True


@cache  # keyed by pid: a forked child never uses its parent's context
def _process_context(pid: int):
    import zmq

    return zmq.Context()


@lru_cache(maxsize=1)
def _view_class():
    import zmq.asyncio

    class KernelContext(zmq.asyncio.Context):
        """One kernel's view of the process's zmq context: ``destroy`` closes the sockets made
        through this view and leaves the context (and its I/O thread) to the next kernel."""

        def destroy(self, linger=None) -> None:
            for sock in list(self._sockets):
                sock.close(linger=linger)

        def term(self) -> None:
            return None

    return KernelContext


def kernel_context(message_bytes: int):
    """A zmq context for one kernel's sockets, every frame capped at ``message_bytes``.

    All kernels of a process share one libzmq context: a context of their own started an
    I/O thread and a reaper thread for each kernel and joined them at its end.
    """
    import zmq

    view = _view_class()(shadow=_process_context(os.getpid()))
    # zmq drops a single frame above this size before the grader allocates it; the relay
    # caps whole messages (all frames) at the same size.
    view.setsockopt(zmq.MAXMSGSIZE, message_bytes)
    return view
