"""`robocourse.course.helpers` (what every chapter imports) and `robocourse.course.percent` (its sources)."""

from __future__ import annotations

import doctest
import json

import nbformat
import pytest

from robocourse.course import export, helpers, percent
from robocourse.grader.kernels.client import tolerate_lost_wakeups


@pytest.mark.parametrize("module", [helpers, percent, export], ids=lambda m: m.__name__)
def test_doctests(module):
    assert doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE).failed == 0


def test_compare_labels_the_reference_and_keeps_the_result(capsys):
    helpers.compare("t-notes", [1.0, 2.0], [1.0, 2.0], against="notes")
    helpers.compare("t-method", [1.0], [1.5], against="Newton-Euler")
    out = capsys.readouterr().out
    assert "notes:" in out and "Newton-Euler:" in out
    assert out.count("agree") == 1 and "DIFFER" in out
    assert helpers.checks["t-notes"] == [1.0, 2.0]


def test_compare_needs_a_source_and_errata_belong_to_the_notes(capsys):
    with pytest.raises(TypeError):
        helpers.compare("x", 1.0, 1.0)  # against= is required
    with pytest.raises(ValueError, match="erratum corrects the notes"):
        helpers.compare("x", 1.0, 2.0, against="closed form", erratum=1.0)
    helpers.compare("x", 1.0, 2.0, against="notes", erratum=1.0)
    out = capsys.readouterr().out
    assert "erratum" in out and "agree" in out


def test_outside_a_kernel_sliders_draw_once_at_the_starts():
    seen = []
    assert helpers.sliders(lambda a, b: seen.append((a, b)) or a + b, a=(0, 1, 0.1, 0.5), b=(0, 2, 1, 2)) == 2.5
    assert seen == [(0.5, 2)]
    with pytest.raises(ValueError, match="low <= start <= high"):
        helpers.sliders(lambda a: a, a=(0, 1, 0.1, 3))


def test_dh_table_labels_every_column():
    from robocourse.robots import load_robot

    table = helpers.dh_table(load_robot("rrp_table31"))
    markdown = table._repr_markdown_()
    assert "| link | joint | a (m) | α (deg) | d (m) | θ (deg) |" in markdown
    assert "| 3 | prismatic | 0 | 0 | d3 | 0 |" in markdown


def test_percent_format_errors_name_the_line():
    with pytest.raises(percent.PercentFormatError, match="line 1"):
        percent.read_percent("x = 1\n# %%\ny = 2\n")
    with pytest.raises(percent.PercentFormatError, match="line 3"):
        percent.read_percent("# %% [markdown]\n# text\nnot commented\n")
    cells, meta = percent.read_percent("# ---\n# a:\n#   b: 3\n# ---\n\n# %% one\nx = 1\n")
    assert meta == {"a": {"b": 3}} and cells[0].key == "one"


def _run_in_kernel(cells, tmp_path):
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.on_notebook_start = lambda notebook: tolerate_lost_wakeups(client.kc)
    client.execute()
    return nb


@pytest.mark.slow
def test_in_a_kernel_the_default_drawing_is_ordinary_output_and_a_slider_redraws_it_in_place(tmp_path, monkeypatch):
    pytest.importorskip("ipywidgets")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = _run_in_kernel(
        [
            "from robocourse.course.helpers import sliders, plt\n"
            "def draw(a):\n"
            "    print(f'a = {a:g}')\n"
            "    fig, ax = plt.subplots(); ax.plot([0, 1], [0, a]); plt.show()\n"
            "    return a\n"
            "first = sliders(draw, a=(0, 10, 1, 3))",
            # move the slider as a student would (the front end sets the widget's value)
            "import gc, ipywidgets\n"
            "(slider,) = [w for w in gc.get_objects() if isinstance(w, ipywidgets.FloatSlider)]\n"
            "slider.value = 7\n"
            "print(first)",
        ],
        tmp_path,
    )
    outputs = nb.cells[0].outputs
    kinds = [sorted(o.get("data", {})) for o in outputs]
    assert ["application/vnd.jupyter.widget-view+json", "text/plain"] in kinds
    assert any("image/png" in k for k in kinds)  # a static viewer sees the figure
    widget = next(o for o in outputs if "application/vnd.jupyter.widget-view+json" in o["data"])
    assert "run the notebook to move them" in widget["data"]["text/plain"]
    texts = [o["data"]["text/plain"] for o in outputs if list(o.get("data", {})) == ["text/plain"]]
    assert texts == ["a = 7"]  # redrawn in place by the slider
    assert nb.cells[1].outputs[0]["text"].strip() == "3"  # the first drawing's result


@pytest.mark.slow
def test_show_demo_keeps_a_still_and_the_recording_and_replay_reads_it_back(tmp_path, monkeypatch):
    pytest.importorskip("rerun_notebook")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("RERUN_NOTEBOOK_ASSET", raising=False)
    nb = _run_in_kernel(
        ["from robocourse.course.helpers import show_demo\nsummary = show_demo('arm', samples=21)"], tmp_path
    )
    nb.cells[0]["id"] = "demo-cell"
    saved = [o for o in nb.cells[0].outputs if helpers.RRD_MIME in o.get("data", {})]
    assert len(saved) == 1 and "image/png" in saved[0]["data"]
    text = nbformat.writes(nb)
    assert len(text) < 1_000_000  # the recording, not the viewer's script
    path = tmp_path / "executed.ipynb"
    path.write_text(text)
    recordings = helpers.saved_recordings(path)
    assert list(recordings) == ["demo-cell"]
    rrd = tmp_path / "back.rrd"
    rrd.write_bytes(recordings["demo-cell"])
    from robocourse.viz.rrd import read_rrd

    contents = read_rrd(rrd)
    assert any(p.endswith("end_effector") for p in contents.entity_paths)
    assert (
        json.loads(text)["metadata"].get("widgets") is None or len(json.dumps(json.loads(text)["metadata"])) < 100_000
    )


@pytest.mark.slow
def test_joint_sliders_stream_each_move_to_the_3d_viewer(tmp_path, monkeypatch):
    pytest.importorskip("rerun_notebook")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("RERUN_NOTEBOOK_ASSET", raising=False)
    nb = _run_in_kernel(
        [
            "import numpy as np\n"
            "from robocourse.course.helpers import arm_sliders\n"
            "from robocourse.robots import load_robot\n"
            "pose = arm_sliders(load_robot('two_link_planar'), np.radians([30.0, 45.0]))",
            # no front end here, so the viewer queues what it is sent until it is ready: count that
            "import gc, ipywidgets, rerun_notebook\n"
            "(viewer,) = [w for w in gc.get_objects() if isinstance(w, rerun_notebook.Viewer)]\n"
            "before = sum(len(b or []) for _, b in viewer._event_queue)\n"
            "slider = [w for w in gc.get_objects()\n"
            "          if isinstance(w, ipywidgets.FloatSlider) and w.description == 'q2_deg'][0]\n"
            "slider.value = 90.0\n"
            "after = sum(len(b or []) for _, b in viewer._event_queue)\n"
            "print(before, after)",
        ],
        tmp_path,
    )
    before, after = map(int, nb.cells[1].outputs[-1]["text"].split())
    assert before >= 1 and after > before  # the new pose went to the viewer
    images = [o for o in nb.cells[0].outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1  # the drawing a static viewer shows
