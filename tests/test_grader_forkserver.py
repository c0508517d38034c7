"""Kernels forked from the zygote (grader/kernels/forkserver.py, grader/kernels/zygote.py) are kept apart as
well as bwrap's: two alive at once share no uid, pid, file, terminal, socket or memory they
could meet in; each has its own random stream; nothing outlives a kill of the kernel, of the
zygote or of the grader; a request the zygote must refuse runs no kernel, and the zygote
serves on. What one kernel sees from inside is tested for both paths in
test_grader_sandbox_isolation.py.

Every wait is bounded and every kernel runs under tight limits, so a broken sandbox fails a
test instead of taking the machine down; processes a test starts carry a unique marker and
are killed by pid if a test fails.
"""

import asyncio
import contextlib
import hashlib
import json
import os
import secrets
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest
from nbformat.v4 import new_code_cell, new_notebook

from robocourse.grader.kernels.sandbox import Limits, sandbox_unavailable_reason

pytestmark = pytest.mark.skipif(
    sandbox_unavailable_reason() is not None, reason=f"no sandbox here: {sandbox_unavailable_reason()}"
)

MiB = 1024 * 1024
LIMITS = Limits(
    cell_timeout_s=10,
    notebook_timeout_s=30,
    startup_timeout_s=30,
    memory_bytes=1536 * MiB,
    processes=40,
    disk_bytes=16 * MiB,
    file_size_bytes=8 * MiB,
)
CONNECTION = {
    "shell_port": 1,
    "iopub_port": 2,
    "stdin_port": 3,
    "control_port": 4,
    "hb_port": 5,
    "key": "0" * 64,
    "signature_scheme": "hmac-sha256",
}

# Run in a kernel: a child that forks a grandchild in a session of its own, both sleeping
# with the marker (argv[1]) in their command line; 120 s bounds them if every kill failed.
SLEEPERS = "import os, time\nif os.fork() == 0:\n    os.setsid()\ntime.sleep(120)"


def start_sleepers(marker: str) -> str:
    return (
        f"import subprocess, sys\n"
        f"sleepers = subprocess.Popen([sys.executable, '-c', {SLEEPERS!r}, {marker!r}])\n"
        "print('[]')"
    )


# ---------------------------------------------------------------- host-side helpers


def marked_pids(marker: str) -> list[int]:
    """Host pids of live processes whose command line holds the marker."""
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == os.getpid():
            continue
        try:
            with open(f"/proc/{name}/cmdline", "rb") as handle:
                if marker.encode() in handle.read():
                    found.append(int(name))
        except OSError:
            pass
    return found


def identity(pid: int):
    """(pid, start time) of a live, non-zombie process, else None: tells a reused pid apart."""
    try:
        with open(f"/proc/{pid}/stat") as handle:
            fields = handle.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return None if fields[0] in ("Z", "X") else (pid, int(fields[19]))


def descendants(pid: int) -> set:
    """Identities of every live process below pid."""
    found, todo = set(), [pid]
    while todo:
        parent = todo.pop()
        try:
            tasks = os.listdir(f"/proc/{parent}/task")
        except OSError:
            continue
        for task in tasks:
            try:
                with open(f"/proc/{parent}/task/{task}/children") as handle:
                    children = [int(child) for child in handle.read().split()]
            except OSError:
                continue
            for child in children:
                ident = identity(child)
                if ident is not None and ident not in found:
                    found.add(ident)
                    todo.append(child)
    return found


def still_alive(identities) -> set:
    return {ident for ident in identities if identity(ident[0]) == ident}


def wait_for(condition, timeout: float = 10.0):
    """Poll condition() until it is truthy or timeout seconds pass; returns its last value."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(0.05)


def kill_marked(marker: str) -> None:
    """Clean-up after a failed test: kill, by pid, what carries this test's marker."""
    for pid in marked_pids(marker):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


