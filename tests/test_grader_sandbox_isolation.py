"""What a kernel sees from inside the sandbox, for both ways of starting one (bwrap, and a fork
of the zygote): its own uid without capabilities or groups, its own pid namespace, no network,
a scrubbed environment with one BLAS thread, the limits set, nothing of the host writable."""

import asyncio
import os

import pytest
from nbformat.v4 import new_code_cell, new_notebook

from robocourse.grader.extract import decode_value
from robocourse.grader.kernels.execute import execute_notebook_async
from robocourse.grader.kernels.sandbox import KernelSandbox, Limits, sandbox_unavailable_reason

pytestmark = pytest.mark.skipif(
    sandbox_unavailable_reason() is not None, reason=f"no sandbox here: {sandbox_unavailable_reason()}"
)

SECRET = "do-not-leak-5e1d"

PROBE = r"""
import fcntl, os, resource, socket, struct, sys
uid, gid, pid, groups = os.getuid(), os.getgid(), os.getpid(), os.getgroups()
status = dict(line.split(":\t", 1) for line in open("/proc/self/status").read().splitlines()
              if ":\t" in line)
capabilities = [status[key].strip() for key in ("CapInh", "CapEff", "CapPrm", "CapBnd", "CapAmb")]
no_new_privs = status["NoNewPrivs"].strip()
pids = sorted(int(p) for p in os.listdir("/proc") if p.isdigit())
hostname = socket.gethostname()
interfaces = sorted(name for _, name in socket.if_nameindex())
with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:  # SIOCGIFFLAGS, IFF_UP
    lo_up = struct.unpack("16sH", fcntl.ioctl(probe, 0x8913, struct.pack("16sH14x", b"lo", 0))[:18])[1] & 1
environment = sorted(os.environ)
try:  # the environment the process was started with (a forked kernel may not read its own)
    initial = open("/proc/self/environ", "rb").read().decode("latin-1")
except OSError:
    initial = ""
secret_seen = int(SECRET_TEXT in repr(dict(os.environ)) or SECRET_TEXT in initial)
blas = os.environ.get("OPENBLAS_NUM_THREADS")
cwd = os.getcwd()
limits = [resource.getrlimit(r)[0] for r in (resource.RLIMIT_AS, resource.RLIMIT_NPROC,
                                             resource.RLIMIT_FSIZE, resource.RLIMIT_NOFILE,
                                             resource.RLIMIT_CPU, resource.RLIMIT_CORE)]
usr_writable = int(os.access("/usr", os.W_OK))

def write_error(path, mode="w"):
    try:
        open(path, mode).close()
        return "written"
    except OSError as error:
        return type(error).__name__

usr_write = write_error("/usr/lib/pwned")
connection_file = sys.argv[sys.argv.index("-f") + 1]
connection_write = [write_error(os.path.join(os.path.dirname(connection_file), "pwned")),
                    write_error(connection_file, "a")]
ip = get_ipython()
shell = [type(ip).__name__, ip.kernel.shell is ip, ip.displayhook.pub_socket is ip.kernel.iopub_socket,
         ip.display_pub.session is ip.kernel.session, type(ip.compile).__name__, ip.history_manager.enabled,
         ip.profile_dir.location == os.path.expanduser("~/.ipython/profile_default"),
         os.path.isdir(ip.profile_dir.location), ip.execution_count,
         [os.environ.get(name) for name in ("TERM", "CLICOLOR", "PAGER", "GIT_PAGER")]]
""".replace("SECRET_TEXT", repr(SECRET))

NAMES = [
    "uid",
    "gid",
    "pid",
    "groups",
    "capabilities",
    "no_new_privs",
    "pids",
    "hostname",
    "interfaces",
    "lo_up",
    "environment",
    "secret_seen",
    "blas",
    "cwd",
    "limits",
    "usr_writable",
    "usr_write",
    "connection_write",
    "shell",
]


@pytest.fixture(scope="module", params=["bwrap", "fork"])
def seen(request):
    from robocourse.grader.kernels.forkserver import ForkedKernelSandbox, Zygote

    nb = new_notebook()
    nb.cells = [new_code_cell(PROBE)]
    limits = Limits(
        memory_bytes=1536 * 1024**2, processes=40, file_size_bytes=4 * 1024**2, open_files=200, notebook_timeout_s=40
    )
    requests = [{"name": n, "encoding": {"type": "numeric"}} for n in NAMES]
    zygote = None
    os.environ["ROBOCOURSE_COURSE_SECRET"] = SECRET
    try:
        if request.param == "fork":
            zygote = Zygote()  # started while the secret is in the environment it inherits
            sandbox = ForkedKernelSandbox(limits, zygote=zygote)
        else:
            sandbox = KernelSandbox(limits)
        result = asyncio.run(execute_notebook_async(nb, requests, limits, sandbox=sandbox))
    finally:
        del os.environ["ROBOCOURSE_COURSE_SECRET"]
        if zygote is not None:
            zygote.close()
    assert result.status == "graded", (result.reason, result.log)
    assert result.sandboxed
    assert all("value" in entry for entry in result.answers.values()), (result.answers, result.log)
    values = {name: decode_value(entry["value"]) for name, entry in result.answers.items()}
    return values, limits, request.param


def test_kernel_runs_as_an_unprivileged_uid_without_capabilities(seen):
    values, _, _ = seen
    assert values["uid"] >= 200_000 and values["gid"] == values["uid"]
    assert values["groups"] == []
    assert values["capabilities"] == ["0000000000000000"] * 5
    assert values["no_new_privs"] == "1"


def test_kernel_has_its_own_pid_namespace_and_no_network(seen):
    values, _, _ = seen
    # The kernel's monitor is pid 1 beside the kernel, on both kernel starts.
    assert 1 in values["pids"] and set(values["pids"]) <= {1, values["pid"]}
    assert values["pids"] == [1, 2] and values["pid"] == 2
    assert values["hostname"] == "sandbox"
    assert values["interfaces"] == ["lo"] and values["lo_up"] == 1


def test_environment_is_scrubbed_with_one_blas_thread(seen):
    values, _, _ = seen
    assert values["blas"] == "1"
    assert values["secret_seen"] == 0
    assert not any("SECRET" in name or name.startswith("JPY_") for name in values["environment"])
    assert values["cwd"] == "/home/student"


def test_limits_are_set_and_the_system_is_read_only(seen):
    values, limits, _ = seen
    assert values["limits"] == [
        limits.memory_bytes,
        limits.processes,
        limits.file_size_bytes,
        limits.open_files,
        limits.effective_cpu_seconds,
        0,
    ]
    assert values["usr_writable"] == 0
    assert values["usr_write"] in ("OSError", "PermissionError")
    assert values["connection_write"] == ["OSError", "OSError"]


def test_the_ipython_shell_is_the_kernels_own_on_both_paths(seen):
    """The zygote builds the shell once and each forked kernel ties it to itself: from inside it
    reads as the shell a started kernel builds (bound to this kernel's sockets and session,
    ipykernel's compiler, no history, a profile in the kernel's home, ipykernel's variables)."""
    values, _, _ = seen
    assert values["shell"] == [
        "ZMQInteractiveShell",
        True,
        True,
        True,
        "XCachingCompiler",
        False,
        True,
        True,
        1,
        ["xterm-color", "1", "cat", "cat"],
    ]
