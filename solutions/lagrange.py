"""Equations of motion by Lagrangian mechanics, derived symbolically with sympy (notes chapter 11).

The generalised coordinates q, their rates q̇ and accelerations q̈ are plain sympy symbols
(`coordinates("theta1 theta2")`), and time derivatives follow the chain rule
d/dt f(q, q̇) = Σ ∂f/∂q_j q̇_j + ∂f/∂q̇_j q̈_j, which holds for the scleronomic systems of
the notes.  From the kinetic energy K and potential energy P, `equations_of_motion` forms
L = K - P, applies Lagrange's equation d/dt ∂L/∂q̇_i - ∂L/∂q_i = Q_i (eq. 11.1) and splits
the left side into M(q) q̈ + C(q, q̇) + G(q) (eq. 11.2).  Viscous friction enters the
generalised inputs as -c_i q̇_i, which is -∂D/∂q̇_i of the Rayleigh dissipation function
D = ½ Σ c_i q̇_i², as in Example 11.1.  `state_space_function` lambdifies the state-space
form ẋ = f(x, u) of eq. 11.3 to numpy for `scipy.integrate.solve_ivp`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cache
from typing import TYPE_CHECKING, TypeAlias

import numpy as np

from ._lazy import lazy_module
from ._types import ArrayLike, FloatArray

# One error for a singular mass matrix, whichever method found it (here: ẋ = f(x, u), eq. 11.3,
# has no solution at that state).
from .dynamics import SingularMassMatrixError

# the numeric side (no sympy): the terms' callables, q̈ = M⁻¹ rhs, the chapter's data
from .numeric_eom import EXAMPLE_11_1, TABLE_11_1, Inputs, NumericEOM, NumericTerms, StateFunction, solve_accelerations

if TYPE_CHECKING:
    import sympy as sp
else:
    # imported where a derivation first needs it: the worked examples' data (`TABLE_11_1`) and a
    # caller that only reads shipped results (robocourse.exercises) need no sympy
    sp = lazy_module("sympy")

__all__ = [
    "SingularMassMatrixError",
    "EquationsOfMotion",
    "coordinates",
    "coordinate_jacobian",
    "coordinate_singularities",
    "time_derivative",
    "lagrange_equations",
    "rayleigh_dissipation",
    "dissipation_inputs",
    "tidy",
    "split_equations",
    "equations_of_motion",
    "singularities",
    "state_space_symbolic",
    "NumericTerms",
    "numeric_terms",
    "numeric_source",
    "compiled",
    "solve_accelerations",
    "state_space_function",
    "energy_function",
    "single_link_eom",
    "single_link_height_eom",
    "two_link_eom",
    "EXAMPLE_11_1",
    "TABLE_11_1",
]

# Values of an EOM's parameters, keyed by symbol or by the symbol's name (`EXAMPLE_11_1`).
Parameters: TypeAlias = "Mapping[sp.Symbol | str, sp.Expr | float]"
# A solution of equations in the coordinates: coordinate -> its value.
Solution: TypeAlias = "dict[sp.Symbol, sp.Expr]"


def coordinates(names: str | Sequence[str]) -> tuple[tuple[sp.Symbol, ...], ...]:
    """Symbols (q, q̇, q̈) for the named generalised coordinates; rates are named d<q>, dd<q>.

    >>> q, qd, qdd = coordinates("theta1 theta2")
    >>> q, qd, qdd
    ((theta1, theta2), (dtheta1, dtheta2), (ddtheta1, ddtheta2))
    """
    if isinstance(names, str):
        names = names.replace(",", " ").split()
    names = list(names)
    if not names:
        raise ValueError("at least one generalised coordinate name is needed")
    q = tuple(sp.Symbol(n, real=True) for n in names)
    qd = tuple(sp.Symbol(f"d{n}", real=True) for n in names)
    qdd = tuple(sp.Symbol(f"dd{n}", real=True) for n in names)
    return q, qd, qdd


def _check_lengths(q: Sequence[object], qd: Sequence[object], qdd: Sequence[object] | None = None) -> None:
    if len(qd) != len(q) or (qdd is not None and len(qdd) != len(q)):
        raise ValueError(
            f"need as many rates as coordinates: {len(q)} coordinates, {len(qd)} rates"
            + ("" if qdd is None else f", {len(qdd)} accelerations")
        )


def coordinate_jacobian(coordinates_of_q: Iterable[sp.Expr], q: Iterable[sp.Symbol]) -> sp.Matrix:
    """∂v/∂q for candidate coordinates v(q) written in terms of known good coordinates q.

    v is a valid set of generalised coordinates near a configuration only where this
    N x N matrix is invertible (notes section 5.2: N independent coordinates).
    """
    v = sp.Matrix([sp.sympify(e) for e in coordinates_of_q])
    q = list(q)
    if v.shape[0] != len(q):
        raise ValueError(f"need as many candidate coordinates as known ones ({len(q)}), got {v.shape[0]}")
    return v.jacobian(q)


def coordinate_singularities(coordinates_of_q: Iterable[sp.Expr], q: Iterable[sp.Symbol]) -> list[Solution]:
    """Configurations q where the candidate coordinates v(q) stop determining the position.

    They are the solutions of det ∂v/∂q = 0.  Example 5.1's polar robot (θ, d), with the
    mixed choice v = [θ, x] and x = d cos θ, fails at θ = ±π/2, where x = 0 whatever d is:

    >>> theta, d = sp.symbols("theta d", real=True)
    >>> coordinate_singularities([theta, d * sp.cos(theta)], [theta, d])
    [{theta: pi/2}, {theta: 3*pi/2}]
    """
    q = list(q)
    det = sp.factor(sp.simplify(coordinate_jacobian(coordinates_of_q, q).det()))
    found: list[Solution] = []
    for factor in sp.Mul.make_args(det):
        base = factor.base if isinstance(factor, sp.Pow) else factor
        if not (base.free_symbols & set(q)):
            continue
        for solution in sp.solve(base, q, dict=True):
            if solution not in found:
                found.append(solution)
    return sorted(found, key=lambda s: sp.default_sort_key(tuple(s.items())))


def time_derivative(
    expr: sp.Expr,
    q: Iterable[sp.Symbol],
    qd: Iterable[sp.Symbol],
    qdd: Iterable[sp.Symbol] | None = None,
    t: sp.Symbol | None = None,
) -> sp.Expr:
    """d/dt of an expression in q and q̇ by the chain rule (a matrix is differentiated entrywise).

    >>> (theta,), (dtheta,), (ddtheta,) = coordinates("theta")
    >>> a = sp.Symbol("a")
    >>> time_derivative(a * sp.cos(theta), [theta], [dtheta])
    -a*dtheta*sin(theta)
    """
    q, qd = list(q), list(qd)
    qdd = [] if qdd is None else list(qdd)
    _check_lengths(q, qd)
    expr = sp.sympify(expr)
    result = sum((sp.diff(expr, qj) * qdj for qj, qdj in zip(q, qd)), sp.Integer(0))
    result += sum((sp.diff(expr, qdj) * qddj for qdj, qddj in zip(qd, qdd)), sp.Integer(0))
    if t is not None:
        result += sp.diff(expr, t)
    return result


def lagrange_equations(
    L: sp.Expr, q: Iterable[sp.Symbol], qd: Iterable[sp.Symbol], qdd: Iterable[sp.Symbol]
) -> sp.Matrix:
    """The left sides d/dt ∂L/∂q̇_i - ∂L/∂q_i of Lagrange's equations (eq. 11.1), expanded.

    >>> (x,), (dx,), (ddx,) = coordinates("x")
    >>> m, k = sp.symbols("m k")
    >>> lagrange_equations(m * dx**2 / 2 - k * x**2 / 2, [x], [dx], [ddx])
    Matrix([[ddx*m + k*x]])
    """
    q, qd, qdd = list(q), list(qd), list(qdd)
    _check_lengths(q, qd, qdd)
    L = sp.sympify(L)
    rows = []
    for qi, qdi in zip(q, qd):
        momentum = sp.diff(L, qdi)
        rows.append(sp.expand(time_derivative(momentum, q, qd, qdd) - sp.diff(L, qi)))
    return sp.Matrix(rows)


def rayleigh_dissipation(c: Iterable[sp.Expr], qd: Iterable[sp.Symbol]) -> sp.Expr:
    """D = ½ Σ c_i q̇_i², the Rayleigh function of viscous joint friction with coefficients c_i.

    >>> (theta,), (dtheta,), _ = coordinates("theta")
    >>> rayleigh_dissipation([sp.Symbol("c1")], [dtheta])
    c1*dtheta**2/2
    """
    c, qd = list(c), list(qd)
    if len(c) != len(qd):
        raise ValueError(f"need one friction coefficient per rate ({len(qd)}), got {len(c)}")
    return sum((sp.sympify(ci) * qdi**2 / 2 for ci, qdi in zip(c, qd)), sp.Integer(0))


def dissipation_inputs(D: sp.Expr, qd: Iterable[sp.Symbol]) -> sp.Matrix:
    """The generalised inputs -∂D/∂q̇_i of a dissipation function D (viscous friction: -c_i q̇_i).

    >>> (theta,), (dtheta,), _ = coordinates("theta")
    >>> dissipation_inputs(rayleigh_dissipation([sp.Rational(1, 2)], [dtheta]), [dtheta])
    Matrix([[-dtheta/2]])
    """
    return sp.Matrix([-sp.diff(sp.sympify(D), qdi) for qdi in qd])


def tidy(expr: sp.Expr, rates: Iterable[sp.Symbol] = ()) -> sp.Expr:
    """Simplify an expression that is a polynomial in the rates, one coefficient at a time.

    Simplifying the coefficients of each rate monomial separately (with sympy's `fu`
    trigonometric rules) is much faster than `sympy.simplify` on the whole expression and
    gives the notes' grouping, e.g. the coefficient of θ̇1² in eq. 11.10.

    >>> (th1, th2), (d1, d2), _ = coordinates("theta1 theta2")
    >>> tidy(d1**2 * (sp.sin(th1)**2 + sp.cos(th1)**2) + d1 * d2 * sp.sin(th2)**2, [d1, d2])
    dtheta1**2 + dtheta1*dtheta2*sin(theta2)**2
    """
    expr = sp.expand(sp.sympify(expr))
    rates = [r for r in rates if expr.has(r)]
    if not rates:
        return _simplify_coefficient(expr)
    try:
        terms = sp.Poly(expr, *rates).as_dict()
    except sp.PolynomialError:
        return sp.simplify(expr)
    return sum(
        (_simplify_coefficient(c) * sp.Mul(*[r**k for r, k in zip(rates, powers)]) for powers, c in terms.items()),
        sp.Integer(0),
    )


def _simplify_coefficient(c: sp.Expr) -> sp.Expr:
    c = sp.sympify(c)
    if c.is_number:
        return c
    trig = {f.args[0] for f in c.atoms(sp.sin, sp.cos)}
    if len(trig) > 1:
        # several angles: fu's rules combine products of sines and cosines quickly
        return sp.factor_terms(sp.fu(c))
    return sp.simplify(c)


def split_equations(
    lhs: sp.Matrix, q: Iterable[sp.Symbol], qd: Iterable[sp.Symbol], qdd: Iterable[sp.Symbol]
) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(M, C, G) with lhs = M(q) q̈ + C(q, q̇) + G(q) (eq. 11.2).

    M is the coefficient matrix of q̈, G what is left at q̇ = 0, C the rest (the velocity
    terms, quadratic in q̇ for the scleronomic systems of the notes).

    >>> (x,), (dx,), (ddx,) = coordinates("x")
    >>> split_equations(sp.Matrix([3 * ddx + x * dx**2 + 9 * x]), [x], [dx], [ddx])
    (Matrix([[3]]), Matrix([[dx**2*x]]), Matrix([[9*x]]))
    """
    lhs = sp.Matrix(lhs)
    qdd, qd = list(qdd), list(qd)
    M = lhs.jacobian(qdd).applyfunc(tidy)
    rest = lhs.subs({a: 0 for a in qdd})
    G = rest.subs({v: 0 for v in qd}).applyfunc(tidy)
    C = (rest - G).applyfunc(lambda e: tidy(e, qd))
    if any(sp.diff(M, a) != sp.zeros(*M.shape) for a in qdd):
        raise ValueError("the equations are not linear in the accelerations q̈")
    return M, C, G