async def run_code(client, code: str, timeout: float = 20.0):
    """Run code in a kernel; returns the JSON its last printed line holds."""
    out, errors = [], []

    def hook(msg):
        if msg["msg_type"] == "stream" and msg["content"]["name"] == "stdout":
            out.append(msg["content"]["text"])
        elif msg["msg_type"] == "error":
            errors.append(f"{msg['content']['ename']}: {msg['content']['evalue']}")

    reply = await asyncio.wait_for(client.execute_interactive(code, timeout=timeout, output_hook=hook), timeout + 5)
    assert reply["content"]["status"] == "ok" and not errors, errors
    return json.loads("".join(out).strip().splitlines()[-1])


# ---------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def loop():
    loop = asyncio.new_event_loop()
    yield loop
    loop.close()


@pytest.fixture(scope="module")
def zygote():
    from robocourse.grader.kernels.forkserver import Zygote

    zygote = Zygote()
    zygote.wait_ready()
    yield zygote
    zygote.close()


class Kernels:
    """Forked kernels driven on one event loop; every one is closed at the end."""

    def __init__(self, loop, zygote):
        self.loop, self.zygote, self.boxes = loop, zygote, []

    def start(self, limits=LIMITS, zygote=None):
        from robocourse.grader.kernels.forkserver import ForkedKernelSandbox

        box = ForkedKernelSandbox(limits, zygote=zygote or self.zygote)
        self.boxes.append(box)
        _, client = self.loop.run_until_complete(asyncio.wait_for(box.ready(), 60))
        return box, client

    def ask(self, client, code: str, timeout: float = 20.0):
        return self.loop.run_until_complete(run_code(client, code, timeout))

    def close(self):
        for box in self.boxes:
            self.loop.run_until_complete(asyncio.wait_for(box.close(), 30))
            box.remove_files()
        self.boxes = []


@pytest.fixture(scope="module")
def kernels(loop, zygote):
    kernels = Kernels(loop, zygote)
    yield kernels
    kernels.close()


@pytest.fixture(scope="module")
def pair(kernels):
    """Two kernels of one zygote, alive at the same time."""
    return [kernels.start(), kernels.start()]


# ---------------------------------------------------------------- two kernels at once


def test_two_kernels_have_their_own_uids_and_see_none_of_each_others_pids(kernels, pair):
    (box_a, a), (box_b, b) = pair
    probe = (
        "import os, json\n"
        "print(json.dumps([os.getuid(), os.getgid(), os.getpid(),"
        " sorted(int(p) for p in os.listdir('/proc') if p.isdigit())]))"
    )
    uid_a, gid_a, pid_a, pids_a = kernels.ask(a, probe)
    uid_b, gid_b, pid_b, pids_b = kernels.ask(b, probe)
    assert (uid_a, gid_a, uid_b, gid_b) == (box_a.uid, box_a.uid, box_b.uid, box_b.uid)
    assert uid_a != uid_b and min(uid_a, uid_b) >= 200_000
    # Each kernel runs beside its own monitor only (pid 1 of its namespace, which counts
    # its CPU and memory); the other kernel and its monitor are invisible.
    assert pid_a == pid_b == 2 and pids_a == pids_b == [1, 2]
    assert box_a.pid != box_b.pid
    # The other kernel's host pid names no process in this one's namespace.
    for client, other in ((a, box_b.pid), (b, box_a.pid)):
        assert (
            kernels.ask(
                client,
                "import os, json\n"
                "try:\n"
                f"    os.kill({other}, 0); seen = 'reached'\n"
                "except ProcessLookupError:\n"
                "    seen = 'no such process'\n"
                "except PermissionError:\n"
                "    seen = 'not permitted'\n"
                "print(json.dumps(seen))",
            )
            == "no such process"
        )


def test_files_one_kernel_writes_are_invisible_to_the_other(kernels, pair):
    (_, a), (_, b) = pair
    token = secrets.token_hex(8)
    paths = [f"/tmp/{token}", f"/dev/shm/{token}", f"/home/student/{token}"]
    write = f"import json\nfor path in {paths!r}:\n    open(path, 'w').write('hello')\nprint('[]')"
    look = f"import json, os\nprint(json.dumps([os.path.exists(p) for p in {paths!r}]))"
    kernels.ask(a, write)
    assert kernels.ask(a, look) == [True] * 3
    assert kernels.ask(b, look) == [False] * 3


