"""Exercise generators for chapter 3 (the Jacobian): symbolic Jacobians, the explicit Jacobian at a
state, velocities, singularities.

Four generators (notes sections 3.2-3.4, Examples 3.1, 3.2, tutorial questions 3.1, 3.2):

- `JACOBIAN_SYMBOLIC` (``jacobian-symbolic``): the Jacobian of a named arm as a sympy matrix,
  by direct differentiation of a given position vector or from the DH table, and the velocity
  J q̇ of a point at the end of a link;
- `JACOBIAN_EXPLICIT` (``jacobian-explicit``): the 6 x n explicit Jacobian of a DH chain at
  given joint values, for the end effector or the end of a link;
- `JACOBIAN_VELOCITY` (``jacobian-velocity``): the twist [v; ω] = J q̇ from joint rates;
- `JACOBIAN_SINGULARITY` (``jacobian-singularity``): det J symbolically, and a singular joint value.

Its DH chains (a list of rows ``[joint, a, alpha_deg, d, theta_deg]``) are `chains.py`'s, shared
with the transform-derivative exercises of chapter 6.

>>> v = JACOBIAN_SYMBOLIC.variant(ref="example-3.1")
>>> v.solution()["J"]
'Matrix([[-q2*sin(q1), cos(q1)], [q2*cos(q1), sin(q1)], [1, 0]])'
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np

from robocourse.solutions._lazy import lazy_module
from robocourse.solutions.jacobian import (
    ROW_NAMES,
    end_effector_velocity,
    explicit_jacobian,
    joint_symbols,
    singularity_condition,
    symbolic_forward_kinematics,
    symbolic_jacobian,
)
from robocourse.solutions.kinematics import frames
from robocourse.solutions.robot import Robot

from . import derived_models
from . import trig_polynomials as tp
from .base import AnswerSpec, Exercise, Mistake, Param, Reading, Symbols, degrees_for_radians
from .chains import (
    chain_markdown,
    chain_robot,
    check_chain,
    check_joint_values,
    draw_chain,
    draw_joint_values,
    joint_values,
    joints_markdown,
)
from .formatting import number_text

if TYPE_CHECKING:
    import sympy
else:
    # imported where a symbolic path first needs it
    sympy = lazy_module("sympy")

__all__ = [
    "JACOBIAN_SYMBOLIC",
    "JACOBIAN_EXPLICIT",
    "JACOBIAN_VELOCITY",
    "JACOBIAN_SINGULARITY",
    "ARMS",
    "shipped_derivations",
]


def _well_conditioned(J: np.ndarray, columns: int) -> bool:
    # The joints that move the point must give independent linear-velocity columns of a sensible size
    # (a joint whose axis passes through the point would make a zero column: a dull question).
    s = np.linalg.svd(J[:3, :columns], compute_uv=False)
    return bool(s[-1] > 0.1 * s[0] and s[-1] > 0.05 and np.abs(J).max() < 5.0)


# ------------------------------------------------------------ the named arms of chapter 3 (symbolic exercises)

# Each arm: DH rows (lengths 1.0 stand for the symbols), which solver symbol (a_i or d_i of
# `symbolic_lengths`) is which of the notes' names, its planar orientation angle if planar,
# which links' end points move (a point on the base axis has a zero Jacobian: not asked),
# and what the notes' figure shows.
ARMS: dict[str, dict] = {
    "planar-rp": {
        "rows": [["revolute", 0, 90, 0, 90], ["prismatic", 0, 0, 0, 0]],
        "lengths": {},
        "planar": True,
        "angle": "q1",
        "points": (2,),
        "text": "the planar RP arm of notes Fig. 3.1: a revolute joint $q_1 = \\theta$ at the base and a "
        "prismatic joint $q_2 = d$ along the arm, the end effector at the end of the sliding link",
    },
    "planar-2r": {
        "rows": [["revolute", 1.0, 0, 0, 0], ["revolute", 1.0, 0, 0, 0]],
        "lengths": {"a1": "L1", "a2": "L2"},
        "planar": True,
        "angle": "q1 + q2",
        "points": (1, 2),
        "text": "the two-link planar RR arm of notes Fig. 2.2 (links $L_1$, $L_2$, joint angles $q_1$, $q_2$)",
    },
    "planar-3r": {
        "rows": [["revolute", 1.0, 0, 0, 0], ["revolute", 1.0, 0, 0, 0], ["revolute", 1.0, 0, 0, 0]],
        "lengths": {"a1": "L1", "a2": "L2", "a3": "L3"},
        "planar": True,
        "angle": "q1 + q2 + q3",
        "points": (1, 2, 3),
        "text": "the three-link planar RRR arm of notes Fig. 3.3 (links $L_1$, $L_2$, $L_3$ in the $X_0$-$Y_0$ "
        "plane, joint angles $q_i = \\theta_i$, each measured from the previous link)",
    },
    "rrp-spherical": {
        "rows": [["revolute", 0, 90, 1.0, 0], ["revolute", 0, 90, 0, 0], ["prismatic", 0, 0, 0, 0]],
        "lengths": {"d1": "d1"},
        "planar": False,
        "angle": None,
        "points": (3,),
        "text": "the RRP arm of notes Fig. 3.2 / Table 3.1 (waist $q_1 = \\theta_1$, shoulder $q_2 = \\theta_2$, "
        "boom $q_3 = d_3$; column height $d_1$)",
    },
    "elbow": {
        "rows": [["revolute", 0, 90, 1.0, 0], ["revolute", 1.0, 0, 0, 0], ["revolute", 1.0, 0, 0, 0]],
        "lengths": {"d1": "L1", "a2": "L2", "a3": "L3"},
        "planar": False,
        "angle": None,
        "points": (2, 3),
        "text": "the RRR elbow arm of notes Fig. 3.4: a vertical base column $L_1$ turning about $Z_0$ ($q_1$), "
        "then two links $L_2$, $L_3$ moving in a vertical plane (shoulder $q_2$, elbow $q_3$)",
    },
}


def _arm_rows(p: Mapping) -> list:
    """The arm's DH rows with the params' numeric lengths filled in (in the order of the arm's length names)."""
    arm = ARMS[p["arm"]]
    rows = [list(r) for r in arm["rows"]]
    if p["lengths"]:
        values = dict(zip(arm["lengths"], p["lengths"]))
        for i, row in enumerate(rows, 1):
            if f"a{i}" in values:
                row[1] = values[f"a{i}"]
            if f"d{i}" in values:
                row[3] = values[f"d{i}"]
    return rows


def _arm_robot(p: Mapping) -> Robot:
    return chain_robot(_arm_rows(p), p["arm"])


def _length_symbols(p: Mapping) -> list[str]:
    return list(ARMS[p["arm"]]["lengths"].values()) if not p["lengths"] else []


def _rename(M, p: Mapping):
    """Solver length symbols (a_i, d_i) to the notes' names (L_i, d_1)."""
    names = ARMS[p["arm"]]["lengths"]
    return M.xreplace({sympy.Symbol(k): sympy.Symbol(v) for k, v in names.items()})


def _check_symbolic_params(p: Mapping) -> None:
    arm = ARMS[p["arm"]]
    if p["lengths"] and len(p["lengths"]) != len(arm["lengths"]):
        raise ValueError(
            f"arm {p['arm']!r} takes {len(arm['lengths'])} lengths "
            f"({', '.join(arm['lengths'].values())}) or none (symbolic), got {len(p['lengths'])}"
        )
    for key in ("link", "velocity_link"):
        if p[key] not in arm["points"]:
            raise ValueError(
                f"{key} must be one of {', '.join(map(str, arm['points']))} for arm {p['arm']!r} "
                f"(the end of an earlier link does not move), got {p[key]}"
            )
    allowed = ("vx", "vy", "wz") if arm["planar"] else ROW_NAMES
    if not p["rows"] or any(r not in allowed for r in p["rows"]) or len(set(p["rows"])) != len(p["rows"]):
        raise ValueError(f"rows must be distinct names from {', '.join(allowed)}, got {p['rows']!r}")
    if (p["given"] == "position" and any(r in ("wx", "wy") for r in p["rows"])) or (
        p["given"] == "position" and not arm["planar"] and "wz" in p["rows"]
    ):
        raise ValueError(
            "direct differentiation of a position vector gives only the position rows "
            "(and wz for a planar arm's angle): use given 'dh' for angular rows"
        )


def _check_rows(rows: list) -> None:
    if not rows or not all(r in ROW_NAMES for r in rows) or len(set(rows)) != len(rows):
        raise ValueError(f"rows must be distinct names from {', '.join(ROW_NAMES)}, got {rows!r}")


def _check_lengths(values: list) -> None:
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and 0 < x <= 10 for x in values):
        raise ValueError(f"lengths must be numbers in (0, 10] m, or an empty list for symbols, got {values!r}")


