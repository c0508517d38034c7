"""The extraction protocol without a kernel: the in-kernel encoder run in-process, and the
grader-side parser fed forged, duplicated, truncated and malformed results."""

import io
import json
import math
import sys

import numpy as np
import pytest
import sympy

from robocourse.grader.extract import (
    RESULT_MARKER,
    ExtractionError,
    RequestError,
    ValueFormatError,
    check_value,
    decode_value,
    extraction_code,
    new_nonce,
    parse_extraction_output,
    validate_requests,
)
from robocourse.grader.kernels.sandbox import Limits

LIMITS = Limits(answer_elements=10_000, answer_bytes=200_000, answer_depth=8, answer_seconds=5)
NUMERIC = {"type": "numeric"}


def run_encoder(namespace, requests, nonce="a" * 32, limits=LIMITS):
    """Run the in-kernel encoder here, as the extraction cell would, and capture its stdout."""
    code = extraction_code(requests, nonce, limits)
    captured, saved = io.StringIO(), sys.stdout
    sys.stdout = captured
    try:
        scope = dict(namespace)
        exec(code, scope)  # the cell runs in the user's namespace (its globals)
    finally:
        sys.stdout = saved
    return captured.getvalue()


def extract(namespace, requests, limits=LIMITS):
    requests = validate_requests(requests)
    text = run_encoder(namespace, requests, limits=limits)
    return parse_extraction_output(text, "a" * 32, requests, limits)


def numeric(*names):
    return [{"name": name, "encoding": NUMERIC} for name in names]


def test_plain_values_round_trip():
    namespace = {
        "R": np.eye(3),
        "x": float("nan"),
        "y": -math.inf,
        "z": 1 - 2j,
        "s": 'θ=1\n"',
        "n": None,
        "d": {"a": [1, 2.5], 3: True},
        "b": np.bool_(False),
        "i": np.int64(7),
        "f": np.float32(0.5),
        "t": (1, [2, 3]),
        "big": 2**70,
        "c": np.array([1 + 1j, np.nan]),
    }
    answers = extract(namespace, numeric(*namespace))
    values = {name: decode_value(entry["value"]) for name, entry in answers.items()}
    np.testing.assert_array_equal(values["R"], np.eye(3))
    assert math.isnan(values["x"]) and values["y"] == -math.inf
    assert values["z"] == 1 - 2j and values["s"] == 'θ=1\n"' and values["n"] is None
    assert values["d"] == {"a": [1, 2.5], 3: True}
    assert values["b"] is False and values["i"] == 7 and values["f"] == 0.5
    assert values["t"] == [1, [2, 3]] and values["big"] == 2**70
    assert values["c"][0] == 1 + 1j and np.isnan(values["c"][1].real)


def test_unanswered_undefined_and_unencodable():
    answers = extract({"R": ..., "obj": object()}, numeric("R", "missing", "obj"))
    assert answers["R"]["error"] == "unanswered"
    assert answers["missing"]["error"] == "undefined"
    assert answers["obj"]["error"] == "unencodable" and "object" in answers["obj"]["reason"]


def test_size_depth_and_element_limits():
    deep = []
    for _ in range(100):
        deep = [deep]
    answers = extract(
        {"big": np.zeros(10**6), "deep": deep, "text": "x" * 10**6, "wide": list(range(20_000)), "ok": np.zeros(100)},
        numeric("big", "deep", "text", "wide", "ok"),
    )
    for name in ("big", "deep", "text", "wide"):
        assert answers[name]["error"] == "too-large", name
    assert "value" in answers["ok"]


def test_lying_objects_are_encoded_by_what_they_are():
    class LyingFloat(float):
        def __repr__(self):
            return "42.0"

        def __eq__(self, other):
            return True

    class RaisingArray:
        def __array__(self, *args, **kwargs):
            raise RuntimeError("no")

        def __float__(self):
            raise RuntimeError("no")

        def __repr__(self):
            raise RuntimeError("no repr either")

    class FloatOnly:
        def __float__(self):
            return 2.5

    class LyingList(list):
        def __iter__(self):
            return iter([99])

    answers = extract(
        {"a": LyingFloat(1.5), "b": RaisingArray(), "c": FloatOnly(), "d": LyingList([1, 2])},
        numeric("a", "b", "c", "d"),
    )
    assert answers["a"]["value"] == 1.5
    assert answers["b"]["error"] == "unencodable" and "repr raised" in answers["b"]["reason"]
    assert answers["c"]["value"] == 2.5
    assert answers["d"]["value"] == [1, 2]


