"""Exact polynomials in symbols and in sines and cosines of sums of symbols, written as sympy and
LaTeX text without importing sympy: how the chapter 3 exercises print a variant's Jacobian, velocity
and det J (exercise-side text generation, not a solver).

A polynomial is a dict from a monomial to its nonzero `fractions.Fraction` coefficient; a monomial
is a tuple of ``(atom, power)`` pairs sorted by atom, an atom the sympy text of a symbol (``q2``,
``L1``, ``qd3``) or of ``sin``/``cos`` of a symbol or of a sum of symbols (``cos(q2 + q3)``): the
form `sympy_text` reads a printed expression into.  A result `derived_models` ships as printed
text is read (`from_text`), a variant's lengths substituted (`substitute`), rows differentiated
(`differentiate`) and multiplied out, and the result printed (`text`, `latex`), in pure Python.

`text` writes what sympy's own printer writes for the expanded polynomial (the same order of terms
and factors), so an answer key reads as sympy would show it; with ``factor=True`` a factor common
to every term (and a common minus sign) is taken out, as a simplified Jacobian entry reads:

>>> x = add(multiply(atom("L2"), atom("cos(q2)")), multiply(atom("L3"), atom("cos(q2 + q3)")))
>>> J11 = multiply(constant(-1), multiply(x, atom("sin(q1)")))
>>> text(J11)
'-L2*sin(q1)*cos(q2) - L3*sin(q1)*cos(q2 + q3)'
>>> text(J11, factor=True)
'-(L2*cos(q2) + L3*cos(q2 + q3))*sin(q1)'
>>> text(substitute(J11, {"L2": Fraction(1, 2), "L3": Fraction(57, 100)}), factor=True)
'-(cos(q2)/2 + 57*cos(q2 + q3)/100)*sin(q1)'
>>> text(differentiate(J11, "q3"))
'L3*sin(q1)*sin(q2 + q3)'
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction
from typing import Any

from .sympy_text import Polynomial, add, collect, constant, multiply, times

# the algebra (add, constant, multiply, collect, times) is sympy_text's, the one of this polynomial form

__all__ = [
    "Polynomial",
    "Matrix",
    "constant",
    "atom",
    "add",
    "multiply",
    "substitute",
    "rename",
    "differentiate",
    "evaluate",
    "text",
    "latex",
    "matrix_text",
    "latex_matrix",
    "from_text",
    "NotATrigPolynomial",
]

Monomial = tuple[tuple[str, int], ...]
Matrix = list[list[Polynomial]]

_FUNCTIONS = {"sin": 20, "cos": 21}  # sympy's class order of the two functions (sin sorts first)
_ATOM = re.compile(r"^(?:(sin|cos)\((\w+(?: \+ \w+)*)\)|(\w+))$")
_NAME = re.compile(r"^([A-Za-z]+)(\d+)$")


class NotATrigPolynomial(ValueError):
    """An expression that is not a polynomial in symbols and sin/cos of sums of symbols."""


# ------------------------------------------------------------ atoms


@functools.lru_cache(maxsize=4096)
def _parse(atom_text: str) -> tuple[str | None, tuple[str, ...]]:
    """(function or None, the symbols of its argument); a symbol is (None, (name,))."""
    found = _ATOM.match(atom_text)
    if not found:
        raise NotATrigPolynomial(f"{atom_text!r} is not a symbol or sin/cos of a sum of symbols")
    if found.group(3):
        return None, (found.group(3),)
    return found.group(1), tuple(found.group(2).split(" + "))


def _symbol_key(name: str) -> tuple[Any, ...]:
    return ((2, 0, "Symbol"), (1, (name,)))


@functools.lru_cache(maxsize=4096)
def _key(atom_text: str) -> tuple[Any, ...]:
    """sympy's default sort key of the atom (its constant tail dropped): the order sympy prints factors in."""
    function, names = _parse(atom_text)
    if function is None:
        return _symbol_key(names[0])
    if len(names) == 1:
        argument = _symbol_key(names[0])
    else:
        argument = ((3, 1, "Add"), (len(names), tuple(map(_symbol_key, names))))
    return ((4, _FUNCTIONS[function], function), (1, (argument,)))


def _atom_text(function: str | None, names: Iterable[str]) -> str:
    names = sorted(names, key=_symbol_key)
    return names[0] if function is None else f"{function}({' + '.join(names)})"


# ------------------------------------------------------------ algebra


def atom(atom_text: str, power: int = 1) -> Polynomial:
    _parse(atom_text)
    return {((atom_text, power),): Fraction(1)}


