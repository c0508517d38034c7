"""Symbolic results derived once and shipped with the package: what the symbolic generators need.

Deriving the equations of motion of chapter 11 by Lagrange's equations, or a symbolic
Jacobian with trigonometric simplification (chapter 3), takes sympy seconds of CPU; every
`solve`, `new-exercise`, `assign` and grading of such an exercise needs one.  A derivation
depends on the structure only (which arm, which link), never on a variant's numbers, which
are substituted afterwards.  So each is done once, by `python -m robocourse.exercises.derived_models`,
and stored in `derived_models.json` beside this file as sympy `srepr` strings, under a key
such as ``eom/two-link`` or ``jacobian/elbow/3``.  `get(key, derive)` reads one back in
milliseconds; where the file does not hold the key it calls `derive()` (the same answer,
only slower).

Each record also holds the result as sympy prints it (``sympy.sstr``; for equations of
motion, each field's).  `printed(key, derive)` returns that text without importing sympy
(0.3 CPU-s on its own), for a `solve` or `new-exercise` whose answer key or question only
shows the derivation; where the file lacks it, the result is derived and printed now.

Each equations-of-motion record also holds its numeric form: the matrices printed as
plain Python source in `math` only, with a fixed order of arguments
(`robocourse.solutions.lagrange.numeric_source`).  `numeric(key, derive)` compiles it into
a `robocourse.solutions.numeric_eom.NumericEOM` without importing sympy, for the exercises
that evaluate or simulate the equations (`numeric_equations_of_motion(system)`); where the
record lacks it, the equations are derived (or read) and printed now, with sympy.  The
source is this package's own file, written by the build step below, never anyone's input.

The keys and their derivations are listed by `derivations()` (this module's equations of
motion, `robocourse.exercises.jacobians.shipped_derivations()`, the coordinate determinants
of `robocourse.exercises.lagrange.shipped_derivations()`, the products of two elementary
rotations of `robocourse.exercises.rotations.shipped_derivations()` and the generalised inputs
of `robocourse.exercises.virtual_work.shipped_derivations()`).  Where a variant puts numbers
into a printed result, `robocourse.exercises.sympy_text` does it without sympy.  A test (slow) derives
every one afresh and checks the shipped result equals it at random values of its symbols,
so the file can never drift from `robocourse.solutions`.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from robocourse.solutions.numeric_eom import NumericEOM

__all__ = [
    "SYSTEMS",
    "derivations",
    "equations_of_motion",
    "numeric_equations_of_motion",
    "derive",
    "get",
    "numeric",
    "printed",
    "printed_equations_of_motion",
    "shipped",
    "write_shipped",
]

_FILE = Path(__file__).with_name("derived_models.json")
_FORMAT = 2


def _derivations() -> dict[str, Callable]:
    from robocourse.solutions import lagrange as lg

    return {"single-link": lg.single_link_eom, "height": lg.single_link_height_eom, "two-link": lg.two_link_eom}


SYSTEMS = ("single-link", "height", "two-link")


def derive(system: str):
    """The equations of motion of `system`, derived now by `robocourse.solutions.lagrange`."""
    try:
        return _derivations()[system]()
    except KeyError:
        raise ValueError(f"unknown system {system!r}; known: {', '.join(SYSTEMS)}") from None


# module-level callables (not lambdas), so that a key's derivation is the same object in every call
_DERIVE_EOM = {system: functools.partial(derive, system) for system in SYSTEMS}


def _encode(value) -> dict:
    import sympy as sp

    from robocourse.solutions.lagrange import EquationsOfMotion, numeric_source

    if isinstance(value, EquationsOfMotion):
        return {
            "numeric": numeric_source(value),
            "eom": {
                f.name: getattr(value, f.name)
                if isinstance(getattr(value, f.name), str)
                else sp.srepr(getattr(value, f.name))
                for f in fields(value)
            },
            "eom_str": _print(value),
        }
    return {"expr": sp.srepr(value), "str": _print(value)}


def _print(value) -> str | dict[str, str]:
    """`value` as sympy prints it; equations of motion field by field (their name and notes as they are)."""
    import sympy as sp

    from robocourse.solutions.lagrange import EquationsOfMotion

    if isinstance(value, EquationsOfMotion):
        return {
            f.name: getattr(value, f.name)
            if isinstance(getattr(value, f.name), str)
            else sp.sstr(getattr(value, f.name))
            for f in fields(value)
        }
    return sp.sstr(value)


@functools.lru_cache(maxsize=1)
def _namespace() -> dict:
    import sympy

    return dict(vars(sympy))


def _decode(data: dict):
    namespace = _namespace()
    # the file is ours, written by write_shipped from sympy's own srepr
    if "expr" in data:
        return eval(data["expr"], namespace)
    from robocourse.solutions.lagrange import EquationsOfMotion

    values = {}
    for f in fields(EquationsOfMotion):
        text = data["eom"][f.name]
        values[f.name] = text if f.name in ("name", "notes") else eval(text, namespace)
    return EquationsOfMotion(**values)


@functools.lru_cache(maxsize=1)
def _shipped_data() -> dict:
    try:
        data = json.loads(_FILE.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data.get("models", {}) if data.get("format") == _FORMAT else {}


def shipped(key: str):
    """The shipped result under `key`, or None where the file does not hold it."""
    data = _shipped_data().get(key)
    return None if data is None else _decode(data)


_CACHE: dict[str, object] = {}


def printed(key: str, derive: Callable) -> str | dict[str, str]:
    """The result under `key` as sympy prints it (a dict of fields for equations of motion):
    read from the file without importing sympy where it holds the text, else derived and printed."""
    data = _shipped_data().get(key)
    text = None if data is None else data.get("str", data.get("eom_str"))
    return text if text is not None else _print(get(key, derive))


_NUMERIC_CACHE: dict[str, NumericEOM] = {}


def numeric(key: str, derive: Callable) -> NumericEOM:
    """The equations of motion under `key` compiled to plain Python functions (a `NumericEOM`):
    from the record's shipped source without importing sympy, else printed now from `get(key, derive)`."""
    if key not in _NUMERIC_CACHE:
        from robocourse.solutions.numeric_eom import NumericEOM

        data = _shipped_data().get(key)
        record = None if data is None else data.get("numeric")
        if record is None:
            from robocourse.solutions.lagrange import numeric_source

            record = numeric_source(get(key, derive))
        _NUMERIC_CACHE[key] = NumericEOM.from_record(record)
    return _NUMERIC_CACHE[key]


