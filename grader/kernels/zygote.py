"""The kernel zygote: a pre-imported interpreter that forks one fresh, isolated kernel per request.

This file runs *inside* an outer bubblewrap sandbox (see ``forkserver.py``), as
``python -c <this source>``: it imports only the standard library at module level, so
it never needs robocourse to be importable inside the sandbox. It imports IPython,
ipykernel's shell, zmq and numpy once, then serves requests on a Unix socket (fd 3): for each one it
forks a child that is isolated from the zygote and from every other child before any
student code runs:

- its own pid namespace (its monitor is pid 1 there: when it dies, everything dies),
  mount, network (loopback only), IPC and UTS namespaces;
- fresh size-capped tmpfs mounts on the working directory, /tmp, /dev/shm and the
  socket directory, a read-only one holding its connection file, its own /dev/pts and /proc;
  the rest of the filesystem is the outer sandbox's read-only view;
- resource limits (address space, processes, file size, open files, CPU, no core), and a
  monitor as pid 1 that charges CPU and memory over all the kernel's processes;
- a scrubbed environment, a fresh random uid and gid, no supplementary groups, no
  capabilities (bounding and ambient sets cleared), no_new_privs, and SIGKILL when the
  zygote dies;
- every descriptor of the zygote closed; stdout and stderr go to the log file the
  grader passed with the request (until the kernel makes them pipes of its own output).

Only then does the child serve its kernel (``kernel.py``: IPython's shell behind the Jupyter
protocol, on one thread; the zygote compiled it from the source on its command line) on IPC
sockets in its socket directory. A failure at any step ends the child with exit code 70
before the kernel starts: it never runs a kernel half-isolated. The zygote itself runs only
this file and the kernel's; it never executes student code, and a kernel never serves two
submissions.

The forked child stays as pid 1 of the kernel's namespace: the *monitor* (``_monitor``). It
builds the mounts as root, forks the kernel (pid 2, which drops to its uid and limits before
anything else), reaps every process of the namespace, counts their CPU and memory, ends the
namespace when the grader's CPU budget or the total memory is passed, and reports to the
grader over a channel of its own (a socket the grader passed with the request). The bwrap
path runs the same monitor (``python -c <this file> --monitor ...``, see ``sandbox.py``).

Protocol (SOCK_SEQPACKET, one JSON object per message):
  request  {"op": "spawn", "uid": int, "limits": {...}, "connection": {...}, "env": {...},
            "keep": [read-only directories of the interpreter], "monitor": {...}}
           with the log file's and the monitor channel's descriptors attached (SCM_RIGHTS)
  reply    {"ok": true} with a pidfd of the monitor attached, or {"ok": false, "error": str}
  request  {"op": "ping"} -> {"ok": true, "preloaded": [...], "modules": int, "kernel_modules": [...],
            "wire": the name of the answer encoder's module in every kernel's sys.modules, or null}
  request  {"op": "attach"} with one SOCK_SEQPACKET socket attached, no reply: the zygote serves
           that socket too (another worker process of the same grading run), until it closes

The zygote exits when its first channel closes (the grader process that started it is gone).
Attached channels reach the same zygote only through a descriptor the grader passed; no kernel
ever holds one (each child closes every descriptor but its own before anything else runs).
"""

import contextlib
import ctypes
import gc
import json
import os
import resource
import select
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
KERNEL_MODULE = "_robocourse_kernel"  # kernel.py, compiled from the source on the command line

_libc = ctypes.CDLL(None, use_errno=True)


def _check(result, what):
    if result != 0:
        error = ctypes.get_errno()
        raise OSError(error, f"{what}: {os.strerror(error)}")


def _mount(source, target, fstype, flags=0, data=None):
    _check(
        _libc.mount(
            source and source.encode(),
            target.encode(),
            fstype and fstype.encode(),
            ctypes.c_ulong(flags),
            data and data.encode(),
        ),
        f"mount {target}",
    )


def _loopback_up():
    import fcntl
    import struct

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        fcntl.ioctl(probe, SIOCSIFFLAGS, struct.pack("16sH14x", b"lo", IFF_UP | IFF_LOOPBACK | IFF_RUNNING))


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


