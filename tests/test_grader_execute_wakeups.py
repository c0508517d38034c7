"""tolerate_lost_wakeups: a kernel message whose wake-up was missed is still read within a step."""

import asyncio
import queue
import time
from types import SimpleNamespace

import pytest

from robocourse.grader.kernels.client import tolerate_lost_wakeups


class LostWakeupChannel:
    """A channel whose poll never wakes for a message: it is found only when a poll times out
    (as pyzmq's asyncio poll behaves after a missed edge) or by a poll that starts after it."""

    def __init__(self, arrives_after: float | None):
        self.arrives_at = None if arrives_after is None else time.monotonic() + arrives_after

    def _there(self):
        return self.arrives_at is not None and time.monotonic() >= self.arrives_at

    async def get_msg(self, timeout=None):
        if self._there():
            return {"msg_type": "execute_reply"}
        if timeout is None:
            await asyncio.sleep(3600)
        await asyncio.sleep(timeout)
        if self._there():
            return {"msg_type": "execute_reply"}
        raise queue.Empty


def client(arrives_after):
    return SimpleNamespace(
        shell_channel=LostWakeupChannel(arrives_after), iopub_channel=LostWakeupChannel(arrives_after)
    )


def test_a_missed_wakeup_costs_one_step_not_the_whole_timeout():
    kc = client(arrives_after=0.1)
    tolerate_lost_wakeups(kc, step=0.2)
    tolerate_lost_wakeups(kc, step=0.2)  # applying it twice changes nothing
    started = time.monotonic()
    reply = asyncio.run(asyncio.wait_for(kc.shell_channel.get_msg(timeout=60), 10))
    assert reply["msg_type"] == "execute_reply"
    assert time.monotonic() - started < 1.0
    started = time.monotonic()
    asyncio.run(asyncio.wait_for(kc.iopub_channel.get_msg(timeout=None), 10))  # no timeout at all
    assert time.monotonic() - started < 1.0


def test_the_timeout_still_means_no_message():
    kc = client(arrives_after=None)
    tolerate_lost_wakeups(kc, step=0.2)
    started = time.monotonic()
    with pytest.raises(queue.Empty):
        asyncio.run(kc.shell_channel.get_msg(timeout=0.7))
    assert 0.6 < time.monotonic() - started < 2.0