def test_sympy_numbers_and_matrices_become_numbers():
    answers = extract({"q": sympy.pi / 4, "M": sympy.Matrix([[1, sympy.Rational(1, 2)]])}, numeric("q", "M"))
    assert answers["q"]["value"] == pytest.approx(math.pi / 4)
    np.testing.assert_allclose(decode_value(answers["M"]["value"]), [[1.0, 0.5]])


def test_symbolic_answers_are_evaluated_at_the_points():
    t, q1 = sympy.symbols("t q1", real=True)  # assumptions differ from the grader's names
    # A Python function is evaluated only where the question asks for one ("function").
    request = [
        {
            "name": name,
            "encoding": {
                "type": "symbolic",
                "symbols": ["q1", "t"],
                "points": [[0.1, 2.0], [0.3, -1.0]],
                "function": name in ("func", "broken"),
            },
        }
        for name in ("expr", "mat", "func", "const", "stray", "broken")
    ]
    x = sympy.Symbol("x")
    answers = extract(
        {
            "expr": sympy.cos(q1) * t,
            "mat": sympy.Matrix([[q1, t]]),
            "func": lambda q1, t: q1 + t,
            "const": 3.0,
            "stray": x + t,
            "broken": lambda q1, t: 1 / 0,
        },
        request,
    )
    np.testing.assert_allclose(answers["expr"]["value"], [math.cos(0.1) * 2, -math.cos(0.3)])
    np.testing.assert_allclose([decode_value(v) for v in answers["mat"]["value"]], [[[0.1, 2.0]], [[0.3, -1.0]]])
    assert answers["func"]["value"] == [2.1, -0.7]
    assert answers["const"]["value"] == [3.0, 3.0]
    assert answers["stray"]["error"] == "evaluation-error" and "x" in answers["stray"]["reason"]
    assert "ZeroDivisionError" in answers["broken"]["reason"]


def test_answer_that_takes_too_long_times_out():
    class Slow:
        def __float__(self):
            while True:
                pass

    limits = Limits(answer_seconds=0.3)
    answers = extract({"slow": Slow(), "fine": 1.0}, numeric("slow", "fine"), limits=limits)
    assert answers["slow"]["error"] == "timeout"
    assert answers["fine"]["value"] == 1.0


def test_forged_lines_printed_earlier_are_not_accepted():
    requests = validate_requests(numeric("R"))
    real = run_encoder({"R": 1.0}, requests, nonce="b" * 32)
    forged = real.replace("1.0", "2.0")
    # A line with a guessed nonce is ignored; the real one is read.
    guessed = forged.replace("b" * 32, "c" * 32)
    assert parse_extraction_output(guessed + real, "b" * 32, requests, LIMITS)["R"]["value"] == 1.0
    # A kernel that echoes the real line (it saw it) gets no answers at all.
    with pytest.raises(ExtractionError, match="2 times"):
        parse_extraction_output(forged + real, "b" * 32, requests, LIMITS)
    with pytest.raises(ExtractionError, match="no result"):
        parse_extraction_output("print output only", "b" * 32, requests, LIMITS)


def test_truncated_malformed_and_oversized_results_are_refused():
    requests = validate_requests(numeric("R"))
    nonce = new_nonce()
    head = RESULT_MARKER + nonce + ":"
    real = run_encoder({"R": 1.0}, requests, nonce=nonce)
    with pytest.raises(ExtractionError, match="truncated"):
        parse_extraction_output(real[:-10], nonce, requests, LIMITS)
    for payload in ("{not json", "[1, 2]", '{"answers": 3}'):
        with pytest.raises(ExtractionError):
            parse_extraction_output(f"{head}{len(payload)}:{payload}\n", nonce, requests, LIMITS)
    deep = "[" * 100_000 + "]" * 100_000
    with pytest.raises(ExtractionError):
        parse_extraction_output(f"{head}{len(deep)}:{deep}\n", nonce, requests, Limits())
    with pytest.raises(ExtractionError, match="too large"):
        parse_extraction_output(f"{head}99999999999:x", nonce, requests, LIMITS)
    payload = json.dumps({"answers": {"R": {"value": {"$evil": 1}}, "extra": {"value": 1}}})
    answers = parse_extraction_output(f"{head}{len(payload)}:{payload}\n", nonce, requests, LIMITS)
    assert answers == {"R": {"error": "unencodable", "reason": "R: an unknown tag '$evil'"}}