def _numbers(p: Mapping) -> dict[str, Fraction]:
    """The notes' length symbols -> the params' lengths as exact rationals (empty when symbolic)."""
    names = list(ARMS[p["arm"]]["lengths"].values())
    return {k: Fraction(repr(float(v))) for k, v in zip(names, p["lengths"])}


# The symbolic results are derived once per arm and point and shipped as sympy prints them
# (`derived_models.printed`); a variant's lengths are substituted into their exact terms and the
# result printed by `trig_polynomials`, so neither the answer key nor the question needs sympy.


_TERMS: dict[str, tp.Polynomial | tp.Matrix] = {}


def _terms(key: str, derive: Callable) -> tp.Polynomial | tp.Matrix:
    """The shipped result under `key` as exact terms (derived and printed now where the file lacks it).
    Kept for the process: not to be changed in place."""
    if key not in _TERMS:
        text = derived_models.printed(key, derive)
        assert isinstance(text, str)
        _TERMS[key] = tp.from_text(text)
    return _TERMS[key]


def _full_jacobian(arm: str, link: int) -> tp.Matrix:
    """The 6 x n Jacobian of the end of `link`, lengths as the notes' symbols."""
    found = _terms(f"jacobian/{arm}/{link}", functools.partial(_derive_full_jacobian, arm, link))
    assert isinstance(found, list)
    return found


def _derive_full_jacobian(arm: str, link: int) -> sympy.Matrix:
    p = {"arm": arm, "lengths": []}
    return _rename(symbolic_jacobian(_arm_robot(p), link=link, symbolic_lengths=True, method="explicit"), p)


def _coordinates(arm: str, link: int, rows: tuple) -> list[tp.Polynomial]:
    """The coordinates the question gives for direct differentiation: position of the point, and α if asked
    (lengths as the notes' symbols)."""
    origin = _terms(f"point/{arm}/{link}", functools.partial(_derive_point, arm, link))
    assert isinstance(origin, list)
    values = {"vx": origin[0][0], "vy": origin[1][0], "vz": origin[2][0]}
    if ARMS[arm]["angle"]:
        # the planar angle counts only the revolute joints up to the point's link
        joints = ARMS[arm]["rows"][:link]
        values["wz"] = tp.add(*(tp.atom(f"q{i}") for i, row in enumerate(joints, 1) if row[0] == "revolute"))
    return [tp.rename(values[r], ARMS[arm]["lengths"]) for r in rows]


def _derive_point(arm: str, link: int) -> sympy.Matrix:
    """The origin of frame `link` of the arm, with symbolic lengths (solver names a_i, d_i)."""
    p = {"arm": arm, "lengths": []}
    point_robot = chain_robot(_arm_rows(p)[:link], arm)
    T = symbolic_forward_kinematics(point_robot, joint_symbols(len(ARMS[arm]["rows"]))[:link], symbolic_lengths=True)
    return sympy.Matrix(T[:3, 3])