def test_a_terminal_one_kernel_opens_is_invisible_to_the_other(kernels, pair):
    (_, a), (_, b) = pair
    before = kernels.ask(b, "import os, json\nprint(json.dumps(sorted(os.listdir('/dev/pts'))))")
    name = kernels.ask(a, "import os, json\nterminal = os.openpty()\nprint(json.dumps(os.ttyname(terminal[1])))")
    assert name.startswith("/dev/pts/")
    assert kernels.ask(b, "import os, json\nprint(json.dumps(sorted(os.listdir('/dev/pts'))))") == before


def test_sysv_shared_memory_of_one_kernel_is_invisible_to_the_other(kernels, pair):
    (_, a), (_, b) = pair
    key = secrets.randbelow(1 << 30) + 1
    shmget = f"import ctypes, json\nlibc = ctypes.CDLL(None)\nprint(json.dumps(libc.shmget({key}, 4096, FLAGS)))"
    assert kernels.ask(a, shmget.replace("FLAGS", "0o1600")) >= 0  # IPC_CREAT | 0600
    assert kernels.ask(a, shmget.replace("FLAGS", "0")) >= 0
    assert kernels.ask(b, shmget.replace("FLAGS", "0")) == -1


def test_an_abstract_unix_socket_of_one_kernel_is_unreachable_from_the_other(kernels, pair):
    (_, a), (_, b) = pair
    address = f"\0robocourse-test-{secrets.token_hex(8)}"
    connect = (
        "import json, socket\n"
        "probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)\n"
        "probe.settimeout(3)\n"
        "try:\n"
        f"    probe.connect({address!r}); reached = 'connected'\n"
        "except OSError as error:\n"
        "    reached = type(error).__name__\n"
        "probe.close()\n"
        "print(json.dumps(reached))"
    )
    kernels.ask(
        a,
        "import socket\nlistener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)\n"
        f"listener.bind({address!r})\nlistener.listen(4)\nprint('[]')",
    )
    assert kernels.ask(a, connect) == "connected"  # the probe itself works
    assert kernels.ask(b, connect) == "ConnectionRefusedError"


def test_a_tcp_listener_of_one_kernel_is_unreachable_from_the_other(kernels, pair):
    (_, a), (_, b) = pair
    port = kernels.ask(
        a,
        "import json, socket\nserver = socket.create_server(('127.0.0.1', 0))\n"
        "print(json.dumps(server.getsockname()[1]))",
    )
    connect = (
        "import json, socket\n"
        "try:\n"
        f"    socket.create_connection(('127.0.0.1', {port}), timeout=3).close()\n"
        "    reached = 'connected'\n"
        "except OSError as error:\n"
        "    reached = type(error).__name__\n"
        "print(json.dumps(reached))"
    )
    assert kernels.ask(a, connect) == "connected"
    assert kernels.ask(b, connect) == "ConnectionRefusedError"
    # Its own loopback: the same port is free to bind there.
    assert (
        kernels.ask(
            b,
            "import json, socket\n"
            f"server = socket.create_server(('127.0.0.1', {port}))\n"
            "print(json.dumps(server.getsockname()[1]))",
        )
        == port
    )


def test_no_kernel_holds_another_kernels_connection_key(kernels, pair):
    """Both were forked from one zygote that handled both requests: neither memory holds
    the other's HMAC key (searched by hash, so the search itself does not plant it)."""
    (box_a, a), (box_b, b) = pair
    names = {hashlib.sha256(box.client.session.key).hexdigest(): name for box, name in ((box_a, "a"), (box_b, "b"))}
    scan = textwrap.dedent(f"""
        import ctypes, hashlib, json, re
        names = {names!r}
        found = set()
        for line in open('/proc/self/maps'):
            parts = line.split()
            if 'rw' not in parts[1] or (len(parts) > 5 and parts[5].startswith('[v')):
                continue
            low, high = (int(x, 16) for x in parts[0].split('-'))
            for match in re.finditer(rb'[0-9a-f]{{64}}', ctypes.string_at(low, high - low)):
                found.add(names.get(hashlib.sha256(match.group()).hexdigest()))
        print(json.dumps(sorted(name for name in found if name)))
    """)
    assert kernels.ask(a, scan, 60) == ["a"]
    assert kernels.ask(b, scan, 60) == ["b"]


