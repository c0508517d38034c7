"""Exercise generators for elementary rotations and their composition (notes 2.4, tutorial questions 2.1-2.3, 2.5).

This module is the worked example of the generator API (`base.py`): copy its shape.
Each exercise is one `Exercise` object; everything it needs is a function of the params
dict, and references come from `robocourse.solutions`.  After adding an exercise, list
it in `catalogue.REGISTRY` (``robocourse author new`` does both).

>>> v = ELEMENTARY_ROTATION.variant(ref="tutorial-2.2")
>>> np.round(v.solution()["R"], 3).tolist()
[[1.0, 0.0, 0.0], [0.0, 0.5, 0.866], [0.0, -0.866, 0.5]]
"""

from __future__ import annotations

import functools
import itertools
import math
import re
from collections.abc import Mapping

import numpy as np

from robocourse.solutions.transforms import compose_rotations, rot_axis

from . import derived_models
from .base import AnswerSpec, Exercise, Mistake, Param, Symbols, degrees_for_radians
from .sympy_text import entries, matrix_text

__all__ = ["ELEMENTARY_ROTATION", "ROTATION_COMPOSITION", "SYMBOLIC_COMPOSITION"]

_AXES = ("x", "y", "z")
_ROTATION_DESCRIBE = "3x3 rotation matrix (numpy array), unitless"


def _radians(angle: float, unit: str) -> float:
    return math.radians(angle) if unit == "deg" else float(angle)


def _angle_text(angle: float, unit: str) -> str:
    return f"{angle:g}^\\circ" if unit == "deg" else f"{angle:g}\\ \\text{{rad}}"


# ------------------------------------------------------------ rotation about one axis


def _draw_elementary(rng: np.random.Generator) -> dict:
    axis = str(rng.choice(_AXES))
    unit = "deg" if rng.random() < 0.75 else "rad"
    angle: float  # whole degrees (an int) or radians to 2 decimals
    if unit == "deg":
        # Multiples of 5 degrees, never 0 or 180 where the transpose is the same matrix.
        angle = int(rng.choice([k for k in range(-175, 180, 5) if k % 180 != 0]))
    else:
        angle = round(float(rng.choice([-1, 1]) * rng.uniform(0.2, 3.0)), 2)
    return {"axis": axis, "angle": angle, "unit": unit}


def _elementary_question(p: Mapping) -> str:
    return (
        f"Frame $\\{{Q\\}}$ is coincident with frame $\\{{P\\}}$ but rotated by "
        f"${_angle_text(p['angle'], p['unit'])}$ about the ${p['axis'].upper()}$ axis.\n\n"
        "Find the rotation matrix $R^P_Q$ (the orientation of $\\{Q\\}$ with respect to $\\{P\\}$) "
        "and store it in `R`."
    )


def _elementary_answers(p: Mapping) -> list[AnswerSpec]:
    R = rot_axis(p["axis"], _radians(p["angle"], p["unit"]))
    return [AnswerSpec("R", "rotation", R, points=2, describe=_ROTATION_DESCRIBE)]


def _unit_confused(p: Mapping, reference) -> np.ndarray:
    # Degrees passed to a function of radians (or the reverse when the question is in radians).
    angle = float(p["angle"]) if p["unit"] == "deg" else math.radians(p["angle"])
    return rot_axis(p["axis"], angle)


def _elementary_steps(p: Mapping) -> list[str]:
    axis = p["axis"].upper()
    return [
        f"A rotation about ${axis}$ leaves the ${axis}$ axis fixed: its row and column are those of the identity.",
        f"The other two axes turn by $\\theta = {_angle_text(p['angle'], p['unit'])}$; write the elementary "
        f"rotation $R_{{{axis},\\theta}}$ of eqs. 2.9-2.11 with $\\cos\\theta$ and $\\pm\\sin\\theta$.",
        "Check: the columns are unit vectors, mutually perpendicular, and $\\det R = +1$.",
    ]