def _position_vector(p: Mapping) -> list[tp.Polynomial]:
    """The coordinates of the question, with the variant's lengths."""
    numbers = _numbers(p)
    return [tp.substitute(f, numbers) for f in _coordinates(p["arm"], p["link"], tuple(p["rows"]))]


def _jacobian(p: Mapping, link: int, given: str) -> tp.Matrix:
    """The rows `p["rows"]` of the Jacobian of the end of `link`, by direct differentiation of the
    coordinates (given "position") or from the DH table (given "dh"), with the variant's lengths."""
    arm = p["arm"]
    n = len(ARMS[arm]["rows"])
    if given == "position":
        coordinates = _coordinates(arm, link, tuple(p["rows"]))
        J = [[tp.differentiate(f, f"q{j}") for j in range(1, n + 1)] for f in coordinates]
    else:
        full = _full_jacobian(arm, link)
        J = [full[ROW_NAMES.index(r)] for r in p["rows"]]
    numbers = _numbers(p)
    return [[tp.substitute(x, numbers) for x in row] for row in J]


def _J(p: Mapping) -> tp.Matrix:
    return _jacobian(p, p["link"], p["given"])


def _J_at(p: Mapping, link: int) -> tp.Matrix:
    return _jacobian(p, link, "dh")


def _velocity(p: Mapping, link: int) -> tp.Matrix:
    """J q̇ of the end of `link`, multiplied out (a column)."""
    return [[tp.add(*(tp.multiply(x, tp.atom(f"qd{j}")) for j, x in enumerate(row, 1)))] for row in _J_at(p, link)]


def _jacobian_text(J: tp.Matrix) -> str:
    # One line, no padding: the string is also what a filled notebook's cell shows; a factor common
    # to an entry's terms is taken out, as a simplified Jacobian reads.
    return tp.matrix_text(J, factor=True)


def _draw_symbolic(rng: np.random.Generator) -> dict:
    arm = str(rng.choice(list(ARMS)))
    spec = ARMS[arm]
    n = len(spec["rows"])
    lengths = [] if rng.random() < 0.5 else [round(float(rng.uniform(0.3, 1.2)), 2) for _ in spec["lengths"]]
    points = list(spec["points"])
    link = n if rng.random() < 0.7 else int(rng.choice(points))
    velocity_link = link if rng.random() < 0.6 else int(rng.choice(points))
    if spec["planar"]:
        rows = ["vx", "vy", "wz"] if rng.random() < 0.6 else ["vx", "vy"]
        given = str(rng.choice(["position", "dh"]))
    else:
        given = str(rng.choice(["position", "dh"]))
        rows = ["vx", "vy", "vz"] if given == "position" else list(ROW_NAMES)
    return {"arm": arm, "lengths": lengths, "link": link, "velocity_link": velocity_link, "rows": rows, "given": given}


_ROW_TEXT = {"vx": "\\dot x", "vy": "\\dot y", "vz": "\\dot z", "wx": "\\omega_x", "wy": "\\omega_y", "wz": "\\omega_z"}


def _point_text(p: Mapping, link: int) -> str:
    n = len(ARMS[p["arm"]]["rows"])
    return "the end effector" if link == n else f"the point at the end of link {link}"


def _symbolic_question(p: Mapping) -> str:
    arm = ARMS[p["arm"]]
    n = len(arm["rows"])
    q_names = ", ".join(f"q{i}" for i in range(1, n + 1))
    rows_text = ", ".join(_ROW_TEXT[r] for r in p["rows"])
    if p["lengths"]:
        lengths = ", ".join(f"${_tex(name)} = {x:g}$ m" for name, x in zip(arm["lengths"].values(), p["lengths"]))
        length_text = f"The lengths are {lengths}."
    else:
        lengths = ", ".join(f"`{s}`" for s in _length_symbols(p))
        length_text = f"Keep the lengths as the symbols {lengths}." if lengths else ""
    text = [f"The robot is {arm['text']}. {length_text}", ""]
    if p["given"] == "position":
        f = _position_vector(p)
        names = {"vx": "x", "vy": "y", "vz": "z", "wz": "\\alpha"}
        text += [
            f"The coordinates of {_point_text(p, p['link'])} are "
            f"$[{', '.join(names[r] for r in p['rows'])}]^T = {tp.latex_matrix([[x] for x in f], factor=True)}$"
            + (" ($\\alpha$ its orientation angle in the plane)." if "wz" in p["rows"] else "."),
            "",
            "By direct differentiation (notes eq. 3.5) find the Jacobian $J(q)$ with "
            f"$[{rows_text}]^T = J \\dot q$ and store it in `J`.",
        ]
    else:
        text += [
            "Its DH table (ours, following the notes' frame assignment; $q_i$ is joint $i$'s variable):",
            "",
            chain_markdown(_arm_rows(p)) if p["lengths"] else _symbolic_table(p),
            "",
            f"Find the Jacobian $J(q)$ of {_point_text(p, p['link'])} (linear velocity of the point, angular "
            f"velocity of its link, in frame $\\{{0\\}}$) with the rows $[{rows_text}]^T$ and store it in `J`.",
        ]
    text += [
        "",
        f"Then find the velocity $[{rows_text}]^T$ of {_point_text(p, p['velocity_link'])} in terms of the "
        f"joint rates `{', '.join(f'qd{i}' for i in range(1, n + 1))}` ($\\dot q_i$) and store it in `v` "
        "(a column, sympy Matrix).",
        "",
        f"Use the sympy symbols `{q_names}` (angles in radians, prismatic variables in metres) defined in "
        "the cell below; `J` is a sympy Matrix with one column per joint, in joint order.",
    ]
    return "\n".join(text)


