"""Exercise generators for chapters 5 and 11: generalised coordinates, Lagrange's equations of motion, simulation.

- `GENERALISED_COORDINATES` (Examples 5.1, 5.2): degrees of freedom, states, and where a
  choice of coordinates fails (det ∂v/∂q, symbolic);
- `LAGRANGE_EOM` (Example 11.1, section 11.5 eqs. 11.13-11.16): M, C, G and the viscous
  friction's generalised input from the kinetic and potential energy (symbolic);
- `HEIGHT_COORDINATE` (Example 11.2): the same link with its height as the coordinate, and
  the singularity of that choice;
- `FORWARD_DYNAMICS` (Figure 11.2, Example 11.3): joint angles of a free fall at given times;
- `PERIODIC_TORQUES` (Example 11.4): the torques that drive a periodic motion (eq. 11.17).

References come from `robocourse.solutions.lagrange` and `robocourse.solutions.simulate`.

>>> LAGRANGE_EOM.variant(ref="example-11.1").solution()["M"]
'Matrix([[I1 + a1**2*m1]])'
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from collections.abc import Callable, Mapping
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np

from robocourse.solutions import lagrange as lg
from robocourse.solutions._lazy import lazy_module

from . import derived_models
from .base import AnswerSpec, Exercise, Mistake, Param, Symbols
from .sympy_text import UnsupportedExpression, entries, matrix_text, names_of, substitute

if TYPE_CHECKING:
    import sympy as sp

    from robocourse.solutions import simulate
else:
    # imported where a symbolic path first needs it
    sp = lazy_module("sympy")
    # the simulation exercises only
    simulate = lazy_module("robocourse.solutions.simulate")

__all__ = ["GENERALISED_COORDINATES", "LAGRANGE_EOM", "HEIGHT_COORDINATE", "FORWARD_DYNAMICS", "PERIODIC_TORQUES"]


def _matrix_string(M) -> str:
    # one line, no padding: the string is also what a filled notebook's cell shows
    return "Matrix(" + sp.sstr(sp.Matrix(M).tolist()) + ")"


def _key(p: Mapping) -> str:
    return json.dumps(dict(p), sort_keys=True)


def _numbers(values: list, what: str, low: float, high: float, count=(1, 4)) -> None:
    if not count[0] <= len(values) <= count[1]:
        raise ValueError(f"expected {count[0]} to {count[1]} {what}, got {len(values)}")
    for x in values:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not low <= x <= high:
            raise ValueError(f"each of the {what} must be a number in [{low}, {high}], got {x!r}")


# ================================================================ generalised-coordinates (ch. 5)

_MECHANISMS = {
    # joint coordinates, end-effector expressions, the figure
    "polar": (
        ("theta", "d"),
        "Figure 5.1: a planar polar robot, a revolute joint θ at the origin and a prismatic "
        "joint d along the arm, so the end effector is at $x = d\\cos\\theta$, $y = d\\sin\\theta$",
    ),
    "scara": (
        ("theta1", "theta2"),
        "Figure 5.2: a planar SCARA (two revolute joints θ1, θ2, links $a_1$, $a_2$), "
        "end effector at $x = a_1\\cos\\theta_1 + a_2\\cos(\\theta_1 + \\theta_2)$, "
        "$y = a_1\\sin\\theta_1 + a_2\\sin(\\theta_1 + \\theta_2)$",
    ),
    "planar-3r": (
        ("theta1", "theta2", "theta3"),
        "a planar arm of three revolute joints θ1, θ2, θ3 (links $a_1$, "
        "$a_2$, $a_3$), end effector at $x = a_1 c_1 + a_2 c_{12} + a_3 c_{123}$, $y = a_1 s_1 + a_2 s_{12} "
        "+ a_3 s_{123}$, with orientation $\\phi = \\theta_1 + \\theta_2 + \\theta_3$",
    ),
}
_CANDIDATES = {
    "polar": (("x", "y"), ("theta", "x"), ("theta", "y"), ("d", "x"), ("d", "y")),
    "scara": (("x", "y"), ("theta1", "x"), ("theta1", "y"), ("theta2", "x"), ("theta2", "y")),
    "planar-3r": (("x", "y", "phi"), ("theta1", "x", "y"), ("x", "y", "theta3")),
}
_TEX = {
    "theta": "\\theta",
    "theta1": "\\theta_1",
    "theta2": "\\theta_2",
    "theta3": "\\theta_3",
    "d": "d",
    "x": "x",
    "y": "y",
    "phi": "\\phi",
}


def _mechanism_expressions(mechanism: str) -> tuple[list, dict]:
    names = _MECHANISMS[mechanism][0]
    q = [sp.Symbol(n, real=True) for n in names]
    if mechanism == "polar":
        th, d = q
        expressions = {"x": d * sp.cos(th), "y": d * sp.sin(th)}
    else:
        a = sp.symbols(" ".join(f"a{i + 1}" for i in range(len(q))), positive=True)
        absolute = [sum(q[: i + 1]) for i in range(len(q))]
        expressions = {
            "x": sum(ai * sp.cos(t) for ai, t in zip(a, absolute)),
            "y": sum(ai * sp.sin(t) for ai, t in zip(a, absolute)),
            "phi": absolute[-1],
        }
    expressions.update({n: s for n, s in zip(names, q)})
    return q, expressions


def _derive_determinant(mechanism: str, candidate: tuple):
    q, expressions = _mechanism_expressions(mechanism)
    J = lg.coordinate_jacobian([expressions[c] for c in candidate], q)
    return sp.factor(sp.simplify(J.det()))


def _determinant_key(mechanism: str, candidate: tuple) -> str:
    return f"determinant/{mechanism}/{','.join(candidate)}"


@functools.lru_cache(maxsize=64)
def _coordinate_determinant(mechanism: str, candidate: tuple) -> str:
    # shipped (derived_models): the simplification takes sympy seconds, and there are few candidates;
    # read as printed, so the answer key needs no sympy
    derive = functools.partial(_derive_determinant, mechanism, candidate)
    text = derived_models.printed(_determinant_key(mechanism, candidate), derive)
    assert isinstance(text, str)
    return text


def shipped_derivations() -> dict:
    """The symbolic results of this module that `derived_models` ships, by key, with their derivations."""
    return {
        _determinant_key(mechanism, candidate): functools.partial(_derive_determinant, mechanism, candidate)
        for mechanism, candidates in _CANDIDATES.items()
        for candidate in candidates
    }


def _gc_symbols(p: Mapping) -> list[str]:
    names = list(_MECHANISMS[p["mechanism"]][0])
    if p["mechanism"] != "polar":
        names += [f"a{i + 1}" for i in range(len(names))]
    return names


def _gc_check(p: Mapping) -> None:
    if tuple(p["candidate"]) not in _CANDIDATES[p["mechanism"]]:
        options = "; ".join(", ".join(c) for c in _CANDIDATES[p["mechanism"]])
        raise ValueError(
            f"param 'candidate' must be one of ({options}) for the {p['mechanism']} mechanism, got {p['candidate']!r}"
        )


def _gc_draw(rng: np.random.Generator) -> dict:
    mechanism = str(rng.choice(list(_MECHANISMS)))
    options = _CANDIDATES[mechanism]
    return {"mechanism": mechanism, "candidate": list(options[int(rng.integers(len(options)))])}


def _gc_question(p: Mapping) -> str:
    joints, figure = _MECHANISMS[p["mechanism"]]
    n = len(joints)
    q_tex = ", ".join(_TEX[j] for j in joints)
    v_tex = ", ".join(_TEX[c] for c in p["candidate"])
    return (
        f"Consider {figure} (notes chapter 5).\n\n"
        f"1. How many degrees of freedom $M$ does it have? Store the number in `dof`.\n"
        f"2. With $N = M$ generalised coordinates, how many states (eq. 5.1's state vector $[q; \\dot q]$) does "
        f"its dynamics have? Store it in `states`.\n"
        f"3. Someone proposes the generalised coordinates $v = [{v_tex}]^T$. Written as functions of the joint "
        f"coordinates $q = [{q_tex}]^T$, they determine the position only where the {n}x{n} Jacobian "
        f"$\\partial v/\\partial q$ is invertible. Find $\\det(\\partial v/\\partial q)$ (rows in the order of $v$, "
        f"columns in the order of $q$) as a sympy expression of `{'`, `'.join(_gc_symbols(p))}` and store it in "
        "`detJ`; where it vanishes, that choice fails."
    )


def _gc_answers(p: Mapping) -> list[AnswerSpec]:
    n = len(_MECHANISMS[p["mechanism"]][0])
    return [
        AnswerSpec("dof", "integer", n, points=1, describe="a whole number"),
        AnswerSpec(
            "states",
            "integer",
            2 * n,
            points=1,
            describe="a whole number",
            depends_on=("dof",),
            carried=lambda p, dof: 2 * dof,
        ),
        AnswerSpec(
            "detJ",
            "symbolic",
            _coordinate_determinant(p["mechanism"], tuple(p["candidate"])),
            points=2,
            options={"symbols": _gc_symbols(p), "domain": [0.2, 1.4]},
            describe="a sympy expression of the given symbols",
        ),
    ]


def _gc_steps(p: Mapping) -> list[str]:
    q, expressions = _mechanism_expressions(p["mechanism"])
    det = _coordinate_determinant(p["mechanism"], tuple(p["candidate"]))
    J = lg.coordinate_jacobian([expressions[c] for c in p["candidate"]], q)
    return [
        f"{len(q)} independent joint coordinates fix every part of the mechanism, so $M = {len(q)}$; the states "
        f"are the {len(q)} positions and {len(q)} velocities, {2 * len(q)} in all.",
        f"Write $v$ in the joint coordinates and differentiate: $\\partial v/\\partial q = {sp.latex(J)}$.",
        f"$\\det = {sp.latex(sp.sympify(det))}$; the proposed coordinates fail where it vanishes.",
    ]


GENERALISED_COORDINATES = Exercise(
    id="generalised-coordinates",
    chapter=5,
    title="Degrees of freedom and a choice of generalised coordinates",
    outcome="Count degrees of freedom and states, and test whether a set of generalised coordinates describes "
    "the position uniquely (notes section 5.2, Examples 5.1, 5.2).",
    parameters={
        "mechanism": Param(str, "the mechanism", choices=tuple(_MECHANISMS)),
        "candidate": Param(list, "the proposed generalised coordinates, by name"),
    },
    draw=_gc_draw,
    question=_gc_question,
    answers=_gc_answers,
    textbook={
        # Example 5.1: q = [θ, x] fails at θ = ±π/2 (x = 0 whatever d is): det = cos θ
        "example-5.1": {"mechanism": "polar", "candidate": ["theta", "x"]},
        # Example 5.2: (x, y) of the SCARA do not tell the elbow's side: det = a1 a2 sin θ2
        "example-5.2": {"mechanism": "scara", "candidate": ["x", "y"]},
    },
    givens=lambda p: {"symbols": Symbols(_gc_symbols(p))},
    check=_gc_check,
    mistakes=[
        Mistake(
            "states-equal-dof",
            "states",
            lambda p, ref: ref // 2,
            "each generalised coordinate contributes a position and a velocity to the state",
        ),
        Mistake(
            "counted-bodies-and-base",
            "dof",
            lambda p, ref: ref + 1,
            "count the independent coordinates needed to fix every part: one per joint here, the base does not move",
        ),
    ],
    hint="Express each proposed coordinate in the joint coordinates, form the Jacobian and take its determinant.",
    worked_solution=_gc_steps,
)


# ================================================================ lagrange-eom (ch. 11)

_DATA_KEYS = {
    "single-link": ("m1", "a1", "I1", "c1", "g"),
    "two-link": ("m1", "m2", "m3", "L1", "L2", "a1", "a2", "I1", "I2", "c1", "c2", "g"),
}


def _eom(system: str) -> lg.EquationsOfMotion:
    # derived once per structure and shipped (exercises/derived_models.py): seconds of sympy saved per call
    return derived_models.equations_of_motion(system)


@functools.cache
def _parameters(system: str) -> tuple:
    # EquationsOfMotion.parameters walks every expression's free symbols: once per system, not per call
    return _eom(system).parameters


def _rational(x) -> sp.Rational:
    """A param's number as the exact rational it is written as (0.35 -> 7/20), as nsimplify(x,
    rational=True) gives for such decimals, without its search for a closed form (most of the
    CPU of assigning a lagrange-eom variant)."""
    return sp.Integer(x) if isinstance(x, int) else sp.Rational(repr(float(x)))


def _exact(e):
    # the shipped models and the params' rationals are exact: only a Float needs nsimplify
    return sp.nsimplify(e) if e.has(sp.Float) else e


def _substitute(system: str, expr, data: Mapping):
    # symbols -> exact numbers: xreplace rebuilds the tree once, as subs does, without subs's matching
    # of every subexpression (most of the CPU of assigning a lagrange-eom variant)
    values = {s: _rational(data[s.name]) for s in _parameters(system) if s.name in data}
    return sp.Matrix(expr).xreplace(values)


def _check_data(data: Mapping) -> None:
    for key, value in data.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1000:
            raise ValueError(f"data[{key!r}] must be a number in [0, 1000], got {value!r}")


def _eom_check(p: Mapping) -> None:
    keys = _DATA_KEYS[p["system"]]
    if p["data"] and set(p["data"]) != set(keys):
        missing = sorted(set(keys) - set(p["data"]))
        extra = sorted(set(p["data"]) - set(keys))
        raise ValueError(
            f"param 'data' must be empty (symbolic) or give all of {', '.join(keys)}"
            + (f"; missing {', '.join(missing)}" if missing else "")
            + (f"; unknown {', '.join(extra)}" if extra else "")
        )


def _draw_data(rng: np.random.Generator, system: str) -> dict:
    r = lambda low, high, digits=1: round(float(rng.uniform(low, high)), digits)  # noqa: E731
    data = {"m1": r(0.5, 3.0), "I1": r(0.005, 0.05, 3), "c1": r(0.1, 1.0), "g": 9.81}
    if system == "single-link":
        data["a1"] = r(0.2, 0.8, 2)
        return data
    L1, L2 = r(0.5, 1.5), r(0.5, 1.5)
    data.update(
        m2=r(0.5, 3.0),
        m3=r(0.5, 3.0),
        L1=L1,
        L2=L2,
        a1=round(L1 * float(rng.uniform(0.3, 0.7)), 2),
        a2=round(L2 * float(rng.uniform(0.3, 0.7)), 2),
        I2=r(0.005, 0.05, 3),
        c2=r(0.1, 1.0),
    )
    return data


def _eom_draw(rng: np.random.Generator) -> dict:
    system = str(rng.choice(list(_DATA_KEYS)))
    data = _draw_data(rng, system) if rng.random() < 0.7 else {}
    return {"system": system, "data": data}


def _eom_symbols(p: Mapping) -> list[str]:
    printed = derived_models.printed_equations_of_motion(p["system"])
    names = names_of(printed["q"]) + names_of(printed["qd"])
    if not p["data"]:
        names += list(_DATA_KEYS[p["system"]])
    return names


def _fraction(x) -> Fraction:
    """A param's number as the exact rational it is written as (0.35 -> 7/20), as `_rational`."""
    return Fraction(x) if isinstance(x, int) else Fraction(repr(float(x)))


