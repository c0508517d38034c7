"""Exact matrix inversion by the adjugate (notes Appendix A): minors, cofactors, determinant, inverse.

Entries are converted to sympy numbers first, so integer, `fractions.Fraction` and sympy
`Rational` input gives an exact rational answer (an integer matrix has an exact rational
inverse), and symbolic entries give a symbolic one.  Floats stay floats.  The determinant
is the cofactor (Laplace) expansion the notes use, which costs O(N!) operations: it is
meant for the small matrices of hand calculations, not for numerical work.

The same steps for integer and `fractions.Fraction` matrices alone, on nested lists of
`Fraction` and without sympy (importing it costs more than a whole exercise), are
`rational_matrix`, `rational_minor`, `rational_determinant`, `rational_cofactor_matrix`,
`rational_adjugate` and `rational_inverse`.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from ._lazy import lazy_module

if TYPE_CHECKING:
    import sympy as sp
else:
    # imported where a symbolic path first needs it
    sp = lazy_module("sympy")


__all__ = [
    "SingularMatrixError",
    "exact_matrix",
    "minor",
    "determinant",
    "cofactor_matrix",
    "adjugate",
    "adjugate_inverse",
    "RationalMatrix",
    "rational_matrix",
    "rational_text",
    "rational_minor",
    "rational_determinant",
    "rational_cofactor_matrix",
    "rational_adjugate",
    "rational_inverse",
]

# A square matrix of exact rationals, as a list of rows.
RationalMatrix = list[list[Fraction]]


MAX_SIZE = 8  # cofactor expansion of a dense 8 x 8 matrix already takes seconds in sympy


class SingularMatrixError(ValueError):
    """The matrix has determinant zero, so it has no inverse."""


def _entry(value: object) -> sp.Expr:
    if isinstance(value, Fraction):
        return sp.Rational(value.numerator, value.denominator)
    return sp.sympify(value)


def exact_matrix(A: object) -> sp.ImmutableMatrix:
    """A square matrix as a sympy matrix of exact entries (ints and Fractions become Rationals).

    >>> exact_matrix([[1, Fraction(1, 2)], [0, 2]])
    Matrix([
    [1, 1/2],
    [0,   2]])
    >>> exact_matrix([[1, 2, 3]])
    Traceback (most recent call last):
    ...
    ValueError: matrix must be square (N x N), got shape (1, 3)
    """
    if isinstance(A, sp.MatrixBase):
        rows = A.tolist()
    else:
        try:  # numpy arrays, nested lists and tuples
            nested: Any = A.tolist() if hasattr(A, "tolist") else A
            rows = [list(row) for row in nested]
        except TypeError:
            raise ValueError(f"matrix must be a nested sequence of numbers, got {A!r}") from None
    n = len(rows)
    shape = (n, len(rows[0]) if n else 0)
    if n == 0 or any(len(row) != n for row in rows):
        raise ValueError(f"matrix must be square (N x N), got shape {shape}")
    if n > MAX_SIZE:
        raise ValueError(
            f"a {n} x {n} matrix is beyond the {MAX_SIZE} x {MAX_SIZE} that cofactor expansion "
            "handles in reasonable time (it costs N! products); use sympy's or numpy's inverse"
        )
    return sp.ImmutableMatrix([[_entry(v) for v in row] for row in rows])


def minor(A: object, i: int, j: int) -> sp.ImmutableMatrix:
    """M_ij: the (N-1) x (N-1) matrix left when row i and column j are removed (0-based indices).

    >>> minor([[1, 2, 1], [0, 3, 1], [0, 1, 2]], 0, 0)
    Matrix([
    [3, 1],
    [1, 2]])
    """
    M = exact_matrix(A)
    n = M.shape[0]
    if not (0 <= i < n and 0 <= j < n):
        raise ValueError(f"minor index ({i}, {j}) is outside a {n} x {n} matrix")
    rows = [r for r in range(n) if r != i]
    cols = [c for c in range(n) if c != j]
    return M.extract(rows, cols)


def _laplace(rows: Sequence[Sequence[Any]]) -> Any:
    """Det of a square matrix given by rows of exact entries (`Fraction`s or sympy numbers and
    expressions alike: it only adds and multiplies them), by cofactor expansion along the first
    column, as the notes do in Example A.1; a zero entry is skipped, so a triangular-looking
    column costs one minor only."""
    n = len(rows)
    if n == 1:
        return rows[0][0]
    if n == 2:
        return rows[0][0] * rows[1][1] - rows[0][1] * rows[1][0]
    total = rows[0][0] * 0  # a zero of the entries' own kind
    for i in range(n):
        if rows[i][0] != 0:
            total += (-1) ** i * rows[i][0] * _laplace([row[1:] for r, row in enumerate(rows) if r != i])
    return total


def _laplace_determinant(A: sp.ImmutableMatrix) -> sp.Expr:
    total = sp.sympify(_laplace(A.tolist()))
    return sp.expand(total) if total.free_symbols else total


def determinant(A: object) -> sp.Expr:
    """Det(A) by cofactor expansion along the first column (notes Appendix A, Example A.1).

    >>> determinant([[1, 2, 1], [0, 3, 1], [0, 1, 2]])
    5
    """
    return _laplace_determinant(exact_matrix(A))


def cofactor_matrix(A: object) -> sp.ImmutableMatrix:
    """The matrix of cofactors C_ij = (-1)^(i+j) Det(M_ij) (notes Appendix A).

    >>> cofactor_matrix([[1, 2, 1], [0, 3, 1], [0, 1, 2]])
    Matrix([
    [ 5,  0,  0],
    [-3,  2, -1],
    [-1, -1,  3]])
    """
    M = exact_matrix(A)
    n = M.shape[0]
    if n == 1:
        return sp.ImmutableMatrix([[1]])
    return sp.ImmutableMatrix(n, n, lambda i, j: (-1) ** (i + j) * _laplace_determinant(minor(M, i, j)))


def adjugate(A: object) -> sp.ImmutableMatrix:
    """Adj(A), the transpose of the cofactor matrix (the notes call it the adjoint).

    >>> adjugate([[1, 2, 1], [0, 3, 1], [0, 1, 2]])
    Matrix([
    [5, -3, -1],
    [0,  2, -1],
    [0, -1,  3]])
    """
    return cofactor_matrix(A).T


def adjugate_inverse(A: object) -> sp.ImmutableMatrix:
    """A^-1 = Adj(A) / Det(A) (notes Appendix A); exact for integer and rational entries.

    >>> adjugate_inverse([[1, 2, 1], [0, 3, 1], [0, 1, 2]])   # notes Example A.1
    Matrix([
    [1, -3/5, -1/5],
    [0,  2/5, -1/5],
    [0, -1/5,  3/5]])
    >>> adjugate_inverse([[1, 2], [2, 4]])
    Traceback (most recent call last):
    ...
    robocourse.solutions.linalg.SingularMatrixError: matrix [[1, 2], [2, 4]] is singular (Det = 0), so it has no
    inverse (notes Appendix A)
    """
    M = exact_matrix(A)
    det = _laplace_determinant(M)
    if det.free_symbols:
        det = sp.simplify(det)
    if det == 0 or (det.is_number and abs(complex(det)) == 0):
        raise SingularMatrixError(f"matrix {M.tolist()} is singular (Det = 0), so it has no inverse (notes Appendix A)")
    inverse = adjugate(M) / det
    if det.free_symbols:
        inverse = inverse.applyfunc(sp.simplify)
    return sp.ImmutableMatrix(inverse)


# --- the same with the standard library's exact rationals (no sympy) ------------------------


def rational_matrix(A: object) -> RationalMatrix:
    """A square matrix of integers and Fractions as rows of `Fraction`s (a copy).

    >>> rational_matrix([[1, Fraction(1, 2)], [0, 2]])
    [[Fraction(1, 1), Fraction(1, 2)], [Fraction(0, 1), Fraction(2, 1)]]
    >>> rational_matrix([[1, 0.5], [0, 2]])
    Traceback (most recent call last):
    ...
    ValueError: entries must be integers or fractions.Fraction for an exact rational result, got 0.5
    """
    try:  # numpy arrays, nested lists and tuples
        nested: Any = A.tolist() if hasattr(A, "tolist") else A
        rows = [list(row) for row in nested]
    except TypeError:
        raise ValueError(f"matrix must be a nested sequence of numbers, got {A!r}") from None
    n = len(rows)
    if n == 0 or any(len(row) != n for row in rows):
        raise ValueError(f"matrix must be square (N x N), got shape {(n, len(rows[0]) if n else 0)}")
    if n > MAX_SIZE:
        raise ValueError(f"a {n} x {n} matrix is beyond the {MAX_SIZE} x {MAX_SIZE} that cofactor expansion handles")
    out: RationalMatrix = []
    for row in rows:
        converted = []
        for value in row:
            if isinstance(value, bool) or not isinstance(value, (int, Fraction)):
                raise ValueError(
                    f"entries must be integers or fractions.Fraction for an exact rational result, got {value!r}"
                )
            converted.append(Fraction(value))
        out.append(converted)
    return out


def rational_text(A: RationalMatrix) -> str:
    """The rows as one line with entries as fractions, as sympy prints a matrix's `tolist()`.

    >>> rational_text([[Fraction(1), Fraction(-3, 5)], [Fraction(0), Fraction(2, 5)]])
    '[[1, -3/5], [0, 2/5]]'
    """
    return "[" + ", ".join("[" + ", ".join(str(x) for x in row) + "]" for row in A) + "]"


def rational_minor(A: object, i: int, j: int) -> RationalMatrix:
    """M_ij of an integer or rational matrix (0-based indices), as `minor` without sympy.

    >>> [[int(x) for x in row] for row in rational_minor([[1, 2, 1], [0, 3, 1], [0, 1, 2]], 0, 0)]
    [[3, 1], [1, 2]]
    """
    M = rational_matrix(A)
    n = len(M)
    if not (0 <= i < n and 0 <= j < n):
        raise ValueError(f"minor index ({i}, {j}) is outside a {n} x {n} matrix")
    return [[x for c, x in enumerate(row) if c != j] for r, row in enumerate(M) if r != i]


def _rational_laplace(A: RationalMatrix) -> Fraction:
    return Fraction(_laplace(A))


def rational_determinant(A: object) -> Fraction:
    """Det(A) of an integer or rational matrix by cofactor expansion, exactly (no sympy).

    >>> rational_determinant([[1, 2, 1], [0, 3, 1], [0, 1, 2]])
    Fraction(5, 1)
    """
    return _rational_laplace(rational_matrix(A))


def rational_cofactor_matrix(A: object) -> RationalMatrix:
    """The cofactors C_ij = (-1)^(i+j) Det(M_ij) of an integer or rational matrix (no sympy).

    >>> [[int(x) for x in row] for row in rational_cofactor_matrix([[1, 2, 1], [0, 3, 1], [0, 1, 2]])]
    [[5, 0, 0], [-3, 2, -1], [-1, -1, 3]]
    """
    M = rational_matrix(A)
    n = len(M)
    if n == 1:
        return [[Fraction(1)]]
    return [[(-1) ** (i + j) * _rational_laplace(rational_minor(M, i, j)) for j in range(n)] for i in range(n)]


def rational_adjugate(A: object) -> RationalMatrix:
    """Adj(A), the transpose of the cofactor matrix, of an integer or rational matrix (no sympy).

    >>> [[int(x) for x in row] for row in rational_adjugate([[1, 2, 1], [0, 3, 1], [0, 1, 2]])]
    [[5, -3, -1], [0, 2, -1], [0, -1, 3]]
    """
    C = rational_cofactor_matrix(A)
    return [list(column) for column in zip(*C)]


def rational_inverse(A: object) -> RationalMatrix:
    """A^-1 = Adj(A) / Det(A) of an integer or rational matrix, exactly (no sympy).

    >>> [[str(x) for x in row] for row in rational_inverse([[1, 2, 1], [0, 3, 1], [0, 1, 2]])]
    [['1', '-3/5', '-1/5'], ['0', '2/5', '-1/5'], ['0', '-1/5', '3/5']]
    >>> rational_inverse([[1, 2], [2, 4]])
    Traceback (most recent call last):
    ...
    robocourse.solutions.linalg.SingularMatrixError: matrix [[1, 2], [2, 4]] is singular (Det = 0), so it has no
    inverse (notes Appendix A)
    """
    M = rational_matrix(A)
    det = _rational_laplace(M)
    if det == 0:
        raise SingularMatrixError(
            f"matrix {rational_text(M)} is singular (Det = 0), so it has no inverse (notes Appendix A)"
        )
    return [[x / det for x in row] for row in rational_adjugate(M)]
