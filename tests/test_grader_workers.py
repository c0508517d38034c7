"""How the pool's workers start: forked from a process that runs no other thread (they inherit
its imports and the kernel client classes), spawned otherwise; a forked worker leaves the
parent's zygote alone.

Each case runs in a fresh interpreter: a pytest process (xdist, plugins) may run threads of
its own, and a fork from it would not be the CLI's case."""

import json
import subprocess
import sys
import textwrap

import pytest

from robocourse.grader.kernels.sandbox import sandbox_unavailable_reason

needs_sandbox = pytest.mark.skipif(sandbox_unavailable_reason() is not None, reason="bubblewrap is unavailable here")


def run_script(source: str, timeout: float = 120) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(source)], capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_workers_are_forked_only_while_no_other_thread_runs():
    figures = run_script(
        """
        import json, threading
        from robocourse.grader.kernels.executor import _worker_context

        alone = _worker_context().get_start_method()
        stop = threading.Event()
        other = threading.Thread(target=stop.wait)
        other.start()
        beside = _worker_context().get_start_method()
        stop.set()
        other.join()
        print(json.dumps({"alone": alone, "beside": beside}))
        """
    )
    assert figures == {"alone": "fork", "beside": "spawn"}


@needs_sandbox
def test_a_forked_child_forgets_the_parents_zygote_and_stops_nothing():
    figures = run_script(
        """
        import json, os
        from robocourse.grader.kernels import forkserver

        zygote = forkserver.shared_zygote()
        zygote.wait_ready()
        reader, writer = os.pipe()
        pid = os.fork()
        if pid == 0:
            seen = {"registry": len(forkserver._zygotes), "retired": not forkserver._parents[0].alive()}
            forkserver.close_zygotes()  # as a worker does on its way out
            os.write(writer, json.dumps(seen).encode())
            os._exit(0)
        os.close(writer)
        child = json.loads(os.read(reader, 4096))
        os.waitpid(pid, 0)
        figures = dict(child, parent_alive=zygote.alive(), parent_answers=zygote._request({"op": "ping"})[0]["ok"])
        print(json.dumps(figures))
        """
    )
    assert figures == {"registry": 0, "retired": True, "parent_alive": True, "parent_answers": True}


@needs_sandbox
def test_a_batch_from_a_single_threaded_process_grades_on_forked_workers():
    figures = run_script(
        """
        import json, os
        from nbformat.v4 import new_code_cell, new_notebook
        from robocourse.grader.kernels.executor import ExecutionJob, LocalExecutor

        def job(index):
            nb = new_notebook(cells=[new_code_cell(f"R = {index}")])
            return ExecutionJob(f"s{index}", nb, [{"name": "R", "encoding": {"type": "numeric"}}])

        if __name__ == "__main__":
            commands = set()
            with LocalExecutor(jobs=2) as executor:
                results = dict(executor.run([job(index) for index in range(4)]))
                for process, _ in executor._workers.values():
                    with open(f"/proc/{process.pid}/cmdline", "rb") as handle:
                        commands.add(handle.read() == open("/proc/self/cmdline", "rb").read())
            print(json.dumps({
                "statuses": sorted(result.status for result in results.values()),
                "answers": sorted(result.answers["R"]["value"] for result in results.values()),
                "workers_are_forks": sorted(commands),
            }))
        """,
        timeout=300,
    )
    assert figures["statuses"] == ["graded"] * 4
    assert figures["answers"] == [0, 1, 2, 3]
    assert figures["workers_are_forks"] == [True]  # a fork keeps its parent's command line