def test_numpy_and_random_streams_differ_between_forked_kernels(kernels, pair):
    (_, a), (_, b) = pair
    draw = "import json, random, numpy\nprint(json.dumps([numpy.random.random(4).tolist(), random.random()]))"
    numbers_a, numbers_b = kernels.ask(a, draw), kernels.ask(b, draw)
    assert numbers_a[0] != numbers_b[0]
    assert numbers_a[1] != numbers_b[1]


# ---------------------------------------------------------------- killing


def test_kill_now_takes_everything_the_kernel_started_along(kernels):
    marker = f"robocourse-forktest-{secrets.token_hex(6)}"
    try:
        box, client = kernels.start()
        kernels.ask(client, start_sleepers(marker))
        assert len(wait_for(lambda: len(marked_pids(marker)) >= 2 and marked_pids(marker))) >= 2
        box.kill_now()
        assert wait_for(lambda: not marked_pids(marker)), marked_pids(marker)
        assert wait_for(lambda: not box.is_alive())
    finally:
        kill_marked(marker)


def inner_zygote_pid(zygote) -> int:
    """Host pid of the zygote itself, the child of bwrap's monitor (zygote.process)."""
    with open(f"/proc/{zygote.process.pid}/task/{zygote.process.pid}/children") as handle:
        return int(handle.read().split()[0])


@pytest.mark.parametrize("victim", ["monitor", "zygote"])
def test_a_dying_zygote_takes_its_kernels_along(kernels, victim):
    """Whether bwrap's monitor is killed (the grader stopping its zygote) or the zygote itself
    dies by SIGKILL with the grader alive (no parent-death signal involved: it is its
    namespace's init, bwrap --as-pid-1), every kernel and all they started end."""
    from robocourse.grader.kernels.forkserver import Zygote

    marker = f"robocourse-forktest-{secrets.token_hex(6)}"
    zygote = Zygote()
    try:
        box, client = kernels.start(zygote=zygote)
        kernels.ask(client, start_sleepers(marker))
        assert wait_for(lambda: len(marked_pids(marker)) >= 2)
        inner = inner_zygote_pid(zygote)
        below = descendants(inner) | {identity(inner)}  # the zygote, its kernel, the sleepers
        assert len(below) >= 4, below
        os.kill(zygote.process.pid if victim == "monitor" else inner, signal.SIGKILL)
        assert wait_for(lambda: not still_alive(below)), still_alive(below)
        assert not marked_pids(marker)
        assert wait_for(lambda: not box.is_alive())
        zygote.process.wait(timeout=10)
    finally:
        zygote.close()
        kill_marked(marker)


GRADER = textwrap.dedent("""
    import asyncio, sys, threading
    from robocourse.grader.kernels.forkserver import ForkedKernelSandbox
    from robocourse.grader.kernels.sandbox import Limits

    async def main():
        box = ForkedKernelSandbox(Limits(memory_bytes=1536 << 20, processes=40))
        _, client = await asyncio.wait_for(box.ready(), 60)
        reply = await client.execute_interactive(sys.argv[1], timeout=20,
                                                 output_hook=lambda msg: None)
        print(reply["content"]["status"], flush=True)
        await asyncio.sleep(60)

    if sys.argv[2] == "main":
        asyncio.run(main())
    else:  # a zygote started off the main thread has no bwrap --die-with-parent
        runner = threading.Thread(target=asyncio.run, args=(main(),), daemon=True)
        runner.start()
        runner.join(90)
""")


