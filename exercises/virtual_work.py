"""Exercise generators for the principle of virtual work (notes chapter 9, Examples 9.1, 9.2, eqs. 9.1-9.9).

`VIRTUAL_WORK` asks for the generalised inputs of motor torques and applied forces, with
absolute or relative angles as generalised coordinates (symbolic answers);
`GRAVITY_COMPENSATION` for the joint torques that hold a planar arm still (numeric).
References come from `robocourse.solutions.virtual_work`.

>>> v = VIRTUAL_WORK.variant(ref="example-9.2")
>>> v.solution()["Q"]
'Matrix([[T_m1 - T_m2], [T_m2]])'
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from robocourse.solutions import virtual_work as vw
from robocourse.solutions._lazy import lazy_module
from robocourse.solutions.robot import Robot

from . import derived_models
from .base import AnswerSpec, Exercise, Mistake, Param, Symbols, degrees_for_radians
from .sympy_text import entries, matrix_text

if TYPE_CHECKING:
    import sympy as sp
else:
    # imported where a symbolic path first needs it
    sp = lazy_module("sympy")

__all__ = ["VIRTUAL_WORK", "GRAVITY_COMPENSATION"]


# ------------------------------------------------------------ virtual-work (symbolic)

_SYSTEMS = ("single-link", "two-link")


def _symbol_table(p: Mapping) -> dict[str, str]:
    """The variant's symbols by role (``theta1``, ``tau1``/``Tm1``, ``L1``, ``F``, ...): their names."""
    names = {"theta1": "theta1"}
    if p["system"] == "single-link":
        names.update(tau1="tau1", length="a1" if p["force_at"] == "com" else "L1")
    else:
        names.update(
            Tm1="T_m1", Tm2="T_m2", L1="L1", L2="L2", angle2="alpha2" if p["coordinates"] == "absolute" else "theta2"
        )
    if p["force"] != "none":
        names["F"] = "F_" + p["force"]
    return names


def _symbols(p: Mapping) -> dict:
    return {k: sp.Symbol(v) for k, v in _symbol_table(p).items()}


def _loads(p: Mapping, *, transposed: bool = False, swap_component: bool = False) -> tuple[list, list]:
    """(loads, q) for `solutions.virtual_work.generalised_inputs`; the flags build named mistakes."""
    s = _symbols(p)
    th1 = s["theta1"]
    loads = []
    if p["system"] == "single-link":
        q = [th1]
        loads.append((s["tau1"], th1))
        position = [s["length"] * sp.cos(th1), s["length"] * sp.sin(th1)]
    else:
        a2 = s["angle2"]
        q = [th1, a2]
        absolute2 = a2 if p["coordinates"] == "absolute" else th1 + a2  # the second link's angle from x
        relative2 = a2 - th1 if p["coordinates"] == "absolute" else a2  # the angle between the links
        # joint motors act on the relative angles, floor-mounted (belt) drives on the absolute ones
        actuated = [th1, relative2] if p["actuators"] == "joint-motors" else [th1, absolute2]
        if transposed:
            B = vw.input_matrix(actuated, q).T  # Q = J u instead of Jᵀ u
            return [(B[j, 0] * s["Tm1"] + B[j, 1] * s["Tm2"], q[j]) for j in range(2)] + _force_loads(p, s, q), q
        loads += [(s["Tm1"], actuated[0]), (s["Tm2"], actuated[1])]
        position = [
            s["L1"] * sp.cos(th1) + s["L2"] * sp.cos(absolute2),
            s["L1"] * sp.sin(th1) + s["L2"] * sp.sin(absolute2),
        ]
    if p["force"] != "none":
        component = {"x": 0, "y": 1}[p["force"]]
        if swap_component:
            component = 1 - component
        loads.append((s["F"], position[component]))
    return loads, q


def _force_loads(p: Mapping, s: dict, q: list) -> list:
    if p["force"] == "none":
        return []
    th1, a2 = q
    absolute2 = a2 if p["coordinates"] == "absolute" else th1 + a2
    position = [
        s["L1"] * sp.cos(th1) + s["L2"] * sp.cos(absolute2),
        s["L1"] * sp.sin(th1) + s["L2"] * sp.sin(absolute2),
    ]
    return [(s["F"], position[{"x": 0, "y": 1}[p["force"]]])]


def _derive_inputs(key: str, **flags):
    loads, q = _loads(json.loads(key), **flags)
    return vw.generalised_inputs(loads, q)