@dataclass(frozen=True)
class EquationsOfMotion:
    """M(q) q̈ + C(q, q̇) + G(q) = Q (eq. 11.2), with the energies they came from.

    `Q` holds every generalised input: the `inputs` symbols (motor torques, applied forces)
    and the friction terms -c_i q̇_i.  All expressions are in the symbols q, qd, qdd.
    """

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]
    M: sp.ImmutableMatrix
    C: sp.ImmutableMatrix
    G: sp.ImmutableMatrix
    Q: sp.ImmutableMatrix
    K: sp.Expr
    P: sp.Expr
    inputs: tuple[sp.Symbol, ...] = ()
    name: str = ""
    notes: str = field(default="", compare=False)

    @property
    def n(self) -> int:
        return len(self.q)

    @property
    def lhs(self) -> sp.Matrix:
        """M q̈ + C + G."""
        return self.M * sp.Matrix(self.qdd) + self.C + self.G

    @property
    def equations(self) -> list[sp.Eq]:
        """The N equations of motion as sympy equalities lhs_i = Q_i."""
        return [sp.Eq(left, right) for left, right in zip(self.lhs, self.Q)]

    @property
    def parameters(self) -> tuple[sp.Symbol, ...]:
        """The free symbols that are neither states nor inputs (masses, lengths, g, ...), by name."""
        states = set(self.q) | set(self.qd) | set(self.qdd) | set(self.inputs)
        found: set[sp.Symbol] = set()
        for part in (self.M, self.C, self.G, self.Q, sp.Matrix([self.K, self.P])):
            found |= part.free_symbols
        return tuple(sorted(found - states, key=lambda s: s.name))


