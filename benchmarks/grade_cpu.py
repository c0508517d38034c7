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
``ROBOCOURSE_CPU_LOG``) and their monitors' (``monitor_cpu_seconds``, until each monitor's
report) must fit inside that total, and the total is cross-checked against the machine's busy
CPU from ``/proc/stat`` over the same run: on a quiet machine (idle before the run) a
disagreement above 20 % fails loudly (exit status 1). On a shared, busy machine the check is
reported but cannot hold (other processes are busy too); the JSON says which it was.

``--rounds R`` alternates R baseline runs with R grade runs and gives the ratio of the totals
(and each round's): on a virtual machine whose speed drifts by 10-20 % from one minute to
the next, one pair of runs can land on either side of a target that the totals do not.

    python benchmarks/grade_cpu.py --n 100 --jobs 2 --rounds 3

Measured on 2026-12-25 on the 2-core development machine (a KVM guest whose speed drifts),
--n 100 --jobs 2 --rounds 3, three series: 10.9x, 10.8x and 10.9x less CPU (rounds 11.1, 11.7,
10.1; 10.8, 10.6, 10.8; 12.2, 10.05, 10.7): grade 0.073-0.080 CPU-s per notebook,
0.028-0.030 of it the kernels' own and 0.009-0.010 the monitors', against 0.80-0.86 for plain
nbclient; /proc/stat within 6 %. Later that day, with a hang fixed (a reader's lost
cancellation, see zmtp.ZmtpStream.receive): 10.9x (12.2, 10.5, 10.3) and 10.6x (9.1, 13.5, 9.9,
where one grade round's /proc/stat figure was 27 % above the count and the script failed the
series), 0.071 CPU-s per notebook against 0.76-0.77; then, clean, 10.9x (11.6, 10.5, 10.8),
0.073 against 0.79, and 11.1x (10.7, 12.3, 10.5), 0.069 against 0.77. The
same machine gave 9.4x (9.1, 10.0, 9.1) before a forked kernel's channels spoke ZMTP on the
relay's connections (``zmtp.py``) instead of through zmq sockets of the grader's behind the
relay. On the earlier development machine, thirteen single runs before that gave grade
0.056-0.068 against 0.624-0.744: 9.9-11.6x. It was 0.069-0.071 (9.3-9.5x) before pool workers were forked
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
is 10x) over all rounds and in each, wall ratios, the kernels' and the monitors' shares,
/proc/stat's figures, the load before and after.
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


def grade_command(folder: Path, database: Path, jobs: int | None) -> list[str]:
    command = [sys.executable, "-m", "robocourse.cli.main", "grade", str(folder), "--db", str(database)]
    return command + (["--jobs", str(jobs)] if jobs else [])


def one_round(scratch: Path, folder: Path, jobs: int | None, index: int) -> dict:
    """One baseline run and one grade run on the same notebooks, each after an idle window."""
    quiet_cores = idle_load()
    base = measured([sys.executable, __file__, "--baseline-child", str(folder)])
    log = scratch / f"cpu-{index}.jsonl"
    quiet_cores = max(quiet_cores, idle_load())
    grade = measured(
        grade_command(folder, scratch / f"gradebook-{index}.sqlite", jobs),
        env=dict(os.environ, ROBOCOURSE_CPU_LOG=str(log)),
    )
    records = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    return {"base": base, "grade": grade, "records": records, "quiet_cores": quiet_cores}


def per_notebook(run: dict, n: int) -> dict:
    return {
        "cpu_s_per_notebook": round(run["cpu"] / n, 4),
        "wall_s_per_notebook": round(run["wall"] / n, 4),
        "machine_busy_s_per_notebook": round(run["machine_busy"] / n, 4),
    }


def summed(runs) -> dict:
    return {key: sum(run[key] for run in runs) for key in ("cpu", "wall", "machine_busy")}


def report(rounds: list, n: int, figures: dict) -> list[str]:
    """Fill ``figures`` from the rounds (totals over all of them); returns the problems found."""
    base, grade = summed([r["base"] for r in rounds]), summed([r["grade"] for r in rounds])
    records = [record for r in rounds for record in r["records"]]
    kernels = sum(record["kernel_cpu_seconds"] for record in records)
    monitors = sum(record.get("monitor_cpu_seconds", 0.0) for record in records)
    quiet = all(r["quiet_cores"] < QUIET_CORES for r in rounds)
    disagreements = [abs(r["grade"]["machine_busy"] - r["grade"]["cpu"]) / max(r["grade"]["cpu"], 1e-9) for r in rounds]
    jobs = n * len(rounds)
    figures.update(
        {
            "rounds": len(rounds),
            "quiet": quiet,
            "idle_busy_cores": round(max(r["quiet_cores"] for r in rounds), 3),
            "baseline": per_notebook(base, jobs),
            "grade": dict(
                per_notebook(grade, jobs),
                kernels_reported_s_per_notebook=round(kernels / max(1, jobs), 4),
                monitors_reported_s_per_notebook=round(monitors / max(1, jobs), 4),
                jobs_reported=len(records),
            ),
            "cpu_ratio": round(base["cpu"] / grade["cpu"], 2),
            "cpu_ratio_each_round": [round(r["base"]["cpu"] / r["grade"]["cpu"], 2) for r in rounds],
            "wall_ratio": round(base["wall"] / grade["wall"], 2),
            "proc_stat_disagreement": round(max(disagreements), 3),
            "load_after": os.getloadavg()[0],
        }
    )
    problems = []
    if kernels + monitors > grade["cpu"] * (1 + TOLERANCE):
        problems.append("the kernels and monitors reported more CPU than the whole grade runs' process trees")
    if len(records) < jobs:
        problems.append(f"only {len(records)} of {jobs} jobs reported their kernel's CPU")
    if quiet and max(disagreements) > TOLERANCE:
        problems.append(f"the count and /proc/stat disagree by {max(disagreements):.0%} on a quiet machine")
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--jobs", type=int, default=None, help="grade --jobs (default: cores)")
    parser.add_argument(
        "--rounds", type=int, default=1, help="baseline and grade runs, alternated (the ratio is of the totals)"
    )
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
        rounds = [one_round(scratch, folder, args.jobs, index) for index in range(max(1, args.rounds))]
    problems = report(rounds, args.n, figures)
    figures["ok"] = not problems
    print(json.dumps(figures))
    for problem in problems:
        print(f"grade_cpu: FAIL: {problem}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