def _symbolic_table(p: Mapping) -> str:
    arm = ARMS[p["arm"]]
    lines = ["| $i$ | joint | $a_i$ | $\\alpha_i$ (°) | $d_i$ | $\\theta_i$ |", "|---|---|---|---|---|---|"]
    for i, (joint, a, alpha, d, theta) in enumerate(arm["rows"], 1):
        a_text = f"${_tex(arm['lengths'][f'a{i}'])}$" if f"a{i}" in arm["lengths"] else number_text(a)
        d_text = f"${_tex(arm['lengths'][f'd{i}'])}$" if f"d{i}" in arm["lengths"] else number_text(d)
        if joint == "prismatic":
            d_text = f"$q_{i}$" if d == 0 else f"{d_text} + $q_{i}$"
        t_text = (
            (f"$q_{i}$" if theta == 0 else f"$q_{i}$ + {number_text(theta)}°")
            if joint == "revolute"
            else number_text(theta)
        )
        lines.append(f"| {i} | {joint} | {a_text} | {number_text(alpha)} | {d_text} | {t_text} |")
    return "\n".join(lines)


def _tex(name: str) -> str:
    """A length symbol's LaTeX: L1 -> L_1."""
    return f"{name[0]}_{name[1:]}"


def _symbols_of(p: Mapping, rates: bool = False) -> list[str]:
    n = len(ARMS[p["arm"]]["rows"])
    names = [f"q{i}" for i in range(1, n + 1)] + _length_symbols(p)
    return names + ([f"qd{i}" for i in range(1, n + 1)] if rates else [])


def _velocity_from_values(p: Mapping, J: np.ndarray, *, options: Mapping) -> Reading:
    """v = J q̇ at each of v's points, from the student's J evaluated at the same joint values and lengths.

    (Both answers are known from the student only by their values at points; `Variant.answers`
    gives v's points J's values of the symbols they share.)
    """
    symbols = list(options["symbols"])
    points = np.asarray(options["points"], dtype=float)
    rates = points[:, [symbols.index(f"qd{i}") for i in range(1, J.shape[-1] + 1)]]
    values = np.einsum("prc,pc->pr", J, rates)[..., None]
    return Reading(values, "matrix", {"rtol": options.get("rtol", 1e-6), "atol": options.get("atol", 1e-6)})


def _symbolic_answers(p: Mapping) -> list[AnswerSpec]:
    _check_symbolic_params(p)
    # v is carried forward from the student's J when both are of the same link
    chained = p["velocity_link"] == p["link"]
    return [
        AnswerSpec(
            "J",
            "symbolic",
            _jacobian_text(_J(p)),
            points=2,
            options={"symbols": _symbols_of(p), "domain": [0.2, 1.3]},
            describe=f"{len(p['rows'])}x{len(ARMS[p['arm']]['rows'])} sympy Matrix of the given symbols",
        ),
        AnswerSpec(
            "v",
            "symbolic",
            tp.matrix_text(_velocity(p, p["velocity_link"])),
            points=1,
            options={"symbols": _symbols_of(p, rates=True), "domain": [0.2, 1.3]},
            describe=f"{len(p['rows'])}x1 sympy Matrix of the joint variables, rates and lengths",
            depends_on=("J",) if chained else (),
            carried=_velocity_from_values if chained else None,
        ),
    ]


# The notes' printed eq. 3.11, with the slip of eq. 3.10 carried into entries (2, 1) and
# (3, 2) (docs/errata/ch3.md, E3.2): copying it is a named mistake of example-3.2.
_PRINTED_3_11 = (
    "Matrix([[-q3*sin(q1)*sin(q2), q3*cos(q1)*cos(q2), sin(q2)*cos(q1)],"
    " [q3*sin(q1)*cos(q1), q3*sin(q1)*cos(q2), sin(q1)*sin(q2)],"
    " [0, q3*cos(q1)**2*sin(q1) + q3*sin(q2)*sin(q1)**2, -cos(q2)],"
    " [0, sin(q1), 0], [0, -cos(q1), 0], [1, 0, 0]])"
)


def _printed_erratum(p: Mapping, ref):
    if p["arm"] == "rrp-spherical" and not p["lengths"] and p["rows"] == list(ROW_NAMES) and p["link"] == 3:
        return _PRINTED_3_11
    return ref


def _reversed_columns(p: Mapping, ref):
    return _jacobian_text([row[::-1] for row in _J(p)])


def _velocity_at_end_effector(p: Mapping, ref):
    return tp.matrix_text(_velocity(p, len(ARMS[p["arm"]]["rows"])))


def _jacobian_at_end_effector(p: Mapping, ref):
    return _jacobian_text(_J_at(p, len(ARMS[p["arm"]]["rows"])))


def _symbolic_steps(p: Mapping) -> list[str]:
    steps = []
    if p["given"] == "position":
        steps.append(
            "Differentiate each coordinate with respect to each joint variable: entry (i, j) of J is "
            "∂f_i/∂q_j (eq. 3.5). Products and sums of angles need the chain rule, e.g. "
            "∂cos(q1 + q2)/∂q1 = -sin(q1 + q2)."
        )
    else:
        steps.append(
            "Multiply the link transforms A_i of the DH rows to get every T_i^0 (eq. 2.18); read z_{i-1} "
            "(third column) and o_{i-1} (fourth column) of each."
        )
        steps.append(
            "Column i: revolute joint [z_{i-1} × (p - o_{i-1}); z_{i-1}], prismatic joint [z_{i-1}; 0] "
            f"(section 3.4.2), with p the origin of frame {p['link']}; "
            f"joints beyond link {p['link']} give zero columns."
        )
        steps.append(f"Keep the rows {', '.join(p['rows'])}, in that order.")
    steps.append(
        f"v = J' q̇ with J' the same rows of the Jacobian of {_point_text(p, p['velocity_link'])}"
        f"{'' if p['velocity_link'] == p['link'] else ' (not the point of J)'}."
    )
    steps.append("J = " + _jacobian_text(_J(p)))
    return steps


