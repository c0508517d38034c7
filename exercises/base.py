"""The generator declaration API: what an exercise module declares, and the variants it makes.

An exercise is one `Exercise` object at module level (see `rotations.py`, the worked
example to copy).  It declares, as plain functions of a params dict:

- ``draw(rng) -> params``: a well-conditioned random variant, JSON-able params;
- ``question(params) -> str``: Markdown with LaTeX;
- ``answers(params) -> list[AnswerSpec]``: one spec per variable the student defines,
  the reference computed by `robocourse.solutions`;
- optionally ``givens(params) -> dict`` (values put in a code cell for the student),
  ``mistakes`` (named common mistakes), ``hint``, ``worked_solution(params) -> [steps]``
  and, for IK answers, ``arm(params) -> Robot`` (drawn on feedback pages);

and as data: ``id`` (stable slug), ``chapter``, ``title``, ``outcome`` (the learning
outcome), ``parameters`` (name -> `Param`, used to check params given by hand) and
``textbook`` (reference such as ``"tutorial-2.1"`` -> the notes' params).

A `Variant` is an exercise with concrete params (from a seed, a textbook reference or
given params); it renders the question and builds the answer specs with the named
mistakes' wrong values attached, so `AnswerSpec.compare` needs nothing else.

Writing a generator (``robocourse author new SLUG --chapter N`` scaffolds all of this):

1. one module per topic in `exercises/`, one `Exercise` object per exercise;
2. params are JSON data (numbers, strings, lists; no numpy) and every key is declared
   in `parameters`, so `--params` input is checked and errors name the key;
3. `draw` uses only the `rng` it is given (same seed, same variant, on any machine) and
   avoids degenerate cases where a named mistake would equal the right answer;
4. references come from `robocourse.solutions`, never re-derived in the generator, and
   angles are in the unit the question states;
5. each `textbook` reference is the notes' own params; add a test that its answer is the
   printed one (at the notes' rounding), and list the refs in `catalogue.REGISTRY`;
6. name the mistakes students make; `validate` checks each is detected and named;
7. symbolic answers: kind ``"symbolic"``, reference a sympy string, options
   ``{"symbols": [...]}`` (points are drawn from the variant), and a `Symbols` given so
   the notebook defines them; DH tables: kind ``"dh"`` with options ``{"joints": [...]}``
   (the joint values compared at are drawn from the variant too);
8. chained parts: an answer computed from earlier answers declares them, with the
   function that recomputes its reference from them, so a student's wrong earlier part is
   carried forward (`robocourse.exercises.carry`)::

       AnswerSpec("p0", "vector", T @ p1, depends_on=("T",),
                  carried=lambda params, T: transform_point(T, params["point"]))

   The function gets the params and each earlier answer as the student gave it, decoded
   and checked by its kind (finite, the reference's shape: a 4x4 float array for a
   transform), and returns the dependent's reference in the same form as `reference`,
   computed with `robocourse.solutions`; it may raise (a singular or unreachable value
   carries nothing).  A dependency must come earlier in the list, and a symbolic answer
   that depends on another symbolic answer is evaluated at the same values of their
   common symbols (so the carried function can combine the two evaluations; it then takes
   the keyword ``options`` and returns `Reading` values at ``options["points"]``);
9. run ``robocourse validate SLUG``.

>>> from robocourse.exercises.rotations import ELEMENTARY_ROTATION as ex
>>> v = ex.variant(ref="tutorial-2.1")
>>> v.params
{'axis': 'z', 'angle': 40, 'unit': 'deg'}
>>> [a.name for a in v.answers()]
['R']
>>> v.answers()[0].compare(v.solution()["R"]).fraction
1.0
"""

from __future__ import annotations

import inspect
import keyword
import math
import string
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robocourse.errors import UserError

from . import kinds, seeding

__all__ = [
    "Param",
    "Mistake",
    "AnswerSpec",
    "Exercise",
    "Variant",
    "ParamsError",
    "Symbols",
    "jsonable",
    "Reading",
    "CarryBinding",
    "DependencyError",
    "check_dependencies",
    "part_label",
]


class ParamsError(UserError, ValueError):
    """Params that do not fit an exercise's declared parameters; the message names the key."""