def equations_of_motion(
    K: sp.Expr,
    P: sp.Expr,
    q: Iterable[sp.Symbol],
    qd: Iterable[sp.Symbol],
    qdd: Iterable[sp.Symbol],
    Q: Iterable[sp.Expr] | None = None,
    *,
    dissipation: sp.Expr | None = None,
    inputs: Iterable[sp.Symbol] = (),
    name: str = "",
) -> EquationsOfMotion:
    """Lagrange's equations of motion from K(q, q̇) and P(q) (eqs. 11.1-11.2).

    `Q` are the applied generalised inputs (e.g. from `virtual_work.generalised_inputs`),
    `dissipation` a Rayleigh function whose -∂D/∂q̇ is added to them.  Example 11.1's
    single link, free of friction:

    >>> (th,), (dth,), (ddth,) = coordinates("theta1")
    >>> m, a, I, g, tau = sp.symbols("m1 a1 I1 g tau1")
    >>> eom = equations_of_motion((m * a**2 + I) * dth**2 / 2, m * g * a * sp.sin(th),
    ...                           [th], [dth], [ddth], Q=[tau], inputs=[tau])
    >>> eom.M, eom.G
    (Matrix([[I1 + a1**2*m1]]), Matrix([[a1*g*m1*cos(theta1)]]))
    """
    q, qd, qdd = tuple(q), tuple(qd), tuple(qdd)
    _check_lengths(q, qd, qdd)
    K, P = sp.sympify(K), sp.sympify(P)
    if any(sp.diff(P, v) != 0 for v in qd):
        raise ValueError("the potential energy P must not depend on the rates q̇")
    lhs = lagrange_equations(K - P, q, qd, qdd)
    M, C, G = split_equations(lhs, q, qd, qdd)
    Qv = sp.zeros(len(q), 1) if Q is None else sp.Matrix(Q).reshape(len(q), 1)
    if dissipation is not None:
        Qv = Qv + dissipation_inputs(dissipation, qd)
    fixed = sp.ImmutableMatrix  # the EOM is a value: its matrices must not change in place
    return EquationsOfMotion(
        q=q,
        qd=qd,
        qdd=qdd,
        M=fixed(M),
        C=fixed(C),
        G=fixed(G),
        Q=fixed(Qv),
        K=K,
        P=P,
        inputs=tuple(inputs),
        name=name,
    )