def _check_request(request):
    limits, uid = request["limits"], int(request["uid"])
    if not 100_000 <= uid < 2**31:
        raise ValueError(f"refusing uid {uid}")
    size = int(limits["disk_bytes"])
    # The kernel reads size= modulo 2**64, and tmpfs takes a size that wraps to 0 as
    # "unlimited": refuse what bwrap's --size refuses (0 or above SIZE_MAX / 2).
    if not 0 < size < 2**63:
        raise ValueError(f"refusing disk size {size} bytes")
    return limits, uid, size


def _isolate_mounts(request):
    """The kernel's namespaces and mounts: runs as root in pid 1 (the monitor); raises on failure."""
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # the zygote's reaper is not the kernel's
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGCHLD])  # blocked around the fork
    _, _, size = _check_request(request)  # the whole request is checked; the mounts need its size
    _check(_libc.unshare(CLONE_NEWNS | CLONE_NEWNET | CLONE_NEWIPC | CLONE_NEWUTS), "unshare")
    _mount(None, "/", None, MS_REC | MS_PRIVATE)
    private = ("/tmp", "/dev/shm", SANDBOX_HOME)
    # The interpreter's read-only directories that lie under a private mount (a CI venv in
    # /tmp): held open now, bound again on top of the fresh tmpfs that would hide them.
    held = [
        (path, os.open(path, os.O_PATH | os.O_DIRECTORY | os.O_CLOEXEC))
        for path in request.get("keep", ())
        if any(path.startswith(target + "/") for target in private)
    ]
    for target in private:
        _mount("tmpfs", target, "tmpfs", MS_NOSUID | MS_NODEV, f"mode=1777,size={size}")
    for path, descriptor in held:
        _make_parents(path)
        _mount(f"/proc/self/fd/{descriptor}", path, None, MS_BIND | MS_REC)
        _mount(None, path, None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV)
        os.close(descriptor)
    # A devpts instance of its own (/dev/ptmx links to pts/ptmx): the zygote's is shared by
    # every kernel, which would see (and count) the others' terminals, as bwrap's never do.
    _mount("devpts", "/dev/pts", "devpts", MS_NOSUID | MS_NOEXEC, "newinstance,ptmxmode=0666,mode=620")
    _mount("tmpfs", SOCKET_DIR, "tmpfs", MS_NOSUID | MS_NODEV | MS_NOEXEC, f"mode=1777,size={1 << 20}")
    # The connection file, on a tmpfs of its own made read-only before the kernel starts.
    _mount("tmpfs", CONNECTION_DIR, "tmpfs", MS_NOSUID | MS_NODEV | MS_NOEXEC, "mode=0755,size=65536")
    connection = dict(request["connection"], ip=SOCKET_DIR + "/ipc", transport="ipc")
    with open(CONNECTION_FILE, "w") as handle:
        json.dump(connection, handle)
    os.chmod(CONNECTION_FILE, 0o444)
    _mount(None, CONNECTION_DIR, None, MS_REMOUNT | MS_RDONLY | MS_NOSUID | MS_NODEV | MS_NOEXEC)
    _mount("proc", "/proc", "proc", MS_NOSUID | MS_NODEV | MS_NOEXEC)
    socket.sethostname("sandbox")
    _loopback_up()


def _become_kernel(request, log_fd):
    """Everything between the monitor's fork and the kernel: runs as root in pid 2; raises on failure."""
    limits, uid, _ = _check_request(request)
    # A session of its own, apart from its monitor's and the zygote's: with the scheduler's
    # autogroups, a kernel's processes then share one CPU share, so a kernel that forks a
    # crowd of busy processes slows itself, not the monitors or the other kernels.
    os.setsid()
    os.dup2(log_fd, 1)
    os.dup2(log_fd, 2)
    os.closerange(3, 1 << 16)
    devnull = os.open("/dev/null", os.O_RDONLY)
    os.dup2(devnull, 0)
    if devnull != 0:
        os.close(devnull)

    cpu = int(limits["cpu_seconds"])
    for kind, value in (
        (resource.RLIMIT_AS, limits["memory_bytes"]),
        (resource.RLIMIT_NPROC, limits["processes"]),
        (resource.RLIMIT_FSIZE, limits["file_size_bytes"]),
        (resource.RLIMIT_NOFILE, limits["open_files"]),
        (resource.RLIMIT_CPU, cpu),
        (resource.RLIMIT_CORE, 0),
    ):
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


