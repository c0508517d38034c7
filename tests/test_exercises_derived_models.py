"""The shipped symbolic results (exercises/derived_models.json) equal a fresh derivation, and are used."""

from __future__ import annotations

import random

import numpy as np
import pytest
import sympy as sp

from robocourse.exercises import derived_models, trig_polynomials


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


def _same_expressions_at_random_values(a, b, trials: int = 5) -> None:
    a, b = sp.Matrix([a]) if not hasattr(a, "shape") else a, sp.Matrix([b]) if not hasattr(b, "shape") else b
    assert a.shape == b.shape
    symbols = sorted(a.free_symbols | b.free_symbols, key=str)
    assert a.free_symbols == b.free_symbols
    rng = random.Random(5)
    for _ in range(trials):
        values = {s: rng.uniform(0.5, 2.0) for s in symbols}
        assert all(abs(x) < 1e-9 for x in (a - b).subs(values).evalf()), (a, b)


def _terms_equal_at_random_values(terms, expected, trials: int = 5) -> None:
    """Exact terms (`trig_polynomials`) and a sympy result agree at random values of every symbol."""
    expected = sp.Matrix([expected]) if not hasattr(expected, "shape") else expected
    rows = [[terms]] if isinstance(terms, dict) else terms
    assert (len(rows), len(rows[0])) == expected.shape
    symbols = sorted(expected.free_symbols, key=str)
    names = {a for row in rows for p in row for m in p for a, _ in m}
    rng = random.Random(7)
    for _ in range(trials):
        values = {s.name: rng.uniform(0.5, 2.0) for s in symbols}
        want = np.asarray(expected.subs({s: values[s.name] for s in symbols}).evalf(), dtype=float)
        got = np.array([[trig_polynomials.evaluate(p, values) for p in row] for row in rows], dtype=float)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9), (names, expected)


def test_every_derivation_is_shipped():
    missing = [key for key in KEYS if derived_models.shipped(key) is None]
    assert not missing, f"not in derived_models.json: {missing}; run python -m robocourse.exercises.derived_models"


@pytest.mark.slow
@pytest.mark.parametrize("key", KEYS)
def test_shipped_result_equals_a_fresh_derivation(key):
    fresh = derived_models.derivations()[key]()
    if key.startswith("eom/"):
        _same_at_random_states(derived_models.shipped(key), fresh)
    else:
        _same_expressions_at_random_values(derived_models.shipped(key), fresh)
    if key.startswith(derived_models.TERM_KEYS):
        # the exact terms solve and new-exercise print from are the fresh result too
        _terms_equal_at_random_values(derived_models.terms(key, lambda: pytest.fail("a shipped key is derived")), fresh)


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


TERM_KEYS = [key for key in KEYS if key.startswith(derived_models.TERM_KEYS)]


def test_term_keys_hold_the_shipped_result_as_exact_terms():
    assert TERM_KEYS, "no key holds exact terms"
    for key in TERM_KEYS:
        data = derived_models._shipped_data()[key]
        assert "terms" in data, f"{key} has no terms; run python -m robocourse.exercises.derived_models"
        assert trig_polynomials.decode(data["terms"]) == trig_polynomials.from_sympy(derived_models.shipped(key))


def test_terms_are_read_without_importing_sympy():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from robocourse.exercises import derived_models as d, trig_polynomials as tp\n"
        f"found = [d.terms(k, None) for k in {TERM_KEYS!r}]\n"
        "assert all(isinstance(t, (list, dict)) for t in found)\n"
        "assert 'sympy' not in sys.modules, 'sympy was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_terms_fall_back_to_the_derivation(monkeypatch):
    monkeypatch.setattr(derived_models, "_shipped_data", lambda: {})
    monkeypatch.setattr(derived_models, "_CACHE", {})
    monkeypatch.setattr(derived_models, "_TERMS_CACHE", {})
    q1, L1 = sp.symbols("q1 L1")
    found = derived_models.terms("jacobian/test/1", lambda: sp.Matrix([[-L1 * sp.sin(q1)], [1]]))
    assert trig_polynomials.matrix_text(found) == "Matrix([[-L1*sin(q1)], [1]])"
