"""The kernel zygote: a pre-imported interpreter that forks one fresh, isolated kernel per request.

This file runs *inside* an outer bubblewrap sandbox (see ``forkserver.py``), as
``python -c <this source>``: it imports only the standard library at module level, so
it never needs robocourse to be importable inside the sandbox. It imports ipykernel,
IPython and numpy once, then serves requests on a Unix socket (fd 3): for each one it
forks a child that is isolated from the zygote and from every other child before any
student code runs:

- its own pid namespace (it is pid 1 there: when it dies, everything it started dies),
  mount, network (loopback only), IPC and UTS namespaces;
- fresh size-capped tmpfs mounts on the working directory, /tmp, /dev/shm and the
  socket directory, a read-only one holding its connection file, its own /dev/pts and /proc;
  the rest of the filesystem is the outer sandbox's read-only view;
- resource limits (address space, processes, file size, open files, CPU, no core);
- a scrubbed environment, a fresh random uid and gid, no supplementary groups, no
  capabilities (bounding and ambient sets cleared), no_new_privs, and SIGKILL when the
  zygote dies;
- every descriptor of the zygote closed; stdout and stderr go to the log file the
  grader passed with the request.

Only then does the child start ``IPKernelApp`` on IPC sockets in its socket directory.
A failure at any step ends the child with exit code 70 before the kernel starts: it
never runs a kernel half-isolated. The zygote itself runs only this file; it never
executes student code, and a kernel never serves two submissions.

Protocol (SOCK_SEQPACKET, one JSON object per message):
  request  {"op": "spawn", "uid": int, "limits": {...}, "connection": {...}, "env": {...},
            "keep": [read-only directories of the interpreter]}
           with the log file's descriptor attached (SCM_RIGHTS)
  reply    {"ok": true} with a pidfd of the kernel attached, or {"ok": false, "error": str}
  request  {"op": "ping"} -> {"ok": true, "preloaded": [...], "modules": int}
"""

import array
import ctypes
import json
import os
import resource
import signal
import socket
import sys

CLONE_NEWNS = 0x00020000
CLONE_NEWUTS = 0x04000000
CLONE_NEWIPC = 0x08000000
CLONE_NEWPID = 0x20000000
CLONE_NEWNET = 0x40000000
MS_RDONLY, MS_NOSUID, MS_NODEV, MS_NOEXEC, MS_REMOUNT = 1, 2, 4, 8, 32
MS_BIND, MS_REC, MS_PRIVATE = 0x1000, 0x4000, 1 << 18
PR_SET_PDEATHSIG, PR_SET_NO_NEW_PRIVS, PR_CAPBSET_DROP = 1, 38, 24
PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL = 47, 4
SIOCSIFFLAGS, IFF_UP, IFF_LOOPBACK, IFF_RUNNING = 0x8914, 0x1, 0x8, 0x40
SETUP_FAILED = 70

SANDBOX_HOME = "/home/student"
SOCKET_DIR = "/run/kernel"
CONNECTION_DIR = "/run/connection"
CONNECTION_FILE = CONNECTION_DIR + "/kernel.json"
MESSAGE_BYTES = 1 << 20

_libc = ctypes.CDLL(None, use_errno=True)


def _check(result, what):
    if result != 0:
        error = ctypes.get_errno()
        raise OSError(error, f"{what}: {os.strerror(error)}")


def _mount(source, target, fstype, flags=0, data=None):
    _check(_libc.mount(source and source.encode(), target.encode(), fstype and fstype.encode(),
                       ctypes.c_ulong(flags), data and data.encode()), f"mount {target}")


def _loopback_up():
    import fcntl
    import struct

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        fcntl.ioctl(probe, SIOCSIFFLAGS,
                    struct.pack("16sH14x", b"lo", IFF_UP | IFF_LOOPBACK | IFF_RUNNING))