def _inputs_key(p: Mapping, **flags) -> str:
    # every param of the exercise and the mistake's flags: what the derivation depends on
    mistake = "-".join(sorted(name for name, on in flags.items() if on)) or "reference"
    return "virtual-work/" + "/".join(str(p[name]) for name in _VW_CHOICES) + "/" + mistake


@functools.lru_cache(maxsize=256)
def _reference(key: str, **flags) -> str:
    # shipped (derived_models) for every variant the params allow: each simplifies for a CPU-second;
    # read as printed, so the answer key needs no sympy
    p = json.loads(key)
    Q = derived_models.printed(_inputs_key(p, **flags), functools.partial(_derive_inputs, key, **flags))
    assert isinstance(Q, str)
    return matrix_text(entries(Q))


def _ref(p: Mapping, **flags) -> str:
    return _reference(json.dumps(dict(p), sort_keys=True), **flags)


def _symbol_names(p: Mapping) -> list[str]:
    return list(_symbol_table(p).values())


def _vw_check(p: Mapping) -> None:
    if p["system"] == "single-link" and p["actuators"] != "joint-motors":
        raise ValueError("param 'actuators' must be 'joint-motors' for the single link (its motor drives θ1)")
    if p["system"] == "single-link" and p["coordinates"] != "absolute":
        raise ValueError("param 'coordinates' must be 'absolute' for the single link (θ1 is measured from x)")
    if p["system"] == "two-link" and p["force_at"] != "tip":
        raise ValueError("param 'force_at' must be 'tip' for the two-link arm")


def _vw_draw(rng: np.random.Generator) -> dict:
    if rng.random() < 0.4:
        return {
            "system": "single-link",
            "coordinates": "absolute",
            "actuators": "joint-motors",
            "force": str(rng.choice(["x", "y"])),
            "force_at": str(rng.choice(["com", "tip"])),
        }
    return {
        "system": "two-link",
        "coordinates": str(rng.choice(["absolute", "relative"])),
        "actuators": str(rng.choice(["joint-motors", "base-motors"])),
        "force": str(rng.choice(["none", "x", "y"])),
        "force_at": "tip",
    }


def _vw_question(p: Mapping) -> str:
    force_text = {"x": "horizontal force $F_x$ (along $+x$)", "y": "vertical force $F_y$ (along $+y$)"}
    if p["system"] == "single-link":
        where = (
            "its centre of mass, at distance $a_1$ from the joint"
            if p["force_at"] == "com"
            else "its tip, at distance $L_1$ from the joint"
        )
        return (
            "A single link turns in the $x$-$y$ plane about a revolute joint at the origin (Figure 9.1 of the "
            "notes); its angle $\\theta_1$ is measured from the $x$ axis and is the generalised coordinate. "
            f"A motor applies the torque $\\tau_1$ at the joint, and a {force_text[p['force']]} acts on the "
            f"link at {where}.\n\n"
            "By the principle of virtual work (eqs. 9.1-9.4), find the generalised input $Q_1$ in terms of "
            f"`{'`, `'.join(_symbol_names(p))}` (sympy symbols, defined below) and store it in `Q` as a 1x1 sympy "
            "Matrix."
        )
    angle = (
        "the absolute angles $\\theta_1$ and $\\alpha_2$ of the two links, each measured from the $x$ axis"
        if p["coordinates"] == "absolute"
        else "the joint angles $\\theta_1$ (link 1 from the $x$ axis) and $\\theta_2$ (link 2 relative to link 1)"
    )
    motors = (
        "Motor 1 at the base drives link 1, so $T_{m1}$ acts on $\\theta_1$; motor 2 sits at the elbow "
        "between the links, so $T_{m2}$ acts on the angle between them (Figure 9.2)."
        if p["actuators"] == "joint-motors"
        else "Both motors are on the floor: motor 1 drives link 1 ($T_{m1}$ acts on the angle of link 1 from $x$) "
        "and motor 2 drives link 2 through a belt ($T_{m2}$ acts on the absolute angle of link 2 from $x$)."
    )
    force = f"\n\nA {force_text[p['force']]} acts on the tip of link 2." if p["force"] != "none" else ""
    return (
        "A two-link planar arm (link lengths $L_1$, $L_2$) moves in the $x$-$y$ plane. The generalised "
        f"coordinates are {angle}. {motors}{force}\n\n"
        "By the principle of virtual work (eqs. 9.1-9.5), find the generalised inputs $Q = [Q_1, Q_2]^T$ in terms "
        f"of `{'`, `'.join(_symbol_names(p))}` (sympy symbols, defined below) and store them in `Q` as a 2x1 "
        "sympy Matrix, in the order of the generalised coordinates."
    )


