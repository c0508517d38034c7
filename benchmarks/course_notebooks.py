"""CPU each course notebook takes to execute headless, counted in the kernel (issue 16: each under 20 CPU-s).

Every chapter runs top to bottom in a fresh kernel, as CI does (nbclient, MPLBACKEND=Agg).  The
kernel's own CPU is what the notebook costs: a last cell injected into the notebook reads the
kernel process's `os.times()` (user + system, plus any children it reaped), so the client's
share (nbclient, zmq) is not in it; the client's CPU is reported beside it, and so is the
wall time and the machine's load average, which says how far the wall times can be trusted.
Prints one JSON line.

    python benchmarks/course_notebooks.py [CHAPTER ...] [--budget 20]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

MARKER = "ROBOCOURSE-KERNEL-CPU:"
READ_CPU = f"""
import os as _os, json as _json
_t = _os.times()
print({MARKER!r} + _json.dumps({{"self": _t.user + _t.system, "children": _t.children_user + _t.children_system}}))
"""


def run_chapter(stem_text: str, workdir: str) -> dict:
    import nbclient
    import nbformat

    from robocourse.grader.kernels.client import tolerate_lost_wakeups

    nb = nbformat.reads(stem_text, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(READ_CPU))
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": workdir}})
    client.on_notebook_start = lambda notebook: tolerate_lost_wakeups(client.kc)
    own_before, wall_before = time.process_time(), time.perf_counter()
    client.execute()
    wall = time.perf_counter() - wall_before
    own = time.process_time() - own_before
    lines = [
        line
        for o in nb.cells[-1].outputs
        if o.output_type == "stream"
        for line in o.text.splitlines()
        if line.startswith(MARKER)
    ]
    if len(lines) != 1:
        raise RuntimeError("the notebook did not reach its last cell")
    kernel = json.loads(lines[0][len(MARKER) :])
    errors = [o.ename for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    size = len(nbformat.writes(nb).encode())
    return {
        "kernel_cpu_s": round(kernel["self"] + kernel["children"], 2),
        "client_cpu_s": round(own, 2),
        "wall_s": round(wall, 2),
        "executed_mb": round(size / 1e6, 3),
        "errors": errors,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("chapters", nargs="*", help="chapters to run (4, A, ...); default all")
    parser.add_argument("--budget", type=float, default=20.0, help="kernel CPU-s each chapter may use")
    args = parser.parse_args(argv)
    os.environ["MPLBACKEND"] = "Agg"
    os.environ.pop("DISPLAY", None)

    from robocourse.course import find, notebooks

    chosen = [find(c) for c in args.chapters] if args.chapters else notebooks()
    load_before = os.getloadavg()
    results = {}
    with tempfile.TemporaryDirectory(prefix="robocourse-bench-") as workdir:
        for entry in chosen:
            results[entry.file[:-6]] = run_chapter(entry.text(), workdir)
            print(f"{entry.file}: {results[entry.file[:-6]]}", file=sys.stderr)
    slowest = max(results, key=lambda k: results[k]["kernel_cpu_s"])
    over = [k for k, v in results.items() if v["kernel_cpu_s"] > args.budget or v["errors"]]
    print(
        json.dumps(
            {
                "benchmark": "course_notebooks",
                "budget_kernel_cpu_s": args.budget,
                "slowest": slowest,
                "slowest_kernel_cpu_s": results[slowest]["kernel_cpu_s"],
                "total_kernel_cpu_s": round(sum(v["kernel_cpu_s"] for v in results.values()), 2),
                "over_budget_or_failed": over,
                "load_average_before": [round(x, 2) for x in load_before],
                "load_average_after": [round(x, 2) for x in os.getloadavg()],
                "chapters": results,
            }
        )
    )
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