def _printed_parts(system: str, data: Mapping, names: tuple[str, ...]) -> dict:
    """The fields `names` of `system`'s shipped equations of motion, as one-line Matrix strings
    with `data`'s numbers put in and expanded (as printed where there are none), without sympy.
    ``Qf`` is ``Q`` with the `inputs` (motor torques, forces) at zero."""
    printed = derived_models.printed_equations_of_motion(system)
    values = {name: _fraction(x) for name, x in data.items()}
    inputs = {name: Fraction(0) for name in names_of(printed["inputs"])}
    out = {}
    for name in names:
        if name == "Qf":
            out[name] = substitute(printed["Q"], {**values, **inputs})
        else:
            out[name] = substitute(printed[name], values) if values else matrix_text(entries(printed[name]))
    return out


def _key_parts(system: str, key: str, mistake: str, names: tuple[str, ...], derived: Callable) -> dict:
    """The answer key from the shipped text (so `solve` and `new-exercise` need no sympy); a named
    mistake, or a form the text reader does not handle, from `derived(key, mistake)` (sympy)."""
    if not mistake:
        try:
            return _printed_parts(system, json.loads(key)["data"], names)
        except UnsupportedExpression:
            pass
    return derived(key, mistake)


@functools.lru_cache(maxsize=512)
def _eom_parts(key: str, mistake: str = "") -> dict:
    return _key_parts(json.loads(key)["system"], key, mistake, ("M", "C", "G", "Qf"), _derived_parts)


