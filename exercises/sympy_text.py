"""Sympy-printed expressions read, and numbers substituted into them, without importing sympy.

The symbolic generators' answer keys are sympy strings; their shipped derivations
(`derived_models.printed`) are such strings already.  A `solve` or `new-exercise` that
only shows them should not pay sympy's import (0.3 CPU-s): this module splits a printed
Matrix into its entries' text (`entries`, `matrix_text`) and, for a variant with numbers,
substitutes exact rationals for some symbols and expands (`substitute`), the way
``sympy.expand(expr.xreplace(values))`` does, into a string sympy reads back as the same
expression.

The arithmetic is on polynomials with `fractions.Fraction` coefficients over "atoms" (the
symbols left and the function calls such as ``cos(theta1 + theta2)``), and quotients of two
such polynomials; it knows ``+ - * /``, whole powers and calls, and raises
`UnsupportedExpression` for anything else (the caller then falls back to sympy).  Terms may
come out in another order than sympy's, and a quotient is not reduced: the same expression,
written differently.

>>> substitute("Matrix([[I1 + a1**2*m1]])", {"I1": Fraction(1, 100), "a1": Fraction(1, 2), "m1": 1})
'Matrix([[13/50]])'
>>> substitute("2*L1*dtheta1*dtheta2*(-L2*m3 - a2*m2)*sin(theta2)", {"L1": 1, "L2": 1, "m3": 3, "a2": 1, "m2": 1})
'-8*dtheta1*dtheta2*sin(theta2)'
>>> substitute("(I1 + a1**2*m1)/(a1**2 - y1**2)", {"I1": Fraction(1, 100), "a1": Fraction(1, 2), "m1": 1})
'26/(25*(-4*y1**2 + 1))'
"""

from __future__ import annotations

import ast
import math
from collections.abc import Iterable, Mapping
from fractions import Fraction

__all__ = [
    "UnsupportedExpression",
    "Polynomial",
    "entries",
    "matrix_text",
    "substitute",
    "names_of",
    "polynomial",
    "constant",
    "add",
    "multiply",
    "scale",
    "collect",
    "times",
]

# a monomial: sorted ((atom, power), ...); a polynomial: {monomial: coefficient}
Monomial = tuple[tuple[str, int], ...]
Polynomial = dict[Monomial, Fraction]


class UnsupportedExpression(ValueError):
    """The text uses something this reader does not handle (the caller asks sympy instead)."""


def _parse(text: str) -> ast.expr:
    try:
        return ast.parse(text.strip(), mode="eval").body
    except SyntaxError as error:
        raise UnsupportedExpression(f"not an expression: {text[:80]!r}") from error


def _matrix_rows(node: ast.expr) -> list | None:
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in ("Matrix", "ImmutableMatrix", "MutableDenseMatrix", "ImmutableDenseMatrix")
        and len(node.args) == 1
        and not node.keywords
        and isinstance(node.args[0], ast.List)
        and all(isinstance(row, ast.List) for row in node.args[0].elts)
    ):
        return [row.elts for row in node.args[0].elts]  # type: ignore[attr-defined]
    return None


def entries(text: str) -> list[list[str]]:
    """The entries of a printed Matrix (sympy's padded, multi-line `sstr` or one line), as they are written.

    >>> entries("Matrix([\\n[a*b,   c],\\n[  0, d + 1]])")
    [['a*b', 'c'], ['0', 'd + 1']]
    """
    source = text.strip()
    rows = _matrix_rows(_parse(source))
    if rows is None:
        raise UnsupportedExpression(f"not a printed Matrix: {text[:80]!r}")
    return [[ast.get_source_segment(source, entry) or "" for entry in row] for row in rows]


def matrix_text(rows: list[list[str]]) -> str:
    """One line, as ``"Matrix(" + sympy.sstr(M.tolist()) + ")"`` prints it (what a filled notebook's cell shows).

    >>> matrix_text([["a*b", "c"], ["0", "d + 1"]])
    'Matrix([[a*b, c], [0, d + 1]])'
    """
    return "Matrix([" + ", ".join("[" + ", ".join(row) + "]" for row in rows) + "])"


def names_of(text: str) -> list[str]:
    """The names of a printed tuple of symbols such as ``(theta1, theta2)`` or ``(y1,)``.

    >>> names_of("(theta1, theta2)"), names_of("(y1,)")
    (['theta1', 'theta2'], ['y1'])
    """
    node = _parse(text)
    elements = node.elts if isinstance(node, ast.Tuple) else [node]
    if not all(isinstance(e, ast.Name) for e in elements):
        raise UnsupportedExpression(f"not a tuple of symbols: {text[:80]!r}")
    return [e.id for e in elements]  # type: ignore[attr-defined]