@dataclass(frozen=True)
class Param:
    """One parameter of an exercise: its type (float, int, str, list), choices or bounds, and meaning."""

    type: type
    description: str = ""
    choices: tuple | None = None
    minimum: float | None = None
    maximum: float | None = None
    # Further checks of a structured value (a list of pairs, ...): raise ValueError saying what is wrong.
    validator: Callable[[Any], None] | None = None

    def check(self, name: str, value: Any) -> Any:
        expected = {float: "a number", int: "an integer", str: "a string", list: "a list", bool: "true or false"}.get(
            self.type, self.type.__name__
        )
        ok = isinstance(value, self.type) and not (isinstance(value, bool) and self.type is not bool)
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            ok = True
        if self.type is float and ok and not math.isfinite(value):
            ok = False
        if not ok:
            raise ParamsError(
                f"param {name!r} must be {expected}"
                + (f" ({self.description})" if self.description else "")
                + f", got {value!r}"
            )
        if self.choices is not None and value not in self.choices:
            raise ParamsError(f"param {name!r} must be one of {', '.join(map(repr, self.choices))}, got {value!r}")
        if (self.minimum is not None and value < self.minimum) or (self.maximum is not None and value > self.maximum):
            raise ParamsError(f"param {name!r} must be in [{self.minimum}, {self.maximum}], got {value!r}")
        if self.validator is not None:
            try:
                self.validator(value)
            except ValueError as exc:
                raise ParamsError(f"param {name!r}: {exc}") from None
        return value


class Symbols(tuple):
    """A given that declares sympy symbols: the notebook defines ``theta, alpha = sp.symbols("theta alpha")``.

    >>> Symbols(["theta", "alpha"])
    Symbols(('theta', 'alpha'))
    """

    def __repr__(self) -> str:
        return f"Symbols({tuple(self)!r})"


@dataclass(frozen=True)
class Mistake:
    """A named common mistake: `wrong(params, reference)` gives the value a student who makes it answers.

    Used for feedback (an answer equal to the wrong value is told the mistake's `feedback`)
    and by `validate` (the wrong value must not score full marks).  `credit` is the
    fraction awarded when it is detected (0 by default).
    """

    name: str
    answer: str
    wrong: Callable[[Mapping, Any], Any]
    feedback: str
    credit: float = 0.0


def degrees_for_radians(answer: str, wrong: Callable[[Mapping, Any], Any], *, what: str = "joint angles") -> Mistake:
    """The mistake every exercise with angles shares: degrees given to functions that take radians.

    `wrong(params, reference)` is the answer computed that way; `what` names the angles in the
    feedback sentence, the same sentence wherever the mistake is made.
    """
    return Mistake(
        "degrees-for-radians",
        answer,
        wrong,
        f"degrees were used for the {what}: numpy's trigonometric functions take radians (np.radians converts)",
    )


def jsonable(value: Any) -> Any:
    """`value` with numpy arrays and scalars turned into lists and Python numbers.

    >>> jsonable({"R": np.eye(2), "n": np.int64(3)})
    {'R': [[1.0, 0.0], [0.0, 1.0]], 'n': 3}
    """
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and value == 0.0:
        return 0.0  # no -0.0: it prints oddly in notebooks and differs byte-wise
    return value


class DependencyError(ValueError):
    """A chained answer declared wrongly (unknown or later answer, a cycle, a carried function of the wrong form)."""


def part_label(index: int) -> str:
    """The letter of the answer at `index` (0-based) in its exercise, as feedback names it: (a), (b), ...

    >>> part_label(0), part_label(2), part_label(27)
    ('a', 'c', '28')
    """
    return string.ascii_lowercase[index] if 0 <= index < 26 else str(index + 1)


@dataclass(frozen=True)
class Reading:
    """A reference recomputed by a carried function, to be compared as `kind` with `options`.

    Carried functions return the dependent's reference in its own form; one whose answer
    cannot be written in that form from the student's values (a symbolic answer, known
    from the student only by its values at points) returns the values, and how to compare
    them, as a `Reading`.
    """

    reference: Any
    kind: str
    options: Mapping = field(default_factory=dict)


@dataclass(frozen=True)
class CarryBinding:
    """What `Variant.answers` attaches to each spec for carrying errors forward.

    `params` are the variant's, `group` is one object per built answer list (so answers
    of two exercises with the same names never mix), `labels` the part letter of each
    answer name.
    """

    params: Mapping
    group: object
    labels: Mapping[str, str]