def _fresh_random_streams():
    """Reseed numpy's global random stream: each kernel a fresh one, as a new process would have."""
    if "numpy" in sys.modules:
        sys.modules["numpy"].random.seed()


def _shell():
    """The kernels' IPython shell, built once in the zygote (``_prepare``): ipykernel's
    ``ZMQInteractiveShell`` configured as a started kernel's (its compiler, no history). A
    traitlets singleton, so each forked kernel finds it built, unconnected, and ties it to
    its own sockets (``kernel.serve``). It never runs a cell in the zygote."""
    from ipykernel.compiler import XCachingCompiler
    from ipykernel.zmqshell import ZMQInteractiveShell
    from traitlets.config import Config

    config = Config({"HistoryManager": {"enabled": False}})
    return ZMQInteractiveShell.instance(config=config, compiler_class=XCachingCompiler)


def _run_kernel():
    """Serve the kernel (``kernel.py``, compiled by ``_prepare``) on this namespace's sockets,
    with the command line a started kernel has (``python -m ipykernel_launcher -f FILE``)."""
    _fresh_random_streams()
    sys.argv = ["ipykernel_launcher", "-f", CONNECTION_FILE]
    code = sys.modules[KERNEL_MODULE].serve(CONNECTION_FILE, _shell())
    raise SystemExit(code)


def _setup_failed(error, log_fd):
    import traceback

    where = traceback.extract_tb(error.__traceback__)[-1]
    message = (f"robocourse zygote: sandbox setup failed at line {where.lineno} ({where.line}): {error}\n").encode()
    for fd in (log_fd, 2):  # the log, before or after it became stderr
        try:
            os.write(fd, message)
            break
        except OSError:
            continue
    os._exit(SETUP_FAILED)


def _kernel_process(request, log_fd):
    """pid 2 of the namespace: drop to the kernel's uid and limits, then run the kernel."""
    try:
        _become_kernel(request, log_fd)
    except BaseException as error:  # noqa: BLE001 - never run a kernel half-isolated
        _setup_failed(error, log_fd)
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


def _child(request, log_fd, channel_fd):
    """pid 1 of a new namespace: build the kernel's mounts, then fork the kernel and watch it."""
    try:
        _isolate_mounts(request)
        sockets = os.open(SOCKET_DIR, os.O_PATH | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC)
        channel = socket.socket(fileno=channel_fd)
        _close_all_but({log_fd, channel_fd, sockets})
    except BaseException as error:  # noqa: BLE001 - never run a kernel half-isolated
        _setup_failed(error, log_fd)

    def start():
        pid = os.fork()
        if pid == 0:
            _kernel_process(request, log_fd)  # never returns
        return pid

    _monitor(channel, request["monitor"], start, sockets, log_fd)


def _close_all_but(keep):
    low = 3
    for fd in sorted(keep) + [1 << 16]:
        if fd >= low:
            os.closerange(low, fd)
            low = fd + 1


# ---- the monitor: pid 1 of every kernel's pid namespace ---------------------------------
#
# The kernel's CPU time is counted where its processes are reaped: a process reaped inside
# a pid namespace never reaches the grader's RUSAGE_CHILDREN. The monitor is that reaper
# (every orphan of the namespace is re-parented to it), so its RUSAGE_CHILDREN plus the
# live processes' own and reaped-children times (/proc/<pid>/stat) is the CPU of everything
# the submission ran. It kills the whole namespace when the CPU budget the grader set, or
# the memory of all the kernel's processes together, is exceeded, and reports the total
# CPU at exit. It never runs student code: it stays root with the few capabilities it
# needs (kill), in the namespace it watches, and the kernel's uid cannot signal or trace it.

TICKS = os.sysconf("SC_CLK_TCK")
PAGE = os.sysconf("SC_PAGE_SIZE")
MONITOR_STEP_S = 0.1


