"""The chapter notebooks: valid, shipped without outputs, up to date with their build script and
the catalogue, and each one executed top to bottom (headless, offline, warnings as errors)
with the worked examples' numbers read back from the kernel and checked against the notes
(or the documented erratum, docs/errata.md)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from robocourse.course.helpers import RRD_MIME
from robocourse.grader.kernels.client import tolerate_lost_wakeups

nbformat = pytest.importorskip("nbformat")

ROOT = Path(__file__).resolve().parents[1]
COURSE = ROOT / "course"
NOTEBOOK_PATHS = sorted(COURSE.glob("*.ipynb"))

# The time budget of each notebook: 60 s of the kernel's CPU time (what the notebook computes,
# imports included).  On an idle machine every notebook runs in under 40 s of wall-clock time,
# the largest costs being the inline rerun viewers and chapter 11's sympy derivation; CPU time
# is what the test holds to, because wall-clock time on a shared CI machine running the other
# tests beside these varies tenfold.  A hung cell still fails, after CELL_TIMEOUT seconds.
CPU_BUDGET = 60.0
CELL_TIMEOUT = 300.0

MARKER = "ROBOCOURSE-CHECKS:"

# Run first in the kernel: every warning is an error, except these, which are known and harmless.
WARNINGS_AS_ERRORS = """
import warnings
warnings.simplefilter("error")
# jupyter_client's own deprecation of naive datetimes, raised in the kernel's messaging thread
warnings.filterwarnings("ignore", category=DeprecationWarning, module="jupyter_client")
warnings.filterwarnings("ignore", category=DeprecationWarning, module="ipykernel")
# ipykernel's shutdown handler warns about its own API while the test closes the kernel
warnings.filterwarnings("ignore", category=PendingDeprecationWarning, module="ipykernel")
"""

READ_BACK = f"""
import json as _json, sys as _sys, time as _time
_viewer = _sys.modules.get("rerun_notebook")
print({MARKER!r} + _json.dumps({{
    "checks": _sys.modules["robocourse.course.helpers"].checks,
    "cpu_seconds": _time.process_time(),
    "viewer_offline": None if _viewer is None else (not str(_viewer.ESM_MOD).startswith(("http://", "https://"))
                                                    or str(_viewer.ESM_MOD).startswith(("http://localhost:", "http://127.0.0.1:"))),
}}))
"""

# The notes' worked examples: name in `checks` -> (expected, absolute tolerance).  Printed numbers
# at the notes' rounding; where the notes are wrong, the right value with its erratum number.
GOLDEN = {
    "01-introduction": {
        "fk-two-link": (
            [np.cos(np.pi / 6) + np.cos(np.radians(75)), np.sin(np.pi / 6) + np.sin(np.radians(75))],
            1e-12,
        ),
        "manipulability-at-theta2-0": (0.0, 1e-9),
    },
    "02-kinematics": {
        "tutorial-2.1": ([[0.766, -0.643, 0], [0.643, 0.766, 0], [0, 0, 1]], 5e-4),
        "tutorial-2.2": ([[1, 0, 0], [0, 0.5, 0.866], [0, -0.866, 0.5]], 5e-4),
        "fig-2.8": ([1, 1, 0], 1e-12),
        "fig-2.14": ([0, 2, 2], 1e-12),
        "tutorial-2.4": ([-7.32, 2.33, 4], 5e-3),
        "tutorial-2.6": ([3, 4.24, 0], 5e-3),
        "tutorial-2.7": ([[0, 0, -1], [0.866, 0.5, 0], [0.5, -0.866, 0]], 5e-4),
        "tutorial-2.8-T30": ([[0, 1, 0, -0.5], [1, 0, 0, 1.5], [0, 0, -1, 3], [0, 0, 0, 1]], 1e-12),
        "table-2.1-zero-pose": ([0.2, 0, 0], 1e-12),
        "tutorial-2.18-solutions": (8, 0),
        "eq-2.12-zyx": (
            np.array([[0.8138, -0.4410, 0.3785], [0.4698, 0.8826, 0.0180], [-0.3420, 0.1632, 0.9254]]),
            5e-4,
        ),
        "zyx-inverse-positive-deg": ([30.0, 20.0, 10.0], 1e-9),
        "elbow-ik-steps": ([30.0, 40.0, -60.0, 20.0, 50.0, 10.0], 1e-9),  # section 2.8.2's six steps, by hand
        "elbow-ik-branches": (8, 0),
        "section-2.4.2-dot-products": ([[0.766, -0.6428, 0], [0.6428, 0.766, 0], [0, 0, 1]], 5e-4),
        "tutorial-2.3-matches": (True, None),
    },
    "03-jacobian": {
        # J at q = (30°, 1.5 m): [-q2 s1, c1; q2 c1, s1; 1, 0]
        "example-3.1": ([[-0.75, np.sqrt(3) / 2], [1.5 * np.sqrt(3) / 2, 0.5], [1, 0]], 1e-12),
        # erratum #3: J21 = C1 S2 d3, J32 = d3 S2 at q = (0.4, 0.9, 0.7)
        "example-3.2-J21": (np.cos(0.4) * np.sin(0.9) * 0.7, 1e-12),
        "example-3.2-J32": (0.7 * np.sin(0.9), 1e-12),
        "two-link-manipulability-at-0": (0.0, 1e-9),
        "section-3.2-two-link": ([[-0.5 - 1.0, -1.0], [np.sqrt(3) / 2, 0.0]], 1e-12),  # at (30°, 60°)
        "tutorial-3-three_link_planar-methods-agree": (True, None),
        "tutorial-3-elbow-methods-agree": (True, None),
    },
    "04-trajectory-planning": {
        "example-4.1": ([15, 0, 20, -4.44], 5e-3),
        "example-4.1-max-velocity": (30.0, 1e-9),  # printed 30.03 from the rounded a3: erratum #4
        "example-4.2": ([[15, 0, 3.75, 0.625], [35, 22.5, 7.5, -4.375]], 5e-4),
        "example-4.3": ([15, 0, 0, 22.2222, -11.1111, 1.4815], 5e-5),
        "example-4.4": ([15, 0, 1.25, 3.125, -0.625], 5e-4),
        "example-4.5a-minimum-acceleration": (26.667, 5e-4),
        "example-4.5b": ([1.0, 30.0], 1e-9),
        "example-4.5c": ([0.5, 24.0], 1e-9),
        "example-4.6-start": ([11.392, -82.747], 5e-4),
        "example-4.6-goal": ([70.508, -55.598], 5e-4),  # printed -55.998: erratum #5
        "example-4.6-theta1": ([73.895, -55.4212, 11.0842], 5e-3),
        "example-4.6-theta2": ([33.9367, -25.4525, 5.0905], 5e-4),  # printed 33.4362 ...: erratum #6
        "example-4.7-y": ([-0.75, 0, 0, 2.4375, -1.8281, 0.3656], 5e-5),
        "tutorial-4.3": ([[5, 0, 12.5, -2.5], [15, 17.5, 40, -32.5]], 5e-4),  # eq. 4.8 solved numerically
        "section-4.2-unreachable-samples": (35, 0),  # the line 0.1 m from the base, inner reach 0.4 m
        "section-4.2-branch-switches": (1, 0),
        "tutorial-4.2-samples": (
            [[57.78, 13.332, 6.668], [72.22, 13.34, -6.664], [80, 0, -20]],
            1e-2,
        ),  # printed from rounded a3
        "tutorial-4.4": ([0, 0, 5, 24.44, -13.33, 1.85], 5e-3),
        "tutorial-4.5-blend-time": (1.0, 1e-9),
        "tutorial-4.6b-angles": ([[143.13, -143.13], [65.83, -103.59]], 5e-3),  # erratum #7
    },
    "05-equations-of-motion": {
        "example-5.1-det-xy": ("-d", None),
        "table-11.1-M-symmetric": (True, None),
        # section 5.3: the polar robot's two Lagrange equations collected into M q̈ + C + G
        "section-5.3-polar-M": ("[[I + m*r**2, 0], [0, m]]", None),
        "section-5.3-polar-C": ("[[2*m*r*rdot*thetadot, -m*r*thetadot**2]]", None),
        "section-5.3-two-link-assembly-error": (0.0, 1e-9),
    },
    "06-transform-derivatives": {
        "eq-6.19-revolute-Q": ([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]], 0),
        "eq-6.20-prismatic-Q": ([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]], 0),
        "U-finite-difference-error": (0.0, 1e-8),
    },
    "07-pseudo-inertia-matrices": {
        "fig-7.1-cuboid": ([2 / 12 * 0.05, 2 / 12 * 0.10, 2 / 12 * 0.13], 1e-12),
        "fig-7.1-cylinder": ([2 / 12 * (3 * 0.0025 + 0.16)] * 2 + [0.0025], 1e-12),
        "rod-about-end-Izz": (1 / 3, 1e-4),
        # the L bracket about its corner: both bars lie on the axes, so the products vanish there (eq. 7.10)
        "eq-7.10-products": ([0.2 / 15, 0.8 / 15, 1.0 / 15, 0.0, 0.0, 0.0], 1e-4),
    },
    "08-control-architecture": {
        "feedforward-reduces-error": (True, None),  # by more than half, with a 0.5 kg payload unmodelled
        "axis-velocity-ff-reduces-error": (True, None),  # the cascaded P/PI loop of Fig. 8.4, by more than half
        "axis-torque-ff-reduces-error": (True, None),  # and the torque feedforward halves it again
        "eq-8.5-matrix-form": ([14.185, 0.8747], 5e-4),  # M q̈ + C + G assembled from eqs. 8.2-8.4, 8.8
    },
    "09-virtual-work": {
        "example-9.1": (2.0 + 10.0 * 0.5 * 0.5, 1e-12),
        "example-9.2-B": ([[1, -1], [0, 1]], 0),
        "two-link-horizontal-holding": ([19.62, 4.905], 1e-9),
    },
    "10-inverse-dynamics": {
        # uniform 1 kg, 1 m rods at q = (30°, 60°), q̇ = (1, -0.5): the closed form in the notebook's text
        "two-link-M": ([[5 / 3 + 0.5, 1 / 3 + 0.25], [1 / 3 + 0.25, 1 / 3]], 1e-12),
        "two-link-C": ([np.sin(np.pi / 3) * 0.375, np.sin(np.pi / 3) * 0.5], 1e-12),
        "two-link-G": ([9.81 * 1.5 * np.cos(np.pi / 6), 0.0], 1e-12),
        "eq-10.6-G": ([9.81 * 1.5 * np.cos(np.pi / 6), 0.0], 1e-12),  # built link by link (section 10.2)
        "section-10.3-particles": ([1.4414, 0.8747], 5e-4),  # Newton on 2000 particles per rod
        "eq-10.21-M": ([[5 / 3 + 0.5, 1 / 3 + 0.25], [1 / 3 + 0.25, 1 / 3]], 1e-12),
    },
    "11-lagrangian-mechanics": {
        "example-11.1-M": ([[0.26]], 1e-12),
        "example-11.1-G": ([4.905], 1e-12),
        "figure-11.2-settles": (-90.0, 1.0),
        "example-11.4-faster-needs-more": (True, None),  # Example 11.4 run at ω = 2π against π
    },
    "A-matrix-inversion": {
        "example-A.1-det": (5, 0),
        "example-A.1-cofactors": ([[5, 0, 0], [-3, 2, -1], [-1, -1, 3]], 0),
        "example-A.1-inverse": ([[1, -0.6, -0.2], [0, 0.4, -0.2], [0, -0.2, 0.6]], 1e-15),
    },
}


def _ids(paths):
    return [p.stem for p in paths]


# ------------------------------------------------------------------------------ static checks (fast)


def test_one_notebook_per_chapter_and_the_appendix():
    stems = {p.stem.split("-")[0] for p in NOTEBOOK_PATHS}
    assert stems == {f"{n:02d}" for n in range(1, 12)} | {"A"}
    assert set(GOLDEN) == {p.stem for p in NOTEBOOK_PATHS}


@pytest.mark.parametrize("path", NOTEBOOK_PATHS, ids=_ids(NOTEBOOK_PATHS))
def test_valid_v4_without_outputs(path):
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    nbformat.validate(nb)
    assert nb.nbformat == 4
    assert nb.metadata["kernelspec"]["name"] == "python3"
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name}: outputs left in a cell"
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    assert nb.cells[-1].source.startswith("## Try it")


def test_committed_notebooks_equal_a_fresh_build(tmp_path):
    # the .ipynb files are generated by course/_build.py: a stale one means someone forgot to rebuild
    from robocourse.course import _build

    for path in _build.build(out_dir=tmp_path):
        committed = COURSE / path.name
        assert committed.read_text() == path.read_text(), (
            f"{path.name} is stale: run python -m robocourse.course._build"
        )


def test_try_it_names_every_exercise_of_the_chapter():
    from robocourse.course._build import chapters
    from robocourse.exercises.catalogue import REGISTRY

    for stem, chapter in [(c.stem, c.number) for c in chapters()]:
        try_it = nbformat.read(COURSE / f"{stem}.ipynb", as_version=4).cells[-1].source
        for entry in REGISTRY:
            if entry.chapter == chapter:
                assert f"`{entry.id}`" in try_it, (stem, entry.id)
        assert ("robocourse new-exercise" in try_it) or ("no exercise" in try_it)


def test_sources_are_python_in_the_percent_format():
    from robocourse.course import _build
    from robocourse.course.percent import read_percent, write_percent

    sources = _build.chapters()
    assert [c.stem for c in sources] == [p.stem for p in NOTEBOOK_PATHS]
    for chapter in sources:
        text = chapter.source.read_text()
        compile(text, str(chapter.source), "exec")  # a linter and an editor see plain Python
        cells, metadata = read_percent(text)
        assert write_percent(cells, metadata) == text, f"{chapter.source.name} does not round-trip"
        assert metadata["jupyter"]["kernelspec"]["name"] == "python3"
        setup = next(c.source for c in cells if c.kind == "code")
        assert setup.startswith("from robocourse.course.helpers import ") and "\n" not in setup


def test_shipped_notebooks_are_trusted_clean():
    # Jupyter trusts a cell without rich output; a shipped notebook has none, so it opens trusted
    # without a signature (nothing stale to fail the check)
    from nbformat.sign import NotebookNotary

    notary = NotebookNotary.__new__(NotebookNotary)  # check_cells keeps no state: no secret file is made
    for path in NOTEBOOK_PATHS:
        nb = nbformat.read(path, as_version=4)
        assert notary.check_cells(nb), path.name
        assert all("trusted" not in c.metadata for c in nb.cells)


def test_cell_ids_are_stable_unique_and_named_after_the_chapter(tmp_path):
    from robocourse.course import _build

    first, second = _build.notebooks(), _build.notebooks()
    for stem, nb in first.items():
        ids = [c["id"] for c in nb.cells]
        assert ids == [c["id"] for c in second[stem].cells]
        assert len(set(ids)) == len(ids)
        assert all(i.startswith(f"ch{stem.split('-')[0].lower()}-") for i in ids), ids
    committed = nbformat.read(COURSE / "04-trajectory-planning.ipynb", as_version=4)
    assert committed.cells[-1]["id"] == "ch04-try-it"


def test_metadata_is_what_the_kernel_reports_so_opening_does_not_modify():
    # a front end rewrites kernelspec and language_info from the running kernel: equal values
    # (but the interpreter's version, which no shipped file can know) leave the notebook unmodified
    from ipykernel.ipkernel import IPythonKernel
    from ipykernel.kernelspec import get_kernel_dict

    reported = {k: v for k, v in IPythonKernel.language_info.items() if k != "version"}
    for path in NOTEBOOK_PATHS:
        nb = json.loads(path.read_text())
        assert nb["metadata"]["language_info"] == reported, path.name
        assert nb["metadata"]["kernelspec"]["display_name"] == get_kernel_dict()["display_name"]
        assert set(nb["metadata"]) == {"kernelspec", "language_info"}
        assert nb["nbformat"] == 4 and nb["nbformat_minor"] == 5


# ------------------------------------------------------------------------------ execution


def execute(path: Path, workdir: Path) -> tuple[dict, list, float]:
    """Run the notebook in a fresh kernel; returns (read-back data, executed cells, seconds)."""
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(WARNINGS_AS_ERRORS))
    nb.cells.append(nbformat.v4.new_code_cell(READ_BACK))
    start = time.monotonic()
    client = nbclient.NotebookClient(
        nb, timeout=CELL_TIMEOUT, kernel_name="python3", resources={"metadata": {"path": str(workdir)}}
    )
    # a slider cell's reply could otherwise sit unseen until CELL_TIMEOUT (see the function)
    client.on_notebook_start = lambda notebook: tolerate_lost_wakeups(client.kc)
    client.execute()
    seconds = time.monotonic() - start
    lines = [
        line
        for cell in nb.cells
        if cell.cell_type == "code"
        for o in cell.outputs
        if o.output_type == "stream"
        for line in o.text.splitlines()
        if line.startswith(MARKER)
    ]
    assert len(lines) == 1
    return json.loads(lines[0][len(MARKER) :]), nb.cells, seconds


def _printed(cells) -> str:
    """Everything a notebook printed: its streams and the text a slider drawing shows in place."""
    return "".join(
        o.text if o.output_type == "stream" else o.get("data", {}).get("text/plain", "")
        for c in cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type != "error"
    )


def _assert_close(name, actual, expected, tol):
    if tol is None:
        assert actual == expected, name
    else:
        np.testing.assert_allclose(
            np.asarray(actual, dtype=float), np.asarray(expected, dtype=float), rtol=0, atol=tol, err_msg=name
        )


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOK_PATHS, ids=_ids(NOTEBOOK_PATHS))
def test_notebook_runs_and_matches_the_notes(path, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")  # headless; the notebooks draw inline
    # unset, so the test sees whether the notebook itself keeps the viewer's assets offline
    monkeypatch.delenv("RERUN_NOTEBOOK_ASSET", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    data, cells, seconds = execute(path, tmp_path)
    assert data["cpu_seconds"] < CPU_BUDGET, (
        f"{path.name} used {data['cpu_seconds']:.0f} s of CPU (budget {CPU_BUDGET:.0f} s; {seconds:.0f} s wall-clock)"
    )

    stderr = [
        o.text
        for c in cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type == "stream" and o.name == "stderr"
    ]
    assert not stderr, f"{path.name} wrote to stderr: {stderr[0][:300]}"
    printed = _printed(cells)
    assert "DIFFER" not in printed, "a worked example disagrees with the notes (see the notebook's compare lines)"

    checks = data["checks"]
    for name, (expected, tol) in GOLDEN[path.stem].items():
        assert name in checks, f"{path.name} does not compute {name}"
        _assert_close(name, checks[name], expected, tol)
    # static and offline: every interactive cell leaves an ordinary image of its default state,
    # and the executed notebook keeps 3-D views as recordings, not as the viewer's script
    for cell in cells:
        if cell.cell_type == "code" and any(
            f"{name}(" in cell.source for name in ("sliders", "show_demo", "arm_sliders")
        ):
            # an image of the default state; a slider that only prints leaves its text the same way
            static = [
                o
                for o in cell.outputs
                if "image/png" in o.get("data", {})
                or (o.get("output_type") == "display_data" and list(o.get("data", {})) == ["text/plain"])
            ]
            assert static, f"{cell.id} leaves no image of its default state"
            if "show_demo(" in cell.source or "plt." in cell.source:
                assert any("image/png" in o.get("data", {}) for o in cell.outputs), f"{cell.id} leaves no image"
    executed = nbformat.v4.new_notebook(cells=cells, metadata=nbformat.read(path, as_version=4).metadata)
    size = len(nbformat.writes(executed).encode())
    assert size < 3_000_000, f"{path.name} executed is {size / 1e6:.1f} MB"
    if data["viewer_offline"] is not None:
        assert data["viewer_offline"], "the rerun viewer would fetch its assets from the internet"
        assert any(
            RRD_MIME in o.get("data", {}) for c in cells if c.cell_type == "code" for o in c.outputs
        ) or "show_demo(" not in "".join(c.source for c in cells), "a 3-D view saved no recording"
        widgets = [
            o
            for c in cells
            if c.cell_type == "code"
            for o in c.outputs
            if "application/vnd.jupyter.widget-view+json" in o.get("data", {})
        ]
        assert widgets, "no inline viewer shown"


@pytest.mark.slow
@pytest.mark.parametrize(
    "missing", [("rerun", "rerun_notebook", "ipywidgets"), ("ipywidgets",)], ids=["no-viz-extra", "no-ipywidgets"]
)
def test_notebook_without_the_viz_extra_says_so_and_still_runs(missing, tmp_path, monkeypatch):
    # without the viz extra (or only without ipywidgets, which the viewer needs too): one line
    # each, the sliders' figures drawn once at their starting values
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(COURSE / "02-kinematics.ipynb", as_version=4)
    blocked = f"import sys\nfor _name in {missing!r}:\n    sys.modules[_name] = None\n"
    nb.cells.insert(0, nbformat.v4.new_code_cell(WARNINGS_AS_ERRORS + blocked))
    nb.cells.append(nbformat.v4.new_code_cell(READ_BACK))
    client = nbclient.NotebookClient(
        nb, timeout=CELL_TIMEOUT, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.on_notebook_start = lambda notebook: tolerate_lost_wakeups(client.kc)
    client.execute()
    printed = "".join(o.text for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "stream")
    assert "ipywidgets is not installed" in printed
    assert "The 3-D viewer needs the viz extra" in printed
    widgets = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if "application/vnd.jupyter.widget-view+json" in o.get("data", {})
    ]
    assert widgets == []
    images = sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert images >= 1  # the slider figure, drawn once


def test_jupytext_reads_the_sources_as_the_build_does():
    # the sources are jupytext's percent format; where jupytext is installed, it must see the same cells
    jupytext = pytest.importorskip("jupytext", reason="jupytext is not installed (optional: pip install jupytext)")
    from robocourse.course import _build

    for chapter in _build.chapters():
        theirs = jupytext.read(chapter.source, fmt="py:percent")
        ours = _build.notebook(chapter)
        assert [(c.cell_type, c.source) for c in theirs.cells] == [(c.cell_type, c.source) for c in ours.cells[:-1]]
        assert theirs.metadata["robocourse"]["chapter"] == chapter.number