def _carried_signature(name: str, function: Callable, depends_on: tuple[str, ...]) -> None:
    """Raise DependencyError unless `function` takes (params, *depends_on) in that order."""
    if not callable(function):
        raise DependencyError(
            f"answer {name!r}: carried must be a function (params, "
            f"{', '.join(depends_on)}) -> reference, got {type(function).__name__}"
        )
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):  # a builtin without a signature: trust it
        return
    try:
        signature.bind(
            *([None] * (1 + len(depends_on))), **({"options": None} if "options" in signature.parameters else {})
        )
    except TypeError:
        raise DependencyError(
            f"answer {name!r}: its carried function must take (params, {', '.join(depends_on)}), "
            f"one argument per answer it depends on; it takes {signature}"
        ) from None
    positional = [
        p.name for p in signature.parameters.values() if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
    ][1 : 1 + len(depends_on)]
    if len(positional) == len(depends_on) and set(positional) == set(depends_on) and positional != list(depends_on):
        raise DependencyError(
            f"answer {name!r}: its carried function takes the earlier answers in the order "
            f"({', '.join(positional)}) but depends_on lists ({', '.join(depends_on)})"
        )


def carried_takes_options(function: Callable) -> bool:
    """True when a carried function asks for the dependent answer's options (a keyword ``options``)."""
    try:
        return "options" in inspect.signature(function).parameters
    except (TypeError, ValueError):
        return False


@dataclass(frozen=True)
class AnswerSpec:
    """One answer: the variable `name` the student defines, its kind, points and reference.

    `reference` is JSON-able (arrays as nested lists, symbolic answers as sympy strings,
    angles in the question's unit); `options` tune the kind (tolerances, unit, order, ...);
    `describe` is the expected type/shape/unit shown in the answer cell; `encoding` is what
    the kernel must send (filled in from the kind when not given); `wrong_answers` are the
    named mistakes' (name, value, feedback, credit), attached by `Variant.answers`.

    `depends_on` names earlier answers of the same exercise this one is computed from, and
    `carried(params, *earlier)` recomputes the reference from them (module docstring, step
    8); `binding` is attached by `Variant.answers`.
    """

    name: str
    kind: str
    reference: Any
    points: float = 1.0
    options: Mapping = field(default_factory=dict)
    describe: str = ""
    encoding: Mapping | None = None
    wrong_answers: tuple = ()
    depends_on: tuple = ()
    carried: Callable | None = field(default=None, compare=False, repr=False)
    binding: CarryBinding | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if not self.name.isidentifier() or keyword.iskeyword(self.name):
            raise ValueError(f"answer name {self.name!r} is not a valid Python identifier")
        kind = kinds.get_kind(self.kind)
        if not (isinstance(self.points, (int, float)) and self.points >= 0):
            raise ValueError(f"answer {self.name!r}: points must be a number >= 0, got {self.points!r}")
        object.__setattr__(self, "reference", jsonable(self.reference))
        object.__setattr__(self, "options", jsonable(dict(self.options)))
        try:
            kind.check_options(self.options)
        except ValueError as error:
            raise ValueError(f"answer {self.name!r}: {error}") from None
        if not self.describe:
            object.__setattr__(self, "describe", kind.describe)
        if self.encoding is None:
            object.__setattr__(self, "encoding", kind.encoding(self.options))
        self._check_dependencies()

    def _check_dependencies(self) -> None:
        depends_on = (self.depends_on,) if isinstance(self.depends_on, str) else tuple(self.depends_on)
        object.__setattr__(self, "depends_on", depends_on)
        for dependency in depends_on:
            if not isinstance(dependency, str) or not dependency.isidentifier():
                raise DependencyError(f"answer {self.name!r}: depends_on must name answers, got {dependency!r}")
            if dependency == self.name:
                raise DependencyError(f"answer {self.name!r} cannot depend on itself")
        if len(set(depends_on)) != len(depends_on):
            raise DependencyError(f"answer {self.name!r}: depends_on names an answer twice: {list(depends_on)}")
        if depends_on and self.carried is None:
            raise DependencyError(
                f"answer {self.name!r} depends on {', '.join(depends_on)} but has no carried "
                "function to recompute its reference from them"
            )
        if self.carried is not None:
            if not depends_on:
                raise DependencyError(
                    f"answer {self.name!r} has a carried function but depends on no answer (give depends_on)"
                )
            _carried_signature(self.name, self.carried, depends_on)

    def compare(self, student: Any, *, reveal: bool = False) -> kinds.Result:
        """Score a student's JSON value (untrusted); never raises.  `reveal` appends the reference to feedback."""
        return kinds.compare(self.kind, student, self.reference, self.options, self.wrong_answers, reveal=reveal)

    def to_dict(self) -> dict:
        out = {
            "name": self.name,
            "kind": self.kind,
            "points": self.points,
            "reference": self.reference,
            "options": self.options,
            "describe": self.describe,
            "encoding": jsonable(self.encoding),
            "wrong_answers": [list(w) for w in self.wrong_answers],
        }
        if self.depends_on:
            out["depends_on"] = list(self.depends_on)
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> AnswerSpec:
        """The spec of `to_dict`'s data; a carried function is code, not data, so the result carries nothing."""
        return cls(
            name=data["name"],
            kind=data["kind"],
            reference=data["reference"],
            points=data.get("points", 1.0),
            options=data.get("options", {}),
            describe=data.get("describe", ""),
            encoding=data.get("encoding"),
            wrong_answers=tuple(tuple(w) for w in data.get("wrong_answers", ())),
        )


