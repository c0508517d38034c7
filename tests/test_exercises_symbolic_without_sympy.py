"""The symbolic exercises' `solve` and `new-exercise` read their shipped derivations as text: no sympy (issue 16).

Importing sympy costs 0.3 CPU-s, more than the rest of either command; these tests check
that neither command imports it (nor scipy) for the exercises whose answer keys are shipped
sympy strings, and that the sympy-free answer keys are the same expressions as the ones
sympy derives (exactly the same text where nothing is substituted).
"""

from __future__ import annotations

import functools
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import sympy as sp

from robocourse.exercises import derived_models, lagrange, rotations, virtual_work
from robocourse.exercises.catalogue import load
from robocourse.exercises.sympy_text import UnsupportedExpression, entries, matrix_text, substitute

EXERCISES = (
    "rotation-composition-symbolic",
    "lagrange-eom",
    "lagrange-height-coordinate",
    "generalised-coordinates",
    "virtual-work",
)
SEEDS = range(12)

# Runs the CLI's own commands in one interpreter, then reports what got imported.
_SCRIPT = textwrap.dedent(
    """
    import json, sys, tempfile, typer.main
    from pathlib import Path
    from robocourse.cli.main import app
    from robocourse.exercises.catalogue import load

    exercise, seeds = sys.argv[1], [int(s) for s in sys.argv[2:]]
    command = typer.main.get_command(app)
    refs = list(load(exercise).textbook)
    with tempfile.TemporaryDirectory() as work:
        runs = [["solve", exercise, "--seed", str(s)] for s in seeds] + [["solve", r] for r in refs]
        runs += [["new-exercise", exercise, "--seed", str(s), "-o", f"{work}/{s}.ipynb"] for s in seeds]
        runs += [["new-exercise", r, "-o", f"{work}/{r}.ipynb"] for r in refs]
        for args in runs:
            command.main(args, prog_name="robocourse", standalone_mode=False)
        written = len(list(Path(work).glob("*.ipynb")))
    print(json.dumps({"runs": len(runs), "written": written,
                      "imported": sorted(m for m in ("sympy", "scipy") if m in sys.modules)}))
    """
)