def _vw_answers(p: Mapping) -> list[AnswerSpec]:
    n = 1 if p["system"] == "single-link" else 2
    return [
        AnswerSpec(
            "Q",
            "symbolic",
            _ref(p),
            points=2,
            options={"symbols": _symbol_names(p), "domain": [-1.5, 1.5]},
            describe=f"{n}x1 sympy Matrix of the given symbols",
        )
    ]


def _vw_steps(p: Mapping) -> list[str]:
    loads, q = _loads(p)
    work = " + ".join(f"{sp.latex(f)}\\,\\delta({sp.latex(v)})" for f, v in loads)
    Q = vw.generalised_inputs(loads, q)
    return [
        f"Virtual work of every load along the coordinate it acts on (eq. 9.1): $\\delta W = {work}$.",
        "Write each displacement in the generalised coordinates and expand $\\delta v = \\sum_j "
        "\\partial v/\\partial q_j\\,\\delta q_j$ (eq. 9.3).",
        f"Collect the coefficient of each $\\delta q_j$ (eq. 9.4): $Q = {sp.latex(Q)}$.",
    ]


def _vw_mistakes() -> list[Mistake]:
    return [
        Mistake(
            "transposed-input-matrix",
            "Q",
            lambda p, ref: _ref(p, transposed=True) if p["system"] == "two-link" else ref,
            "the motor torques enter through the transpose: Q_j = Σ_k T_mk ∂θ_mk/∂q_j (eq. 9.5), "
            "not Σ_k T_mk ∂q_j/∂θ_mk",
        ),
        Mistake(
            "wrong-force-component",
            "Q",
            lambda p, ref: _ref(p, swap_component=True) if p["force"] != "none" else ref,
            "the force does work only through the displacement along its own direction: differentiate that "
            "coordinate of its point of application",
        ),
        Mistake(
            "forgot-motor-torque",
            "Q",
            lambda p, ref: f"({ref}).subs({{'tau1': 0, 'T_m1': 0, 'T_m2': 0}})",
            "the motor torques are generalised inputs too: include their virtual work",
        ),
    ]


_VW_CHOICES = {
    "system": Param(str, "the mechanism", choices=_SYSTEMS),
    "coordinates": Param(
        str, "generalised coordinates: absolute link angles or relative joint angles", choices=("absolute", "relative")
    ),
    "actuators": Param(
        str,
        "where the motors act: on the joint angles, or on absolute angles from the floor",
        choices=("joint-motors", "base-motors"),
    ),
    "force": Param(str, "an applied force's direction", choices=("none", "x", "y")),
    "force_at": Param(str, "where the force acts on the single link", choices=("com", "tip")),
}

VIRTUAL_WORK = Exercise(
    id="virtual-work",
    chapter=9,
    title="Generalised inputs by virtual work",
    outcome="Convert motor torques and applied forces into generalised inputs by the principle of virtual work, "
    "for absolute or relative angles as coordinates (notes eqs. 9.1-9.5, Examples 9.1, 9.2).",
    parameters=_VW_CHOICES,
    draw=_vw_draw,
    question=_vw_question,
    answers=_vw_answers,
    textbook={
        # Example 9.1: τ1 on θ1 and F_y at the centre of mass: Q1 = τ1 + F_y a1 cos θ1
        "example-9.1": {
            "system": "single-link",
            "coordinates": "absolute",
            "actuators": "joint-motors",
            "force": "y",
            "force_at": "com",
        },
        # Example 9.2: absolute angles θ1, α2, joint motors: Q = [T_m1 - T_m2, T_m2] (eq. 9.5)
        "example-9.2": {
            "system": "two-link",
            "coordinates": "absolute",
            "actuators": "joint-motors",
            "force": "none",
            "force_at": "tip",
        },
    },
    givens=lambda p: {"symbols": Symbols(_symbol_names(p))},
    check=_vw_check,
    mistakes=_vw_mistakes(),
    hint="Write δW = Σ F_v δv for every load, express each v in the generalised coordinates, and collect the "
    "coefficient of each δq_j.",
    worked_solution=_vw_steps,
)


# ------------------------------------------------------------ gravity-compensation (numeric)

G_STANDARD = 9.81


