"""The forked kernel (``grader/kernels/kernel.py``, one thread around IPython's shell) against a
started ipykernel (the bwrap path): the same cells give the same outputs."""

import asyncio
import re

import pytest
from nbformat.v4 import new_code_cell, new_notebook

from robocourse.grader.kernels.sandbox import KernelSandbox, Limits, sandbox_unavailable_reason

pytestmark = pytest.mark.skipif(
    sandbox_unavailable_reason() is not None, reason=f"no sandbox here: {sandbox_unavailable_reason()}"
)

CELLS = [
    "print('out')\nimport sys\nprint('err', file=sys.stderr)",
    "1 + 1",
    "from IPython.display import HTML, Math, display\ndisplay(Math(r'\\theta'))\ndisplay(HTML('<b>x</b>'))",
    "def f():\n    return 1 / 0\nf()",
    "!echo from the shell",
    "%matplotlib inline\nimport matplotlib.pyplot as plt\nplt.plot([1, 2])\nplt.show()",
    "input('your answer: ')",
    "import sys\nprint(type(get_ipython()).__name__, __name__, sys.stdout.isatty())\n"
    "print(sys.stdout.encoding, sys.stdout.name, sys.stderr.name)",
    "import warnings\nwarnings.warn('careful')",
    "raise SystemExit(3)",
    "from IPython.display import clear_output\nprint('a')\nclear_output()\nprint('b')",
    "x = 2\nx",
    "import asyncio\nawait asyncio.sleep(0)\n'awaited'",
    "%%capture captured\nprint('hidden')",
    "print(captured.stdout.strip())",
    "import numpy as np\nnp.arange(3)",
    "class Shown:\n    def _repr_html_(self):\n        return '<i>shown</i>'\n"
    "    def __repr__(self):\n        return 'Shown'\nShown()",
    "get_ipython().kernel is not None, get_ipython().execution_count",
    "import sys\nhasattr(sys.stdout, 'buffer'), sys.stdout.writable(), sys.stdout.readable(), sys.stdout.closed",
    "import signal, os\nos.kill(os.getpid(), signal.SIGINT)\nimport time\ntime.sleep(1)",
    "import os\nos.write(1, b'written to fd 1\\n')\n_ = os.system('echo from a child process')",
]
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def _normal(output) -> dict:
    """What a reader of the notebook sees of an output (the figure's pixels aside)."""
    kind = output["output_type"]
    if kind == "stream":
        return {"stream": output["name"], "text": output["text"]}
    if kind == "error":  # the cell's part of the traceback (the kernels' own frames differ)
        lines = _ANSI.sub("", "\n".join(output["traceback"])).splitlines()
        cell = [line for index, line in enumerate(lines) if not any(x.startswith("File ") for x in lines[: index + 1])]
        return {"error": output["ename"], "evalue": output["evalue"], "traceback": cell}
    data = output.get("data", {})
    return {
        kind: sorted(data),
        "text": data.get("text/plain"),
        "html": data.get("text/html"),
        "latex": data.get("text/latex"),
    }


async def _outputs(sandbox, cells):
    from nbclient import NotebookClient

    manager, client = await sandbox.ready()
    client.allow_stdin = False  # as the grader's client (execute._run)
    nb = new_notebook(cells=[new_code_cell(source) for source in cells])
    runner = NotebookClient(nb, km=manager, allow_errors=True, timeout=60, iopub_timeout=5, shutdown_kernel="immediate")
    runner.kc = client
    runner.reset_execution_trackers()
    try:
        for index, cell in enumerate(nb.cells):
            await runner.async_execute_cell(cell, index, store_history=False)
    finally:
        await sandbox.close()
        sandbox.remove_files()
    return [_coalesced([_normal(output) for output in cell.outputs]) for cell in nb.cells]


def _coalesced(outputs) -> list:
    """Consecutive text of one stream as one output, as a notebook shows it (how a kernel cuts
    its stream into messages is its own)."""
    shown = []
    for output in outputs:
        if shown and "stream" in output and shown[-1].get("stream") == output["stream"]:
            shown[-1] = dict(shown[-1], text=shown[-1]["text"] + output["text"])
        else:
            shown.append(output)
    return shown


