"""The shipped symbolic results (exercises/derived_models.json) equal a fresh derivation, and are used."""

from __future__ import annotations

import random

import numpy as np
import pytest
import sympy as sp

from robocourse.exercises import derived_models


def _same_at_random_states(a, b, trials: int = 5) -> None:
    """a and b (equations of motion) agree at random values of every symbol they use."""
    assert a.q == b.q and a.qd == b.qd and a.qdd == b.qdd and a.inputs == b.inputs and a.name == b.name
    parts_a = [a.M, a.C, a.G, a.Q, sp.Matrix([a.K, a.P])]
    parts_b = [b.M, b.C, b.G, b.Q, sp.Matrix([b.K, b.P])]
    symbols = sorted(set().union(*(p.free_symbols for p in parts_a + parts_b)), key=str)
    rng = random.Random(11)
    for _ in range(trials):
        # positive values well inside every model's domain (the height coordinate needs |y1| < a1)
        values = {
            s: rng.uniform(0.1, 0.4) if s.name in ("y1", "dy1", "ddy1") else rng.uniform(0.5, 2.0) for s in symbols
        }
        for pa, pb in zip(parts_a, parts_b):
            assert pa.shape == pb.shape
            difference = (pa - pb).subs(values).evalf()
            assert all(abs(x) < 1e-9 for x in difference), (a.name, pa, pb)


KEYS = sorted(derived_models.derivations())
EOM_KEYS = [key for key in KEYS if key.startswith("eom/")]


def _numeric_agrees_at_random_states(numeric, symbolic, trials: int = 5) -> None:
    """The compiled numeric form (a NumericEOM) gives the symbolic equations' values at random states."""
    assert numeric.q == tuple(s.name for s in symbolic.q) and numeric.qd == tuple(s.name for s in symbolic.qd)
    assert numeric.inputs == tuple(s.name for s in symbolic.inputs)
    assert numeric.parameters == tuple(s.name for s in symbolic.parameters)
    rng = random.Random(13)
    for _ in range(trials):
        # inside every model's domain (the height coordinate needs |y1| < a1)
        values = {
            s: rng.uniform(0.1, 0.4) if s.name in ("y1", "dy1") else rng.uniform(0.5, 2.0)
            for s in (*symbolic.q, *symbolic.qd, *symbolic.inputs, *symbolic.parameters)
        }
        q = [values[s] for s in symbolic.q]
        qd = [values[s] for s in symbolic.qd]
        u = [values[s] for s in symbolic.inputs]
        terms = numeric.terms({s.name: values[s] for s in symbolic.parameters})
        for got, expr in [
            (terms.M(q), symbolic.M),
            (terms.C(q, qd), symbolic.C),
            (terms.G(q), symbolic.G),
            (terms.Q(q, qd, u), symbolic.Q),
            (terms.kinetic(q, qd), symbolic.K),
            (terms.potential(q), symbolic.P),
        ]:
            expected = np.array(sp.Matrix([expr]).subs(values).evalf().tolist(), dtype=float).reshape(np.shape(got))
            assert np.allclose(got, expected, rtol=1e-12, atol=1e-12), (numeric.name, expr)
        qdd = symbolic.M.LUsolve(symbolic.Q - symbolic.C - symbolic.G).subs(values).evalf()
        f = numeric.state_space_function({s.name: values[s] for s in symbolic.parameters}, u)
        assert np.allclose(f(0.0, q + qd), qd + [float(x) for x in qdd], rtol=1e-10, atol=1e-12), numeric.name


def _same_expressions_at_random_values(a, b, trials: int = 5) -> None:
    a, b = sp.Matrix([a]) if not hasattr(a, "shape") else a, sp.Matrix([b]) if not hasattr(b, "shape") else b
    assert a.shape == b.shape
    symbols = sorted(a.free_symbols | b.free_symbols, key=str)
    assert a.free_symbols == b.free_symbols
    rng = random.Random(5)
    for _ in range(trials):
        values = {s: rng.uniform(0.5, 2.0) for s in symbols}
        assert all(abs(x) < 1e-9 for x in (a - b).subs(values).evalf()), (a, b)


def test_every_derivation_is_shipped():
    missing = [key for key in KEYS if derived_models.shipped(key) is None]
    assert not missing, f"not in derived_models.json: {missing}; run python -m robocourse.exercises.derived_models"


@pytest.mark.slow
@pytest.mark.parametrize("key", KEYS)
def test_shipped_result_equals_a_fresh_derivation(key):
    fresh = derived_models.derivations()[key]()
    if key.startswith("eom/"):
        _same_at_random_states(derived_models.shipped(key), fresh)
        _numeric_agrees_at_random_states(derived_models.numeric(key, lambda: pytest.fail("not shipped")), fresh)
    else:
        _same_expressions_at_random_values(derived_models.shipped(key), fresh)