@pytest.mark.parametrize("thread", ["main", "other"])
def test_a_killed_grader_leaves_no_zygote_and_no_kernel_behind(thread):
    marker = f"robocourse-forktest-{secrets.token_hex(6)}"
    with tempfile.TemporaryFile() as errors:
        grader = subprocess.Popen(
            [sys.executable, "-c", GRADER, start_sleepers(marker), thread],
            stdout=subprocess.PIPE,
            stderr=errors,
            stdin=subprocess.DEVNULL,
        )
        try:
            ready, _, _ = select.select([grader.stdout], [], [], 60)
            line = grader.stdout.readline().decode().strip() if ready else ""
            errors.seek(0)
            assert line == "ok", errors.read().decode()[-2000:]
            assert wait_for(lambda: len([pid for pid in marked_pids(marker) if pid != grader.pid]) >= 2)
            below = descendants(grader.pid)  # bwrap, its init, the zygote, kernel, sleepers
            assert len(below) >= 5, below
            grader.kill()
            grader.wait(timeout=10)
            assert wait_for(lambda: not still_alive(below)), still_alive(below)
            assert not marked_pids(marker)
        finally:
            if grader.poll() is None:
                grader.kill()
                grader.wait(timeout=10)
            grader.stdout.close()
            kill_marked(marker)


# ---------------------------------------------------------------- refusals


def spawn_and_wait(zygote, log_path, **request):
    """Spawn through Zygote.spawn; waits (10 s at most) for the child's end, returns its log."""
    from robocourse.grader.kernels.sandbox import Limits

    ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    monitor = {"cpu_budget": 10, "memory_total_bytes": Limits().memory_bytes}
    with open(log_path, "wb") as log, ours, theirs:
        pidfd = zygote.spawn(log_fd=log.fileno(), channel_fd=theirs.fileno(), monitor=monitor, **request)
    try:
        exited, _, _ = select.select([pidfd], [], [], 10)
    finally:
        os.close(pidfd)
    assert exited, "the child the zygote forked is still running"
    return log_path.read_text()


@pytest.mark.parametrize("uid", [0, -1, 1000, 99_999, 2**31])
def test_zygote_refuses_a_privileged_or_out_of_range_uid(zygote, tmp_path, uid):
    log = spawn_and_wait(zygote, tmp_path / "kernel.log", uid=uid, limits=LIMITS, connection=CONNECTION)
    assert "sandbox setup failed" in log and f"refusing uid {uid}" in log, log
    assert zygote._request({"op": "ping"})[0]["ok"]


@pytest.mark.parametrize(
    "message, descriptors, error",
    [
        ({"op": "spawn"}, 0, "exactly two descriptors"),
        ({"op": "spawn"}, 1, "exactly two descriptors"),
        ({"op": "spawn"}, 3, "exactly two descriptors"),
        ({"op": "exec", "argv": ["/bin/sh"]}, 0, "unknown request 'exec'"),
        ({}, 0, "unknown request None"),
        (["spawn"], 1, "AttributeError"),
    ],
)
def test_zygote_refuses_a_malformed_request_and_serves_on(zygote, message, descriptors, error):
    from robocourse.grader.kernels.forkserver import ZygoteError

    fds = [os.open("/dev/null", os.O_WRONLY) for _ in range(descriptors)]
    try:
        with pytest.raises(ZygoteError, match=error):
            zygote._request(message, fds)
    finally:
        for fd in fds:
            os.close(fd)
    assert zygote.alive() and zygote._request({"op": "ping"})[0]["ok"]


def test_a_spawn_request_missing_its_fields_forks_no_kernel(zygote, tmp_path):
    with open(tmp_path / "kernel.log", "wb") as log, socket.socket() as channel:
        _, fds = zygote._request({"op": "spawn", "uid": 300_000}, [log.fileno(), channel.fileno()])
    assert len(fds) == 1
    try:
        assert select.select([fds[0]], [], [], 10)[0]
    finally:
        os.close(fds[0])
    assert "sandbox setup failed" in (tmp_path / "kernel.log").read_text()


def test_zygote_still_forks_a_working_kernel_after_refusals(kernels, zygote, tmp_path):
    from robocourse.grader.kernels.forkserver import ZygoteError

    with pytest.raises(ZygoteError):
        zygote._request({"op": "spawn"})
    spawn_and_wait(zygote, tmp_path / "kernel.log", uid=0, limits=LIMITS, connection=CONNECTION)
    _, client = kernels.start()
    # ... and SIGCHLD, blocked in the zygote around each fork, is not blocked in the kernel.
    assert kernels.ask(
        client,
        "import os, json, signal\n"
        "print(json.dumps([6 * 7, os.getuid() >= 200_000,"
        " sorted(signal.pthread_sigmask(signal.SIG_BLOCK, []))]))",
    ) == [42, True, []]