def substitute(p: Polynomial, values: Mapping[str, Fraction]) -> Polynomial:
    """`p` with the symbols of `values` replaced by those exact numbers (symbols outside sin/cos only)."""
    terms = []
    for monomial, coefficient in p.items():
        kept = []
        for atom_text, power in monomial:
            function, names = _parse(atom_text)
            if function is None and names[0] in values:
                coefficient *= Fraction(values[names[0]]) ** power
            else:
                if function is not None and any(n in values for n in names):
                    raise NotATrigPolynomial(f"cannot substitute a number inside {atom_text}")
                kept.append((atom_text, power))
        terms.append((tuple(kept), coefficient))
    return collect(terms)


def rename(p: Polynomial, names: Mapping[str, str]) -> Polynomial:
    """`p` with symbols renamed (inside sin and cos too)."""

    def renamed(atom_text: str) -> str:
        function, symbols = _parse(atom_text)
        return _atom_text(function, (names.get(s, s) for s in symbols))

    return collect((tuple(sorted((renamed(a), k) for a, k in m)), c) for m, c in p.items())


def differentiate(p: Polynomial, variable: str) -> Polynomial:
    """∂p/∂variable (product and chain rule; sin(q1 + q2) has derivative cos(q1 + q2) in q1)."""
    terms = []
    for monomial, coefficient in p.items():
        for i, (atom_text, power) in enumerate(monomial):
            function, names = _parse(atom_text)
            inner = names.count(variable)
            if not inner:
                continue
            rest = monomial[:i] + (((atom_text, power - 1),) if power > 1 else ()) + monomial[i + 1 :]
            factor = Fraction(power * inner)
            if function == "sin":
                rest = times(rest, ((_atom_text("cos", names), 1),))
            elif function == "cos":
                rest, factor = times(rest, ((_atom_text("sin", names), 1),)), -factor
            terms.append((rest, coefficient * factor))
    return collect(terms)


def evaluate(p: Polynomial, values: Mapping[str, Any]) -> Any:
    """The value of `p` where each symbol has the value (a float or a numpy array) `values` gives."""
    import numpy as np

    total: Any = 0.0
    for monomial, coefficient in p.items():
        term: Any = float(coefficient)
        for atom_text, power in monomial:
            function, names = _parse(atom_text)
            x = sum(values[n] for n in names)
            term = term * (x if function is None else np.sin(x) if function == "sin" else np.cos(x)) ** power
        total = total + term
    return total


# ------------------------------------------------------------ printing


def _ordered_terms(p: Polynomial) -> list[tuple[Monomial, Fraction]]:
    """The terms in the order sympy's printer puts them (`Expr.as_ordered_terms`: lex, highest first)."""
    generators = sorted({a for m in p for a, _ in m}, key=_key)
    index = {a: i for i, a in enumerate(generators)}

    def exponents(monomial: Monomial) -> tuple[int, ...]:
        vector = [0] * len(generators)
        for a, k in monomial:
            vector[index[a]] = k
        return tuple(-k for k in vector)

    terms = sorted(p.items(), key=lambda term: (exponents(term[0]), term[1]))
    # sympy's one exception: a positive number and minus one other factor read "1 - q2"
    if len(terms) == 2 and terms[1][0] == () and terms[1][1] > 0 and len(terms[0][0]) == 1 and terms[0][1] < 0:
        terms.reverse()
    return terms


def _symbol_latex(name: str) -> str:
    found = _NAME.match(name)
    return f"{found.group(1)}_{{{found.group(2)}}}" if found else name


def _factor_text(atom_text: str, power: int, tex: bool) -> str:
    if not tex:
        return atom_text if power == 1 else f"{atom_text}**{power}"
    function, names = _parse(atom_text)
    if function is None:
        base = _symbol_latex(names[0])
        return base if power == 1 else f"{base}^{{{power}}}"
    argument = " + ".join(map(_symbol_latex, names))
    exponent = "" if power == 1 else f"^{{{power}}}"
    return f"\\{function}{exponent}{{\\left({argument} \\right)}}"


def _product(coefficient: Fraction, factors: Sequence[str], tex: bool) -> str:
    """coefficient times the factors (already in order), as sympy prints a product."""
    sign = "-" if coefficient < 0 else ""
    c = abs(coefficient)
    numerator = ([str(c.numerator)] if c.numerator != 1 else []) + list(factors)
    if tex:
        top = " ".join(numerator) or "1"
        body = f"\\frac{{{top}}}{{{c.denominator}}}" if c.denominator != 1 else top
        # sympy writes a negative integer "-3" but a negative product or fraction "- x"
        return f"{sign} {body}" if sign and (factors or c.denominator != 1) else sign + body
    body = "*".join(numerator) or "1"
    return sign + (body if c.denominator == 1 else f"{body}/{c.denominator}")