def singularities(eom: EquationsOfMotion, parameters: Parameters | None = None) -> list[Solution]:
    """Configurations where eq. 11.3 has no solution: det M(q) = 0 or a term is undefined.

    Returns the solutions (dicts coordinate -> value) of det M = 0 and of a vanishing
    denominator in M, C or G; solutions that are certainly not real are dropped.  With
    symbolic parameters sympy cannot always decide that (the two-link arm's det M > 0 gives
    complex-looking roots), so pass `parameters` for a definite answer.
    Example 11.2 (the height y1 as coordinate) is singular at
    y1 = ±a1, where θ1 = ±90°; Example 11.1 has none:

    >>> singularities(single_link_height_eom())
    [{y1: -a1}, {y1: a1}]
    >>> singularities(single_link_eom())
    []
    """
    subs = _parameter_values(eom, parameters) if parameters else {}
    conditions: list[sp.Expr] = []
    M = eom.M.subs(subs)
    det = sp.factor(sp.simplify(M.det()))
    numerator, _denominator = sp.fraction(sp.together(det))
    conditions.append(numerator)
    for part in (M, eom.C.subs(subs), eom.G.subs(subs)):
        for entry in part:
            conditions.append(sp.fraction(sp.together(entry))[1])
    found: list[Solution] = []
    for expr in conditions:
        expr = sp.factor(expr)
        if expr.is_number or not (expr.free_symbols & set(eom.q)):
            continue
        for factor in sp.Mul.make_args(expr):
            base = factor.base if isinstance(factor, sp.Pow) else factor
            if not (base.free_symbols & set(eom.q)):
                continue
            for solution in sp.solve(base, list(eom.q), dict=True):
                if any(v.is_real is False for v in solution.values()):
                    continue
                if solution not in found:
                    found.append(solution)
    return sorted(found, key=lambda s: sp.default_sort_key(tuple(s.items())))