@pytest.mark.parametrize("exercise", EXERCISES)
def test_solve_and_new_exercise_import_neither_sympy_nor_scipy(exercise):
    refs = list(load(exercise).textbook)
    done = subprocess.run(
        [sys.executable, "-c", _SCRIPT, exercise, *map(str, SEEDS)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["runs"] == 2 * (len(SEEDS) + len(refs))
    assert report["written"] == len(SEEDS) + len(refs)
    assert report["imported"] == [], f"{exercise}: solve/new-exercise imported {report['imported']}"


def _variants(exercise: str, seeds=range(60)):
    ex = load(exercise)
    return [ex.variant(seed) for seed in seeds] + [ex.variant(ref=ref) for ref in ex.textbook]


def _equal_at_random_points(new: str, old: str, symbols: list[str], domain: tuple[float, float], seed: int) -> None:
    names = {s: sp.Symbol(s) for s in symbols}
    a, b = sp.sympify(new, locals=names), sp.sympify(old, locals=names)
    assert getattr(a, "shape", ()) == getattr(b, "shape", ())
    f = sp.lambdify(list(names.values()), a, "numpy")
    g = sp.lambdify(list(names.values()), b, "numpy")
    rng = np.random.default_rng(seed)
    for point in rng.uniform(*domain, (6, len(symbols))):
        x, y = np.asarray(f(*point), float), np.asarray(g(*point), float)
        np.testing.assert_allclose(x, y, rtol=1e-10, atol=1e-12)


def test_lagrange_eom_answer_keys_equal_the_sympy_derived_ones():
    kinds = set()
    for v in _variants("lagrange-eom"):
        p = v.params
        kinds.add((p["system"], bool(p["data"])))
        key = lagrange._key(p)
        new, old = lagrange._eom_parts(key), lagrange._derived_parts(key)
        symbols = lagrange._eom_symbols(p)
        for name in ("M", "C", "G", "Qf"):
            if not p["data"] and name != "Qf":
                assert new[name] == old[name]  # nothing substituted: sympy's own text
            _equal_at_random_points(new[name], old[name], symbols, (-1.3, 1.3), v.seed or 0)
    assert kinds == {(s, d) for s in ("single-link", "two-link") for d in (True, False)}


def test_height_coordinate_answer_keys_equal_the_sympy_derived_ones():
    for v in _variants("lagrange-height-coordinate", range(40)):
        key = lagrange._key(v.params)
        new, old = lagrange._height_parts(key), lagrange._derived_height_parts(key)
        a1 = v.params["data"]["a1"]
        for name in ("M", "C", "G"):
            # inside |y1| < a1, where the coordinate describes the link
            _equal_at_random_points(new[name], old[name], ["y1", "dy1"], (-0.9 * a1, 0.9 * a1), v.seed or 0)


def test_generalised_coordinates_and_virtual_work_keys_are_sympy_text():
    for v in _variants("generalised-coordinates", range(30)):
        p = v.params
        derive = functools.partial(lagrange._derive_determinant, p["mechanism"], tuple(p["candidate"]))
        old = str(derived_models.get(lagrange._determinant_key(p["mechanism"], tuple(p["candidate"])), derive))
        assert v.solution()["detJ"] == old
    for v in _variants("virtual-work", range(60)):
        p = v.params
        for flags in ({}, {"transposed": True}, {"swap_component": True}):
            if (flags.get("transposed") and p["system"] != "two-link") or (
                flags.get("swap_component") and p["force"] == "none"
            ):
                continue
            key = json.dumps(dict(p), sort_keys=True)
            Q = derived_models.get(
                virtual_work._inputs_key(p, **flags), functools.partial(virtual_work._derive_inputs, key, **flags)
            )
            assert virtual_work._ref(p, **flags) == "Matrix(" + sp.sstr(Q.tolist()) + ")"


def _sympy_product(steps, frame: str) -> str:
    R = sp.eye(3)
    for axis, name in steps:
        c, s = sp.cos(sp.Symbol(name)), sp.sin(sp.Symbol(name))
        Ri = {
            "x": sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
        }[axis]
        R = R * Ri if frame == "current" else Ri * R
    return "Matrix(" + sp.sstr(R.tolist()) + ")"


def test_symbolic_rotation_keys_are_sympy_text_for_every_variant():
    import itertools

    count = 0
    for a1, a2 in itertools.permutations("xyz", 2):
        for n1, n2 in itertools.permutations(rotations._SYMBOLS, 2):
            for frame in ("current", "fixed"):
                p = {"steps": [[a1, n1], [a2, n2]], "frame": frame}
                v = rotations.SYMBOLIC_COMPOSITION.variant(params=p)
                assert v.solution()["R"] == _sympy_product(p["steps"], frame), p
                count += 1
    assert count == 144  # every variant the params allow


def test_text_reader_refuses_what_it_does_not_handle():
    for text in ("atan2(y, x)", "x**y", "cos(0)", "x**(1/2)", "Matrix([[x]]).T", "x if y else z", "[x]"):
        with pytest.raises(UnsupportedExpression):
            substitute(text, {"y": 1})
    with pytest.raises(UnsupportedExpression):
        entries("x + 1")


def test_text_reader_substitutes_exactly():
    x, y = sp.symbols("x y")
    cases = [
        ("(a + b*x)**3 - a/(2*b)*cos(x + y)", {"a": 3, "b": 7}),
        ("Matrix([[a*x/(b - y**2), -x], [0, (a + x)*(a - x)/b]])", {"a": 5, "b": 2}),
        ("-a*sin(y)/(x*b)", {"a": 1, "b": 3}),
    ]
    for text, values in cases:
        expected = sp.sympify(text).subs({sp.Symbol(k): v for k, v in values.items()})
        got = sp.sympify(substitute(text, values), locals={"x": x, "y": y})
        difference = sp.simplify(got - expected)
        assert difference.is_zero_matrix if isinstance(difference, sp.MatrixBase) else difference == 0
    assert matrix_text(entries("Matrix([\n[a,     b + c],\n[0, d]])")) == "Matrix([[a, b + c], [0, d]])"