@functools.lru_cache(maxsize=512)
def _derived_parts(key: str, mistake: str = "") -> dict:
    """M, C, G and Qf with sympy: the named mistakes' (only grading compares them), and the answer key
    where the text reader cannot (the same expressions as `_printed_parts`, printed as sympy expands them)."""
    p = json.loads(key)
    eom = _eom(p["system"])
    data = p["data"]
    M, C, G = eom.M, eom.C, eom.G
    friction = eom.Q.subs({u: 0 for u in eom.inputs})
    if mistake == "no-inertia":
        M = M.subs({s: 0 for s in _parameters(p["system"]) if s.name.startswith("I")})
    if mistake == "cross-term":
        # the Coriolis term 2 q̇1 q̇2 of eq. 11.16 with its factor 2 lost
        d1, d2 = eom.qd[0], eom.qd[-1]
        C = (
            sp.Matrix(
                [
                    sp.expand(c) - sp.expand(c).coeff(d1 * d2).coeff(d1, 0).coeff(d2, 0) * d1 * d2 / 2
                    if len(eom.qd) > 1
                    else c
                    for c in C
                ]
            )
            if len(eom.qd) > 1
            else C
        )
    if mistake == "friction-sign":
        friction = -friction
    out = {}
    for name, expr in (("M", M), ("C", C), ("G", G), ("Qf", friction)):
        value = _substitute(p["system"], expr, data) if data else sp.Matrix(expr)
        out[name] = _matrix_string(value.applyfunc(lambda e: _exact(sp.expand(e)) if data else e))
    return out


