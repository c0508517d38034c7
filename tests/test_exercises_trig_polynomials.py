"""The exact trigonometric polynomials the chapter 3 exercises print without sympy: they print as sympy
does, and substitution, differentiation, evaluation and storage agree with sympy."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from robocourse.exercises import trig_polynomials as tp

SYMBOLS = sp.symbols("q1 q2 q3 qd1 qd2 L1 L2 L3 d1 a2")
Q = SYMBOLS[:3]
ATOMS = [
    *SYMBOLS,
    sp.sin(Q[0]),
    sp.cos(Q[0]),
    sp.sin(Q[1]),
    sp.cos(Q[2]),
    sp.sin(Q[1] + Q[2]),
    sp.cos(Q[1] + Q[2]),
    sp.sin(Q[0] + Q[1] + Q[2]),
    sp.cos(Q[0] + Q[1]),
]


def random_expressions(count: int, seed: int = 1):
    """Expanded sums of up to four products of rationals, symbols and sines and cosines (some squared)."""
    rng = random.Random(seed)
    for _ in range(count):
        e = sp.Integer(0)
        for _ in range(rng.randint(1, 4)):
            t = sp.Rational(rng.choice([-3, -1, 1, 2, 57, -57]), rng.choice([1, 1, 2, 100, 15625]))
            for _ in range(rng.randint(0, 3)):
                t *= rng.choice(ATOMS) ** rng.choice([1, 1, 1, 2])
            e += t
        yield sp.expand(e)


def read(expression):
    """The polynomial of a sympy expression or matrix, read from its printed text as the exercises do."""
    return tp.from_text(sp.sstr(expression))


def same(a, b) -> bool:
    return sp.expand(sp.sympify(a) - sp.sympify(b)) == 0


def test_text_and_latex_are_what_sympy_prints():
    # what keeps an answer key readable: the expanded form reads as sympy would print it
    for e in random_expressions(400):
        p = read(e)
        assert tp.text(p) == sp.sstr(e)
        assert tp.latex(p) == sp.latex(e)


def test_factored_text_is_the_same_expression():
    for e in random_expressions(300, seed=2):
        p = read(e)
        assert same(tp.text(p, factor=True), e)


def test_factor_takes_out_the_common_factor_and_sign():
    L2, L3, q1, q2, q3 = sp.symbols("L2 L3 q1 q2 q3")
    e = -(L2 * sp.cos(q2) + L3 * sp.cos(q2 + q3)) * sp.sin(q1)
    p = read(e)
    assert tp.text(p, factor=True) == "-(L2*cos(q2) + L3*cos(q2 + q3))*sin(q1)"
    assert tp.latex(p, factor=True) == (
        "- \\left(L_{2} \\cos{\\left(q_{2} \\right)} + L_{3} \\cos{\\left(q_{2} + q_{3} \\right)}\\right) "
        "\\sin{\\left(q_{1} \\right)}"
    )
    assert tp.text(read(-L2 * sp.sin(q1) - L3 * sp.sin(q2)), factor=True) == "-L2*sin(q1) - L3*sin(q2)"


def test_differentiate_is_sympys_derivative():
    for e in random_expressions(300, seed=3):
        p = read(e)
        for q in Q:
            assert same(tp.text(tp.differentiate(p, q.name)), sp.diff(e, q))


def test_substitute_and_rename_are_sympys():
    L1, L2, a2 = sp.symbols("L1 L2 a2")
    values = {"L1": Fraction(57, 100), "L2": Fraction(-3, 2)}
    for e in random_expressions(200, seed=4):
        p = read(e)
        substituted = e.xreplace({L1: sp.Rational(57, 100), L2: sp.Rational(-3, 2)})
        assert same(tp.text(tp.substitute(p, values)), substituted)
        assert same(tp.text(tp.rename(p, {"a2": "L2", "q1": "q3"})), e.xreplace({a2: L2, Q[0]: Q[2]}))


def test_evaluate_is_the_lambdified_expression():
    rng = np.random.default_rng(5)
    for e in random_expressions(100, seed=5):
        p = read(e)
        values = rng.uniform(-2, 2, (len(SYMBOLS), 7))
        expected = np.broadcast_to(sp.lambdify(SYMBOLS, e, modules="numpy")(*values), (7,))
        np.testing.assert_allclose(
            tp.evaluate(p, {s.name: v for s, v in zip(SYMBOLS, values)}), expected, rtol=1e-12, atol=1e-12
        )


def test_matrices_are_read_from_sympys_padded_text_and_printed_on_one_line():
    M = sp.Matrix([[e for e in random_expressions(3, seed=6)], [0, 1, -sp.Rational(1, 2)]])
    assert "\n" in sp.sstr(M)
    terms = read(M)
    assert tp.matrix_text(terms) == "Matrix(" + sp.sstr(M.tolist()) + ")"
    assert (sp.sympify(tp.matrix_text(terms)) - M).expand() == sp.zeros(2, 3)
    factored = sp.Matrix([[-(SYMBOLS[6] * sp.cos(Q[1]) + SYMBOLS[7] * sp.cos(Q[1] + Q[2])) * sp.sin(Q[0])]])
    assert tp.matrix_text(read(factored), factor=True) == "Matrix([[-(L2*cos(q2) + L3*cos(q2 + q3))*sin(q1)]])"


@pytest.mark.parametrize(
    "expression",
    ["sqrt(q1)", "sin(2*q1)", "sin(q1)**(-1)", "tan(q1)", "sin(q1 - q2)", "sin(sin(q1))", "1/q1", "q1**q2", "q1 < 2"],
)
def test_what_is_not_a_trigonometric_polynomial_is_refused(expression):
    with pytest.raises(tp.NotATrigPolynomial):
        tp.from_text(expression)
    with pytest.raises(tp.NotATrigPolynomial):
        tp.from_text(f"Matrix([[q1, {expression}]])")