def state_space_symbolic(eom: EquationsOfMotion, simplify: bool = False) -> sp.Matrix:
    """ẋ = [q̇; M⁻¹ (Q - C - G)] with x = [q; q̇] (eq. 11.3), symbolically.

    `simplify` tidies each entry; it is quick for one coordinate but takes minutes for the
    two-link arm, so it is off by default (numerical work wants `state_space_function`).

    >>> state_space_symbolic(single_link_eom(), simplify=True)
    Matrix([
    [                                                     dtheta1],
    [(-a1*g*m1*cos(theta1) - c1*dtheta1 + tau1)/(I1 + a1**2*m1)]])
    """
    qdd = eom.M.LUsolve(eom.Q - eom.C - eom.G)
    if simplify:
        qdd = qdd.applyfunc(sp.simplify)
    return sp.Matrix.vstack(sp.Matrix(eom.qd), qdd)


def _parameter_values(eom: EquationsOfMotion, parameters: Parameters | None) -> dict[sp.Symbol, sp.Expr]:
    """Map parameter symbols to numbers; keys may be symbols or their names."""
    parameters = dict(parameters or {})
    by_name = {s.name: s for s in eom.parameters}
    values = {}
    for key, value in parameters.items():
        name = key.name if isinstance(key, sp.Symbol) else str(key)
        if name in by_name:
            values[by_name[name]] = sp.sympify(value)
    missing = [s.name for s in eom.parameters if s not in values]
    if missing:
        raise ValueError(
            f"no value for parameter(s) {', '.join(missing)} of the equations of motion"
            f"{' ' + repr(eom.name) if eom.name else ''}"
        )
    return values


def numeric_terms(eom: EquationsOfMotion, parameters: Parameters | None = None) -> NumericTerms:
    """Lambdify M, C, G, Q and the energies with the parameters substituted.

    >>> terms = numeric_terms(single_link_eom(), EXAMPLE_11_1)
    >>> terms.M([0.0]), terms.G([0.0])
    (array([[0.26]]), array([4.905]))
    """
    values = _parameter_values(eom, parameters)
    q, qd, u = list(eom.q), list(eom.qd), list(eom.inputs)

    def make(expr: object, args: list[sp.Symbol], shape: tuple[int, ...]) -> Callable[..., FloatArray]:
        f = sp.lambdify(args, sp.Matrix(expr).subs(values), modules="numpy")

        def evaluate(*arrays: ArrayLike) -> FloatArray:
            flat = [np.asarray(a, dtype=float).reshape(-1) for a in arrays]
            with np.errstate(divide="ignore", invalid="ignore"):
                try:
                    out = f(*[x for a in flat for x in a])
                except ZeroDivisionError:
                    return np.full(shape, np.nan)
            return np.asarray(out, dtype=float).reshape(shape)

        return evaluate

    n = eom.n
    return NumericTerms(
        M=make(eom.M, q, (n, n)),
        C=make(eom.C, q + qd, (n,)),
        G=make(eom.G, q, (n,)),
        Q=make(eom.Q, q + qd + u, (n,)),
        kinetic=make([eom.K], q + qd, ()),
        potential=make([eom.P], q, ()),
        n=n,
        n_inputs=len(u),
    )


