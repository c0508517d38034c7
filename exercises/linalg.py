"""Exercise generator for matrix inversion by the adjugate (notes Appendix A, Example A.1).

The student finds the determinant, one cofactor and the exact inverse of a small integer
matrix; the references are the exact rationals of `robocourse.solutions.linalg` (its `fractions`
path: no sympy).

>>> v = ADJUGATE_INVERSE.variant(ref="example-A.1")
>>> v.solution()["det"], v.solution()["cofactor"]
(5, -3)
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np

from robocourse.solutions import linalg

from .base import AnswerSpec, Exercise, Mistake, Param
from .formatting import latex_matrix

__all__ = ["ADJUGATE_INVERSE"]


def _check_matrix(A: list) -> None:
    if not 2 <= len(A) <= 4 or not all(isinstance(row, list) and len(row) == len(A) for row in A):
        raise ValueError("expected a square matrix of 2 to 4 rows, as a list of rows")
    for row in A:
        for x in row:
            if isinstance(x, bool) or not isinstance(x, int) or abs(x) > 99:
                raise ValueError(f"entries must be whole numbers from -99 to 99, got {x!r}")
    if _parts(A)[0] == 0:
        raise ValueError("the matrix is singular (determinant 0), so it has no inverse")


def _check(p: Mapping) -> None:
    n = len(p["A"])
    for key in ("row", "column"):
        if not 1 <= p[key] <= n:
            raise ValueError(f"param {key!r} must be from 1 to {n} (the matrix is {n}x{n}), got {p[key]}")


def _draw(rng: np.random.Generator) -> dict:
    n = int(rng.choice([2, 3, 3, 3, 4]))
    while True:
        A = rng.integers(-3, 6, (n, n))
        # screen in floating point (exact for these small integers), then the exact solver
        det = round(float(np.linalg.det(A)))
        # small nonzero determinant (readable fractions), not symmetric (a transpose must show)
        if det == 0 or abs(det) > 12 or np.array_equal(A, A.T) or (abs(det) == 1 and n > 2):
            continue
        C = np.array(_parts(A.tolist())[1], dtype=int)
        # a cofactor whose sign (-1)^(i+j) matters and that is not zero
        choices = [(i, j) for i in range(n) for j in range(n) if (i + j) % 2 == 1 and C[i, j] != 0]
        if not choices:
            continue
        i, j = choices[int(rng.integers(len(choices)))]
        return {"A": A.tolist(), "row": i + 1, "column": j + 1}


def _question(p: Mapping) -> str:
    n = len(p["A"])
    return (
        f"Let $A = {latex_matrix(p['A'])}$ (also given as `A`).\n\n"
        "Following Appendix A of the notes, find\n\n"
        "- `det`: the determinant $\\mathrm{Det}(A)$ (a whole number);\n"
        f"- `cofactor`: the cofactor $(-1)^{{i+j}}\\mathrm{{Det}}(M_{{ij}})$ for row $i = {p['row']}$, column "
        f"$j = {p['column']}$ (rows and columns numbered from 1; $M_{{ij}}$ is $A$ without row $i$ and column $j$);\n"
        f"- `Ainv`: the exact inverse $A^{{-1}} = \\mathrm{{Adj}}(A)/\\mathrm{{Det}}(A)$ as a {n}x{n} numpy array "
        "(fractions such as `-3/5` are fine; it is checked to 1e-9).\n\n"
        "Check your inverse: $A A^{-1} = I$."
    )


@functools.lru_cache(maxsize=512)
def _exact(key: tuple) -> tuple:
    """(Det, cofactor matrix, adjugate, inverse) of a matrix given as a tuple of rows.

    Exact rationals (`fractions.Fraction`, rows of lists), without sympy; cached, as variants repeat.
    """
    A = [list(row) for row in key]
    det = linalg.rational_determinant(A)
    if det == 0:
        return det, None, None, None
    return det, linalg.rational_cofactor_matrix(A), linalg.rational_adjugate(A), linalg.rational_inverse(A)


def _parts(A) -> tuple:
    return _exact(tuple(tuple(int(x) for x in row) for row in A))


def _floats(M: list) -> np.ndarray:
    return np.array([[float(x) for x in row] for row in M], dtype=float)


def _inverse(A) -> np.ndarray:
    return _floats(_parts(A)[3])


def _answers(p: Mapping) -> list[AnswerSpec]:
    i, j = p["row"] - 1, p["column"] - 1
    n = len(p["A"])
    return [
        AnswerSpec("det", "integer", int(_parts(p["A"])[0]), points=1, describe="a whole number"),
        AnswerSpec("cofactor", "integer", int(_parts(p["A"])[1][i][j]), points=1, describe="a whole number"),
        AnswerSpec(
            "Ainv",
            "matrix",
            _inverse(p["A"]),
            points=2,
            options={"rtol": 1e-9, "atol": 1e-9},
            describe=f"{n}x{n} numpy array, exact values",
            depends_on=("det",),
            # Adj(A) / Det(A) with the student's determinant (a zero one divides by nothing: no carry).
            carried=lambda p, det: _floats(_parts(p["A"])[2]) / det,
        ),
    ]


def _steps(p: Mapping) -> list[str]:
    A = p["A"]
    det, C, adj, inverse = _parts(A)
    i, j = p["row"], p["column"]
    M = linalg.rational_minor(A, i - 1, j - 1)
    return [
        f"Expand along the first column: Det(A) = {det}.",
        f"Minor $M_{{{i}{j}}}$ = {linalg.rational_text(M)}, its determinant "
        f"{linalg.rational_determinant(M)}, times $(-1)^{{{i}+{j}}}$: cofactor {C[i - 1][j - 1]}.",
        f"All cofactors: {linalg.rational_text(C)}; "
        f"the adjugate is their transpose: Adj(A) = {linalg.rational_text(adj)}.",
        f"$A^{{-1}}$ = Adj(A)/Det(A) = {linalg.rational_text(inverse)}; check $A A^{{-1}} = I$.",
    ]


ADJUGATE_INVERSE = Exercise(
    id="adjugate-inverse",
    chapter=12,  # Appendix A, listed after the chapters
    title="Matrix inverse by the adjugate",
    outcome="Invert a small matrix exactly by cofactors, the adjugate and the determinant (notes Appendix A).",
    parameters={
        "A": Param(list, "a square integer matrix (2x2 to 4x4) as a list of rows", validator=_check_matrix),
        "row": Param(int, "the cofactor's row, numbered from 1", minimum=1, maximum=4),
        "column": Param(int, "the cofactor's column, numbered from 1", minimum=1, maximum=4),
    },
    draw=_draw,
    question=_question,
    answers=_answers,
    textbook={"example-A.1": {"A": [[1, 2, 1], [0, 3, 1], [0, 1, 2]], "row": 2, "column": 1}},
    givens=lambda p: {"A": p["A"]},
    check=_check,
    mistakes=[
        Mistake(
            "cofactors-not-transposed",
            "Ainv",
            lambda p, ref: _floats(_parts(p["A"])[1]) / float(_parts(p["A"])[0]),
            "you divided the matrix of cofactors by the determinant; the adjugate is its transpose",
        ),
        Mistake(
            "not-divided-by-determinant",
            "Ainv",
            lambda p, ref: _floats(_parts(p["A"])[2]),
            "that is the adjugate Adj(A); the inverse divides it by Det(A)",
        ),
        Mistake(
            "minor-without-sign",
            "cofactor",
            lambda p, ref: int(
                linalg.rational_determinant(linalg.rational_minor(p["A"], p["row"] - 1, p["column"] - 1))
            ),
            "that is the minor's determinant; the cofactor also carries the sign (-1)^(i+j)",
        ),
        Mistake(
            "sign",
            "det",
            lambda p, ref: -ref,
            "the determinant has the wrong sign: check the alternating signs of the cofactor expansion",
        ),
    ],
    hint="Det(A) by cofactor expansion; cofactor C_ij = (-1)^(i+j) Det(M_ij); Adj(A) = Cᵀ; A⁻¹ = Adj(A)/Det(A).",
    worked_solution=_steps,
)