def namespace_usage():
    """(CPU seconds, private resident bytes, run-queue wait seconds, processes) of the namespace.

    CPU counts every live process (its threads and its reaped children) and everything the
    calling process reaped; memory is resident minus file-backed and shared pages, summed
    over the processes (pages a fork shares copy-on-write count in each); the run-queue
    wait is the time the live processes were ready to run but had no CPU.
    """
    own = os.getpid()
    ticks = resident = wait = count = 0
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == own:
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as handle:
                stat = handle.read()
            fields = stat[stat.rindex(b")") + 2 :].split()
            here = int(fields[11]) + int(fields[12]) + int(fields[13]) + int(fields[14])
            with open(f"/proc/{name}/statm", "rb") as handle:
                statm = handle.read().split()
        except (OSError, ValueError, IndexError):
            continue  # it ended between the listing and the read: its reaper counts it
        try:
            with open(f"/proc/{name}/schedstat", "rb") as handle:
                wait += int(handle.read().split()[1])
        except (OSError, ValueError, IndexError):
            pass
        ticks += here
        resident += max(0, int(statm[1]) - int(statm[2]))
        count += 1
    reaped = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (ticks / TICKS + reaped.ru_utime + reaped.ru_stime, resident * PAGE, wait / 1e9, count)


def namespace_pss():
    """Proportional anonymous and shared memory of the namespace's processes, in bytes (None if
    unreadable); costlier than ``namespace_usage``, so read only when that one is over."""
    own, total, seen = os.getpid(), 0, False
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == own:
            continue
        try:
            with open(f"/proc/{name}/smaps_rollup", "rb") as handle:
                rollup = handle.read()
        except OSError:
            continue
        fields = {}
        for line in rollup.splitlines()[1:]:
            key, _, rest = line.partition(b":")
            parts = rest.split()
            if parts:
                fields[key] = int(parts[0]) * 1024
        if b"Pss_Anon" in fields:
            total += fields[b"Pss_Anon"] + fields.get(b"Pss_Shmem", 0)
        else:
            total += fields.get(b"Pss", 0)
        seen = True
    return total if seen else None


def _send(channel, message, fds=()):
    try:
        socket.send_fds(channel, [json.dumps(message).encode()], list(fds))
        return True
    except OSError:
        return False


def _monitor(channel, config, start_kernel, sockets_fd, log_fd):
    """Start the kernel (``start_kernel()`` forks it and returns its pid), watch, report, exit.

    Requests (JSON, one per message): {"op": "charge", "cpu_seconds": s} sets the CPU budget
    to s more than used so far and replies with the usage; {"op": "usage"} replies with it;
    {"op": "kill"} ends the namespace; {"op": "go"} releases a monitor told to "hold" (so the
    grader can first move it into the kernel's cgroup). A closed channel (the grader is gone)
    ends the namespace. Events: {"event": "started"} with the socket directory's descriptor
    attached, and {"event": "exit", "cpu": ..., "killed": ..., "code": ...} last of all.
    """
    budget = _Budget(config)
    if config.get("hold"):
        _wait_for_go(channel)
    kernel = start_kernel()
    _send(channel, {"event": "started", "pid": kernel}, [sockets_fd])
    os.close(sockets_fd)
    code, killed = _watch(channel, kernel, budget, float(config.get("step_s", MONITOR_STEP_S)))
    code = _end_namespace(kernel, code)
    _report_exit(channel, killed, code, budget.peak)
    os._exit(0)