JACOBIAN_SYMBOLIC = Exercise(
    id="jacobian-symbolic",
    chapter=3,
    title="The Jacobian of a robot arm, symbolically",
    outcome="Find a manipulator's Jacobian by direct differentiation (notes 3.3) or the explicit method (3.4), "
    "and the velocity J q̇ of a point at the end of a link.",
    parameters={
        "arm": Param(str, "which arm of chapter 3", choices=tuple(ARMS)),
        "lengths": Param(list, "the arm's lengths in metres, or [] to keep them symbolic", validator=_check_lengths),
        "link": Param(int, "J is of the point at the end of this link (n = the end effector)", minimum=1, maximum=3),
        "velocity_link": Param(int, "v is the velocity of the point at the end of this link", minimum=1, maximum=3),
        "rows": Param(list, "the Jacobian's rows, from vx, vy, vz, wx, wy, wz", validator=_check_rows),
        "given": Param(
            str,
            "what the question gives: the position vector ('position') or the DH table ('dh')",
            choices=("position", "dh"),
        ),
    },
    draw=_draw_symbolic,
    question=_symbolic_question,
    answers=_symbolic_answers,
    textbook={
        # Example 3.1: [x, y, α] = [q2 C1, q2 S1, q1], J by direct differentiation, and [ẋ ẏ α̇] = J q̇.
        "example-3.1": {
            "arm": "planar-rp",
            "lengths": [],
            "link": 2,
            "velocity_link": 2,
            "rows": ["vx", "vy", "wz"],
            "given": "position",
        },
        # Example 3.2: Table 3.1, explicit 6 x 3 Jacobian (eq. 3.11, with the errata E3.1/E3.2 corrected).
        "example-3.2": {
            "arm": "rrp-spherical",
            "lengths": [],
            "link": 3,
            "velocity_link": 3,
            "rows": list(ROW_NAMES),
            "given": "dh",
        },
        # Tutorial 3.1: the Jacobian of the 3R planar arm, and the velocity of the end of link 2.
        "tutorial-3.1": {
            "arm": "planar-3r",
            "lengths": [],
            "link": 3,
            "velocity_link": 2,
            "rows": ["vx", "vy", "wz"],
            "given": "dh",
        },
        # Tutorial 3.2: the elbow arm of Fig. 3.4, full 6 x 3 Jacobian.
        "tutorial-3.2": {
            "arm": "elbow",
            "lengths": [],
            "link": 3,
            "velocity_link": 3,
            "rows": list(ROW_NAMES),
            "given": "dh",
        },
    },
    givens=lambda p: {"symbols": Symbols(_symbols_of(p, rates=True))},
    mistakes=[
        Mistake(
            "printed-erratum",
            "J",
            _printed_erratum,
            "two entries carry the slip of the notes' eq. 3.10 (a known erratum): recompute o_3 = o_2 + d3 z_2 "
            "from T_2^0 and the columns that use it",
        ),
        Mistake(
            "reversed-columns",
            "J",
            _reversed_columns,
            "your columns are in reversed joint order: column j holds the derivatives with respect to q_j",
        ),
        Mistake(
            "wrong-point",
            "J",
            _jacobian_at_end_effector,
            "this is the Jacobian of the end effector; the question asks for the point at the end of an "
            "earlier link, which the later joints do not move",
        ),
        Mistake(
            "wrong-point",
            "v",
            _velocity_at_end_effector,
            "this is the end effector's velocity; the question asks for the point at the end of an earlier "
            "link (use that point's Jacobian)",
        ),
    ],
    hint="Column j of J is the rate of change of each coordinate when only joint j moves; a joint beyond the "
    "point's link does not move it.",
    worked_solution=_symbolic_steps,
)


# ------------------------------------------------------------ the explicit Jacobian at a state (numeric)


def _draw_state(rng: np.random.Generator, rates: bool = False) -> dict:
    for _ in range(200):
        rows = draw_chain(rng)
        q = draw_joint_values(rng, rows)
        n = len(rows)
        link = n if rng.random() < 0.7 else int(rng.integers(1, n))
        J = explicit_jacobian(chain_robot(rows), joint_values(rows, q), link=link)
        if _well_conditioned(J, link):
            p = {"links": rows, "q": q, "link": link}
            if rates:
                p["qd"] = [round(float(rng.choice([-1, 1]) * rng.uniform(0.2, 1.5)), 1) for _ in rows]
            return p
    raise RuntimeError("no well-conditioned chain found in 200 draws")  # not reached in practice


def _check_state(p: Mapping) -> None:
    n = len(p["links"])
    for key in ("q", "qd"):
        if key in p and len(p[key]) != n:
            raise ValueError(f"{key} must have {n} values, one per joint, got {len(p[key])}")
    if not 1 <= p["link"] <= n:
        raise ValueError(f"link must be 1..{n}, got {p['link']}")


def _explicit(p: Mapping, q=None) -> np.ndarray:
    _check_state(p)
    q = joint_values(p["links"], p["q"]) if q is None else q
    return explicit_jacobian(chain_robot(p["links"]), q, link=p["link"])


def _degrees_as_radians(p: Mapping) -> np.ndarray:
    return np.array([float(x) for x in p["q"]])


def _next_frame_axes(p: Mapping, ref) -> np.ndarray:
    """The Jacobian built with z_i, o_i (frame i) in column i instead of z_{i-1}, o_{i-1}."""
    robot = chain_robot(p["links"])
    F = frames(robot, joint_values(p["links"], p["q"]))
    point = F[p["link"], :3, 3]
    J = np.zeros((6, robot.n))
    for i in range(p["link"]):
        z, o = F[i + 1, :3, 2], F[i + 1, :3, 3]
        if robot.links[i].revolute:
            J[:3, i], J[3:, i] = np.cross(z, point - o), z
        else:
            J[:3, i] = z
    return J


def _angular_first(p: Mapping, ref) -> np.ndarray:
    J = np.asarray(ref, dtype=float)
    return np.vstack([J[3:], J[:3]])