def check_dependencies(specs: Sequence[AnswerSpec]) -> None:
    """Raise DependencyError unless every answer depends only on earlier answers of the list (so no cycle).

    >>> f = lambda params, a: a
    >>> b = AnswerSpec("b", "scalar", 1.0, depends_on=("a",), carried=f)
    >>> check_dependencies([b, AnswerSpec("a", "scalar", 1.0)])
    Traceback (most recent call last):
    ...
    robocourse.exercises.base.DependencyError: answer 'b' depends on 'a', which comes after it; an answer can only
    depend on earlier answers (order: b, a)
    """
    position = {spec.name: i for i, spec in enumerate(specs)}
    names = ", ".join(position)
    for spec in specs:
        for dependency in spec.depends_on:
            if dependency not in position:
                raise DependencyError(
                    f"answer {spec.name!r} depends on {dependency!r}, which is not an answer of this "
                    f"exercise (answers: {names})"
                )
    graph = {spec.name: spec.depends_on for spec in specs}
    state: dict[str, int] = {}

    def visit(name: str, path: list[str]) -> None:
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            cycle = path[path.index(name) :] + [name]
            raise DependencyError("answers depend on each other in a cycle: " + " -> ".join(cycle))
        state[name] = 1
        for dependency in graph[name]:
            visit(dependency, path + [name])
        state[name] = 2

    for name in graph:
        visit(name, [])
    for spec in specs:
        for dependency in spec.depends_on:
            if position[dependency] > position[spec.name]:
                raise DependencyError(
                    f"answer {spec.name!r} depends on {dependency!r}, which comes after it; an answer "
                    f"can only depend on earlier answers (order: {names})"
                )


@dataclass(frozen=True)
class Exercise:
    """A generator: declared data plus the functions of params described in the module docstring."""

    id: str
    chapter: int
    title: str
    outcome: str
    parameters: Mapping[str, Param]
    draw: Callable[[np.random.Generator], dict]
    question: Callable[[Mapping], str]
    answers: Callable[[Mapping], list]
    textbook: Mapping[str, Mapping] = field(default_factory=dict)
    givens: Callable[[Mapping], Mapping] | None = None
    mistakes: Sequence[Mistake] = ()
    hint: str = ""
    worked_solution: Callable[[Mapping], list] | None = None
    # Checks across keys (q has as many entries as the robot has joints, ...), run after the
    # per-key checks: raise ValueError whose message names the key ("param 'q' ...").
    check: Callable[[Mapping], None] | None = None
    # The robot (a `solutions.robot.Robot`) whose joint values an IK answer gives, so a
    # feedback page can draw the arm at the student's and the expected joint values.
    arm: Callable[[Mapping], Any] | None = None

    def check_params(self, params: Any) -> dict:
        """Params checked against `parameters`: every key known and present, each of its type."""
        if not isinstance(params, Mapping):
            raise ParamsError(f"params of {self.id} must be a JSON object, got {type(params).__name__}")
        unknown = sorted(set(params) - set(self.parameters))
        if unknown:
            raise ParamsError(f"unknown param {unknown[0]!r} for {self.id}; expected {', '.join(self.parameters)}")
        missing = [k for k in self.parameters if k not in params]
        if missing:
            p = self.parameters[missing[0]]
            raise ParamsError(f"missing param {missing[0]!r} for {self.id} ({p.description or p.type.__name__})")
        checked = {k: self.parameters[k].check(k, params[k]) for k in self.parameters}
        if self.check is not None:
            try:
                self.check(checked)
            except ParamsError:
                raise
            except ValueError as exc:
                raise ParamsError(str(exc)) from None
        return checked

    def variant(self, seed: int | None = None, *, params: Mapping | None = None, ref: str | None = None) -> Variant:
        """The variant of `seed`, of textbook reference `ref`, or of explicit `params` (exactly one)."""
        if sum(x is not None for x in (seed, params, ref)) != 1:
            raise ValueError("give exactly one of seed, params or ref")
        if ref is not None:
            if ref not in self.textbook:
                raise ValueError(
                    f"{self.id} has no textbook variant {ref!r}; it has {', '.join(self.textbook) or 'none'}"
                )
            return Variant(self, self.check_params(jsonable(dict(self.textbook[ref]))), ref=ref)
        if params is not None:
            return Variant(self, self.check_params(jsonable(dict(params))))
        seed = seeding.check_seed(seed)
        drawn = jsonable(self.draw(seeding.rng(seed)))
        return Variant(self, self.check_params(drawn), seed=seed)