class _Budget:
    """The limits a monitor enforces: the CPU budget the grader last charged, the memory of all
    the namespace's processes together; and the peak of that memory seen within its limit."""

    def __init__(self, config):
        self.cpu_limit = float(config.get("cpu_budget", 60))
        self.memory_limit = int(config["memory_total_bytes"])
        self.peak = 0
        self._usage = None

    def fresh(self) -> None:
        """A new wake: the next ``usage`` reads /proc again."""
        self._usage = None

    def usage(self):
        """``namespace_usage``, read once per wake (requests and the limits' check share it)."""
        if self._usage is None:
            self._usage = namespace_usage()
        return self._usage

    def answer(self, channel, request) -> None:
        """A "charge" (which moves the CPU limit) or "usage" request: reply with the usage."""
        op = request.get("op")
        cpu, resident, wait, count = self.usage()
        if op == "charge":
            self.cpu_limit = cpu + float(request["cpu_seconds"])
        _send(channel, {"reply": op, "cpu": cpu, "wait": wait, "memory": resident, "processes": count})

    def exceeded(self):
        """ "cpu" or "memory" when the namespace is over a limit now, else None."""
        cpu, resident, _, _ = self.usage()
        if resident <= self.memory_limit:
            self.peak = max(self.peak, resident)
        if cpu > self.cpu_limit:
            return "cpu"
        if resident > self.memory_limit:
            # Pages a fork shares copy-on-write counted in each process: look closer before
            # killing (proportional set size, each shared page split among its users).
            proportional = namespace_pss()
            self.peak = max(self.peak, min(resident, proportional if proportional is not None else resident))
            if proportional is None or proportional > self.memory_limit:
                return "memory"
        return None


def _wait_for_go(channel) -> None:
    """Block until the grader says "go" (the monitor is in the kernel's cgroup); exit if it leaves."""
    while True:
        try:
            data = channel.recv(1 << 16)
        except InterruptedError:
            continue
        if not data:
            os._exit(0)
        if json.loads(data).get("op") == "go":
            return


def _watch(channel, kernel, budget, step):
    """Wake on a child's end, a request, or every ``step`` s; until the kernel ends or must be
    killed. Returns (the kernel's exit code or None, why it is killed or None)."""
    channel.setblocking(False)
    wake_r, wake_w = os.pipe2(os.O_NONBLOCK | os.O_CLOEXEC)
    signal.set_wakeup_fd(wake_w)
    signal.signal(signal.SIGCHLD, lambda *_: None)
    poller = select.poll()
    poller.register(channel, select.POLLIN)
    poller.register(wake_r, select.POLLIN)
    while True:
        with contextlib.suppress(InterruptedError):
            poller.poll(step * 1000)
        budget.fresh()
        _drain_pipe(wake_r)
        code = _reap_ended(kernel)
        killed = _serve_requests(channel, budget)
        if code is not None or killed is not None:
            return code, killed
        killed = budget.exceeded()
        if killed is not None:
            return None, killed


def _drain_pipe(fd) -> None:
    with contextlib.suppress(BlockingIOError):
        while os.read(fd, 512):
            pass


def _reap_ended(kernel):
    """Reap every process of the namespace that ended (orphans are ours too); the kernel's
    exit code if it was among them, else None."""
    code = None
    while True:
        try:
            pid, status = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return code
        if pid == 0:
            return code
        if pid == kernel:
            code = os.waitstatus_to_exitcode(status)


def _serve_requests(channel, budget):
    """Answer every request waiting on the channel; "grader" when it asked for (or, by closing
    the channel, implied) the end of the namespace, else None."""
    while True:
        try:
            data = channel.recv(1 << 16)
        except (BlockingIOError, InterruptedError):
            return None
        except OSError:
            data = b""
        if not data:
            return "grader"
        try:
            request = json.loads(data)
            op = request.get("op")
        except (ValueError, AttributeError):
            continue
        if op == "kill":
            return "grader"
        if op in ("charge", "usage"):
            budget.answer(channel, request)


def _end_namespace(kernel, code):
    """Kill every other process of the namespace and reap them all; the kernel's exit code."""
    with contextlib.suppress(OSError):
        os.kill(-1, signal.SIGKILL)
    while True:
        try:
            pid, status = os.waitpid(-1, 0)
        except ChildProcessError:
            return code
        except InterruptedError:
            continue
        if pid == kernel and code is None:
            code = os.waitstatus_to_exitcode(status)


def _report_exit(channel, killed, code, peak) -> None:
    """The monitor's last word: the CPU of everything it reaped (the whole namespace's), and its own."""
    reaped = resource.getrusage(resource.RUSAGE_CHILDREN)
    own = resource.getrusage(resource.RUSAGE_SELF)
    channel.setblocking(True)
    _send(
        channel,
        {
            "event": "exit",
            "cpu": reaped.ru_utime + reaped.ru_stime,
            "killed": killed,
            "code": code,
            "peak_memory": peak,
            "monitor_cpu": own.ru_utime + own.ru_stime,
        },
    )