def _end_effector_instead(p: Mapping, ref) -> np.ndarray:
    return explicit_jacobian(chain_robot(p["links"]), joint_values(p["links"], p["q"]))


def _state_question(p: Mapping, ask: str) -> str:
    n = len(p["links"])
    point = (
        f"the end effector (the origin of frame $\\{{{n}\\}}$)"
        if p["link"] == n
        else f"the point at the end of link {p['link']} (the origin of frame $\\{{{p['link']}\\}}$)"
    )
    return (
        f"A serial arm has the DH table\n\n{chain_markdown(p['links'])}\n\n"
        f"(standard DH, $A_i = R_z(\\theta_i) T_z(d_i) T_x(a_i) R_x(\\alpha_i)$). The joints are at "
        f"{joints_markdown(p['links'], p['q'])}.\n\n" + ask.format(point=point)
    )


_JACOBIAN_ASK = (
    "Find the explicit Jacobian $J = [J_v; J_\\omega]$ (notes 3.4.2) of {point}: a $6 \\times {n}$ "
    "matrix, rows $(v_x, v_y, v_z, \\omega_x, \\omega_y, \\omega_z)$ in frame $\\{{0\\}}$, one column per "
    "joint in joint order (metres per radian or unitless for revolute columns, unitless for prismatic "
    "ones). Store it in `J` (a numpy array)."
)


def _explicit_steps(p: Mapping) -> list[str]:
    J = np.asarray(_explicit(p))
    return [
        "Convert the revolute joint angles to radians and build A_i for each row, then T_i^0 = A_1 ... A_i.",
        "From each T_{i-1}^0 read z_{i-1} (third column) and o_{i-1} (fourth column); the point p is the fourth "
        f"column of T_{p['link']}^0.",
        "Revolute column: [z_{i-1} × (p - o_{i-1}); z_{i-1}]; prismatic column: [z_{i-1}; 0]; joints after link "
        f"{p['link']} give zero columns.",
        "J = " + np.array2string(J.round(4), separator=", ", suppress_small=True).replace("\n", ""),
    ]


JACOBIAN_EXPLICIT = Exercise(
    id="jacobian-explicit",
    chapter=3,
    title="The explicit Jacobian of a DH chain at a joint state",
    outcome="Compute the 6 x n explicit Jacobian [Jv; Jw] of a point fixed in a link from z_{i-1} and o_{i-1} "
    "(notes 3.4.2).",
    parameters={
        "links": Param(list, "DH rows [joint, a, alpha_deg, d, theta_deg]", validator=check_chain),
        "q": Param(list, "joint values, degrees (revolute) or metres (prismatic)", validator=check_joint_values()),
        "link": Param(int, "the point is the origin of this frame (n = the end effector)", minimum=1, maximum=6),
    },
    draw=_draw_state,
    question=lambda p: _state_question(p, _JACOBIAN_ASK.replace("{n}", str(len(p["links"])))),
    answers=lambda p: [
        AnswerSpec(
            "J",
            "matrix",
            _explicit(p),
            points=2,
            options={"rtol": 2e-3, "atol": 2e-3},
            describe=f"6x{len(p['links'])} matrix (numpy array), rows vx vy vz wx wy wz",
        )
    ],
    givens=lambda p: {"dh_rows": p["links"], "q_given": p["q"]},
    mistakes=[
        degrees_for_radians("J", lambda p, ref: _explicit(p, _degrees_as_radians(p))),
        Mistake(
            "frame-i-axes",
            "J",
            _next_frame_axes,
            "column i must use the axis and origin of frame i-1 (joint i moves about z_{i-1}), not of frame i",
        ),
        Mistake(
            "angular-rows-first",
            "J",
            _angular_first,
            "your rows are in the order [Jw; Jv]; the question asks for the linear rows first",
        ),
        Mistake(
            "wrong-point",
            "J",
            _end_effector_instead,
            "this is the Jacobian of the end effector; the point asked for is the end of an earlier link",
        ),
    ],
    hint="Joint i turns (or slides) about z_{i-1} through o_{i-1}: a revolute column is [z × (p - o); z].",
    worked_solution=_explicit_steps,
)


# ------------------------------------------------------------ velocity from joint rates


def _twist(p: Mapping, q=None, qd=None) -> np.ndarray:
    _check_state(p)
    q = joint_values(p["links"], p["q"]) if q is None else q
    qd = np.asarray(p["qd"], dtype=float) if qd is None else qd
    return end_effector_velocity(chain_robot(p["links"]), q, qd, link=p["link"])


_VELOCITY_ASK = (
    "The joint rates are $\\dot q = QD$ (rad/s for revolute joints, m/s for prismatic ones). Find "
    "the velocity of {point} as the twist $[v_x, v_y, v_z, \\omega_x, \\omega_y, \\omega_z]$ in frame "
    "$\\{{0\\}}$ (m/s and rad/s) and store it in `v` (a numpy array of 6 entries)."
)


def _velocity_question(p: Mapping) -> str:
    qd = "[" + ", ".join(f"{x:g}" for x in p["qd"]) + "]^T"
    return _state_question(p, _VELOCITY_ASK.replace("QD", qd))


def _velocity_steps(p: Mapping) -> list[str]:
    return _explicit_steps(p)[:-1] + [
        "v = J q̇ (eq. 3.5 for rates): " + np.array2string(_twist(p).round(4), separator=", ", suppress_small=True)
    ]


