"""viz.sink: where streams go — display checks, the viewer binary, serving on this machine, the notebook widget."""

import json
import socket
import subprocess
import sys
import textwrap
import time
import urllib.request

import pytest

pytest.importorskip("rerun")

from robocourse.viz import sink


def test_display_detection():
    assert not sink.display_available({}, "linux")
    assert sink.display_available({"WAYLAND_DISPLAY": "wayland-0"}, "linux")
    assert sink.display_available({}, "win32")


def test_the_wheel_ships_a_viewer_binary():
    path = sink.viewer_executable()
    assert path is not None and path.endswith(("rerun", "rerun.exe"))


def test_two_sinks_at_once_are_refused():
    with pytest.raises(sink.SinkError, match="one of --spawn and --serve"):
        sink.open_stream("x", spawn=True, serve=True)
    with pytest.raises(sink.SinkError, match="one of --serve and --save"):
        sink.open_stream("x", serve=True, save="a.rrd")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serve_starts_grpc_and_web_viewer_on_this_machine(tmp_path):
    grpc_port, web_port = _free_port(), _free_port()
    # in a child process, so the servers end with it
    code = textwrap.dedent(f"""
        from robocourse.viz.demos import run_demo
        s = run_demo("arm", serve=True, samples=11, keep_serving=60.0, grpc_port={grpc_port}, web_port={web_port},
                     announce=lambda sink: print(sink.url, sink.web_url, flush=True))
    """)
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = child.stdout.readline().split()
        assert line and line[0] == f"rerun+http://127.0.0.1:{grpc_port}/proxy"
        assert line[1].startswith(f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp")
        deadline = time.monotonic() + 20
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{web_port}/", timeout=2) as response:
                    assert response.status == 200
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()


@pytest.mark.slow
def test_notebook_viewer_is_inline_and_offline(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell(
            textwrap.dedent("""
        import os
        os.environ.pop("RERUN_NOTEBOOK_ASSET", None)
        from robocourse.viz.demos import run_demo
        summary = run_demo("arm", notebook=True, samples=21)
        import rerun_notebook
        print(summary.sink.kind, summary.samples["world/robot"], str(rerun_notebook.ESM_MOD)[:8] != "https://")
    """)
        )
    ]
    from robocourse.grader.kernels.client import tolerate_lost_wakeups

    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3")
    client.on_notebook_start = lambda notebook: tolerate_lost_wakeups(client.kc)  # a widget cell
    client.execute()
    outputs = nb.cells[0].outputs
    widgets = [
        o
        for o in outputs
        if o.output_type == "display_data" and "application/vnd.jupyter.widget-view+json" in o.get("data", {})
    ]
    assert widgets, json.dumps(outputs)[:500]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "notebook 21 True" in text