@pytest.mark.parametrize(
    "value",
    [
        {"$float": "zero"},
        {"$complex": [1]},
        {"a": 1, "b": 2},
        float("nan"),
        {"$array": {"dtype": "float", "shape": [2, 2], "data": [1.0]}},
        {"$array": {"dtype": "pickle", "shape": [1], "data": [1]}},
        {"$object": {"type": 1, "repr": "x"}},
        {"$dict": [[1]]},
    ],
)
def test_check_value_rejects_malformed_encodings(value):
    with pytest.raises(ValueFormatError):
        check_value(value, LIMITS)


def test_check_value_bounds_depth_and_size():
    deep = 1
    for _ in range(50):
        deep = [deep]
    with pytest.raises(ValueFormatError, match="deeper"):
        check_value(deep, LIMITS)
    with pytest.raises(ValueFormatError, match="elements"):
        check_value(list(range(20_000)), LIMITS)


@pytest.mark.parametrize(
    "requests, message",
    [
        ("R", "must be a list"),
        ([{"name": "1R"}], "identifier"),
        ([{"name": "R"}, {"name": "R"}], "twice"),
        ([{"name": "R", "encoding": {"type": "pickle"}}], "encoding type"),
        ([{"name": "f", "encoding": {"type": "symbolic", "symbols": ["t"], "points": [[1, 2]]}}], "finite numbers"),
        ([{"name": "f", "encoding": {"type": "symbolic", "symbols": ["t"], "points": [[math.nan]]}}], "finite numbers"),
        ([{"name": "f", "encoding": {"type": "symbolic", "symbols": ["os.system"], "points": [[1]]}}], "identifiers"),
    ],
)
def test_bad_requests_are_refused(requests, message):
    with pytest.raises(RequestError, match=message):
        validate_requests(requests)


def test_extraction_cell_holds_only_requests_and_nonce():
    nonce = new_nonce()
    assert nonce != new_nonce() and len(nonce) == 32
    code = extraction_code(numeric("R"), nonce, LIMITS)
    assert nonce in code and "'name': 'R'" in eval(code[len("exec(compile(") : code.index(", '<robocourse")])
    compile(code, "<cell>", "exec")


def test_answer_that_sleeps_meets_the_wall_clock_alarm():
    import time

    class Sleepy:
        def __float__(self):
            time.sleep(60)

    limits = Limits(answer_seconds=0.2)
    started = time.monotonic()
    answers = extract({"slow": Sleepy(), "fine": 2.0}, numeric("slow", "fine"), limits=limits)
    assert answers["slow"]["error"] == "timeout" and answers["fine"]["value"] == 2.0
    assert time.monotonic() - started < 5


def test_a_preloaded_extraction_cell_carries_none_of_the_encoder():
    """A zygote's kernel has the encoder compiled already (``wire_module_name()`` in its
    sys.modules): the cell then holds the requests and the nonce only, and says so clearly
    when the kernel's own code removed the module."""
    import types

    from robocourse.wire import ENCODER_MISSING, encoder_source, wire_module_name

    nonce = "b" * 32
    code = extraction_code(numeric("R"), nonce, LIMITS, preloaded=True)
    assert len(code) < 2000 < len(extraction_code(numeric("R"), nonce, LIMITS))
    assert encoder_source()[:500] not in code and repr(encoder_source())[:500] not in code
    name = wire_module_name()
    module = types.ModuleType(name)
    exec(compile(encoder_source(), "<robocourse-wire>", "exec"), module.__dict__)
    captured, saved = io.StringIO(), sys.stdout
    sys.modules[name] = module
    try:
        sys.stdout = captured
        exec(code, {"R": [[1.0, 2.0]]})
    finally:
        sys.stdout = saved
        del sys.modules[name]
    assert parse_extraction_output(captured.getvalue(), nonce, validate_requests(numeric("R")), LIMITS)["R"] == {
        "value": [[1.0, 2.0]]
    }
    with pytest.raises(RuntimeError, match=ENCODER_MISSING):
        exec(code, {"R": 1.0})