JACOBIAN_VELOCITY = Exercise(
    id="jacobian-velocity",
    chapter=3,
    title="Velocity of the end effector from joint rates",
    outcome="Use the Jacobian to find the linear and angular velocity of a point of the arm from the joint "
    "rates, [v; w] = J q̇ (notes 3.4).",
    parameters={
        "links": Param(list, "DH rows [joint, a, alpha_deg, d, theta_deg]", validator=check_chain),
        "q": Param(list, "joint values, degrees (revolute) or metres (prismatic)", validator=check_joint_values()),
        "link": Param(int, "the point is the origin of this frame (n = the end effector)", minimum=1, maximum=6),
        "qd": Param(list, "joint rates, rad/s (revolute) or m/s (prismatic)", validator=check_joint_values()),
    },
    draw=lambda rng: _draw_state(rng, rates=True),
    question=_velocity_question,
    answers=lambda p: [
        AnswerSpec(
            "v",
            "vector",
            _twist(p),
            points=2,
            options={"rtol": 2e-3, "atol": 2e-3},
            describe="6 entries (numpy array): vx, vy, vz in m/s, then wx, wy, wz in rad/s",
        )
    ],
    givens=lambda p: {"dh_rows": p["links"], "q_given": p["q"], "qd_given": p["qd"]},
    mistakes=[
        degrees_for_radians("v", lambda p, ref: _twist(p, q=_degrees_as_radians(p))),
        Mistake(
            "angular-rows-first",
            "v",
            lambda p, ref: np.concatenate([np.asarray(ref)[3:], np.asarray(ref)[:3]]),
            "your entries are in the order [w; v]; the question asks for the linear velocity first",
        ),
        Mistake(
            "wrong-point",
            "v",
            lambda p, ref: end_effector_velocity(
                chain_robot(p["links"]), joint_values(p["links"], p["q"]), np.asarray(p["qd"], float)
            ),
            "this is the end effector's velocity; the point asked for is the end of an earlier link",
        ),
        Mistake(
            "frame-i-axes",
            "v",
            lambda p, ref: _next_frame_axes(p, None) @ np.asarray(p["qd"], float),
            "your Jacobian uses the axis and origin of frame i for joint i; joint i moves about z_{i-1}",
        ),
    ],
    hint="Build the explicit Jacobian at the given joints, then multiply it by the joint-rate vector.",
    worked_solution=_velocity_steps,
)


# ------------------------------------------------------------ singular configurations

_SINGULAR_ARMS = ("planar-2r", "elbow")


def _condition(arm: str) -> tp.Polynomial:
    """det of the square position Jacobian with symbolic lengths (shipped: the symbolic determinant is slow)."""
    found = _terms(f"singularity/{arm}", functools.partial(_derive_condition, arm))
    assert isinstance(found, dict)
    return found


def _derive_condition(arm: str) -> sympy.Expr:
    rows = ("vx", "vy") if ARMS[arm]["planar"] else ("vx", "vy", "vz")
    p = {"arm": arm, "lengths": []}
    condition = singularity_condition(_arm_robot(p), rows=rows, symbolic_lengths=True)
    return _rename(condition, p)


def _determinant(p: Mapping) -> tp.Polynomial:
    """det J with the variant's lengths, multiplied out."""
    return tp.substitute(_condition(p["arm"]), _numbers(p))


def _roots_between(f: Callable, low: float, high: float) -> list[float]:
    """The simple roots in (low, high) of a function of one variable (numpy in, numpy out), by sign
    changes on a grid of 2001 points and bisection."""
    x = np.linspace(low, high, 2001)[1:-1]
    y = np.asarray(f(x), dtype=float) * np.ones_like(x)
    roots = []
    for i in np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0):
        a, b, fa = x[i], x[i + 1], y[i]
        for _ in range(60):
            m = 0.5 * (a + b)
            fm = float(f(m))
            if np.sign(fm) == np.sign(fa):
                a, fa = m, fm
            else:
                b = m
        roots.append(0.5 * (a + b))
    return roots


def _singular_function(p: Mapping, det: Callable[[Mapping], object]) -> tuple[Callable, float, float]:
    """det J along the joint the question asks about (the others fixed), and the interval it asks for;
    `det(values)` evaluates det J at joint values by name."""
    if p["arm"] == "planar-2r":
        return (lambda x: det({"q1": 0.0, "q2": x})), math.pi / 2, 3 * math.pi / 2
    q2 = math.radians(p["q2"])
    return (lambda x: det({"q1": 0.0, "q2": q2, "q3": x})), 0.0, math.pi


def _singular_value(p: Mapping) -> float:
    """The singular joint value the question asks for, in degrees: a root of det J along one joint."""
    determinant = _determinant(p)
    roots = _roots_between(*_singular_function(p, functools.partial(tp.evaluate, determinant)))
    if len(roots) != 1:
        raise ValueError(f"expected one singular value in the asked range, found {len(roots)}")
    return math.degrees(roots[0])


def _elbow_roots(a2: float, a3: float, q2: float) -> list[float]:
    c = -a2 * math.cos(math.radians(q2)) / a3
    if abs(c) >= 1:
        return []
    phi = math.degrees(math.acos(c))

    def wrap(x):
        return (x + 180) % 360 - 180

    return [wrap(phi - q2), wrap(-phi - q2)]


def _other_root(p: Mapping, ref):
    if p["arm"] == "planar-2r":
        return ref
    outside = [r for r in _elbow_roots(p["lengths"][1], p["lengths"][2], p["q2"]) if not 0 < r < 180]
    return outside[0] if outside else ref


def _draw_singular(rng: np.random.Generator) -> dict:
    arm = str(rng.choice(list(_SINGULAR_ARMS)))
    if arm == "planar-2r":
        return {"arm": arm, "lengths": [round(float(rng.uniform(0.3, 1.2)), 2) for _ in range(2)], "q2": 0}
    for _ in range(500):
        lengths = [
            round(float(rng.uniform(0.3, 0.8)), 2),
            round(float(rng.uniform(0.3, 1.0)), 2),
            round(float(rng.uniform(0.4, 1.2)), 2),
        ]
        q2 = int(rng.choice([k for k in range(-170, 171) if 10 <= k % 90 <= 80]))
        # exactly one wrist-over-the-base root in (0°, 180°), well inside it
        inside = [r for r in _elbow_roots(lengths[1], lengths[2], q2) if 0 < r < 180]
        if len(inside) == 1 and 10 < inside[0] < 170:
            return {"arm": arm, "lengths": lengths, "q2": q2}
    raise RuntimeError("no elbow variant found")  # not reached in practice