ELEMENTARY_ROTATION = Exercise(
    id="rotation-elementary",
    chapter=2,
    title="Rotation about a coordinate axis",
    outcome="Write the elementary rotation matrix of a frame rotated about one of its axes (notes eqs. 2.9-2.11).",
    parameters={
        "axis": Param(str, "the rotation axis", choices=_AXES),
        "angle": Param(float, "the rotation angle in `unit`", minimum=-360, maximum=360),
        "unit": Param(str, "unit of the angle", choices=("deg", "rad")),
    },
    draw=_draw_elementary,
    question=_elementary_question,
    answers=_elementary_answers,
    textbook={
        "tutorial-2.1": {"axis": "z", "angle": 40, "unit": "deg"},
        "tutorial-2.2": {"axis": "x", "angle": -60, "unit": "deg"},
    },
    givens=lambda p: {f"angle_{p['unit']}": p["angle"]},
    mistakes=[
        Mistake(
            "transpose",
            "R",
            lambda p, ref: np.transpose(ref),
            "your matrix is the transpose of R^P_Q: the sine terms have swapped signs (a rotation by minus the angle)",
        ),
        # Either way round (degrees where radians are taken, or the reverse for a question in radians).
        Mistake(
            "degrees-for-radians",
            "R",
            _unit_confused,
            "the angle's unit is mixed up: numpy's trigonometric functions take radians (np.radians converts)",
        ),
    ],
    hint="Rotation about an axis keeps that axis; the elementary matrices are eqs. 2.9-2.11 of the notes.",
    worked_solution=_elementary_steps,
)


# ------------------------------------------------------------ composition, fixed vs current frame


def _draw_composition(rng: np.random.Generator) -> dict:
    count = int(rng.integers(2, 4))
    axes = [str(rng.choice(_AXES))]
    while len(axes) < count:
        # Consecutive rotations about one axis would merge and hide the order question.
        axes.append(str(rng.choice([a for a in _AXES if a != axes[-1]])))
    angles = [int(rng.choice([k for k in range(-170, 175, 10) if k % 90 != 0])) for _ in axes]
    return {"steps": [[a, g] for a, g in zip(axes, angles)], "frame": str(rng.choice(["current", "fixed"]))}


def _steps_radians(p: Mapping) -> list[tuple[str, float]]:
    return [(axis, math.radians(angle)) for axis, angle in p["steps"]]


def _composition_question(p: Mapping) -> str:
    frame = {"current": "the current (moving) frame's axes", "fixed": "the axes of the fixed frame $\\{P\\}$"}[
        p["frame"]
    ]
    lines = [f"{i}. ${angle:g}^\\circ$ about ${axis.upper()}$" for i, (axis, angle) in enumerate(p["steps"], 1)]
    return (
        "Frame $\\{Q\\}$ starts coincident with $\\{P\\}$ and is rotated, in this order, about "
        f"{frame}:\n\n" + "\n".join(lines) + "\n\n"
        "Find $R^P_Q$ and store it in `R`. The steps are also given as `steps` (axis, angle in degrees)."
    )


def _composition_answers(p: Mapping) -> list[AnswerSpec]:
    R = compose_rotations(_steps_radians(p), frame=p["frame"])
    return [AnswerSpec("R", "rotation", R, points=2, describe=_ROTATION_DESCRIBE)]


def check_rotation_steps(steps: list, most: int = 6) -> None:
    """A params check: 1 to `most` steps, each [axis, angle_deg] with axis x, y or z and |angle| <= 360."""
    if not 1 <= len(steps) <= most:
        raise ValueError(f"expected 1 to {most} rotation steps, got {len(steps)}")
    for step in steps:
        if not (
            isinstance(step, list)
            and len(step) == 2
            and step[0] in _AXES
            and isinstance(step[1], (int, float))
            and not isinstance(step[1], bool)
            and abs(step[1]) <= 360
        ):
            raise ValueError(
                f"each step must be [axis, angle_deg] with axis 'x', 'y' or 'z' and |angle| <= 360, got {step!r}"
            )


COMPOSITION_FEEDBACK = {
    "current": "you multiplied in the fixed-frame order; about current axes each new rotation post-multiplies",
    "fixed": "you multiplied in the current-frame order; about fixed axes each new rotation pre-multiplies",
}

