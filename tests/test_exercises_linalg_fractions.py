"""adjugate-inverse computes with `fractions.Fraction`, not sympy: the same numbers and the same text as sympy's."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from robocourse.exercises import linalg as exercise
from robocourse.exercises.linalg import ADJUGATE_INVERSE
from robocourse.solutions import linalg

SEEDS = range(200)


def _sympy_steps(p) -> list[str]:
    # the worked solution as it was written with the sympy solvers (their printed lists)
    A = p["A"]
    C = linalg.cofactor_matrix(A).tolist()
    adj = linalg.adjugate(A).tolist()
    i, j = p["row"], p["column"]
    return [
        f"Expand along the first column: Det(A) = {linalg.determinant(A)}.",
        f"Minor $M_{{{i}{j}}}$ = {linalg.minor(A, i - 1, j - 1).tolist()}, its determinant "
        f"{linalg.determinant(linalg.minor(A, i - 1, j - 1))}, times $(-1)^{{{i}+{j}}}$: cofactor {C[i - 1][j - 1]}.",
        f"All cofactors: {C}; the adjugate is their transpose: Adj(A) = {adj}.",
        f"$A^{{-1}}$ = Adj(A)/Det(A) = {linalg.adjugate_inverse(A).tolist()}; check $A A^{{-1}} = I$.",
    ]


def _variants():
    for seed in SEEDS:
        yield ADJUGATE_INVERSE.variant(seed)
    yield ADJUGATE_INVERSE.variant(ref="example-A.1")


def test_rational_results_equal_sympy_over_many_matrices():
    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(1, 6))
        A = rng.integers(-9, 10, (n, n)).tolist()
        exact = sp.Matrix(A)
        assert linalg.rational_determinant(A) == exact.det()
        assert linalg.rational_cofactor_matrix(A) == linalg.cofactor_matrix(A).tolist()
        assert linalg.rational_adjugate(A) == exact.adjugate().tolist()
        if exact.det() != 0:
            assert linalg.rational_inverse(A) == exact.inv().tolist()
            assert linalg.rational_text(linalg.rational_inverse(A)) == str(linalg.adjugate_inverse(A).tolist())
        else:
            with pytest.raises(linalg.SingularMatrixError, match=r"singular \(Det = 0\)"):
                linalg.rational_inverse(A)


def test_fraction_entries_and_bad_entries():
    F = Fraction
    assert linalg.rational_inverse([[F(1, 2), F(1, 3)], [F(1, 4), F(1, 5)]]) == [[12, -20], [-15, 30]]
    with pytest.raises(ValueError, match=r"integers or fractions\.Fraction"):
        linalg.rational_determinant([[1.5, 0], [0, 1]])
    with pytest.raises(ValueError, match=r"square .* got shape \(1, 2\)"):
        linalg.rational_determinant([[1, 2]])


def test_answers_text_and_mistakes_are_those_of_sympy_over_many_seeds():
    for v in _variants():
        p = v.params
        A = p["A"]
        i, j = p["row"] - 1, p["column"] - 1
        solution = v.solution()
        inverse = linalg.adjugate_inverse(A)
        assert solution["det"] == int(linalg.determinant(A))
        assert solution["cofactor"] == int(linalg.cofactor_matrix(A)[i, j])
        # float() of the same exact rationals: equal to the last bit, not only within the tolerance
        assert np.array_equal(np.asarray(solution["Ainv"]), np.array(inverse.tolist(), dtype=float))
        assert ADJUGATE_INVERSE.worked_solution(p) == _sympy_steps(p)
        det = float(linalg.determinant(A))
        adj = np.array(linalg.adjugate(A).tolist(), dtype=float)
        cof = np.array(linalg.cofactor_matrix(A).tolist(), dtype=float)
        wrong = {m.name: m.wrong(p, solution[m.answer]) for m in ADJUGATE_INVERSE.mistakes}
        assert np.array_equal(wrong["cofactors-not-transposed"], cof / det)
        assert np.array_equal(wrong["not-divided-by-determinant"], adj)
        assert wrong["minor-without-sign"] == int(linalg.determinant(linalg.minor(A, i, j)))
        specs = {s.name: s for s in v.answers()}
        assert np.array_equal(specs["Ainv"].carried(p, 7), adj / 7)


def test_draws_are_those_the_sympy_cofactors_give():
    # the draw screens cofactors for a nonzero one with a sign: the same choice as with sympy's
    for seed in SEEDS:
        p = ADJUGATE_INVERSE.variant(seed).params
        C = np.array(linalg.cofactor_matrix(p["A"]).tolist(), dtype=int)
        assert C[p["row"] - 1, p["column"] - 1] != 0
        assert exercise._parts(p["A"])[1] == linalg.cofactor_matrix(p["A"]).tolist()