# ---------------------------------------------------------------- failed set-up


@pytest.mark.parametrize("kind", ["bwrap", "fork"])
@pytest.mark.parametrize(
    "overrides, uid, reason",
    [
        # 2**64 wraps to size=0 in the kernel's parser, which tmpfs takes as "no limit"
        ({"disk_bytes": 2**64}, None, "refusing disk size"),
        ({"disk_bytes": 10**30}, None, "refusing disk size"),
        ({"memory_bytes": 2**64}, None, "too large"),
        ({}, 1000, "refusing uid 1000"),
    ],
    ids=["disk-2**64", "disk-10**30", "memory-2**64", "uid-1000"],
)
def test_a_kernel_whose_setup_fails_runs_no_cell(zygote, kind, overrides, uid, reason):
    from robocourse.grader.kernels.execute import execute_notebook_async
    from robocourse.grader.kernels.forkserver import ForkedKernelSandbox
    from robocourse.grader.kernels.sandbox import KernelSandbox

    if kind == "bwrap" and uid is not None:
        pytest.skip("the bwrap path draws its own uid and does not check one set by hand")
    limits = Limits(**dict(LIMITS.to_dict(), startup_timeout_s=20, **overrides))
    sandbox = ForkedKernelSandbox(limits, zygote=zygote) if kind == "fork" else KernelSandbox(limits)
    if uid is not None:
        sandbox.uid = uid
    nb = new_notebook()
    nb.cells = [new_code_cell("x = 1")]
    started = time.monotonic()
    result = asyncio.run(execute_notebook_async(nb, [{"name": "x"}], limits, sandbox=sandbox))
    assert result.status == "sandbox-error", (result.status, result.reason, result.log)
    assert result.cells == [] and result.answers["x"]["error"] == "missing"
    if kind == "fork":
        assert "sandbox setup failed" in result.log and reason in result.log, result.log
        assert time.monotonic() - started < 10  # found dead at once, not at the start-up timeout