def _eom_question(p: Mapping) -> str:
    if p["system"] == "single-link":
        system = (
            "a single link (Figure 11.1) turning about a revolute joint at the origin in a vertical plane: "
            "mass $m_1$ with its centre of mass at distance $a_1$ from the joint, moment of inertia $I_1$ about "
            "the centre of mass, angle $\\theta_1$ from the horizontal $x$ axis, gravity $g$ along $-y$, viscous "
            "joint friction $c_1$ and motor torque $\\tau_1$"
        )
        q = "$q = \\theta_1$ (symbols `theta1`, rate `dtheta1`)"
    else:
        system = (
            "the two-link arm of Figure 11.3 in a vertical plane: link $i$ has mass $m_i$, length $L_i$, centre "
            "of mass at $a_i$ from joint $i$ and inertia $I_i$ about it; a point load $m_3$ (no inertia) sits at "
            "the tip of link 2; $\\theta_1$ is link 1's angle from the horizontal, $\\theta_2$ link 2's angle "
            "relative to link 1; gravity $g$ along $-y$; viscous joint friction $c_1$, $c_2$; motor torques "
            "$\\tau_1$, $\\tau_2$"
        )
        q = "$q = [\\theta_1, \\theta_2]^T$ (symbols `theta1`, `theta2`, rates `dtheta1`, `dtheta2`)"
    if p["data"]:
        values = ", ".join(f"{k} = {v:g}" for k, v in p["data"].items())
        data = f"The data (SI units: kg, m, kg m², N m s/rad, m/s²) are {values}."
    else:
        data = f"Keep the parameters as symbols: `{'`, `'.join(_DATA_KEYS[p['system']])}`."
    n = 1 if p["system"] == "single-link" else 2
    return (
        f"Consider {system}. {data}\n\n"
        f"With generalised coordinates {q}, write the kinetic and potential energy, form $L = K - P$ and apply "
        "Lagrange's equation (eq. 11.1) to get $M(q)\\ddot q + C(q, \\dot q) + G(q) = Q$ (eq. 11.2). Give, as sympy "
        f"matrices of the symbols defined below:\n\n"
        f"- `M`: the {n}x{n} mass matrix;\n"
        f"- `C`: the {n}x1 vector of velocity (centrifugal and Coriolis) terms;\n"
        f"- `G`: the {n}x1 gravity vector;\n"
        f"- `Qf`: the {n}x1 generalised input of the joint friction alone (without the motor torques)."
    )


def _eom_answers(p: Mapping) -> list[AnswerSpec]:
    parts = _eom_parts(_key(p))
    n = 1 if p["system"] == "single-link" else 2
    options = {"symbols": _eom_symbols(p), "domain": [0.2, 1.3]}
    return [
        AnswerSpec("M", "symbolic", parts["M"], points=2, options=options, describe=f"{n}x{n} sympy Matrix"),
        AnswerSpec("C", "symbolic", parts["C"], points=2, options=options, describe=f"{n}x1 sympy Matrix"),
        AnswerSpec("G", "symbolic", parts["G"], points=1, options=options, describe=f"{n}x1 sympy Matrix"),
        AnswerSpec("Qf", "symbolic", parts["Qf"], points=1, options=options, describe=f"{n}x1 sympy Matrix"),
    ]