ROTATION_COMPOSITION = Exercise(
    id="rotation-composition",
    chapter=2,
    title="Composition of rotations about fixed and current axes",
    outcome="Compose elementary rotations in the right order for rotations about current or fixed axes (notes 2.4).",
    parameters={
        "steps": Param(
            list, "the rotations in the order performed, as [axis, angle_deg] pairs", validator=check_rotation_steps
        ),
        "frame": Param(str, "whose axes the rotations are about", choices=("current", "fixed")),
    },
    draw=_draw_composition,
    question=_composition_question,
    answers=_composition_answers,
    givens=lambda p: {"steps": [tuple(s) for s in p["steps"]]},
    mistakes=[
        Mistake(
            "wrong-frame-order",
            "R",
            lambda p, ref: compose_rotations(
                _steps_radians(p), frame="fixed" if p["frame"] == "current" else "current"
            ),
            "the order of multiplication is that of the other kind of axes: about current axes each new rotation "
            "post-multiplies, about fixed axes it pre-multiplies",
        ),
        Mistake(
            "transpose", "R", lambda p, ref: np.transpose(ref), "your matrix is the transpose (the inverse) of R^P_Q"
        ),
        degrees_for_radians(
            "R",
            lambda p, ref: compose_rotations([(a, float(g)) for a, g in p["steps"]], frame=p["frame"]),
            what="angles",
        ),
    ],
    hint="Write each elementary rotation, then multiply: current axes -> R1 R2 R3, fixed axes -> R3 R2 R1.",
    worked_solution=lambda p: [
        "Write the elementary rotation of each step (eqs. 2.9-2.11).",
        (
            "About current axes each rotation is applied in the frame reached so far, so the matrices "
            "post-multiply: R = R_1 R_2 ... R_n."
            if p["frame"] == "current"
            else "About the fixed frame each rotation acts in {P}, so the matrices pre-multiply: R = R_n ... R_2 R_1."
        ),
        "Multiply out and check the result is orthonormal with determinant +1.",
    ],
)


# ------------------------------------------------------------ the same, symbolically (tutorials 2.3, 2.5)

_SYMBOLS = ("theta", "alpha", "beta", "gamma")
_LATEX = {"theta": "\\theta", "alpha": "\\alpha", "beta": "\\beta", "gamma": "\\gamma"}


def _draw_symbolic(rng: np.random.Generator) -> dict:
    axes = [str(rng.choice(_AXES))]
    axes.append(str(rng.choice([a for a in _AXES if a != axes[0]])))
    names = [str(n) for n in rng.choice(_SYMBOLS, size=2, replace=False)]
    return {"steps": [[a, n] for a, n in zip(axes, names)], "frame": str(rng.choice(["current", "fixed"]))}