def numeric_source(eom: EquationsOfMotion) -> dict[str, str | list[str]]:
    """The equations of motion as Python source in `math` only, with the names of its arguments.

    The source defines M(q, p), C(q, qd, p), G(q, p), Q(q, qd, u, p), K(q, qd, p), P(q, p)
    and forward(q, qd, u, p) (M row by row, and Q - C - G: what q̈ = M⁻¹(Q - C - G) needs),
    each taking sequences of floats in the order of the returned names ``q``, ``qd``,
    ``inputs`` and ``parameters``; common subexpressions are computed once.
    `NumericEOM.from_record` compiles it without sympy (`robocourse.exercises.derived_models`
    ships it for the chapter's systems).

    >>> record = numeric_source(single_link_eom())
    >>> record["q"], record["parameters"]
    (['theta1'], ['I1', 'a1', 'c1', 'g', 'm1'])
    >>> NumericEOM.from_record(record).terms(EXAMPLE_11_1).G([0.0])
    array([4.905])
    """
    from sympy.printing.pycode import PythonCodePrinter

    printer = PythonCodePrinter({"fully_qualified_modules": True})
    names = {
        "q": [s.name for s in eom.q],
        "qd": [s.name for s in eom.qd],
        "inputs": [s.name for s in eom.inputs],
        "parameters": [s.name for s in eom.parameters],
    }
    every = [n for group in names.values() for n in group]
    bad = [n for n in every if not n.isidentifier() or n.startswith("_") or n == "math"]
    if bad or len(set(every)) != len(every):
        raise ValueError(f"symbol names {bad or every} cannot all be Python argument names")
    arguments = {"q": "q", "qd": "qd", "u": "inputs", "p": "parameters"}

    def function(name: str, args: tuple[str, ...], outputs: list[sp.Expr], form: str) -> list[str]:
        lines = [f"def {name}({', '.join(args)}):"]
        for arg in args:
            if names[arguments[arg]]:
                lines.append(f"    {', '.join(names[arguments[arg]])}, = {arg}")
        for s in outputs:  # a power with a fractional exponent would give complex numbers for a negative base
            for power in sp.sympify(s).atoms(sp.Pow):
                if not power.exp.is_integer and abs(power.exp) != sp.Rational(1, 2):
                    raise ValueError(f"{power} in {name} has no real-valued plain Python form")
        replacements, reduced = sp.cse(outputs, symbols=sp.numbered_symbols("_cse"), optimizations="basic")
        lines += [f"    {symbol} = {printer.doprint(value)}" for symbol, value in replacements]
        text = [printer.doprint(e) for e in reduced]
        if form == "scalar":
            lines.append(f"    return {text[0]}")
        elif form == "matrix":
            n = eom.n
            rows = [f"[{', '.join(text[i * n : (i + 1) * n])}]" for i in range(n)]
            lines.append(f"    return [{', '.join(rows)}]")
        elif form == "forward":
            n = eom.n
            lines.append(f"    return [{', '.join(text[: n * n])}], [{', '.join(text[n * n :])}]")
        else:
            lines.append(f"    return [{', '.join(text)}]")
        return lines

    parts = [
        function("M", ("q", "p"), list(eom.M), "matrix"),
        function("C", ("q", "qd", "p"), list(eom.C), "vector"),
        function("G", ("q", "p"), list(eom.G), "vector"),
        function("Q", ("q", "qd", "u", "p"), list(eom.Q), "vector"),
        function("K", ("q", "qd", "p"), [eom.K], "scalar"),
        function("P", ("q", "p"), [eom.P], "scalar"),
        function("forward", ("q", "qd", "u", "p"), list(eom.M) + list(eom.Q - eom.C - eom.G), "forward"),
    ]
    header = f"# the equations of motion {eom.name!r} in plain Python, printed by robocourse from sympy"
    source = "\n\n".join([header] + ["\n".join(lines) for lines in parts]) + "\n"
    return {"name": eom.name, **names, "source": source}


def compiled(eom: EquationsOfMotion) -> NumericEOM:
    """The equations of motion as a `NumericEOM` (its source printed now, see `numeric_source`).

    >>> compiled(single_link_eom()).state_space_function(EXAMPLE_11_1)(0.0, [0.0, 0.0]).round(4)
    array([  0.    , -18.8654])
    """
    return NumericEOM.from_record(numeric_source(eom))