def _eom_steps(p: Mapping) -> list[str]:
    eom = _eom(p["system"])
    parts = _eom_parts(_key(p))
    steps = [
        f"Kinetic energy $K = {sp.latex(eom.K)}$, potential energy $P = {sp.latex(eom.P)}$ "
        "(each body: $\\frac12 m v^2 + \\frac12 I \\dot\\theta^2$ and $m g y$, eqs. 11.4-11.12)."
    ]
    steps.append(
        "Apply $\\frac{d}{dt}\\frac{\\partial L}{\\partial \\dot q_i} - \\frac{\\partial L}{\\partial q_i} = Q_i$; "
        "collect the $\\ddot q$ terms into $M$, the velocity products into $C$, the rest into $G$."
    )
    steps.append("Viscous friction is the generalised input $-c_i \\dot q_i$ (Example 11.1).")
    steps += [f"{name} = {sp.latex(sp.sympify(parts[name]))}" for name in ("M", "C", "G", "Qf")]
    return steps


LAGRANGE_EOM = Exercise(
    id="lagrange-eom",
    chapter=11,
    title="Equations of motion by Lagrange's equations",
    outcome="Derive M(q), C(q, q̇), G(q) and the friction input of a linkage from its energies by Lagrange's "
    "equations (notes eqs. 11.1-11.2, Example 11.1, eqs. 11.13-11.16).",
    parameters={
        "system": Param(str, "the mechanism", choices=tuple(_DATA_KEYS)),
        "data": Param(dict, "parameter values by name (empty: keep them symbolic)", validator=_check_data),
    },
    draw=_eom_draw,
    question=_eom_question,
    answers=_eom_answers,
    textbook={
        # Example 11.1: (m1 a1² + I1) θ̈1 + m1 g a1 cos θ1 = τ1 - c1 θ̇1
        "example-11.1": {"system": "single-link", "data": {}},
        # Section 11.5, eqs. 11.13-11.16 with the data of Table 11.1
        "section-11.5": {"system": "two-link", "data": dict(lg.TABLE_11_1)},
    },
    givens=lambda p: {"symbols": Symbols(_eom_symbols(p))},
    check=_eom_check,
    mistakes=[
        Mistake(
            "no-link-inertia",
            "M",
            lambda p, ref: _eom_parts(_key(p), "no-inertia")["M"],
            "each link also stores kinetic energy ½ I θ̇² turning about its centre of mass",
        ),
        Mistake(
            "coriolis-factor",
            "C",
            lambda p, ref: _eom_parts(_key(p), "cross-term")["C"],
            "check the Coriolis term in θ̇1 θ̇2: d/dt of ∂L/∂θ̇1 gives it twice (eq. 11.16)",
        ),
        Mistake(
            "friction-sign",
            "Qf",
            lambda p, ref: _eom_parts(_key(p), "friction-sign")["Qf"],
            "friction opposes the motion: its generalised input is -c θ̇",
        ),
    ],
    hint="K = Σ ½ m v² + ½ I θ̇², P = Σ m g y; apply eq. 11.1 and sort the terms by q̈, q̇ products and the rest.",
    worked_solution=_eom_steps,
)


# ================================================================ Example 11.2: height as coordinate


def _height_data_check(p: Mapping) -> None:
    if set(p["data"]) != {"m1", "a1", "I1", "g"}:
        raise ValueError("param 'data' must give m1, a1, I1 and g")
    if not p["data"]["a1"] > 0:
        raise ValueError("param 'data': a1 must be positive")


@functools.lru_cache(maxsize=256)
def _height_parts(key: str, mistake: str = "") -> dict:
    # without sympy the key's quotients come out expanded where sympy factors them (the same expressions)
    return _key_parts("height", key, mistake, ("M", "C", "G"), _derived_height_parts)


@functools.lru_cache(maxsize=256)
def _derived_height_parts(key: str, mistake: str = "") -> dict:
    """M, C and G with sympy, factored: the named mistake's, and the answer key where the text reader cannot."""
    p = json.loads(key)
    eom = _eom("height")
    C = eom.C
    if mistake == "printed-velocity-term":
        # the notes' printed equation: (m1 a1²) instead of (m1 a1² + I1) in the velocity term
        I1 = next(s for s in _parameters("height") if s.name == "I1")
        C = C.subs(I1, 0)
    out = {}
    for name, expr in (("M", eom.M), ("C", C), ("G", eom.G)):
        out[name] = _matrix_string(_substitute("height", expr, p["data"]).applyfunc(lambda e: _exact(sp.factor(e))))
    return out


def _height_draw(rng: np.random.Generator) -> dict:
    d = _draw_data(rng, "single-link")
    return {"data": {k: d[k] for k in ("m1", "a1", "I1", "g")}}