def monitor_main(args):
    """The bwrap path: ``python -c <this file> --monitor FD CONFIG -- ARGV...`` runs as pid 1 of
    the sandbox's namespace (bwrap --as-pid-1), forks ARGV (setpriv ... the kernel) and watches."""
    fd, config, argv = int(args[0]), json.loads(args[1]), args[3:]
    channel = socket.socket(fileno=fd)
    channel.set_inheritable(False)
    sockets = os.open(SOCKET_DIR, os.O_PATH | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC)

    def start():
        pid = os.fork()
        if pid == 0:
            try:
                os.setsid()  # as a forked kernel: its own session (and autogroup), not the monitor's
                os.execvp(argv[0], argv)
            finally:
                os._exit(127)
        return pid

    _monitor(channel, config, start, sockets, 2)


def _spawn(request, fds, own_pid_ns):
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
            _child(request, *fds)  # never returns; the child unblocks SIGCHLD in _isolate_mounts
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
    """The modules a kernel imports until its first cell runs, found by making one in a child.

    The child runs only this file and the kernel's (no student code), on sockets in the
    zygote's own /tmp: it makes a kernel, reseeds as a kernel does, runs an empty cell (IPython imports a few
    modules on the first one) and exits before serving. Its list of modules lets the zygote
    import them all once (numpy.random alone, which numpy imports lazily, was 10 ms of every
    kernel's start).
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
                json.dump(
                    dict(
                        shell_port=1,
                        iopub_port=2,
                        stdin_port=3,
                        control_port=4,
                        hb_port=5,
                        ip="/tmp/probe/ipc",
                        transport="ipc",
                        key="probe",
                        signature_scheme="hmac-sha256",
                    ),
                    handle,
                )
            shell = _shell()
            with open("/tmp/probe/kernel.json") as handle:
                sys.modules[KERNEL_MODULE].Kernel(json.load(handle), shell)
            with contextlib.suppress(Exception):
                _fresh_random_streams()
                shell.run_cell("pass", store_history=False)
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
    return [
        name
        for name in b"".join(chunks).decode().split("\n")
        if name and name not in sys.modules and not name.startswith("__")
    ]


def _compile_module(name, source, filename):
    """Make the module ``name`` in ``sys.modules`` from ``source`` (the grader's own code, given
    on the command line); None without a source."""
    if not (name and source):
        return None
    import linecache
    import types

    module = types.ModuleType(name)
    module.__file__ = filename
    # Its lines, for the tracebacks that pass through it (input() raising in a cell).
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    exec(compile(source, filename, "exec"), module.__dict__)  # noqa: S102 - the grader's own code
    sys.modules[name] = module
    return name


def _warm_caches():
    """Fill, once, the caches every kernel fills on its first cell: the tokenizer's compiled
    pattern (tokenize compiles it lazily; 5 ms a kernel) and IPython's input transformers."""
    with contextlib.suppress(Exception):
        from IPython.core.inputtransformer2 import TransformerManager

        TransformerManager().transform_cell("x = 1\n")


def _prepare(preload, known_modules, wire=("", ""), kernel=""):
    """Import what every kernel needs, once; returns (the preloaded names, the kernel's modules,
    the answer encoder's module name).

    ``kernel`` is the source of ``kernel.py``; ``wire`` the answer encoder's module name and
    source (``robocourse.wire.decode.wire_module_name``): both are compiled here into the
    modules every kernel finds in ``sys.modules``, so an extraction cell carries no source.
    ``known_modules`` is the list a probe found before for this interpreter, these libraries
    and this zygote (the grader caches it): importing it directly saves the probe's kernel.
    A stale list only costs time: a missing name is skipped, a module it lacks is imported
    by each kernel as it starts.
    """
    import threading

    if _compile_module(KERNEL_MODULE, kernel, "<robocourse-kernel>") is None:
        raise RuntimeError("the zygote was started without its kernel's source")
    _preload(["ipykernel.zmqshell", "ipykernel.compiler", "IPython.core.interactiveshell", "jupyter_client.session"])
    preload = _preload(preload)
    modules = known_modules if known_modules else _modules_of_a_kernel()
    _preload(modules)
    wire = _compile_module(*wire, "<robocourse-wire>")
    _warm_caches()
    with contextlib.suppress(Exception):  # without it, each kernel builds its own shell
        _shell()
    if threading.active_count() != 1:  # forking a threaded process would be unsafe
        raise RuntimeError(f"the zygote has {threading.active_count()} threads after its imports")
    # Everything imported so far moves to the collector's permanent generation: a kernel's
    # collections then never walk (and so never copy-on-write) the zygote's objects.
    gc.collect()
    gc.freeze()
    return preload, modules, wire