def _symbolic_rotation(axis: str, symbol):
    import sympy

    c, s = sympy.cos(symbol), sympy.sin(symbol)
    return {
        "x": sympy.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "y": sympy.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "z": sympy.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


# The product R_A(u) R_B(v) of two elementary rotations is derived once per axis pair and
# shipped (derived_models) with placeholder symbols s1, s2; sympy orders a printed product's
# factors by the symbols' names, so each pair is shipped twice, with u = s1 < v = s2 and with
# u = s2 > v = s1, and a variant's names (ordered as the placeholders) are written in.
_PLACEHOLDERS = ("s1", "s2")


def _product_key(first: tuple[str, str], second: tuple[str, str]) -> str:
    (a, u), (b, v) = first, second
    return f"rotation-product/R{a}({u})*R{b}({v})"


def _derive_product(first: tuple[str, str], second: tuple[str, str]):
    import sympy

    return _symbolic_rotation(first[0], sympy.Symbol(first[1])) * _symbolic_rotation(second[0], sympy.Symbol(second[1]))


def shipped_derivations() -> dict:
    """The products of two elementary rotations that `derived_models` ships, by key, with their derivations."""
    found = {}
    for a, b in itertools.permutations(_AXES, 2):
        for u, v in (_PLACEHOLDERS, _PLACEHOLDERS[::-1]):
            found[_product_key((a, u), (b, v))] = functools.partial(_derive_product, (a, u), (b, v))
    return found


def _symbolic_product(p: Mapping, frame: str) -> str:
    (a1, n1), (a2, n2) = p["steps"]
    # current axes post-multiply (R = R_1 R_2), fixed axes pre-multiply (R = R_2 R_1)
    (a, u), (b, v) = ((a1, n1), (a2, n2)) if frame == "current" else ((a2, n2), (a1, n1))
    low, high = _PLACEHOLDERS if u < v else _PLACEHOLDERS[::-1]
    first, second = (a, low), (b, high)
    text = derived_models.printed(_product_key(first, second), functools.partial(_derive_product, first, second))
    assert isinstance(text, str)
    names = {low: u, high: v}
    rows = [[re.sub(r"\b(s1|s2)\b", lambda m: names[m.group(1)], e) for e in row] for row in entries(text)]
    # One line, no padding: the string is also what a filled notebook's cell shows.
    return matrix_text(rows)


def _symbolic_question(p: Mapping) -> str:
    axes = "the current frame's" if p["frame"] == "current" else "the fixed frame $\\{P\\}$'s"
    (a1, s1), (a2, s2) = p["steps"]
    return (
        f"Frames $\\{{Q\\}}$ and $\\{{P\\}}$ are initially coincident. $\\{{Q\\}}$ is rotated by ${_LATEX[s1]}$ "
        f"radians about {axes} ${a1.upper()}$ axis, then by ${_LATEX[s2]}$ radians about {axes} "
        f"${a2.upper()}$ axis.\n\nDetermine $R^P_Q$ as a sympy matrix of the symbols `{s1}` and `{s2}` "
        "(defined in the cell below) and store it in `R`."
    )


def _check_symbolic_steps(steps: list) -> None:
    if len(steps) != 2 or not all(
        isinstance(s, list) and len(s) == 2 and s[0] in _AXES and s[1] in _SYMBOLS for s in steps
    ):
        raise ValueError(
            f"expected two [axis, symbol] pairs, axis x/y/z, symbol one of {', '.join(_SYMBOLS)}; got {steps!r}"
        )
    if steps[0][1] == steps[1][1]:
        raise ValueError("the two steps need different symbols")


def _symbolic_answers(p: Mapping) -> list[AnswerSpec]:
    names = [name for _, name in p["steps"]]
    return [
        AnswerSpec(
            "R",
            "symbolic",
            _symbolic_product(p, p["frame"]),
            points=2,
            options={"symbols": names, "domain": [-3.0, 3.0]},
            describe="3x3 sympy Matrix of the given symbols, angles in radians",
        )
    ]


SYMBOLIC_COMPOSITION = Exercise(
    id="rotation-composition-symbolic",
    chapter=2,
    title="Composing two rotations symbolically",
    outcome="Compose two elementary rotations about current or fixed axes as a symbolic matrix (notes 2.4).",
    parameters={
        "steps": Param(list, "two [axis, symbol] pairs in the order performed", validator=_check_symbolic_steps),
        "frame": Param(str, "whose axes the rotations are about", choices=("current", "fixed")),
    },
    draw=_draw_symbolic,
    question=_symbolic_question,
    answers=_symbolic_answers,
    textbook={
        # 2.3: θ about Y_Q, then α about the new Z_Q (current axes): R = R_y,θ R_z,α.
        "tutorial-2.3": {"steps": [["y", "theta"], ["z", "alpha"]], "frame": "current"},
        # 2.5: α about Z_A, then θ about Y_A, both fixed: R = R_y,θ R_z,α.
        "tutorial-2.5": {"steps": [["z", "alpha"], ["y", "theta"]], "frame": "fixed"},
    },
    givens=lambda p: {"symbols": Symbols(name for _, name in p["steps"])},
    mistakes=[
        Mistake(
            "wrong-frame-order",
            "R",
            lambda p, ref: _symbolic_product(p, "fixed" if p["frame"] == "current" else "current"),
            "the order of multiplication is that of the other kind of axes",
        ),
        Mistake("transpose", "R", lambda p, ref: f"({ref}).T", "your matrix is the transpose (the inverse) of R^P_Q"),
    ],
    hint="Multiply the two elementary rotations: current axes post-multiply, fixed axes pre-multiply.",
    worked_solution=lambda p: [
        "Write the two elementary rotations with cos and sin of the symbols.",
        "Current axes: R = R_1 R_2; fixed axes: R = R_2 R_1.",
        "Multiply out entry by entry.",
    ],
)
