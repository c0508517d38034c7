"""Equations of motion as plain numeric functions: M(q), C(q, q̇), G(q), Q, energies and ẋ = f(t, x), without sympy.

`robocourse.solutions.lagrange` derives the equations of motion symbolically; its
`numeric_source` prints them once as Python source that uses only the standard library's
`math` (a record of names and text, which `robocourse.exercises.derived_models` ships with
the package).  `NumericEOM.from_record` compiles such a record in a millisecond, where
importing sympy to lambdify the expressions costs 0.3 CPU-s.  Its `terms(parameters)` are
the `NumericTerms` that `lagrange.numeric_terms` also gives, and its
`state_space_function(parameters, inputs)` is ẋ = [q̇; M⁻¹(Q - C - G)] of eq. 11.3, cheap
enough per call for an integrator's thousands of calls.

The numbers of the chapter's worked examples (Example 11.1, Table 11.1) live here too, so
that a numeric caller needs nothing symbolic.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeAlias

import numpy as np

from ._types import ArrayLike, FloatArray
from .dynamics import SingularMassMatrixError

__all__ = [
    "EXAMPLE_11_1",
    "TABLE_11_1",
    "NumericTerms",
    "NumericEOM",
    "solve_accelerations",
    "StateFunction",
    "Inputs",
]

# ẋ = f(t, x) of eq. 11.3, as an integrator calls it.
StateFunction: TypeAlias = Callable[[float, ArrayLike], FloatArray]
# The inputs u of an EOM: None (zero), fixed values, or u(t, x).
Inputs: TypeAlias = ArrayLike | Callable[[float, FloatArray], ArrayLike] | None

# Example 11.1 data: m1 = 1 kg, a1 = 0.5 m, I1 = 0.01 kg m^2, c1 = 0.5 Nms/rad; g = 9.81
EXAMPLE_11_1 = {"m1": 1.0, "a1": 0.5, "I1": 0.01, "c1": 0.5, "g": 9.81}

# Table 11.1 (Examples 11.3, 11.4); i = 3 is the point load, which has no inertia or joint
TABLE_11_1 = {
    "m1": 1.0,
    "m2": 1.0,
    "m3": 3.0,
    "L1": 1.0,
    "L2": 1.0,
    "I1": 0.01,
    "I2": 0.01,
    "a1": 0.5,
    "a2": 0.5,
    "c1": 0.5,
    "c2": 0.5,
    "g": 9.81,
}


@dataclass(frozen=True)
class NumericTerms:
    """numpy callables M(q), C(q, qd), G(q), Q(q, qd, u) and energy(q, qd) of one EOM."""

    M: Callable[[ArrayLike], FloatArray]
    C: Callable[[ArrayLike, ArrayLike], FloatArray]
    G: Callable[[ArrayLike], FloatArray]
    Q: Callable[[ArrayLike, ArrayLike, ArrayLike], FloatArray]
    kinetic: Callable[[ArrayLike, ArrayLike], FloatArray]
    potential: Callable[[ArrayLike], FloatArray]
    n: int
    n_inputs: int


def solve_accelerations(M: ArrayLike, rhs: FloatArray, q: FloatArray, qd: FloatArray) -> FloatArray:
    """q̈ = M⁻¹ rhs, or a `SingularMassMatrixError` naming the state where M cannot be inverted."""
    M = np.asarray(M, dtype=float)
    if not np.all(np.isfinite(M)) or not np.all(np.isfinite(rhs)):
        raise SingularMassMatrixError(
            f"the equations of motion are undefined (division by zero) at q = {np.round(q, 6).tolist()}, "
            f"qd = {np.round(qd, 6).tolist()}: a singular configuration (notes section 11.3)"
        )
    # For a positive definite M, det M <= Π M_ii (Hadamard), with equality for a diagonal M;
    # a ratio near rounding level means M q̈ = rhs has no reliable solution.
    det = np.linalg.det(M)
    state = f"q = {np.round(q, 6).tolist()}, qd = {np.round(qd, 6).tolist()}"
    if det < 0 or np.any(np.diag(M) < 0):
        # a kinetic energy that is not positive: the state has crossed a singularity into
        # values the chosen coordinates do not describe (Example 11.2 past y1 = ±a1)
        raise SingularMassMatrixError(
            f"mass matrix M(q) is not positive definite at {state} (det M = {det:.3g}): "
            "the state is past a singular configuration of these coordinates (notes section 11.3)"
        )
    if not det > 1e-12 * np.prod(np.maximum(np.abs(np.diag(M)), np.finfo(float).tiny)):
        raise SingularMassMatrixError(
            f"mass matrix M(q) is singular at {state} (det M = {det:.3g}): no forward dynamics there (notes eq. 11.3)"
        )
    return np.linalg.solve(M, rhs)


def _small_solve(m: Sequence[float], r: Sequence[float]) -> list[float] | None:
    """M⁻¹ r for N = 1 or 2 (M given row by row) in plain floats, where `solve_accelerations`
    would accept M; None where it would not (or N > 2), so that it decides and words the error."""
    tiny = 2.2250738585072014e-308  # the smallest normal float, as solve_accelerations uses
    if len(r) == 1:
        (a,), (b,) = m, r
        if math.isfinite(a) and math.isfinite(b) and a > 1e-12 * max(abs(a), tiny):
            return [b / a]
        return None
    if len(r) == 2:
        a, b, c, d = m
        e, g = r
        det = a * d - b * c
        if (
            math.isfinite(
                a + b + c + d + e + g
            )  # a nan or an inf among them (or an overflow: the general solver decides)
            and a >= 0
            and d >= 0
            and det > 1e-12 * max(abs(a), tiny) * max(abs(d), tiny)
        ):
            return [(e * d - b * g) / det, (a * g - c * e) / det]
    return None


def _names(values: Sequence[Any]) -> tuple[str, ...]:
    return tuple(str(v) for v in values)


@dataclass(frozen=True)
class NumericEOM:
    """M q̈ + C + G = Q (eq. 11.2) compiled to plain Python functions of (q, qd, u, parameters).

    `q`, `qd`, `inputs` and `parameters` are the names of the arguments in the order the
    functions take them; `source` is the text they were compiled from.
    """

    name: str
    q: tuple[str, ...]
    qd: tuple[str, ...]
    inputs: tuple[str, ...]
    parameters: tuple[str, ...]
    source: str
    functions: Mapping[str, Callable[..., Any]] = field(repr=False, compare=False)

    FUNCTIONS = ("M", "C", "G", "Q", "K", "P", "forward")

    @property
    def n(self) -> int:
        return len(self.q)

    @classmethod
    def from_record(cls, record: Mapping[str, Any]) -> NumericEOM:
        """Compile a record of `lagrange.numeric_source` (the package's own generated text, never input)."""
        namespace: dict[str, Any] = {"math": math}
        name = str(record.get("name", ""))
        code = compile(str(record["source"]), f"<equations of motion {name}>", "exec")
        exec(code, namespace)  # noqa: S102 - our own generated source (lagrange.numeric_source), never input
        missing = [f for f in cls.FUNCTIONS if not callable(namespace.get(f))]
        if missing:
            raise ValueError(f"the numeric equations of motion {name!r} lack the function(s) {', '.join(missing)}")
        return cls(
            name=name,
            q=_names(record["q"]),
            qd=_names(record["qd"]),
            inputs=_names(record["inputs"]),
            parameters=_names(record["parameters"]),
            source=str(record["source"]),
            functions={f: namespace[f] for f in cls.FUNCTIONS},
        )

    def values(self, parameters: Mapping[Any, Any] | None) -> list[float]:
        """The parameters' values in the functions' order; keys are names (or symbols, by their name)."""
        by_name = {str(getattr(key, "name", key)): value for key, value in dict(parameters or {}).items()}
        missing = [p for p in self.parameters if p not in by_name]
        if missing:
            raise ValueError(
                f"no value for parameter(s) {', '.join(missing)} of the equations of motion"
                f"{' ' + repr(self.name) if self.name else ''}"
            )
        return [float(by_name[p]) for p in self.parameters]

    def terms(self, parameters: Mapping[Any, Any] | None = None) -> NumericTerms:
        """numpy-array callables of M, C, G, Q and the energies with the parameters' values in.

        Where a term is undefined (a division by zero, a square root of a negative number) it is NaN.
        """
        p = self.values(parameters)
        n, k = self.n, len(self.inputs)
        fn = self.functions

        def flat(a: ArrayLike, size: int) -> list[float]:
            values = np.asarray(a, dtype=float).reshape(-1).tolist()
            if len(values) != size:
                raise ValueError(f"expected {size} value(s), got {len(values)}")
            return values

        def call(name: str, shape: tuple[int, ...], *args: list[float]) -> FloatArray:
            try:
                out = fn[name](*args, p)
            except (ZeroDivisionError, ValueError, OverflowError):
                return np.full(shape, np.nan)
            return np.asarray(out, dtype=float).reshape(shape)

        return NumericTerms(
            M=lambda q: call("M", (n, n), flat(q, n)),
            C=lambda q, qd: call("C", (n,), flat(q, n), flat(qd, n)),
            G=lambda q: call("G", (n,), flat(q, n)),
            Q=lambda q, qd, u: call("Q", (n,), flat(q, n), flat(qd, n), flat(u, k)),
            kinetic=lambda q, qd: call("K", (), flat(q, n), flat(qd, n)),
            potential=lambda q: call("P", (), flat(q, n)),
            n=n,
            n_inputs=k,
        )

    def state_space_function(self, parameters: Mapping[Any, Any] | None = None, inputs: Inputs = None) -> StateFunction:
        """f(t, x) = ẋ of eq. 11.3, as `lagrange.state_space_function` gives for the symbolic equations.

        `inputs` gives the values u of `inputs`: None (all zero, a free response), an array,
        or a callable u(t, x).  A singular state raises `SingularMassMatrixError`.
        """
        p = self.values(parameters)
        n, k = self.n, len(self.inputs)
        forward = self.functions["forward"]
        zeros = [0.0] * k
        u_of: Callable[[float, FloatArray], ArrayLike] | None = None
        fixed = zeros
        if callable(inputs):
            u_of = inputs
        elif inputs is not None:
            fixed = np.asarray(inputs, dtype=float).reshape(-1).tolist()
            if len(fixed) != k:
                raise ValueError(f"need {k} input value(s) for {list(self.inputs)}, got {len(fixed)}")

        def f(t: float, x: ArrayLike) -> FloatArray:
            state = np.asarray(x, dtype=float)
            if state.shape != (2 * n,):
                raise ValueError(f"state x = [q, qd] must have {2 * n} entries, got shape {state.shape}")
            values = state.tolist()
            q, qd = values[:n], values[n:]
            u = fixed if u_of is None else np.asarray(u_of(t, state), dtype=float).reshape(-1).tolist()
            try:
                m, rhs = forward(q, qd, u, p)
            except (ZeroDivisionError, ValueError, OverflowError):  # 1/0, sqrt(-1): outside the model
                m, rhs = [math.nan] * (n * n), [math.nan] * n
            qdd = _small_solve(m, rhs)
            if qdd is None:  # let the general solver decide, and name the state if it fails
                qdd = solve_accelerations(
                    np.reshape(m, (n, n)), np.asarray(rhs, dtype=float), state[:n], state[n:]
                ).tolist()
            return np.array(qd + qdd)

        return f