def serve(channel, preload, known_modules=(), wire=("", ""), kernel=""):
    """Serve spawn requests on ``channel`` and on every channel attached through it; return
    when ``channel`` closes (the grader process is gone). An attached channel (a pool worker
    of the same grader run) that closes is dropped."""
    preload, modules, wire = _prepare(preload, list(known_modules), wire, kernel)
    own_pid_ns = os.open("/proc/self/ns/pid", os.O_RDONLY | os.O_CLOEXEC)
    signal.signal(signal.SIGCHLD, _reap)
    channels = {channel.fileno(): channel}
    poller = select.poll()
    poller.register(channel, select.POLLIN)
    while True:
        try:
            events = poller.poll()
        except InterruptedError:
            continue
        for fd, _ in events:
            attached = _serve_one(channels[fd], (preload, modules, wire), own_pid_ns)
            if attached is False:
                if fd == channel.fileno():
                    return
                poller.unregister(fd)
                channels.pop(fd).close()
            elif attached is not None:
                channels[attached.fileno()] = attached
                poller.register(attached, select.POLLIN)


def _serve_one(channel, prepared, own_pid_ns):
    """Answer one request of ``channel``: False when it closed, the new channel of an "attach"
    request (which has no reply), else None."""
    try:
        data, fds, _, _ = socket.recv_fds(channel, MESSAGE_BYTES, 4)
    except InterruptedError:
        return None
    except OSError:
        data, fds = b"", []
    if not data:
        for fd in fds:
            os.close(fd)
        return False
    reply, send = {"ok": True}, []
    try:
        request = json.loads(data)
        if request.get("op") == "attach":
            if len(fds) != 1:
                raise ValueError("an attach request carries exactly one descriptor (the new channel)")
            attached = socket.socket(fileno=fds.pop())
            if attached.type != socket.SOCK_SEQPACKET:
                attached.close()
                raise ValueError("an attached channel must be a SOCK_SEQPACKET socket")
            return attached
        if request.get("op") == "ping":
            preload, modules, wire = prepared
            reply.update(preloaded=list(preload), modules=len(sys.modules), kernel_modules=modules, wire=wire)
        elif request.get("op") == "spawn":
            if len(fds) != 2:
                raise ValueError("a spawn request carries exactly two descriptors (the log, the monitor's channel)")
            send = [_spawn(request, fds, own_pid_ns)]
        else:
            raise ValueError(f"unknown request {request.get('op')!r}")
    except Exception as error:  # noqa: BLE001 - report, keep serving
        reply = {"ok": False, "error": f"{type(error).__name__}: {error}"[:500]}
    finally:
        for fd in fds:
            os.close(fd)
    try:
        socket.send_fds(channel, [json.dumps(reply).encode()], send)
    except OSError:
        pass  # its grader process is gone: the channel reads as closed next
    finally:
        for fd in send:
            os.close(fd)
    return None


if __name__ == "__main__" and sys.argv[1:2] == ["--monitor"]:
    monitor_main(sys.argv[2:])
elif __name__ == "__main__":
    _channel = socket.socket(fileno=int(sys.argv[1]))
    _known = sys.argv[3].split(",") if len(sys.argv) > 3 else []
    _wire = (sys.argv[4], sys.argv[5]) if len(sys.argv) > 5 else ("", "")
    _kernel = sys.argv[6] if len(sys.argv) > 6 else ""
    serve(
        _channel, [name for name in sys.argv[2].split(",") if name], [name for name in _known if name], _wire, _kernel
    )
    # Its grader is gone: end at once, without finalising an interpreter that holds ipykernel,
    # IPython and numpy (tens of ms the grader would wait for at its own exit).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
