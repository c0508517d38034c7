"""Total CPU of a `robocourse grade` run, every process it starts included, against plain nbclient.

Both runs happen in child processes of this script on the same N solved chapter-2 practice
notebooks (``grade_memory.write_submissions``):

- ``baseline``: plain nbclient executing the files one after another (no sandbox, no
  extraction), its kernels reaped by jupyter_client;
- ``grade``: ``robocourse grade FOLDER --db ... --jobs J`` (sandbox, per-submission limits,
  forked kernels, the zygote's start-up and the grader's own imports included).

Each run's CPU is the rusage of its whole process tree (``os.wait4``): a sandboxed kernel is
reaped by its monitor (pid 1 of its namespace), the monitor by the zygote (or by bwrap), the
zygote by bwrap when its channel closes, bwrap by its grader worker, the worker by ``grade``,
so nothing escapes. The kernels' own reports (``kernel_cpu_seconds`` of every job, through
``ROBOCOURSE_CPU_LOG``) must fit inside that total, and the total is cross-checked against the
machine's busy CPU from ``/proc/stat`` over the same run: on a quiet machine (idle before the
run) a disagreement above 20 % fails loudly (exit status 1). On a shared, busy machine the check
is reported but cannot hold (other processes are busy too); the JSON says which it was.

    python benchmarks/grade_cpu.py --n 100 --jobs 2

Measured on the 2-core development machine, quiet (/proc/stat's cross-check within 2.6 %),
--n 100 --jobs 2, thirteen runs: grade 0.056-0.068 CPU-s per notebook, 0.019-0.023 of it the
kernels' own, against 0.624-0.744 for plain nbclient: 9.9-11.6x less CPU (target 10x; eleven
of the thirteen reached it). It was 0.069-0.071 (9.3-9.5x) before pool workers were forked
from the grading process instead of spawned and the grader's kernel client took a waiting
message without jupyter_client's poll;
0.098-0.104 (6.5-6.7x) before a forked kernel served the Jupyter protocol from one thread
(grader/kernels/kernel.py) instead of starting ipykernel's application, 0.135 (5.0x) before
forked kernels found numpy's random module, ipykernel's application object and the IPython
shell made in the zygote, before the last code cell's answers went without a capture of their
own and before the relay ran on asyncio protocols; 0.165 (4.0x) before the zygote compiled the
answer encoder once and left ipykernel's debugger out; 0.21 before one zygote served the whole
run. With ``--jobs 1`` the zygote lives in the ``grade`` process itself; it is stopped and
reaped at exit so that its CPU and its kernels' reach this count (earlier it was not, and a
``--jobs 1`` run counted about a third of its CPU).

Prints one JSON line: CPU-s per notebook of each run, the ratio (baseline / grade, the target
is 10x), wall ratios, the kernels' share, /proc/stat's figures, the load before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TOLERANCE = 0.20
QUIET_CORES = 0.10  # busy cores in the idle window before a run, for the machine to be quiet


def busy_seconds() -> float:
    """CPU-seconds the whole machine has been busy (every state but idle and iowait)."""
    with open("/proc/stat") as handle:
        fields = [int(value) for value in handle.readline().split()[1:]]
    user, nice, system, _idle, _iowait, irq, softirq, steal = (fields + [0] * 8)[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def idle_load(seconds: float = 2.0) -> float:
    """Busy cores over a short window with nothing of ours running."""
    before = busy_seconds()
    time.sleep(seconds)
    return (busy_seconds() - before) / seconds


def measured(argv, env=None) -> dict:
    """Run argv; its tree's CPU (wait4), wall time and the machine's busy CPU meanwhile."""
    busy, started = busy_seconds(), time.perf_counter()
    process = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    stderr = process.stderr.read()
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - started
    if process.returncode != 0:
        raise SystemExit(f"{argv[:4]} failed ({process.returncode}): {stderr.decode()[-800:]}")
    return {"cpu": usage.ru_utime + usage.ru_stime, "wall": wall, "machine_busy": busy_seconds() - busy}


def baseline_child(folder: str) -> None:
    """Plain nbclient, one notebook after another (as grade_throughput's baseline)."""
    import nbformat
    from nbclient import NotebookClient

    os.environ["ROBOCOURSE_GRADING"] = "1"
    for path in sorted(Path(folder).glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        NotebookClient(
            nb, timeout=60, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
        ).execute()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--jobs", type=int, default=None, help="grade --jobs (default: cores)")
    parser.add_argument("--baseline-child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.baseline_child:
        baseline_child(args.baseline_child)
        return 0
    sys.path.insert(0, str(Path(__file__).parent))
    from grade_memory import write_submissions

    figures = {"n": args.n, "jobs": args.jobs, "load_before": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        folder = scratch / "submissions"
        folder.mkdir()
        write_submissions(folder, args.n)
        quiet_cores = idle_load()
        base = measured([sys.executable, __file__, "--baseline-child", str(folder)])
        log = scratch / "cpu.jsonl"
        env = dict(os.environ, ROBOCOURSE_CPU_LOG=str(log))
        command = [
            sys.executable,
            "-m",
            "robocourse.cli.main",
            "grade",
            str(folder),
            "--db",
            str(scratch / "gradebook.sqlite"),
        ]
        if args.jobs:
            command += ["--jobs", str(args.jobs)]
        quiet_cores = max(quiet_cores, idle_load())
        grade = measured(command, env=env)
        records = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    kernels = sum(record["kernel_cpu_seconds"] for record in records)
    quiet = quiet_cores < QUIET_CORES
    disagreement = abs(grade["machine_busy"] - grade["cpu"]) / max(grade["cpu"], 1e-9)
    figures.update(
        {
            "quiet": quiet,
            "idle_busy_cores": round(quiet_cores, 3),
            "baseline": {
                "cpu_s_per_notebook": round(base["cpu"] / args.n, 4),
                "wall_s_per_notebook": round(base["wall"] / args.n, 4),
                "machine_busy_s_per_notebook": round(base["machine_busy"] / args.n, 4),
            },
            "grade": {
                "cpu_s_per_notebook": round(grade["cpu"] / args.n, 4),
                "wall_s_per_notebook": round(grade["wall"] / args.n, 4),
                "kernels_reported_s_per_notebook": round(kernels / max(1, args.n), 4),
                "jobs_reported": len(records),
                "machine_busy_s_per_notebook": round(grade["machine_busy"] / args.n, 4),
            },
            "cpu_ratio": round(base["cpu"] / grade["cpu"], 2),
            "wall_ratio": round(base["wall"] / grade["wall"], 2),
            "proc_stat_disagreement": round(disagreement, 3),
            "load_after": os.getloadavg()[0],
        }
    )
    problems = []
    if kernels > grade["cpu"] * (1 + TOLERANCE):
        problems.append("the kernels reported more CPU than the whole grade run's process tree")
    if len(records) < args.n:
        problems.append(f"only {len(records)} of {args.n} jobs reported their kernel's CPU")
    if quiet and disagreement > TOLERANCE:
        problems.append(f"the count and /proc/stat disagree by {disagreement:.0%} on a quiet machine")
    figures["ok"] = not problems
    print(json.dumps(figures))
    for problem in problems:
        print(f"grade_cpu: FAIL: {problem}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