def _height_question(p: Mapping) -> str:
    values = ", ".join(f"{k} = {v:g}" for k, v in p["data"].items())
    return (
        "The single link of Figure 11.1 (Example 11.1) turns about a revolute joint in a vertical plane: mass "
        "$m_1$, centre of mass at distance $a_1$ from the joint, inertia $I_1$ about the centre of mass, gravity "
        f"$g$ along $-y$; {values} (SI units). Instead of the angle, take the height $y_1$ of the centre of mass "
        "as the generalised coordinate (symbols `y1`, rate `dy1`), with $x_1 = +\\sqrt{a_1^2 - y_1^2}$ "
        "($x_1 > 0$), and a force $F_y$ along $y_1$ as the generalised input (Example 11.2).\n\n"
        "Give, as 1x1 sympy matrices of `y1` and `dy1`, the terms of $M(y_1)\\ddot y_1 + C(y_1, \\dot y_1) + "
        "G(y_1) = F_y$: `M`, `C`, `G`. Then give `y_singular`, the positive height (m) at which these equations "
        "are singular."
    )


def _height_answers(p: Mapping) -> list[AnswerSpec]:
    parts = _height_parts(_key(p))
    a1 = p["data"]["a1"]
    # points with |y1| < a1, where the coordinate describes the link
    options = {"symbols": ["y1", "dy1"], "domain": [round(-0.8 * a1, 3), round(0.8 * a1, 3)]}
    return [
        AnswerSpec("M", "symbolic", parts["M"], points=1, options=options, describe="1x1 sympy Matrix"),
        AnswerSpec("C", "symbolic", parts["C"], points=2, options=options, describe="1x1 sympy Matrix"),
        AnswerSpec("G", "symbolic", parts["G"], points=1, options=options, describe="1x1 sympy Matrix"),
        AnswerSpec(
            "y_singular", "scalar", a1, points=1, options={"rtol": 1e-3, "atol": 1e-4}, describe="a number, in metres"
        ),
    ]


HEIGHT_COORDINATE = Exercise(
    id="lagrange-height-coordinate",
    chapter=11,
    title="A height as generalised coordinate, and its singularity",
    outcome="Derive the equation of motion in a non-joint coordinate by Lagrange's equations and recognise where "
    "it is singular (notes Example 11.2, section 11.3).",
    parameters={"data": Param(dict, "m1, a1, I1 and g (SI units)", validator=_check_data)},
    draw=_height_draw,
    question=_height_question,
    answers=_height_answers,
    # Example 11.2 uses the link of Example 11.1 (m1 = 1 kg, a1 = 0.5 m, I1 = 0.01 kg m², g = 9.81)
    textbook={"example-11.2": {"data": {k: lg.EXAMPLE_11_1[k] for k in ("m1", "a1", "I1", "g")}}},
    givens=lambda p: {"symbols": Symbols(["y1", "dy1"])},
    check=_height_data_check,
    mistakes=[
        Mistake(
            "printed-velocity-term",
            "C",
            lambda p, ref: _height_parts(_key(p), "printed-velocity-term")["C"],
            "the velocity term's coefficient is incomplete: the link's own inertia contributes to it as it does to "
            "M (compare d/dt ∂L/∂ẏ1 with ∂L/∂y1)",
        ),
        Mistake(
            "angle-for-height",
            "y_singular",
            lambda p, ref: math.pi / 2,
            "that is the angle θ1 = 90°; the question asks for the height y1 there, in metres",
        ),
    ],
    hint="θ̇1 = ẏ1/√(a1² - y1²) and ẋ1 = -y1 ẏ1/√(a1² - y1²); the terms divide by a1² - y1².",
    worked_solution=lambda p: [
        "$x_1 = \\sqrt{a_1^2 - y_1^2}$, $\\dot x_1 = -y_1\\dot y_1/\\sqrt{a_1^2 - y_1^2}$, "
        "$\\dot\\theta_1 = \\dot y_1/\\sqrt{a_1^2 - y_1^2}$.",
        "$L = \\frac12 \\frac{m_1 a_1^2 + I_1}{a_1^2 - y_1^2}\\dot y_1^2 - m_1 g y_1$.",
        f"M = {_height_parts(_key(p))['M']}, C = {_height_parts(_key(p))['C']}, G = {_height_parts(_key(p))['G']}.",
        f"The terms divide by $a_1^2 - y_1^2$: singular at $y_1 = \\pm a_1 = \\pm{p['data']['a1']:g}$ m "
        "($\\theta_1 = \\pm 90°$).",
    ],
)


# ================================================================ forward-dynamics-simulation


def _fd_check(p: Mapping) -> None:
    _eom_check({"system": p["system"], "data": p["data"]})
    if not p["data"]:
        raise ValueError("param 'data' must give the parameter values: a simulation needs numbers")
    n = 1 if p["system"] == "single-link" else 2
    if len(p["q0_deg"]) != n:
        raise ValueError(f"param 'q0_deg' must have {n} entries for the {p['system']} system, got {len(p['q0_deg'])}")
    times = p["times"]
    if times[0] < 0 or any(b <= a for a, b in itertools.pairwise(times)):
        raise ValueError("param 'times' must increase strictly from 0 s or later")


@functools.lru_cache(maxsize=256)
def _simulate(key: str, damping: bool = True) -> np.ndarray:
    p = json.loads(key)
    data = dict(p["data"])
    if not damping:
        data.update({k: 0.0 for k in data if k.startswith("c")})
    times = np.asarray(p["times"], float)
    # the shipped numeric form and numpy's own Dormand-Prince: neither sympy nor scipy to import
    run = simulate.simulate_eom(
        derived_models.numeric_equations_of_motion(p["system"]),
        data,
        np.radians(p["q0_deg"]),
        np.zeros(len(p["q0_deg"])),
        float(times[-1]),
        t_eval=times,
        rtol=1e-9,
        atol=1e-9,
        method=simulate.OWN_METHOD,
    )
    return np.degrees(run.q)