# ------------------------------------------------------------------ polynomial arithmetic
# The one algebra of this form; trig_polynomials builds its substitution, derivatives and
# sympy-identical printing on it.


def constant(value: int | Fraction) -> Polynomial:
    """The number `value` as a polynomial (the empty one for zero)."""
    value = Fraction(value)
    return {(): value} if value else {}


def collect(terms: Iterable[tuple[Monomial, Fraction]]) -> Polynomial:
    """The polynomial of these (monomial, coefficient) terms, like terms added and zeros dropped."""
    out: Polynomial = {}
    for monomial, coefficient in terms:
        out[monomial] = out.get(monomial, Fraction(0)) + coefficient
    return {m: c for m, c in out.items() if c}


def add(*polynomials: Polynomial) -> Polynomial:
    return collect(term for p in polynomials for term in p.items())


def times(a: Monomial, b: Monomial) -> Monomial:
    """The product of two monomials (sorted by atom)."""
    powers = dict(a)
    for atom_text, power in b:
        powers[atom_text] = powers.get(atom_text, 0) + power
    return tuple(sorted(powers.items()))


def multiply(a: Polynomial, b: Polynomial) -> Polynomial:
    return collect((times(ma, mb), ca * cb) for ma, ca in a.items() for mb, cb in b.items())


def scale(a: Polynomial, c: Fraction | int) -> Polynomial:
    return {m: v * c for m, v in a.items()} if c else {}


def _add(a: Polynomial, b: Polynomial, sign: int = 1) -> Polynomial:
    return add(a, scale(b, sign))


def _is_constant(a: Polynomial) -> bool:
    return not a or set(a) == {()}


def _constant_of(a: Polynomial) -> Fraction:
    return a.get((), Fraction(0))


# a quotient of two polynomials: (numerator, denominator)
Quotient = tuple[Polynomial, Polynomial]
_ONE: Polynomial = {(): Fraction(1)}


def _q_add(a: Quotient, b: Quotient, sign: int = 1) -> Quotient:
    if a[1] == b[1]:
        return _add(a[0], b[0], sign), a[1]
    return _add(multiply(a[0], b[1]), multiply(b[0], a[1]), sign), multiply(a[1], b[1])


def _q_multiply(a: Quotient, b: Quotient) -> Quotient:
    return multiply(a[0], b[0]), multiply(a[1], b[1])


def _q_divide(a: Quotient, b: Quotient) -> Quotient:
    if not b[0]:
        raise UnsupportedExpression("division by zero")
    if _is_constant(b[0]) and _is_constant(b[1]):
        return scale(a[0], _constant_of(b[1]) / _constant_of(b[0])), a[1]
    return multiply(a[0], b[1]), multiply(a[1], b[0])


def _q_power(a: Quotient, k: int) -> Quotient:
    if k < 0:
        a, k = _q_divide((_ONE, _ONE), a), -k
    out: Quotient = (_ONE, _ONE)
    for _ in range(k):
        out = _q_multiply(out, a)
    return out


def _evaluate(node: ast.expr, values: Mapping[str, Fraction]) -> Quotient:
    if isinstance(node, ast.Constant) and isinstance(node.value, int) and not isinstance(node.value, bool):
        return constant(Fraction(node.value)), _ONE
    if isinstance(node, ast.Constant) and isinstance(node.value, float):
        return constant(Fraction(repr(node.value))), _ONE
    if isinstance(node, ast.Name):
        if node.id in values:
            return constant(Fraction(values[node.id])), _ONE
        return {((node.id, 1),): Fraction(1)}, _ONE
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _evaluate(node.operand, values)
        return (scale(inner[0], Fraction(-1)), inner[1]) if isinstance(node.op, ast.USub) else inner
    if isinstance(node, ast.BinOp):
        left, right = _evaluate(node.left, values), node.right
        if isinstance(node.op, ast.Pow):
            if not (isinstance(right, ast.Constant) and isinstance(right.value, int)) and not (
                isinstance(right, ast.UnaryOp)
                and isinstance(right.op, ast.USub)
                and isinstance(right.operand, ast.Constant)
                and isinstance(right.operand.value, int)
            ):
                raise UnsupportedExpression(f"a power that is not a whole number: {ast.unparse(node)}")
            return _q_power(left, int(ast.literal_eval(right)))
        other = _evaluate(right, values)
        if isinstance(node.op, ast.Add):
            return _q_add(left, other)
        if isinstance(node.op, ast.Sub):
            return _q_add(left, other, -1)
        if isinstance(node.op, ast.Mult):
            return _q_multiply(left, other)
        if isinstance(node.op, ast.Div):
            return _q_divide(left, other)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS:
        if len(node.args) != 1 or node.keywords:
            raise UnsupportedExpression(f"a call this reader does not know: {ast.unparse(node)}")
        argument = _evaluate(node.args[0], values)
        if not _is_constant(argument[1]):
            raise UnsupportedExpression(f"a quotient inside a call: {ast.unparse(node)}")
        body = scale(argument[0], 1 / _constant_of(argument[1]))
        if _is_constant(body):
            raise UnsupportedExpression(f"a call of a number: {ast.unparse(node)}")
        return {((f"{node.func.id}({_polynomial_text(body)})", 1),): Fraction(1)}, _ONE
    raise UnsupportedExpression(f"not handled: {ast.unparse(node)}")