def _arm(p: Mapping, *, absolute: bool = False) -> Robot:
    """The planar arm of the params as a `Robot`: point masses on the links, optional payload at the tip."""
    links = []
    n = len(p["lengths"])
    for i, (L, a, m) in enumerate(zip(p["lengths"], p["com_distances"], p["masses"])):
        com_x, mass = a - L, m
        if i == n - 1 and p["payload"] > 0:
            mass = m + p["payload"]
            com_x = m * (a - L) / mass  # the payload sits at the tip, x = 0 in the last frame
        links.append(
            {
                "joint": "revolute",
                "a": L,
                "alpha_deg": 0.0,
                "d": 0.0,
                "theta_deg": 0.0,
                "mass": mass,
                "com": [com_x, 0.0, 0.0],
            }
        )
    return Robot.from_dict({"name": "planar_arm", "gravity": [0.0, -G_STANDARD, 0.0], "links": links})


def _joint_angles(p: Mapping, unit_error: bool = False, absolute_error: bool = False) -> np.ndarray:
    q = np.array(p["angles_deg"], dtype=float)
    if absolute_error:
        # the given relative angles read as absolute ones (each link's angle from x)
        q = np.concatenate([q[:1], np.diff(q)])
    return q if unit_error else np.radians(q)


def _gc_reference(p: Mapping, **flags) -> np.ndarray:
    return vw.gravity_compensation(_arm(p), _joint_angles(p, **flags))


def _gc_check(p: Mapping) -> None:
    n = len(p["lengths"])
    for key in ("com_distances", "masses", "angles_deg"):
        if len(p[key]) != n:
            raise ValueError(f"param {key!r} must have {n} entries (one per link, as 'lengths'), got {len(p[key])}")
    for i, (a, L) in enumerate(zip(p["com_distances"], p["lengths"])):
        if not 0 < a <= L:
            raise ValueError(f"param 'com_distances' entry {i + 1} must be in (0, L{i + 1} = {L}], got {a}")


def _positive_list(what: str, maximum: float):
    def check(values: list) -> None:
        if not 1 <= len(values) <= 4:
            raise ValueError(f"expected 1 to 4 {what}, got {len(values)}")
        for x in values:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not 0 < x <= maximum:
                raise ValueError(f"each of the {what} must be a number in (0, {maximum}], got {x!r}")

    return check


def _angles_check(values: list) -> None:
    if not 1 <= len(values) <= 4:
        raise ValueError(f"expected 1 to 4 angles, got {len(values)}")
    for x in values:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or abs(x) > 360:
            raise ValueError(f"each angle must be a number of degrees in [-360, 360], got {x!r}")


def _gc_draw(rng: np.random.Generator) -> dict:
    n = int(rng.choice([2, 2, 3]))
    lengths = [round(float(rng.uniform(0.4, 1.2)), 1) for _ in range(n)]
    com = [round(float(L * rng.uniform(0.3, 0.7)), 2) for L in lengths]
    masses = [round(float(rng.uniform(1.0, 8.0)), 1) for _ in range(n)]
    while True:
        angles = [int(rng.integers(-170, 171)) for _ in range(n)]
        absolute = np.cumsum(angles)
        # no link exactly vertical or horizontal, where terms vanish and mistakes coincide
        if all(min(abs(a) % 90, 90 - abs(a) % 90) >= 8 for a in absolute) and all(abs(a) % 90 >= 8 for a in angles):
            break
    payload = round(float(rng.uniform(0.5, 3.0)), 1) if rng.random() < 0.5 else 0.0
    return {"lengths": lengths, "com_distances": com, "masses": masses, "angles_deg": angles, "payload": payload}


def _gc_question(p: Mapping) -> str:
    n = len(p["lengths"])
    rows = [
        "| link $i$ | length $L_i$ (m) | centre of mass from joint $i$, $a_i$ (m) | mass $m_i$ (kg) | "
        "joint angle $\\theta_i$ (°) |",
        "|---|---|---|---|---|",
    ]
    for i in range(n):
        rows.append(
            f"| {i + 1} | {p['lengths'][i]:g} | {p['com_distances'][i]:g} | {p['masses'][i]:g} | "
            f"{p['angles_deg'][i]:g} |"
        )
    payload = f" A payload of {p['payload']:g} kg hangs at the tip of link {n} (a point mass)." if p["payload"] else ""
    return (
        f"A planar arm of {n} revolute joints moves in a vertical plane ($y$ up, gravity $g = 9.81$ m/s² "
        "along $-y$). Each link's mass is concentrated at its centre of mass on the line of the link. "
        "$\\theta_1$ is measured from the horizontal $x$ axis and each further $\\theta_i$ relative to the "
        f"previous link (positive anticlockwise).{payload}\n\n" + "\n".join(rows) + "\n\n"
        "Using virtual work (eqs. 9.6-9.9), find the joint torques $Q = G(q)$ that hold the arm still, "
        f"and store them in `Q` as a numpy array of {n} entries in N m (joint 1 first)."
    )