def test_missing_file_falls_back_to_deriving(monkeypatch):
    monkeypatch.setattr(derived_models, "_shipped_data", lambda: {})
    monkeypatch.setattr(derived_models, "_CACHE", {})
    eom = derived_models.equations_of_motion("single-link")
    assert (
        sp.Matrix(
            [[sp.Symbol("I1", positive=True) + sp.Symbol("a1", positive=True) ** 2 * sp.Symbol("m1", positive=True)]]
        )
        == eom.M
    )
    assert derived_models.get("eom/single-link", lambda: None) is eom  # kept for the process


def test_unknown_system_is_one_clear_error():
    with pytest.raises(ValueError, match="unknown system 'three-link'"):
        derived_models.equations_of_motion("three-link")


@pytest.mark.slow
def test_written_file_reads_back(tmp_path, monkeypatch):
    path = derived_models.write_shipped(tmp_path / "models.json")
    text = path.read_text(encoding="utf-8")
    assert '"format": 2' in text and "eom/two-link" in text and "jacobian/elbow/3" in text


@pytest.mark.slow
def test_shipped_coordinate_determinants_print_as_a_fresh_derivation():
    # generalised-coordinates' answer key is the printed determinant: the same text, not only the same value
    from robocourse.exercises import lagrange

    for key, derive in lagrange.shipped_derivations().items():
        assert str(derived_models.shipped(key)) == str(derive()), key


@pytest.mark.parametrize("key", KEYS)
def test_printed_form_is_the_shipped_result_as_sympy_prints_it(key):
    result = derived_models.shipped(key)
    text = derived_models.printed(key, lambda: pytest.fail("a shipped key is not derived again"))
    if key.startswith("eom/"):
        assert text == {
            name: value if isinstance(value, str) else sp.sstr(value) for name, value in vars(result).items()
        }
    else:
        assert text == sp.sstr(result)


def test_printed_form_is_read_without_importing_sympy():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from robocourse.exercises import derived_models as d\n"
        f"texts = [d.printed(k, None) for k in {KEYS!r}]\n"
        "assert all(texts)\n"
        "assert 'sympy' not in sys.modules, 'sympy was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_printed_form_falls_back_to_deriving(monkeypatch):
    monkeypatch.setattr(derived_models, "_shipped_data", lambda: {})
    monkeypatch.setattr(derived_models, "_CACHE", {})
    assert (
        derived_models.printed("eom/single-link", lambda: derived_models.derive("single-link"))["M"]
        == "Matrix([[I1 + a1**2*m1]])"
    )


@pytest.mark.parametrize("key", EOM_KEYS)
def test_every_equations_of_motion_record_ships_its_numeric_form(key):
    record = derived_models._shipped_data()[key]["numeric"]
    assert record["source"].startswith("# the equations of motion")
    numeric = derived_models.numeric(key, lambda: pytest.fail("a shipped key is not derived again"))
    _numeric_agrees_at_random_states(numeric, derived_models.shipped(key), trials=2)


def test_numeric_form_is_compiled_without_importing_sympy():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from robocourse.exercises import derived_models as d\n"
        "from robocourse.solutions.numeric_eom import TABLE_11_1\n"
        f"models = [d.numeric(k, None) for k in {EOM_KEYS!r}]\n"
        "f = d.numeric_equations_of_motion('two-link').state_space_function(TABLE_11_1)\n"
        "assert abs(f(0.0, [0.0, 0.0, 0.0, 0.0])[2]) > 1\n"
        "assert 'sympy' not in sys.modules, 'sympy was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_numeric_form_falls_back_to_printing_the_equations(monkeypatch):
    # a record without its numeric form (a file written before it existed): printed from the equations now
    shipped = derived_models._shipped_data()
    without = {key: {k: v for k, v in data.items() if k != "numeric"} for key, data in shipped.items()}
    monkeypatch.setattr(derived_models, "_shipped_data", lambda: without)
    monkeypatch.setattr(derived_models, "_NUMERIC_CACHE", {})
    numeric = derived_models.numeric_equations_of_motion("two-link")
    assert numeric.source == shipped["eom/two-link"]["numeric"]["source"]
    monkeypatch.setattr(derived_models, "_shipped_data", lambda: {})
    monkeypatch.setattr(derived_models, "_CACHE", {})
    monkeypatch.setattr(derived_models, "_NUMERIC_CACHE", {})
    assert derived_models.numeric_equations_of_motion("single-link").terms(
        {"m1": 1.0, "a1": 0.5, "I1": 0.01, "c1": 0.5, "g": 9.81}
    ).M([0.3]).tolist() == [[0.26]]
    with pytest.raises(ValueError, match="unknown system 'three-link'"):
        derived_models.numeric_equations_of_motion("three-link")


def test_numeric_form_names_a_missing_parameter():
    with pytest.raises(ValueError, match=r"no value for parameter\(s\) g of the equations of motion 'example-11\.1'"):
        derived_models.numeric_equations_of_motion("single-link").terms({"m1": 1.0, "a1": 0.5, "I1": 0.01, "c1": 0.5})
