"""jacobian-symbolic and jacobian-singularity print their answer keys and questions without sympy
(exact terms shipped per arm, `exercises.trig_polynomials`), and what they print is what sympy
derives: the same expressions at random values, for every arm, point, row set and given, over many
seeds; q_singular is the root the sympy path finds."""

from __future__ import annotations

import itertools
import json
import math
import random
import subprocess
import sys

import numpy as np
import pytest
import sympy

from robocourse.exercises import derived_models, jacobians
from robocourse.exercises import trig_polynomials as tp
from robocourse.exercises.jacobians import ARMS, JACOBIAN_SINGULARITY, JACOBIAN_SYMBOLIC
from robocourse.solutions.jacobian import ROW_NAMES, differentiate, joint_symbols, select_rows


def test_solve_and_new_exercise_never_import_sympy(tmp_path):
    """The CLI's own commands, in process, for seeds and the textbook variants of both exercises."""
    runs = [
        ["solve", exercise, "--seed", str(seed)]
        for exercise in ("jacobian-symbolic", "jacobian-singularity")
        for seed in (1, 2, 3, 7, 11, 20)
    ]
    runs += [["solve", ref] for ref in JACOBIAN_SYMBOLIC.textbook]
    runs += [
        ["new-exercise", exercise, "--seed", str(seed), "-o", str(tmp_path / f"{exercise}-{seed}.ipynb")]
        for exercise in ("jacobian-symbolic", "jacobian-singularity")
        for seed in (1, 2, 3, 7, 11, 20)
    ]
    runs += [["new-exercise", ref, "-o", str(tmp_path / f"{ref}.ipynb")] for ref in JACOBIAN_SYMBOLIC.textbook]
    code = (
        "import json, sys\n"
        "from robocourse.cli.main import app\n"
        f"for args in json.loads({json.dumps(runs)!r}):\n"
        "    app(args, standalone_mode=False)\n"
        "from robocourse.exercises.catalogue import load\n"
        "for exercise in ('jacobian-symbolic', 'jacobian-singularity'):\n"
        "    for seed in range(40):\n"
        "        v = load(exercise).variant(seed)\n"
        "        assert v.solution() and v.question() and v.givens()\n"
        "assert 'sympy' not in sys.modules, 'sympy was imported'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    notebooks = 12 + len(JACOBIAN_SYMBOLIC.textbook)
    assert done.stdout.count("q_singular = ") == 6 and done.stdout.count("wrote ") == notebooks
    assert len(list(tmp_path.glob("*.ipynb"))) == notebooks


def test_the_terms_read_from_the_printed_records_are_the_shipped_results():
    keys = [key for key in derived_models.derivations() if key.startswith(("jacobian/", "point/", "singularity/"))]
    assert len(keys) == 2 * sum(len(spec["rows"]) for spec in ARMS.values()) + 2
    rng = random.Random(4)
    for key in keys:
        shipped = derived_models.shipped(key)
        terms = jacobians._terms(key, lambda: pytest.fail("a shipped key is derived again"))
        text = tp.matrix_text(terms) if isinstance(terms, list) else tp.text(terms)
        names = sorted(str(s) for s in shipped.free_symbols) or ["q1"]
        _same_at_random_values(text, shipped, names, rng)


# ------------------------------------------------------------ the sympy path, as it was


def _numbers(p):
    names = list(ARMS[p["arm"]]["lengths"].values())
    return {sympy.Symbol(k): sympy.Rational(repr(float(v))) for k, v in zip(names, p["lengths"])}


def _sympy_coordinates(arm, link, rows):
    origin = derived_models.shipped(f"point/{arm}/{link}")
    values = {"vx": origin[0], "vy": origin[1], "vz": origin[2]}
    n = len(ARMS[arm]["rows"])
    q = joint_symbols(n)
    if ARMS[arm]["angle"]:
        values["wz"] = sum(q[i] for i in range(link) if ARMS[arm]["rows"][i][0] == "revolute")
    rename = {sympy.Symbol(k): sympy.Symbol(v) for k, v in ARMS[arm]["lengths"].items()}
    return sympy.Matrix([values[r] for r in rows]).xreplace(rename)


def _sympy_jacobian(p, link, given):
    arm, n = p["arm"], len(ARMS[p["arm"]]["rows"])
    if given == "position":
        J = differentiate(_sympy_coordinates(arm, link, tuple(p["rows"])), joint_symbols(n))
    else:
        J = select_rows(derived_models.shipped(f"jacobian/{arm}/{link}"), tuple(p["rows"]))
    return J.xreplace(_numbers(p))


def _sympy_velocity(p, link):
    n = len(ARMS[p["arm"]]["rows"])
    return sympy.expand(_sympy_jacobian(p, link, "dh") * sympy.Matrix(sympy.symbols(f"qd1:{n + 1}")))


def _same_at_random_values(text, expected, names, rng):
    def matrix(x):
        return sympy.Matrix(x) if hasattr(x, "shape") else sympy.Matrix([x])

    value = matrix(sympy.sympify(text, locals={n: sympy.Symbol(n) for n in names}))
    expected = matrix(expected)
    assert value.shape == expected.shape
    assert value.free_symbols <= {sympy.Symbol(n) for n in names}
    symbols = [sympy.Symbol(n) for n in names]
    f, g = (sympy.lambdify(symbols, m, modules="numpy") for m in (value, expected))
    for _ in range(4):
        point = [rng.uniform(-2.0, 2.0) for _ in names]
        np.testing.assert_allclose(np.asarray(f(*point), float), np.asarray(g(*point), float), rtol=1e-12, atol=1e-12)


def _symbolic_params():
    """Every arm, J point, v point, row set and given the exercise draws, symbolic and with numbers."""
    rng = random.Random(3)
    for arm, spec in ARMS.items():
        planar = spec["planar"]
        row_sets = {"position": [["vx", "vy", "wz"], ["vx", "vy"]] if planar else [["vx", "vy", "vz"]]}
        row_sets["dh"] = [["vx", "vy", "wz"], ["vx", "vy"]] if planar else [list(ROW_NAMES)]
        for link, velocity_link in itertools.product(spec["points"], repeat=2):
            for given, rows_list in row_sets.items():
                for rows in rows_list:
                    for lengths in ([], [round(rng.uniform(0.3, 1.2), 2) for _ in spec["lengths"]]):
                        yield {
                            "arm": arm,
                            "lengths": lengths,
                            "link": link,
                            "velocity_link": velocity_link,
                            "rows": rows,
                            "given": given,
                        }


def _check_symbolic(v, rng):
    p = v.params
    names = jacobians._symbols_of(p, rates=True)
    solution = v.solution()
    _same_at_random_values(solution["J"], _sympy_jacobian(p, p["link"], p["given"]), names, rng)
    _same_at_random_values(solution["v"], _sympy_velocity(p, p["velocity_link"]), names, rng)
    # the mistakes' wrong values and the question's coordinates
    n = len(ARMS[p["arm"]]["rows"])
    J = _sympy_jacobian(p, p["link"], p["given"])
    _same_at_random_values(jacobians._reversed_columns(p, None), J[:, ::-1], names, rng)
    _same_at_random_values(jacobians._jacobian_at_end_effector(p, None), _sympy_jacobian(p, n, "dh"), names, rng)
    _same_at_random_values(jacobians._velocity_at_end_effector(p, None), _sympy_velocity(p, n), names, rng)
    if p["given"] == "position":
        coordinates = tp.matrix_text([[x] for x in jacobians._position_vector(p)])
        expected = _sympy_coordinates(p["arm"], p["link"], tuple(p["rows"])).xreplace(_numbers(p))
        _same_at_random_values(coordinates, expected, names, rng)
        assert tp.latex_matrix([[x] for x in jacobians._position_vector(p)], factor=True) in v.question()


def test_every_combination_the_exercise_draws_is_sympys():
    rng = random.Random(1)
    combinations = list(_symbolic_params())
    assert len(combinations) > 60
    for params in combinations:
        _check_symbolic(JACOBIAN_SYMBOLIC.variant(params=params), rng)


def test_drawn_variants_and_the_textbook_ones_are_sympys():
    rng = random.Random(2)
    for seed in range(60):
        _check_symbolic(JACOBIAN_SYMBOLIC.variant(seed), rng)
    for ref in JACOBIAN_SYMBOLIC.textbook:
        _check_symbolic(JACOBIAN_SYMBOLIC.variant(ref=ref), rng)


def test_symbolic_lengths_read_as_the_shipped_sympy_result():
    # with the lengths kept as symbols the answer key is the text sympy printed for the simplified result
    for ref in JACOBIAN_SYMBOLIC.textbook:
        p = JACOBIAN_SYMBOLIC.variant(ref=ref).params
        if p["given"] == "dh":
            expected = select_rows(derived_models.shipped(f"jacobian/{p['arm']}/{p['link']}"), tuple(p["rows"]))
            assert JACOBIAN_SYMBOLIC.variant(ref=ref).solution()["J"] == "Matrix(" + sympy.sstr(expected.tolist()) + ")"


# ------------------------------------------------------------ singularities


def _sympy_singular_value(p):
    """q_singular as the sympy path found it: the substituted, expanded det J, lambdified along one joint."""
    q = joint_symbols(3 if p["arm"] == "elbow" else 2)
    det = sympy.expand(derived_models.shipped(f"singularity/{p['arm']}").xreplace(_numbers(p)))
    if p["arm"] == "planar-2r":
        expression, variable, low, high = det.subs(q[0], 0), q[1], math.pi / 2, 3 * math.pi / 2
    else:
        expression, variable, low, high = det.subs({q[0]: 0, q[1]: math.radians(p["q2"])}), q[2], 0.0, math.pi
    f = sympy.lambdify(variable, expression, modules="numpy")
    (root,) = jacobians._roots_between(f, low, high)
    return math.degrees(root), det


def test_determinant_and_singular_value_are_the_sympy_paths():
    for seed in range(120):
        v = JACOBIAN_SINGULARITY.variant(seed)
        p = v.params
        expected, det = _sympy_singular_value(p)
        solution = v.solution()
        names = [f"q{i}" for i in range(1, len(ARMS[p["arm"]]["rows"]) + 1)]
        assert sympy.expand(sympy.sympify(solution["detJ"], locals={n: sympy.Symbol(n) for n in names}) - det) == 0
        # far inside the grading tolerance (0.1°): the same root of the same function
        assert abs(jacobians._singular_value(p) - expected) < 1e-9
        assert solution["q_singular"] == round(expected, 6) or abs(solution["q_singular"] - expected) < 1e-6
        if p["arm"] == "elbow":
            inside = [r for r in jacobians._elbow_roots(*p["lengths"][1:], p["q2"]) if 0 < r < 180]
            assert inside == [pytest.approx(expected, abs=1e-9)]


def test_missing_records_fall_back_to_the_sympy_derivation(monkeypatch):
    expected_J = JACOBIAN_SYMBOLIC.variant(ref="example-3.1").solution()
    expected_det = JACOBIAN_SINGULARITY.variant(params={"arm": "planar-2r", "lengths": [0.8, 0.5], "q2": 0}).solution()
    monkeypatch.setattr(derived_models, "_shipped_data", lambda: {})
    monkeypatch.setattr(derived_models, "_CACHE", {})
    monkeypatch.setattr(jacobians, "_TERMS", {})
    assert JACOBIAN_SYMBOLIC.variant(ref="example-3.1").solution() == expected_J
    params = {"arm": "planar-2r", "lengths": [0.8, 0.5], "q2": 0}
    assert JACOBIAN_SINGULARITY.variant(params=params).solution() == expected_det
    assert set(jacobians._TERMS) == {"point/planar-rp/2", "jacobian/planar-rp/2", "singularity/planar-2r"}