@dataclass(frozen=True)
class Variant:
    """An exercise with concrete params, and where they came from (seed or textbook ref)."""

    exercise: Exercise
    params: dict
    seed: int | None = None
    ref: str | None = None

    def identity(self) -> dict:
        """What names this variant in notebook metadata and signatures."""
        out: dict = {"exercise": self.exercise.id}
        if self.seed is not None:
            out["seed"] = self.seed
        elif self.ref is not None:
            out["ref"] = self.ref
        else:
            out["params"] = self.params
        return out

    def question(self) -> str:
        return self.exercise.question(self.params)

    def givens(self) -> dict:
        return dict(self.exercise.givens(self.params)) if self.exercise.givens else {}

    def _answer_rng(self, name: str):
        """The stream `rng(*labels)` a kind draws an answer's fixed options from (`Kind.bind`)."""
        return lambda *labels: seeding.sub_rng(self.exercise.id, self.params, name, *labels)

    def answers(self, *, mistakes: bool = True) -> list[AnswerSpec]:
        """The answer specs, with each named mistake's wrong value attached and symbolic points drawn.

        Each spec is bound (`CarryBinding`) to this variant's params and to this one list,
        for carrying a wrong earlier answer forward; a wrong declaration raises DependencyError.
        Without `mistakes` no wrong value is computed (a notebook's cells do not show them, and
        a symbolic one is compared with the reference by sympy): `wrong_answers` stay empty.
        """
        import dataclasses

        specs = []
        drawn: dict = {}  # what the kinds drew for earlier answers (`Kind.bind`)
        for spec in self.exercise.answers(self.params):
            kind = kinds.get_kind(spec.kind)
            options = kind.bind(spec.options, self._answer_rng(spec.name), drawn, spec.name, spec.depends_on)
            if options is not None:
                spec = dataclasses.replace(spec, options=options, encoding=None)
            wrong = []
            for m in self.exercise.mistakes if mistakes else ():
                if m.answer != spec.name:
                    continue
                value = jsonable(m.wrong(self.params, spec.reference))
                # A mistake that happens to give the right answer for these params is no mistake here.
                submitted = kinds.as_submitted(spec.kind, value, spec.options)
                if not kinds.compare(spec.kind, submitted, spec.reference, spec.options).correct:
                    wrong.append((m.name, value, m.feedback, m.credit))
            specs.append(dataclasses.replace(spec, wrong_answers=tuple(wrong)))
        check_dependencies(specs)
        binding = CarryBinding(self.params, object(), {s.name: part_label(i) for i, s in enumerate(specs)})
        return [dataclasses.replace(s, binding=binding) for s in specs]

    def solution(self) -> dict:
        """The reference answers by name (JSON-able)."""
        return {spec.name: spec.reference for spec in self.exercise.answers(self.params)}

    def worked_solution(self) -> list[str]:
        return list(self.exercise.worked_solution(self.params)) if self.exercise.worked_solution else []