def state_space_function(
    eom: EquationsOfMotion, parameters: Parameters | None = None, inputs: Inputs = None
) -> StateFunction:
    """f(t, x) = ẋ of eq. 11.3 as a numpy function, ready for `scipy.integrate.solve_ivp`.

    `inputs` gives the values u of `eom.inputs`: None (all zero, a free response), an array,
    or a callable u(t, x).  A singular state raises `SingularMassMatrixError`.

    >>> f = state_space_function(single_link_eom(), EXAMPLE_11_1)
    >>> f(0.0, [0.0, 0.0]).round(4)            # Example 11.1 released from rest at θ1 = 0
    array([  0.    , -18.8654])
    """
    values = _parameter_values(eom, parameters)
    n, k = eom.n, len(eom.inputs)
    args = list(eom.q) + list(eom.qd) + list(eom.inputs)
    # one scalar function for M and Q - C - G with common subexpressions shared: an
    # integrator calls it thousands of times, so per-call overhead matters more than vectorising
    outputs = list(eom.M.subs(values)) + list((eom.Q - eom.C - eom.G).subs(values))
    scalar = sp.lambdify(args, outputs, modules="math", cse=True)
    u_of: Callable[[float, FloatArray], ArrayLike]
    if inputs is None:
        u_of = lambda t, x: np.zeros(k)  # noqa: E731
    elif callable(inputs):
        u_of = inputs
    else:
        fixed = np.asarray(inputs, dtype=float).reshape(-1)
        if fixed.size != k:
            raise ValueError(f"need {k} input value(s) for {[s.name for s in eom.inputs]}, got {fixed.size}")
        u_of = lambda t, x: fixed  # noqa: E731

    def f(t: float, x: ArrayLike) -> FloatArray:
        x = np.asarray(x, dtype=float)
        if x.shape != (2 * n,):
            raise ValueError(f"state x = [q, qd] must have {2 * n} entries, got shape {x.shape}")
        q, qd = x[:n], x[n:]
        u = np.asarray(u_of(t, x), dtype=float).reshape(-1)
        try:
            out = np.array(scalar(*x.tolist(), *u.tolist()), dtype=float)
        except (ZeroDivisionError, ValueError, OverflowError):  # 1/0, sqrt(-1): outside the model
            out = np.full(n * n + n, np.nan)
        M, rhs = out[: n * n].reshape(n, n), out[n * n :]
        return np.concatenate([qd, solve_accelerations(M, rhs, q, qd)])

    return f


def energy_function(eom: EquationsOfMotion, parameters: Parameters | None = None) -> Callable[[ArrayLike], FloatArray]:
    """E(x) = K + P along states x = [q, qd] of shape (..., 2N) (kinetic plus potential energy).

    >>> E = energy_function(single_link_eom(), EXAMPLE_11_1)
    >>> E(np.array([[0.0, 0.0], [np.pi / 2, 0.0]])).round(4)
    array([0.    , 4.905])
    """
    terms = numeric_terms(eom, parameters)
    n = terms.n

    def energy(x: ArrayLike) -> FloatArray:
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1, 2 * n)
        out = np.array([terms.kinetic(s[:n], s[n:]) + terms.potential(s[:n]) for s in flat])
        return out.reshape(x.shape[:-1])

    return energy


# --- the worked examples of chapter 11 --------------------------------------------------


@cache
def _link_symbols() -> tuple[sp.Symbol, ...]:
    """m1, a1, I1, g, c1 of the single link (Examples 11.1, 11.2)."""
    return tuple(sp.symbols("m1 a1 I1 g c1", positive=True))


def single_link_eom(friction: bool = True) -> EquationsOfMotion:
    """Example 11.1: a single link about joint θ1, centre of mass at a1, motor torque τ1.

    (m1 a1² + I1) θ̈1 + m1 g a1 cos θ1 = τ1 - c1 θ̇1

    >>> eom = single_link_eom()
    >>> eom.equations[0]
    Eq(a1*g*m1*cos(theta1) + ddtheta1*(I1 + a1**2*m1), -c1*dtheta1 + tau1)
    """
    _m1, _a1, _I1, _g, _c1 = _link_symbols()
    (th,), (dth,), (ddth,) = coordinates("theta1")
    tau = sp.Symbol("tau1", real=True)
    x, y = _a1 * sp.cos(th), _a1 * sp.sin(th)
    dx, dy = time_derivative(x, [th], [dth]), time_derivative(y, [th], [dth])
    K = sp.simplify(_m1 * (dx**2 + dy**2) / 2 + _I1 * dth**2 / 2)
    P = _m1 * _g * y
    return equations_of_motion(
        K,
        P,
        [th],
        [dth],
        [ddth],
        Q=[tau],
        dissipation=rayleigh_dissipation([_c1], [dth]) if friction else None,
        inputs=[tau],
        name="example-11.1",
    )