def _fd_draw(rng: np.random.Generator) -> dict:
    system = str(rng.choice(list(_DATA_KEYS)))
    n = 1 if system == "single-link" else 2
    q0 = [int(rng.integers(-60, 61)) for _ in range(n)]
    t_final = float(rng.choice([2.0, 3.0]))
    return {
        "system": system,
        "data": _draw_data(rng, system),
        "q0_deg": q0,
        "times": [round(0.25 * k, 2) for k in range(int(t_final / 0.25) + 1)],
    }


def _fd_question(p: Mapping) -> str:
    n = 1 if p["system"] == "single-link" else 2
    values = ", ".join(f"{k} = {v:g}" for k, v in p["data"].items())
    system = (
        "the single link of Example 11.1 (Figure 11.1)"
        if n == 1
        else "the two-link arm of Figure 11.3 with a point load $m_3$ at the tip (section 11.5, eq. 11.15)"
    )
    start = ", ".join(f"$\\theta_{i + 1} = {a:g}°$" for i, a in enumerate(p["q0_deg"]))
    times = ", ".join(f"{t:g}" for t in p["times"])
    return (
        f"Simulate the free fall ($\\tau = 0$) of {system} with viscous joint friction, data {values} (SI units; "
        f"angles from the horizontal, $\\theta_2$ relative to link 1). It is released from rest at {start}.\n\n"
        "Write the state-space form $\\dot x = [\\dot q;\\ M^{-1}(Q - C - G)]$ (eq. 11.3) and integrate it "
        "accurately (e.g. `scipy.integrate.solve_ivp` with `rtol=1e-9, atol=1e-9`). Store the joint angles in "
        f"degrees at the times t = {times} s (given as `times`) in `q_deg`, an array of "
        f"{len(p['times'])} rows and {n} column{'s' if n > 1 else ''}; within 0.5° counts."
    )


def _fd_answers(p: Mapping) -> list[AnswerSpec]:
    q = _simulate(_key(p))
    n = q.shape[1]
    return [
        AnswerSpec(
            "q_deg",
            "trajectory",
            q,
            points=3,
            options={"rtol": 0.0, "atol": 0.5, "unit": "deg", "times": p["times"]},
            describe=f"array of {len(p['times'])} x {n} joint angles in degrees",
        )
    ]


FORWARD_DYNAMICS = Exercise(
    id="forward-dynamics-simulation",
    chapter=11,
    title="Simulating a free fall by forward dynamics",
    outcome="Put equations of motion in state-space form and integrate them to simulate a free fall with joint "
    "friction (notes eq. 11.3, Figure 11.2, Example 11.3).",
    parameters={
        "system": Param(str, "the mechanism", choices=tuple(_DATA_KEYS)),
        "data": Param(dict, "parameter values by name, SI units", validator=_check_data),
        "q0_deg": Param(
            list,
            "initial joint angles in degrees (released from rest)",
            validator=lambda v: _numbers(v, "angles", -180, 180, (1, 2)),
        ),
        "times": Param(list, "sample times in s", validator=lambda v: _numbers(v, "times", 0, 20, (2, 81))),
    },
    draw=_fd_draw,
    question=_fd_question,
    answers=_fd_answers,
    textbook={
        # Figure 11.2: Example 11.1's link released at θ1 = 0, 6 s
        "figure-11.2": {
            "system": "single-link",
            "data": dict(lg.EXAMPLE_11_1),
            "q0_deg": [0],
            "times": [round(0.5 * k, 1) for k in range(13)],
        },
        # Example 11.3 / Figure 11.4: Table 11.1 arm from rest, stretched out horizontally (see the errata), 10 s
        "example-11.3": {
            "system": "two-link",
            "data": dict(lg.TABLE_11_1),
            "q0_deg": [0, 0],
            "times": [round(0.5 * k, 1) for k in range(21)],
        },
    },
    givens=lambda p: {"data": p["data"], "q0_deg": p["q0_deg"], "times": p["times"]},
    check=_fd_check,
    mistakes=[
        Mistake(
            "no-damping",
            "q_deg",
            lambda p, ref: _simulate(_key(p), damping=False),
            "your arm swings as if there were no joint friction: add the friction input -c θ̇ to Q",
        ),
    ],
    hint="x = [q, q̇]; ẋ = [q̇, M⁻¹(Q - C - G)] with Q = -c q̇ for a free fall; integrate with solve_ivp.",
    worked_solution=lambda p: [
        "Equations of motion from Lagrange's equations: Example 11.1 for one link, eqs. 11.15-11.16 for two.",
        "State space (eq. 11.3): $\\dot x_1 = x_2$, $\\dot x_2 = M^{-1}(-c\\,x_2 - C - G)$, $x(0) = [q_0, 0]$.",
        f"Integrate to t = {p['times'][-1]:g} s and sample; q_deg = "
        f"{json.dumps(np.round(_simulate(_key(p)), 2).tolist())}.",
    ],
)


# ================================================================ Example 11.4: torques for a periodic motion


@functools.lru_cache(maxsize=128)
def _periodic(key: str, friction_override: bool | None = None) -> np.ndarray:
    p = json.loads(key)
    friction = p["friction"] if friction_override is None else friction_override
    _, tau = simulate.example_11_4(
        np.asarray(p["times"], float),
        omega=2 * math.pi / p["period"],
        friction=friction,
        eom=derived_models.numeric_equations_of_motion("two-link"),
    )
    return tau