def _last_capability():
    try:
        with open("/proc/sys/kernel/cap_last_cap") as handle:
            return int(handle.read())
    except OSError:
        return 63


LAST_CAP = _last_capability()


def _clear_capabilities():
    header = (ctypes.c_uint32 * 2)(0x20080522, 0)  # _LINUX_CAPABILITY_VERSION_3, this thread
    data = (ctypes.c_uint32 * 6)()  # effective, permitted, inheritable (x2): all empty
    _check(_libc.capset(header, data), "capset")


def _make_parents(path):
    """Create path's missing directories, root's and traversable (0755) whatever the umask."""
    current = ""
    for part in path.strip("/").split("/"):
        current += "/" + part
        if not os.path.isdir(current):
            os.mkdir(current)
            os.chmod(current, 0o755)


def _isolate(request, log_fd):
    """Everything between fork and the kernel: runs as root in the child; raises on failure."""
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # the zygote's reaper is not the kernel's
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGCHLD])  # blocked around the fork
    limits, uid = request["limits"], int(request["uid"])
    if not 100_000 <= uid < 2**31:
        raise ValueError(f"refusing uid {uid}")
    size = int(limits["disk_bytes"])
    # The kernel reads size= modulo 2**64, and tmpfs takes a size that wraps to 0 as
    # "unlimited": refuse what bwrap's --size refuses (0 or above SIZE_MAX / 2).
    if not 0 < size < 2**63:
        raise ValueError(f"refusing disk size {size} bytes")
    _check(_libc.unshare(CLONE_NEWNS | CLONE_NEWNET | CLONE_NEWIPC | CLONE_NEWUTS), "unshare")
    _mount(None, "/", None, MS_REC | MS_PRIVATE)
    private = ("/tmp", "/dev/shm", SANDBOX_HOME)
    # The interpreter's read-only directories that lie under a private mount (a CI venv in
    # /tmp): held open now, bound again on top of the fresh tmpfs that would hide them.
    held = [(path, os.open(path, os.O_PATH | os.O_DIRECTORY | os.O_CLOEXEC))
            for path in request.get("keep", ())
            if any(path.startswith(target + "/") for target in private)]
    for target in private:
        _mount("tmpfs", target, "tmpfs", MS_NOSUID | MS_NODEV, f"mode=1777,size={size}")
    for path, descriptor in held:
        _make_parents(path)
        _mount(f"/proc/self/fd/{descriptor}", path, None, MS_BIND | MS_REC)
        _mount(None, path, None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV)
        os.close(descriptor)
    # A devpts instance of its own (/dev/ptmx links to pts/ptmx): the zygote's is shared by
    # every kernel, which would see (and count) the others' terminals, as bwrap's never do.
    _mount("devpts", "/dev/pts", "devpts", MS_NOSUID | MS_NOEXEC,
           "newinstance,ptmxmode=0666,mode=620")
    _mount("tmpfs", SOCKET_DIR, "tmpfs", MS_NOSUID | MS_NODEV | MS_NOEXEC,
           f"mode=1777,size={1 << 20}")
    # The connection file, on a tmpfs of its own made read-only before the kernel starts.
    _mount("tmpfs", CONNECTION_DIR, "tmpfs", MS_NOSUID | MS_NODEV | MS_NOEXEC,
           "mode=0755,size=65536")
    connection = dict(request["connection"], ip=SOCKET_DIR + "/ipc", transport="ipc")
    with open(CONNECTION_FILE, "w") as handle:
        json.dump(connection, handle)
    os.chmod(CONNECTION_FILE, 0o444)
    _mount(None, CONNECTION_DIR, None, MS_REMOUNT | MS_RDONLY | MS_NOSUID | MS_NODEV | MS_NOEXEC)
    _mount("proc", "/proc", "proc", MS_NOSUID | MS_NODEV | MS_NOEXEC)
    socket.sethostname("sandbox")
    _loopback_up()

    os.dup2(log_fd, 1)
    os.dup2(log_fd, 2)
    os.closerange(3, 1 << 16)
    devnull = os.open("/dev/null", os.O_RDONLY)
    os.dup2(devnull, 0)
    if devnull != 0:
        os.close(devnull)

    cpu = int(limits["cpu_seconds"])
    for kind, value in ((resource.RLIMIT_AS, limits["memory_bytes"]),
                        (resource.RLIMIT_NPROC, limits["processes"]),
                        (resource.RLIMIT_FSIZE, limits["file_size_bytes"]),
                        (resource.RLIMIT_NOFILE, limits["open_files"]),
                        (resource.RLIMIT_CPU, cpu), (resource.RLIMIT_CORE, 0)):
        resource.setrlimit(kind, (int(value), int(value)))

    os.environ.clear()
    os.environ.update({str(k): str(v) for k, v in request["env"].items()})
    os.chdir(SANDBOX_HOME)

    _check(_libc.prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0), "clear ambient caps")
    for cap in range(LAST_CAP + 1):
        _check(_libc.prctl(PR_CAPBSET_DROP, cap, 0, 0, 0), f"drop capability {cap}")
    _check(_libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), "no_new_privs")
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)  # clears the permitted and effective capability sets
    _clear_capabilities()  # the inheritable set survives setresuid; empty it as well
    _check(_libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0), "parent-death signal")
    # setresuid without an exec leaves the process non-dumpable: its /proc entries stay root's
    # (no ptrace, no /proc/<pid>/mem or environ, even by its own children). Stricter than a
    # started kernel, and kept so: nothing a notebook needs lives there.
    if os.getuid() != uid or os.geteuid() != uid or os.getgid() != uid or os.getgroups():
        raise RuntimeError("the uid did not change")
    with open("/proc/self/status") as handle:
        status = handle.read()
    for line in status.splitlines():
        if line.startswith(("CapInh:", "CapPrm:", "CapEff:", "CapBnd:", "CapAmb:")) and int(line.split()[1], 16):
            raise RuntimeError(f"capabilities left: {line}")
        if line.startswith("NoNewPrivs:") and line.split()[1] != "1":
            raise RuntimeError("no_new_privs is not set")