@pytest.fixture(scope="module")
def both():
    from robocourse.grader.kernels.forkserver import ForkedKernelSandbox, Zygote

    limits = Limits(notebook_timeout_s=120)
    zygote = Zygote()
    try:
        forked = asyncio.run(_outputs(ForkedKernelSandbox(limits, zygote=zygote), CELLS))
    finally:
        zygote.close()
    started = asyncio.run(_outputs(KernelSandbox(limits), CELLS))
    return started, forked


@pytest.mark.parametrize("index", range(len(CELLS)), ids=[source.split("\n")[0][:30] for source in CELLS])
def test_a_forked_kernel_shows_what_a_started_ipykernel_shows(both, index):
    started, forked = both
    assert forked[index] == started[index], CELLS[index]


def test_the_outputs_compared_are_the_expected_ones(both):
    """The comparison is not vacuous: the started kernel's outputs are the ones a notebook shows."""
    started, _ = both
    assert started[0] == [{"stream": "stdout", "text": "out\n"}, {"stream": "stderr", "text": "err\n"}]
    assert started[3][0]["error"] == "ZeroDivisionError"
    assert [out["display_data"] for out in started[5] if "display_data" in out] == [["image/png", "text/plain"]]
    assert started[6][0]["error"] == "StdinNotImplementedError"
    assert started[10] == [{"stream": "stdout", "text": "b\n"}]
    assert started[12][0]["text"] == "'awaited'"
    assert started[-1] == [{"stream": "stdout", "text": "written to fd 1\nfrom a child process\n"}]


def test_output_from_two_threads_at_once_arrives_whole():
    """What reaches file descriptor 1 while the cell displays (two threads publishing on one
    socket) all arrives, and the kernel goes on."""
    from robocourse.grader.kernels.forkserver import ForkedKernelSandbox, Zygote

    cells = [
        "import os, threading\nfrom IPython.display import display\n"
        "def spam():\n    for _ in range(2000):\n        os.write(1, b'x' * 100 + b'\\n')\n"
        "writer = threading.Thread(target=spam)\nwriter.start()\n"
        "for i in range(300):\n    display(i)\nwriter.join()",
        "print('alive')",
    ]
    zygote = Zygote()
    try:
        first, second = asyncio.run(_outputs(ForkedKernelSandbox(Limits(), zygote=zygote), cells))
    finally:
        zygote.close()
    text = "".join(output.get("text", "") for output in first if output.get("stream") == "stdout")
    assert text == ("x" * 100 + "\n") * 2000
    assert [output["text"] for output in first if "display_data" in output] == [str(i) for i in range(300)]
    assert second == [{"stream": "stdout", "text": "alive\n"}]


def test_a_cell_that_closes_its_descriptors_leaves_a_quiet_kernel():
    """Closing descriptors 1 and 2 (and the pipes behind them) neither stops print nor sets the
    kernel spinning: the next cell, asleep for a second, costs next to no CPU."""
    from robocourse.grader.kernels.execute import execute_notebook_async
    from robocourse.grader.kernels.forkserver import ForkedKernelSandbox, Zygote

    nb = new_notebook(
        cells=[
            new_code_cell("import os\nos.close(1)\nos.close(2)"),
            new_code_cell(  # and the pipes' other ends, which the kernel reads
                "for fd in os.listdir('/proc/self/fd'):\n"
                "    try:\n"
                "        if os.readlink(f'/proc/self/fd/{fd}').startswith('pipe:'):\n"
                "            os.close(int(fd))\n"
                "    except OSError:  # the listing's own descriptor, gone\n"
                "        pass"
            ),
            new_code_cell("import time\ntime.sleep(1)\nanswer = 42"),
            new_code_cell("print('still printing')"),
        ]
    )
    zygote = Zygote()
    try:
        sandbox = ForkedKernelSandbox(Limits(), zygote=zygote)
        requests = [{"name": "answer", "encoding": {"type": "numeric"}}]
        result = asyncio.run(execute_notebook_async(nb, requests, Limits(), sandbox=sandbox))
    finally:
        zygote.close()
    assert result.status == "graded", (result.reason, result.log)
    assert "still printing" in result.log
    assert [cell["error"] for cell in result.cells] == [None] * 4, result.cells
    asleep = result.cells[2]
    assert asleep["cpu_seconds"] < 0.5, result.cells