def _singular_question(p: Mapping) -> str:
    arm = ARMS[p["arm"]]
    lengths = ", ".join(f"${_tex(name)} = {x:g}$ m" for name, x in zip(arm["lengths"].values(), p["lengths"]))
    if p["arm"] == "planar-2r":
        rows, square = "$[\\dot x, \\dot y]^T$", "2x2"
        second = (
            "The arm is singular when outstretched ($q_2 = 0$) and at one other elbow angle. Find that "
            "angle $q_2$ in $(90^\\circ, 270^\\circ)$, in degrees, and store it in `q_singular`."
        )
    else:
        rows, square = "$[\\dot x, \\dot y, \\dot z]^T$", "3x3"
        second = (
            f"With the shoulder at $q_2 = {p['q2']}^\\circ$, find the elbow angle $q_3$ in "
            "$(0^\\circ, 180^\\circ)$ at which the arm is singular because the end effector lies on the "
            "base axis $Z_0$, in degrees, and store it in `q_singular`."
        )
    return (
        f"The robot is {arm['text']}, with {lengths}.\n\n"
        f"Find the determinant of the {square} position Jacobian (rows {rows}, columns in joint order, notes "
        "eq. 3.3) as a sympy expression of "
        f"`{', '.join(_symbols_of({**p, 'lengths': p['lengths']}))}` (radians) and store it in `detJ`.\n\n{second}"
    )


def _check_singular(p: Mapping) -> None:
    if len(p["lengths"]) != len(ARMS[p["arm"]]["lengths"]):
        raise ValueError(f"arm {p['arm']!r} takes {len(ARMS[p['arm']]['lengths'])} lengths, got {len(p['lengths'])}")


def _singular_answers(p: Mapping) -> list[AnswerSpec]:
    _check_singular(p)
    symbols = [f"q{i}" for i in range(1, len(ARMS[p["arm"]]["rows"]) + 1)]
    return [
        AnswerSpec(
            "detJ",
            "symbolic",
            tp.text(_determinant(p)),
            points=2,
            options={"symbols": symbols, "domain": [-3.0, 3.0]},
            describe="a sympy expression of the joint variables (m^2 or m^3)",
        ),
        AnswerSpec(
            "q_singular",
            "angle",
            round(_singular_value(p), 6),
            points=1,
            options={"unit": "deg", "atol": 0.1},
            describe="an angle in degrees",
        ),
    ]


def _singular_steps(p: Mapping) -> list[str]:
    steps = [
        "Write the position Jacobian (direct differentiation of the end-effector position) and take its "
        "determinant: " + sympy.sstr(sympy.factor(sympy.sympify(tp.text(_determinant(p))))) + "."
    ]
    if p["arm"] == "planar-2r":
        steps.append("det J = L1 L2 sin q2 vanishes where sin q2 = 0: the arm outstretched or folded back.")
    else:
        steps.append(
            "The factor sin q3 is the straight or folded elbow; the factor L2 cos q2 + L3 cos(q2 + q3) "
            "is the reach from the base axis, zero when the end effector is over Z_0."
        )
        steps.append(
            f"Solve L2 cos q2 + L3 cos(q2 + q3) = 0 at q2 = {p['q2']}°: cos(q2 + q3) = -L2 cos q2 / L3, "
            "and keep the root in (0°, 180°)."
        )
    steps.append(f"q_singular = {_singular_value(p):.2f}°")
    return steps


JACOBIAN_SINGULARITY = Exercise(
    id="jacobian-singularity",
    chapter=3,
    title="Singular configurations from det J",
    outcome="Find where a manipulator loses a direction of motion: det J = 0 (notes 3.1, eq. 3.3).",
    parameters={
        "arm": Param(str, "which arm", choices=_SINGULAR_ARMS),
        "lengths": Param(list, "the arm's lengths in metres (L1, L2[, L3])", validator=_check_lengths),
        "q2": Param(int, "the shoulder angle in degrees (elbow arm; 0 for the planar arm)", minimum=-180, maximum=180),
    },
    draw=_draw_singular,
    question=_singular_question,
    answers=_singular_answers,
    givens=lambda p: {
        "symbols": Symbols(f"q{i}" for i in range(1, len(ARMS[p["arm"]]["rows"]) + 1)),
        "lengths_given": p["lengths"],
    },
    mistakes=[
        Mistake(
            "outstretched-not-asked",
            "q_singular",
            lambda p, ref: 0.0 if p["arm"] == "planar-2r" else ref,
            "q2 = 0 is the outstretched singularity; the question asks for the other one",
        ),
        Mistake(
            "other-root",
            "q_singular",
            _other_root,
            "that root of the reach condition is outside (0°, 180°); take the other solution of the arccos",
        ),
        Mistake(
            "radians-for-degrees",
            "q_singular",
            lambda p, ref: math.radians(ref),
            "your value looks like radians; the question asks for degrees",
        ),
    ],
    hint="det J is a product of factors; each factor that vanishes is one kind of singular configuration.",
    worked_solution=_singular_steps,
)


def shipped_derivations() -> dict:
    """The symbolic results of this module that `derived_models` ships, by key, with their derivations."""
    found = {}
    for arm, spec in ARMS.items():
        for link in range(1, len(spec["rows"]) + 1):
            found[f"jacobian/{arm}/{link}"] = functools.partial(_derive_full_jacobian, arm, link)
            found[f"point/{arm}/{link}"] = functools.partial(_derive_point, arm, link)
    for arm in _SINGULAR_ARMS:
        found[f"singularity/{arm}"] = functools.partial(_derive_condition, arm)
    return found