def _run_kernel():
    """Start IPKernelApp exactly as ``python -m ipykernel_launcher -f ...`` would."""
    if "numpy" in sys.modules:  # a fresh random stream per kernel, as a new process would have
        sys.modules["numpy"].random.seed()
    sys.argv = ["ipykernel_launcher", "-f", CONNECTION_FILE,
                "--HistoryManager.enabled=False"]
    from ipykernel.kernelapp import IPKernelApp

    IPKernelApp.launch_instance()


def _child(request, log_fd):
    try:
        _isolate(request, log_fd)
    except BaseException as error:  # noqa: BLE001 - never run a kernel half-isolated
        import traceback

        where = traceback.extract_tb(error.__traceback__)[-1]
        message = (f"robocourse zygote: sandbox setup failed at line {where.lineno} "
                   f"({where.line}): {error}\n").encode()
        for fd in (log_fd, 2):  # the log, before or after it became stderr
            try:
                os.write(fd, message)
                break
            except OSError:
                continue
        os._exit(SETUP_FAILED)
    code = 0
    try:
        _run_kernel()
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else 1
    except BaseException:  # noqa: BLE001 - into the kernel's log, as an exec'd kernel would print it
        import traceback

        traceback.print_exc()
        code = 1
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


def _spawn(request, log_fd, own_pid_ns):
    _check(_libc.unshare(CLONE_NEWPID), "unshare pid")
    # No reaping until the pidfd is open: a child that fails its setup at once would be
    # reaped first (pidfd_open then fails), and its freed pid could name another process.
    signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGCHLD])
    try:
        try:
            pid = os.fork()
        except BaseException:
            _check(_libc.setns(own_pid_ns, CLONE_NEWPID), "setns pid")
            raise
        if pid == 0:
            _child(request, log_fd)  # never returns; the child unblocks SIGCHLD in _isolate
        _check(_libc.setns(own_pid_ns, CLONE_NEWPID), "setns pid")
        return os.pidfd_open(pid)
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGCHLD])