def _term(monomial: Monomial, coefficient: Fraction, tex: bool) -> str:
    factors = sorted(monomial, key=lambda f: _key(f[0]))
    return _product(coefficient, [_factor_text(a, k, tex) for a, k in factors], tex)


def _sum(p: Polynomial, tex: bool) -> str:
    if not p:
        return "0"
    if len(p) == 1:
        ((monomial, coefficient),) = p.items()
        return _term(monomial, coefficient, tex)
    parts = []
    for monomial, coefficient in _ordered_terms(p):
        piece = _term(monomial, coefficient, tex)
        negative = piece.startswith("-")
        piece = piece[1:].lstrip() if negative else piece
        parts += ["-" if negative else "+", piece]
    first = parts.pop(0)
    return ("- " if tex else "-") * (first == "-") + " ".join(parts)


def _common_factor(p: Polynomial) -> Monomial:
    monomials = list(p)
    common = {a: k for a, k in monomials[0]}
    for monomial in monomials[1:]:
        powers = dict(monomial)
        common = {a: min(k, powers[a]) for a, k in common.items() if a in powers}
    return tuple(sorted(common.items()))


def _print(p: Polynomial, factor: bool, tex: bool) -> str:
    common = _common_factor(p) if factor and len(p) > 1 else ()
    if not common:
        return _sum(p, tex)
    powers = dict(common)
    rest: Polynomial = {}
    for monomial, coefficient in p.items():
        left = tuple((a, k - powers.get(a, 0)) for a, k in monomial if k > powers.get(a, 0))
        rest[left] = coefficient
    sign = Fraction(-1) if all(c < 0 for c in rest.values()) else Fraction(1)
    rest = {m: c * sign for m, c in rest.items()}
    inner = _sum(rest, tex)
    grouped = f"\\left({inner}\\right)" if tex else f"({inner})"
    # sympy orders a product's factors by class: symbols, then the sum, then functions
    factors = [(_key(a), _factor_text(a, k, tex)) for a, k in common] + [(((3, 1, "Add"),), grouped)]
    return _product(sign, [f for _, f in sorted(factors)], tex)


def text(p: Polynomial, *, factor: bool = False) -> str:
    """`p` in sympy syntax, as sympy prints the expanded polynomial (with `factor`, a common factor taken out)."""
    return _print(p, factor, tex=False)


def latex(p: Polynomial, *, factor: bool = False) -> str:
    r"""`p` in LaTeX, as sympy.latex writes it.

    >>> latex(substitute(multiply(atom("a2"), atom("cos(q1 + q2)")), {"a2": Fraction(-57, 100)}))
    '- \\frac{57 \\cos{\\left(q_{1} + q_{2} \\right)}}{100}'
    """
    return _print(p, factor, tex=True)


def matrix_text(M: Matrix, *, factor: bool = False) -> str:
    """A matrix on one line as sympy writes ``Matrix(M.tolist())``: ``Matrix([[a, b], [c, d]])``."""
    return "Matrix([" + ", ".join("[" + ", ".join(text(x, factor=factor) for x in row) + "]" for row in M) + "])"


def latex_matrix(M: Matrix, *, factor: bool = False) -> str:
    """A matrix in the project's LaTeX style (bmatrix), entries as `latex` writes them."""
    rows = [" & ".join(latex(x, factor=factor) for x in row) for row in M]
    return "\\begin{bmatrix} " + " \\\\ ".join(rows) + " \\end{bmatrix}"


# ------------------------------------------------------------ reading


def _checked(p: Polynomial) -> Polynomial:
    """`p` with every atom checked (a symbol or sin/cos of a sum of symbols) and written as `text` writes it."""
    out = []
    for monomial, coefficient in p.items():
        atoms = []
        for atom_text, power in monomial:
            function, names = _parse(atom_text)
            atoms.append((_atom_text(function, names), power))
        out.append((tuple(sorted(atoms)), coefficient))
    return collect(out)


def from_text(printed: str) -> Polynomial | Matrix:
    """An expression or a Matrix as sympy prints it (`derived_models.printed`), read without sympy
    (`sympy_text`); raises NotATrigPolynomial where it is not a polynomial of this kind.

    >>> from_text("Matrix([[-q2*sin(q1)], [1]])")
    [[{(('q2', 1), ('sin(q1)', 1)): Fraction(-1, 1)}], [{(): Fraction(1, 1)}]]
    """
    from . import sympy_text

    try:
        try:
            rows = sympy_text.entries(printed)
        except sympy_text.UnsupportedExpression:
            return _checked(sympy_text.polynomial(printed))
        return [[_checked(sympy_text.polynomial(entry)) for entry in row] for row in rows]
    except sympy_text.UnsupportedExpression as error:
        raise NotATrigPolynomial(str(error)) from None
