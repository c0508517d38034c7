"""CPU cost of `robocourse solve` and `robocourse new-exercise` for every exercise of the catalogue (issue 16).

Each command runs as a fresh subprocess; its CPU seconds (user + system, from the process's own
accounting: these commands start no sandboxed process, so ``RUSAGE_CHILDREN`` sees all of it)
minus the CPU of the interpreter's own start (``python -c pass``, measured the same way, in the
same run) is the figure.  The target is at most 0.5 CPU-s beyond interpreter start for every
exercise.  Prints one JSON line: the baseline, the slowest five of each command, how many
exercises miss the target and, with ``--all``, every figure.

    python benchmarks/exercise_speed.py [--seed 7] [--runs 1] [--only ID ...] [--textbook] [--all]

With ``--textbook`` each textbook variant (``solve example-11.3``) is measured as well, named
``<exercise> <reference>`` in the figures.

Byte-code caching is on for the measured commands (a temporary PYTHONPYCACHEPREFIX), as an
installed robocourse has it; each command is run once before it is measured, so its caches
(byte code, and whatever robocourse keeps on disk) are warm, as for a student's second call.

Measured on the 2-core machine, quiet (load 1.5): every one of the 51 exercises and of their
52 textbook variants within the target; the slowest, forward-dynamics-simulation's example-11.3
(a ten-second two-link simulation), 0.44-0.49 CPU-s, every other one 0.21-0.36. Before the
symbolic exercises read their shipped derivations as text (``derived_models.printed``,
``sympy_text``, ``trig_polynomials``), the simulations used the shipped numeric equations and
``solutions.ode``, and adjugate-inverse used ``fractions``, ten exercises took 0.6-2.1 CPU-s,
every one of them importing sympy (0.3 CPU-s alone) or scipy's integrator (0.5).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile

TARGET_CPU_S = 0.5


def cpu_of(command: list[str], env: dict, cwd: str) -> float:
    """CPU seconds (user + system) of one run of `command`, which must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=cwd)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def best_cpu(command: list[str], env: dict, cwd: str, runs: int) -> float:
    cpu_of(command, env, cwd)  # warm: byte code and on-disk caches
    return min(cpu_of(command, env, cwd) for _ in range(runs))


def exercise_ids() -> list[str]:
    from robocourse.exercises.catalogue import entries

    return [entry.id for entry in entries()]


def textbook_refs(ids: list[str]) -> dict[str, str]:
    """The textbook variants of these exercises: reference (what `solve` takes) -> exercise id."""
    from robocourse.exercises.catalogue import entries

    return {ref: entry.id for entry in entries() if entry.id in ids for ref in entry.refs}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=7, help="the variant's seed")
    parser.add_argument("--runs", type=int, default=1, help="measured runs per command (the least CPU is kept)")
    parser.add_argument("--only", nargs="*", help="these exercise ids only")
    parser.add_argument("--all", action="store_true", help="print every exercise's figures")
    parser.add_argument(
        "--textbook",
        action="store_true",
        help="also measure every textbook variant (the notes' worked examples and tutorials), each as its reference",
    )
    args = parser.parse_args(argv)
    ids = args.only or exercise_ids()
    cli = [sys.executable, "-m", "robocourse.cli.main"]
    with tempfile.TemporaryDirectory(prefix="robocourse-bench-") as work:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = os.path.join(work, "pycache")
        baseline = best_cpu([sys.executable, "-c", "pass"], env, work, max(3, args.runs))
        figures: dict[str, dict[str, float]] = {}
        for exercise in ids:
            solve = best_cpu([*cli, "solve", exercise, "--seed", str(args.seed)], env, work, args.runs)
            notebook = os.path.join(work, f"{exercise}.ipynb")
            new = best_cpu(
                [*cli, "new-exercise", exercise, "--seed", str(args.seed), "-o", notebook], env, work, args.runs
            )
            figures[exercise] = {"solve": round(solve - baseline, 3), "new_exercise": round(new - baseline, 3)}
        for ref, exercise in (textbook_refs(ids) if args.textbook else {}).items():
            solve = best_cpu([*cli, "solve", ref], env, work, args.runs)
            notebook = os.path.join(work, f"{ref}.ipynb")
            new = best_cpu([*cli, "new-exercise", ref, "-o", notebook], env, work, args.runs)
            figures[f"{exercise} {ref}"] = {
                "solve": round(solve - baseline, 3),
                "new_exercise": round(new - baseline, 3),
            }

    def slowest(command: str) -> list[dict]:
        ranked = sorted(figures.items(), key=lambda item: -item[1][command])[:5]
        return [{"exercise": exercise, "cpu_s": values[command]} for exercise, values in ranked]

    over = sorted(e for e, v in figures.items() if max(v.values()) > TARGET_CPU_S)
    report = {
        "benchmark": "exercise_speed",
        "seed": args.seed,
        "exercises": len(ids),
        "textbook_variants": len(figures) - len(ids),
        "interpreter_start_cpu_s": round(baseline, 3),
        "slowest_solve": slowest("solve"),
        "slowest_new_exercise": slowest("new_exercise"),
        "target_cpu_s_beyond_start": TARGET_CPU_S,
        "over_target": over,
        "meets_target": not over,
        "load_average": os.getloadavg()[0],
    }
    if args.all:
        report["figures"] = figures
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