def _reap(*_):
    while True:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            return


def _preload(names):
    loaded = []
    for name in names:  # (a name already imported costs nothing)
        try:
            __import__(name)
            loaded.append(name)
        except Exception:  # noqa: BLE001 - a missing optional library is imported later, if asked
            pass
    return loaded


def _modules_of_a_kernel():
    """The modules a kernel imports while it initialises, found by initialising one in a child.

    The child runs only this file (no student code), on sockets in the zygote's own /tmp,
    and exits before serving: its list of modules lets the zygote import them all once.
    """
    reader, writer = os.pipe()
    pid = os.fork()
    if pid == 0:
        try:
            os.close(reader)
            os.dup2(os.open("/dev/null", os.O_WRONLY), 1)
            os.dup2(1, 2)
            os.makedirs("/tmp/probe", exist_ok=True)
            with open("/tmp/probe/kernel.json", "w") as handle:
                json.dump(dict(shell_port=1, iopub_port=2, stdin_port=3, control_port=4,
                               hb_port=5, ip="/tmp/probe/ipc", transport="ipc", key="probe",
                               signature_scheme="hmac-sha256"), handle)
            from ipykernel.kernelapp import IPKernelApp

            IPKernelApp.instance().initialize(["-f", "/tmp/probe/kernel.json",
                                               "--HistoryManager.enabled=False"])
            os.write(writer, "\n".join(list(sys.modules)).encode())
        finally:
            os._exit(0)
    os.close(writer)
    chunks = []
    while True:
        chunk = os.read(reader, 1 << 16)
        if not chunk:
            break
        chunks.append(chunk)
    os.close(reader)
    os.waitpid(pid, 0)
    return [name for name in b"".join(chunks).decode().split("\n")
            if name and name not in sys.modules and not name.startswith("__")]


def serve(channel, preload):
    import threading

    _preload(["ipykernel.kernelapp", "ipykernel.ipkernel", "IPython.core.interactiveshell"])
    preload = _preload(preload)
    _preload(_modules_of_a_kernel())
    if threading.active_count() != 1:  # forking a threaded process would be unsafe
        raise RuntimeError(f"the zygote has {threading.active_count()} threads after its imports")
    own_pid_ns = os.open("/proc/self/ns/pid", os.O_RDONLY | os.O_CLOEXEC)
    signal.signal(signal.SIGCHLD, _reap)
    while True:
        try:
            data, fds, _, _ = socket.recv_fds(channel, MESSAGE_BYTES, 4)
        except InterruptedError:
            continue
        if not data:
            return
        reply, send = {"ok": True}, []
        try:
            request = json.loads(data)
            if request.get("op") == "ping":
                reply["preloaded"], reply["modules"] = list(preload), len(sys.modules)
            elif request.get("op") == "spawn":
                if len(fds) != 1:
                    raise ValueError("a spawn request carries exactly one log descriptor")
                send = [_spawn(request, fds[0], own_pid_ns)]
            else:
                raise ValueError(f"unknown request {request.get('op')!r}")
        except Exception as error:  # noqa: BLE001 - report, keep serving
            reply = {"ok": False, "error": f"{type(error).__name__}: {error}"[:500]}
        finally:
            for fd in fds:
                os.close(fd)
        socket.send_fds(channel, [json.dumps(reply).encode()], send)
        for fd in send:
            os.close(fd)


if __name__ == "__main__":
    _channel = socket.socket(fileno=int(sys.argv[1]))
    serve(_channel, [name for name in sys.argv[2].split(",") if name])