def _gc_answers(p: Mapping) -> list[AnswerSpec]:
    Q = _gc_reference(p)
    scale = float(np.max(np.abs(Q)))
    return [
        AnswerSpec(
            "Q",
            "vector",
            Q,
            points=2,
            options={"rtol": 2e-3, "atol": max(1e-3 * scale, 1e-4)},
            describe=f"vector of {len(Q)} joint torques, N m",
        )
    ]


def _gc_steps(p: Mapping) -> list[str]:
    absolute = np.cumsum(p["angles_deg"])
    Q = _gc_reference(p)
    return [
        f"Absolute link angles from $x$: {', '.join(f'{a:g}°' for a in absolute)}.",
        "Heights of the masses: $y_i = \\sum_{k<i} L_k \\sin\\phi_k + a_i \\sin\\phi_i$ with $\\phi$ the absolute "
        "angles; the payload at the tip.",
        "Virtual work of gravity $\\delta W = -\\sum m_i g\\,\\delta y_i$ (eq. 9.7); $G_j = \\sum_i m_i g\\,"
        "\\partial y_i/\\partial \\theta_j$ (eq. 9.9).",
        f"Holding torques $Q = G$ (eq. 9.6): {json.dumps([round(float(x), 3) for x in Q])} N m.",
    ]


GRAVITY_COMPENSATION = Exercise(
    id="gravity-compensation",
    chapter=9,
    title="Gravity compensation of a planar arm",
    outcome="Find the joint torques that hold an arm still against gravity by virtual work (notes eqs. 9.6-9.9).",
    parameters={
        "lengths": Param(list, "link lengths L_i in m", validator=_positive_list("lengths", 10.0)),
        "com_distances": Param(
            list, "distance a_i of each centre of mass from its joint, m", validator=_positive_list("distances", 10.0)
        ),
        "masses": Param(list, "link masses m_i in kg", validator=_positive_list("masses", 1000.0)),
        "angles_deg": Param(
            list, "joint angles in degrees (theta_1 from x, the rest relative)", validator=_angles_check
        ),
        "payload": Param(float, "point mass at the tip in kg (0 for none)", minimum=0.0, maximum=1000.0),
    },
    draw=_gc_draw,
    question=_gc_question,
    answers=_gc_answers,
    givens=lambda p: {k: p[k] for k in ("lengths", "com_distances", "masses", "angles_deg", "payload")},
    check=_gc_check,
    mistakes=[
        Mistake(
            "gravity-sign",
            "Q",
            lambda p, ref: -np.asarray(ref),
            "the sign is wrong: that is the torque gravity exerts; the motors must supply its negative (eq. 9.6)",
        ),
        degrees_for_radians("Q", lambda p, ref: _gc_reference(p, unit_error=True), what="angles"),
        Mistake(
            "relative-as-absolute",
            "Q",
            lambda p, ref: _gc_reference(p, absolute_error=True),
            "the joint angles after the first are relative to the previous link: add them up for each "
            "link's angle from the horizontal",
        ),
    ],
    hint="Write each mass's height in the joint angles; G_j = Σ m_i g ∂y_i/∂θ_j and the holding torques are Q = G.",
    worked_solution=_gc_steps,
)


def shipped_derivations() -> dict:
    """The generalised inputs of every valid virtual-work variant and of its named mistakes, by key."""
    import itertools

    found = {}
    for values in itertools.product(*(choice.choices or () for choice in _VW_CHOICES.values())):
        p = dict(zip(_VW_CHOICES, values))
        try:
            _vw_check(p)
        except ValueError:
            continue
        key = json.dumps(p, sort_keys=True)
        flag_sets: list[dict[str, bool]] = [{}]
        flag_sets += [{"transposed": True}] if p["system"] == "two-link" else []
        flag_sets += [{"swap_component": True}] if p["force"] != "none" else []
        for flags in flag_sets:
            found[_inputs_key(p, **flags)] = functools.partial(_derive_inputs, key, **flags)
    return found