def single_link_height_eom() -> EquationsOfMotion:
    """Example 11.2: the same link with the height y1 of its centre of mass as coordinate.

    The force Fy along y1 is the generalised input.  The terms divide by a1² - y1², so the
    formulation is singular at y1 = ±a1 (θ1 = ±90°; see `singularities`), and x1 = +√(a1² - y1²)
    restricts it to x1 > 0.

    >>> eom = single_link_height_eom()
    >>> eom.M, eom.C
    (Matrix([[(I1 + a1**2*m1)/(a1**2 - y1**2)]]), Matrix([[dy1**2*y1*(I1 + a1**2*m1)/(a1**4 - 2*a1**2*y1**2 + y1**4)]]))
    """
    _m1, _a1, _I1, _g, _ = _link_symbols()
    (y,), (dy,), (ddy,) = coordinates("y1")
    Fy = sp.Symbol("F_y", real=True)
    x = sp.sqrt(_a1**2 - y**2)
    dx = time_derivative(x, [y], [dy])
    dtheta = dy / sp.sqrt(_a1**2 - y**2)  # θ1 = asin(y1 / a1)
    K = sp.simplify(_m1 * (dx**2 + dy**2) / 2 + _I1 * dtheta**2 / 2)
    P = _m1 * _g * y
    eom = equations_of_motion(K, P, [y], [dy], [ddy], Q=[Fy], inputs=[Fy], name="example-11.2")
    return replace(eom, notes="singular at y1 = ±a1 (θ1 = ±90°); valid for x1 > 0 only")


@cache  # a few seconds of sympy; the result is immutable
def two_link_eom(friction: bool = True) -> EquationsOfMotion:
    """Section 11.5: the two-link arm of Fig. 11.3 with a point load m3 at the tip (eqs. 11.4-11.16).

    Link i has mass m_i, length L_i, centre of mass a_i from joint i and inertia I_i about it;
    q = [θ1, θ2] (θ2 relative, eq. 11.6), motor torques τ1, τ2 and, with `friction`, the
    viscous joint friction -c_i θ̇_i of Example 11.3.

    >>> eom = two_link_eom()
    >>> sp.simplify(eom.M[1, 1])
    I2 + L2**2*m3 + a2**2*m2
    """
    q, qd, qdd = coordinates("theta1 theta2")
    th1, th2 = q
    dth1, dth2 = qd
    m1, m2, m3 = sp.symbols("m1 m2 m3", positive=True)
    L1, L2, a1, a2 = sp.symbols("L1 L2 a1 a2", positive=True)
    I1, I2, g = sp.symbols("I1 I2 g", positive=True)
    c1, c2 = sp.symbols("c1 c2", positive=True)
    tau = sp.symbols("tau1 tau2", real=True)

    def body(
        m: sp.Expr, x: sp.Expr, y: sp.Expr, inertia: sp.Expr | None = None, angle_rate: sp.Expr | None = None
    ) -> tuple[sp.Expr, sp.Expr]:
        dx, dy = time_derivative(x, q, qd), time_derivative(y, q, qd)
        K = m * (dx**2 + dy**2) / 2
        if inertia is not None and angle_rate is not None:
            K += inertia * angle_rate**2 / 2
        return K, m * g * y

    K1, P1 = body(m1, a1 * sp.cos(th1), a1 * sp.sin(th1), I1, dth1)
    x2 = L1 * sp.cos(th1) + a2 * sp.cos(th1 + th2)  # eq. 11.8
    y2 = L1 * sp.sin(th1) + a2 * sp.sin(th1 + th2)
    K2, P2 = body(m2, x2, y2, I2, dth1 + dth2)
    x3 = L1 * sp.cos(th1) + L2 * sp.cos(th1 + th2)  # the point load: no inertia
    y3 = L1 * sp.sin(th1) + L2 * sp.sin(th1 + th2)
    K3, P3 = body(m3, x3, y3)
    K = tidy(K1 + K2 + K3, qd)
    P = P1 + P2 + P3
    if not friction:
        return equations_of_motion(K, P, q, qd, qdd, Q=list(tau), inputs=tau, name="two-link-11.5")
    # friction changes only Q, so reuse the (cached) conservative derivation
    conservative = two_link_eom(friction=False)
    Q = conservative.Q + dissipation_inputs(rayleigh_dissipation([c1, c2], qd), qd)
    return replace(conservative, Q=sp.ImmutableMatrix(Q))