# the functions that may stay unevaluated (their arguments keep a symbol)
_FUNCTIONS = frozenset({"sin", "cos", "tan", "sqrt", "exp", "log"})


# ------------------------------------------------------------------ printing, sympy-like


def _monomial_text(m: Monomial) -> str:
    return "*".join(atom if k == 1 else f"{atom}**{k}" for atom, k in m)


def _term_text(m: Monomial, c: Fraction) -> str:
    if not m:
        return str(c)
    sign, c = ("-", -c) if c < 0 else ("", c)
    body = _monomial_text(m)
    numerator = body if c.numerator == 1 else f"{c.numerator}*{body}"
    return sign + (numerator if c.denominator == 1 else f"{numerator}/{c.denominator}")


def _polynomial_text(a: Polynomial) -> str:
    if not a:
        return "0"
    # as sympy tends to: higher degrees first and the constant last; otherwise by the monomials' text
    ordered = sorted(a.items(), key=lambda item: (-sum(k for _, k in item[0]), _monomial_text(item[0])))
    text = ""
    for m, c in ordered:
        term = _term_text(m, c)
        if not text:
            text = term
        elif term.startswith("-"):
            text += " - " + term[1:]
        else:
            text += " + " + term
    return text


def _content(a: Polynomial) -> Fraction:
    """The positive rational that makes `a`'s coefficients whole numbers without a common factor."""
    denominators = math.lcm(*(c.denominator for c in a.values()))
    numerators = math.gcd(*(c.numerator for c in a.values()))
    return Fraction(denominators, numerators)


def _quotient_text(q: Quotient) -> str:
    numerator, denominator = q
    if not numerator:
        return "0"
    if _is_constant(denominator):
        return _polynomial_text(scale(numerator, 1 / _constant_of(denominator)))
    # whole, coprime coefficients above and below, and the number p/q they share in front
    common = _content(denominator)
    denominator, numerator = scale(denominator, common), scale(numerator, common)
    whole = _content(numerator)
    numerator, number = scale(numerator, whole), 1 / whole
    if numerator == _ONE:
        top = str(number.numerator)
    else:
        core, sign = _polynomial_text(numerator), ""
        if len(numerator) > 1:
            core = f"({core})"
        elif core.startswith("-"):
            sign, core = "-", core[1:]
        top = sign + (core if number.numerator == 1 else f"{number.numerator}*{core}")
    bottom = _polynomial_text(denominator)
    if len(denominator) > 1 and number.denominator != 1:
        bottom = f"({bottom})"
    if number.denominator != 1:
        bottom = f"{number.denominator}*{bottom}"
    if len(denominator) > 1 or "*" in bottom or "/" in bottom:
        bottom = f"({bottom})"
    return f"{top}/{bottom}"


def _expression_text(text: str, values: Mapping[str, Fraction]) -> str:
    return _quotient_text(_evaluate(_parse(text), values))


def substitute(text: str, values: Mapping[str, Fraction | int]) -> str:
    """`text` (an expression or a Matrix, as sympy prints it) with the `values` put in for their
    symbols, expanded: a Matrix comes back on one line (`matrix_text`).  Raises
    `UnsupportedExpression` where the text uses something this reader does not handle."""
    exact = {name: Fraction(value) for name, value in values.items()}
    source = text.strip()
    rows = _matrix_rows(_parse(source))
    if rows is None:
        return _expression_text(source, exact)
    return matrix_text([[_quotient_text(_evaluate(entry, exact)) for entry in row] for row in rows])


def polynomial(text: str) -> Polynomial:
    """A printed expression with no symbol in a denominator, expanded: {monomial: coefficient}, a
    monomial ``((atom, power), ...)`` sorted by atom (for `trig_polynomials`, which prints it as sympy does).

    >>> polynomial("-(L2*cos(q2) + 1/2)*sin(q1)")
    {(('L2', 1), ('cos(q2)', 1), ('sin(q1)', 1)): Fraction(-1, 1), (('sin(q1)', 1),): Fraction(-1, 2)}
    """
    numerator, denominator = _evaluate(_parse(text), {})
    if not _is_constant(denominator):
        raise UnsupportedExpression(f"a symbol in a denominator: {text[:80]!r}")
    return scale(numerator, 1 / _constant_of(denominator))