def _periodic_times(period: float) -> list[float]:
    return [round(period * k / 8, 4) for k in range(9)]


def _pt_check(p: Mapping) -> None:
    times = p["times"]
    if any(b <= a for a, b in itertools.pairwise(times)):
        raise ValueError("param 'times' must increase strictly")


def _pt_draw(rng: np.random.Generator) -> dict:
    period = float(rng.choice([1.0, 1.5, 2.5, 3.0, 4.0]))
    return {"period": period, "friction": bool(rng.random() < 0.5), "times": _periodic_times(period)}


def _pt_question(p: Mapping) -> str:
    data = ", ".join(f"{k} = {v:g}" for k, v in lg.TABLE_11_1.items() if not k.startswith("c"))
    friction = (
        "Include the joint friction $c_1 = c_2 = 0.5$ N m s/rad of Table 11.1: the motors also overcome "
        "$c_i\\dot\\theta_i$."
        if p["friction"]
        else "Ignore joint friction (as eq. 11.15 does)."
    )
    times = ", ".join(f"{t:g}" for t in p["times"])
    return (
        "The two-link arm of Figure 11.3 / Table 11.1 (" + data + "; SI units, point load $m_3$ at the tip) "
        f"must follow the periodic motion of period $T = {p['period']:g}$ s ($\\omega = 2\\pi/T$):\n\n"
        "$$\\theta_1 = \\frac{\\pi}{4}\\sin(\\omega t),\\qquad \\theta_2 = \\frac{\\pi}{8} + \\frac{\\pi}{4}"
        "\\sin(\\omega t + \\pi/6)$$\n\n"
        f"(radians; $\\theta_2$ relative to link 1). {friction}\n\n"
        "By inverse dynamics, $Q = M(q)\\ddot q + C(q, \\dot q) + G(q)$ (eq. 11.17), find the motor torques at "
        f"t = {times} s (given as `times`) and store them in `tau`: an array of {len(p['times'])} rows "
        "$[\\tau_1, \\tau_2]$ in N m (within 0.05 N m or 0.5 %)."
    )


def _pt_answers(p: Mapping) -> list[AnswerSpec]:
    return [
        AnswerSpec(
            "tau",
            "trajectory",
            _periodic(_key(p)),
            points=3,
            options={"rtol": 5e-3, "atol": 0.05, "times": p["times"]},
            describe=f"array of {len(p['times'])} x 2 motor torques, N m",
        )
    ]


def _no_gravity(p: Mapping, ref) -> np.ndarray:
    # the torques without the gravity terms: those of the same motion with g = 0
    t = np.asarray(p["times"], float)
    q, qd, qdd = simulate.example_11_4_motion(t, 2 * math.pi / p["period"])
    terms = derived_models.numeric_equations_of_motion("two-link").terms({**lg.TABLE_11_1, "g": 0.0})
    c = np.array(simulate.TABLE_11_1_DAMPING) if p["friction"] else np.zeros(2)
    return np.array([terms.M(a) @ b + terms.C(a, v) + c * v for a, v, b in zip(q, qd, qdd)])


PERIODIC_TORQUES = Exercise(
    id="periodic-motion-torques",
    chapter=11,
    title="Motor torques for a periodic motion by inverse dynamics",
    outcome="Compute the motor torques that make a two-link arm follow a prescribed motion (notes eq. 11.17, "
    "Example 11.4).",
    parameters={
        "period": Param(float, "period T of the motion in s", minimum=0.2, maximum=20.0),
        "friction": Param(bool, "whether the motors also overcome the joint friction of Table 11.1"),
        "times": Param(list, "sample times in s", validator=lambda v: _numbers(v, "times", 0, 100, (1, 201))),
    },
    draw=_pt_draw,
    question=_pt_question,
    answers=_pt_answers,
    # Figure 11.5(d): T = 2 s; the arm is Example 11.3's, whose Table 11.1 has joint friction (see the errata)
    textbook={"example-11.4": {"period": 2.0, "friction": True, "times": _periodic_times(2.0)}},
    givens=lambda p: {"times": p["times"]},
    check=_pt_check,
    mistakes=[
        Mistake(
            "friction-mixed-up",
            "tau",
            lambda p, ref: _periodic(_key(p), friction_override=not p["friction"]),
            "check the friction torques: include c θ̇ exactly when the question says so",
        ),
        Mistake("no-gravity", "tau", _no_gravity, "the gravity terms G(q) are missing"),
    ],
    hint="Differentiate the motion twice, then evaluate M(q) q̈ + C(q, q̇) + G(q) (eqs. 11.15-11.17) at each time.",
    worked_solution=lambda p: [
        "$\\dot\\theta_1 = \\frac{\\pi}{4}\\omega\\cos\\omega t$, "
        "$\\ddot\\theta_1 = -\\frac{\\pi}{4}\\omega^2\\sin\\omega t$, "
        "and likewise for $\\theta_2$ with the phase $\\pi/6$.",
        "Evaluate $M$, $C$, $G$ of eqs. 11.14-11.16 with Table 11.1's data at each time"
        + (", and add $c_i\\dot\\theta_i$." if p["friction"] else "."),
        f"tau = {json.dumps(np.round(_periodic(_key(p)), 3).tolist())} N m.",
    ],
)