def get(key: str, derive: Callable):
    """The result under `key`: shipped if the file holds it, else `derive()`; kept for the process."""
    if key not in _CACHE:
        found = shipped(key)
        _CACHE[key] = derive() if found is None else found
    return _CACHE[key]


def equations_of_motion(system: str):
    """The equations of motion of `system` (one of `SYSTEMS`): shipped if present, else derived.

    >>> equations_of_motion("single-link").M
    Matrix([[I1 + a1**2*m1]])
    """
    if system not in SYSTEMS:
        raise ValueError(f"unknown system {system!r}; known: {', '.join(SYSTEMS)}")
    return get(f"eom/{system}", _DERIVE_EOM[system])


def numeric_equations_of_motion(system: str) -> NumericEOM:
    """The equations of motion of `system` as compiled numeric functions, without sympy where shipped.

    >>> eom = numeric_equations_of_motion("single-link")
    >>> eom.parameters, eom.terms({"m1": 1.0, "a1": 0.5, "I1": 0.01, "c1": 0.5, "g": 9.81}).M([0.0])
    (('I1', 'a1', 'c1', 'g', 'm1'), array([[0.26]]))
    """
    if system not in SYSTEMS:
        raise ValueError(f"unknown system {system!r}; known: {', '.join(SYSTEMS)}")
    return numeric(f"eom/{system}", _DERIVE_EOM[system])


def printed_equations_of_motion(system: str) -> dict[str, str]:
    """The equations of motion of `system` as sympy prints them, field by field (``M``, ``C``, ``G``,
    ``Q``, ``K``, ``P``, ``q``, ``qd``, ``qdd``, ``inputs``, ``name``, ``notes``): read without sympy
    where the file holds them, else derived and printed.

    >>> printed_equations_of_motion("single-link")["M"]
    'Matrix([[I1 + a1**2*m1]])'
    """
    if system not in SYSTEMS:
        raise ValueError(f"unknown system {system!r}; known: {', '.join(SYSTEMS)}")
    text = printed(f"eom/{system}", _DERIVE_EOM[system])
    assert isinstance(text, dict), "an equations-of-motion record prints field by field"
    return text


def derivations() -> dict[str, Callable]:
    """Every shipped key and the function that derives it."""
    from . import jacobians, lagrange, rotations, virtual_work

    return {
        **{f"eom/{system}": _DERIVE_EOM[system] for system in SYSTEMS},
        **jacobians.shipped_derivations(),
        **lagrange.shipped_derivations(),
        **rotations.shipped_derivations(),
        **virtual_work.shipped_derivations(),
    }


def write_shipped(path: str | Path = _FILE) -> Path:
    """Derive every result and write them to `path` (the build step; run after changing a derivation)."""
    import sympy

    models = {key: _encode(derive_one()) for key, derive_one in sorted(derivations().items())}
    payload = {"format": _FORMAT, "sympy": sympy.__version__, "models": models}
    path = Path(path)
    path.write_text(json.dumps(payload, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


if __name__ == "__main__":
    print(f"wrote {write_shipped()}")