def test_an_interpreter_under_tmp_stays_visible_below_the_kernels_own_tmp(kernels, tmp_path):
    """A venv in /tmp (as CI makes one) is bound into the sandbox; each kernel's fresh /tmp
    must not hide it: a module imported from it after the fork still imports, read-only."""
    import sysconfig

    from robocourse.grader.kernels.forkserver import Zygote

    venv = Path(tempfile.mkdtemp(prefix="robocourse-tmpvenv-", dir="/tmp")) / "venv"
    try:
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=60)
        python = venv / "bin" / "python"
        site = Path(
            subprocess.run(
                [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                check=True,
                capture_output=True,
                text=True,
                timeout=30,
            ).stdout.strip()
        )
        (site / "grader_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
        (site / "only_in_tmp_venv.py").write_text("WHERE = __file__\n")
        zygote = Zygote(python=str(python))
        try:
            _, client = kernels.start(zygote=zygote)
            seen = kernels.ask(
                client,
                "import json, os, only_in_tmp_venv as m\nprint(json.dumps([m.WHERE, os.access(m.WHERE, os.W_OK)]))",
            )
            assert seen == [str(site / "only_in_tmp_venv.py"), False]
        finally:
            zygote.close()
    finally:
        shutil.rmtree(venv.parent, ignore_errors=True)


def test_a_zygote_that_does_not_answer_in_time_is_retired_and_replaced(monkeypatch):
    """A reply that comes late would answer the next request (a pidfd for the wrong kernel):
    the zygote is stopped instead, and the process's next kernel comes from a new one."""
    from robocourse.grader.kernels import forkserver

    monkeypatch.setattr(forkserver, "_zygotes", {})
    first = forkserver.shared_zygote()
    try:
        first.wait_ready()
        os.kill(inner_zygote_pid(first), signal.SIGSTOP)  # hung, as far as the grader can tell
        with pytest.raises(forkserver.ZygoteError, match="did not answer"):
            first._request({"op": "ping"}, timeout=0.5)
        assert not first.alive()
        with pytest.raises(forkserver.ZygoteError, match="stopped"):
            first._request({"op": "ping"})
        second = forkserver.shared_zygote()
        assert second is not first
        second.wait_ready()
        assert second.alive()
    finally:
        forkserver.close_zygotes()
        first.close()


# ---------------------------------------------------------------- one zygote for a run's workers


def test_a_worker_channel_forks_kernels_from_the_same_zygote_and_may_close(kernels, zygote):
    """A pool worker reaches the run's zygote over a channel of its own (attach_channel): its
    kernels are as isolated as any (another uid, no descriptor of any zygote channel), and
    when the worker goes, the zygote serves on for the others."""
    from robocourse.grader.kernels.forkserver import AttachedZygote

    worker = AttachedZygote(zygote.attach_channel())
    try:
        assert worker.alive()
        _, mine = kernels.start()
        _, theirs = kernels.start(zygote=worker)
        probe = (
            "import os, socket, json\n"
            "kinds = []\n"
            "for name in os.listdir('/proc/self/fd'):\n"
            "    try:\n"
            "        s = socket.socket(fileno=os.dup(int(name)))\n"
            "    except OSError:\n"
            "        continue\n"
            "    kinds.append(s.type == socket.SOCK_SEQPACKET)\n"
            "    s.close()\n"
            "print(json.dumps([os.getuid(), any(kinds)]))"
        )
        uid_mine, seqpacket_mine = kernels.ask(mine, probe)
        uid_theirs, seqpacket_theirs = kernels.ask(theirs, probe)
        assert uid_mine != uid_theirs
        assert not seqpacket_mine and not seqpacket_theirs  # no zygote or monitor channel
    finally:
        worker.close()
    assert not worker.alive()
    assert zygote.alive() and zygote._request({"op": "ping"})[0]["ok"]
    _, client = kernels.start()
    assert kernels.ask(client, "print(6 * 7)") == 42


@pytest.mark.parametrize("kind, error", [("stream", "SOCK_SEQPACKET"), ("none", "exactly one descriptor")])
def test_zygote_refuses_an_attach_without_a_seqpacket_channel(zygote, kind, error):
    from robocourse.grader.kernels.forkserver import ZygoteError

    other = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM) if kind == "stream" else ()
    try:
        with pytest.raises(ZygoteError, match=error):
            zygote._request({"op": "attach"}, [other[0].fileno()] if other else [])
    finally:
        for end in other:
            end.close()
    assert zygote.alive() and zygote._request({"op": "ping"})[0]["ok"]


def test_a_worker_channel_reads_as_stopped_once_the_zygote_is_gone():
    from robocourse.grader.kernels.forkserver import AttachedZygote, Zygote, ZygoteError

    owner = Zygote()
    worker = AttachedZygote(owner.attach_channel())
    try:
        worker.wait_ready()
        owner.close()
        assert select.select([worker._channel], [], [], 10)[0]
        assert not worker.alive()
        with pytest.raises(ZygoteError, match="stopped"):
            worker._request({"op": "ping"})
    finally:
        worker.close()
        owner.close()


def test_the_kernel_module_list_is_cached_and_junk_in_the_cache_is_ignored(tmp_path, monkeypatch):
    """The list of modules a kernel imports is cached per interpreter and library set; a cache
    that holds anything but module names is not passed to the zygote."""
    from robocourse.grader.kernels import forkserver

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = forkserver._modules_cache(sys.executable)
    assert path is not None and path.is_relative_to(tmp_path)
    assert forkserver._modules_cache("/usr/bin/python3-not-this-one") is None
    owner = forkserver.Zygote()
    try:
        owner.wait_ready()
        cached = json.loads(path.read_text())
        assert "ipykernel.kernelapp" in sys.modules or cached
        assert all(isinstance(name, str) for name in cached)
    finally:
        owner.close()
    path.write_text(json.dumps(["json", "os; import evil", "../x", 3, "ipykernel.iostream"]))
    assert forkserver._read_modules_cache(path) == ["json", "ipykernel.iostream"]
    path.write_text("{not json")
    assert forkserver._read_modules_cache(path) == []
    again = forkserver.Zygote()  # with a cache it imports the list instead of probing
    try:
        again.wait_ready()
        assert again._request({"op": "ping"})[0]["ok"]
    finally:
        again.close()


def test_writing_a_module_list_keeps_only_the_newest_few_of_other_keys(tmp_path):
    """Each venv, install or zygote version writes a list of its own: writing one prunes the
    oldest lists of other keys, so the cache folder does not grow without end."""
    from robocourse.grader.kernels import forkserver

    kept = forkserver.MODULES_CACHES_KEPT
    for age in range(kept + 5):
        old = tmp_path / f"kernel-modules-old{age:02d}.json"
        old.write_text("[]")
        os.utime(old, (1_000_000 - age, 1_000_000 - age))  # old00 is the newest of them
    unrelated = tmp_path / "something-else.json"
    unrelated.write_text("{}")
    fresh = tmp_path / "kernel-modules-fresh.json"
    forkserver._write_modules_cache(fresh, ["json"])
    assert forkserver._read_modules_cache(fresh) == ["json"]
    left = sorted(p.name for p in tmp_path.glob("kernel-modules-old*.json"))
    assert left == [f"kernel-modules-old{age:02d}.json" for age in range(kept)]
    assert unrelated.exists()


def test_a_worker_channel_with_a_reply_waiting_still_reads_as_alive():
    """Another thread's reply waiting on the channel is not a hang-up: the worker's other
    kernels must not drop the channel (and fail to start) while one request is answered."""
    from robocourse.grader.kernels.forkserver import AttachedZygote

    ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    worker = AttachedZygote(ours)
    try:
        theirs.send(json.dumps({"ok": True, "preloaded": []}).encode())  # a reply not yet read
        assert worker.alive()
        assert worker._request({"op": "ping"})[0]["ok"]
        theirs.close()
        assert not worker.alive()
    finally:
        worker.close()


def test_forked_kernels_start_with_the_answer_encoder_compiled(kernels, zygote):
    """The zygote compiles the grader's encoder once, under the name the grader derives from
    its source; every kernel it forks finds it in sys.modules, and the sandbox says so."""
    from robocourse.wire import wire_module_name

    assert zygote.wire == wire_module_name()
    box, client = kernels.start()
    assert box.wire_preloaded
    found = kernels.ask(
        client, f"import json, sys\nprint(json.dumps(callable(sys.modules[{wire_module_name()!r}].main)))"
    )
    assert found is True


@pytest.mark.slow
def test_a_notebook_that_removes_the_preloaded_encoder_is_still_read():
    """Code that drops the encoder's module from sys.modules costs nothing: the grader sends
    the encoder's source and reads the answers as from any other kernel."""
    from robocourse.grader.kernels.execute import execute_notebook
    from robocourse.wire import decode_value

    drop = (
        "import sys\n"
        "for _name in [n for n in sys.modules if n.startswith('robocourse_wire_')]:\n"
        "    del sys.modules[_name]"
    )
    nb = new_notebook()
    nb.cells = [
        new_code_cell(drop),
        new_code_cell("R = [[1.0, 0.5]]", metadata={"robocourse": {"answer": "R"}}),
        new_code_cell(drop),
    ]
    result = execute_notebook(nb, [{"name": "R", "encoding": {"type": "numeric"}}], LIMITS)
    assert result.status == "graded", result.reason
    assert decode_value(result.answers["R"]["value"]) == [[1.0, 0.5]]


def test_forked_kernels_have_no_debugger_but_may_import_debugpy(kernels):
    """A grading kernel has no debugger (nor ipykernel's kernel object, nor debugpy imported
    for it); a student's own `import debugpy` still works where it is installed."""
    _, client = kernels.start()
    found = kernels.ask(
        client,
        "import json, importlib.util, sys\n"
        "state = ['debugpy' in sys.modules, hasattr(get_ipython().kernel, 'debugger'),\n"
        "         'ipykernel.kernelapp' in sys.modules]\n"
        "if importlib.util.find_spec('debugpy') is not None:\n"
        "    import debugpy\n"
        "    state.append(bool(debugpy.__version__))\n"
        "print(json.dumps(state))",
    )
    assert found[:3] == [False, False, False]
    assert found[3:] in ([], [True])
