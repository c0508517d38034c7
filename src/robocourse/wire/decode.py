"""The grader side of the answer wire: build the encoding cell, then read its one result back.

Nothing here trusts the kernel. The result line must carry this execution's nonce exactly
once; the payload is measured (characters and structural tokens, C-speed counts) before
``json.loads`` sees it, so a forged payload cannot make the grader allocate more than the
budgets allow; every value is then checked, and decoded, under budgets fixed before
decoding (``Budgets``): elements, every dimension and the product of dimensions of an
array (a zero-size array still has to fit: its dimensions are counted as at least one),
nesting depth and string length. A value over budget becomes ``too-large`` for that
answer only. Nothing is unpickled, evaluated or sympified.
"""

from __future__ import annotations

import hashlib
import json
import keyword
import math
import secrets
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

from .encoder import MARKER, tokens

JSONDict = dict[str, Any]

__all__ = [
    "RESULT_MARKER",
    "ERROR_CODES",
    "Budgets",
    "RequestError",
    "ExtractionError",
    "ValueFormatError",
    "TooLargeError",
    "new_nonce",
    "validate_requests",
    "encoder_source",
    "extraction_code",
    "wire_module_name",
    "ENCODER_MISSING",
    "max_result_chars",
    "parse_extraction_output",
    "check_entry",
    "check_value",
    "decode_value",
]

RESULT_MARKER = MARKER
ERROR_CODES = (
    "undefined",
    "unanswered",
    "unencodable",
    "too-large",
    "timeout",
    "evaluation-error",
    "wrong-type",
    "missing",
)

# Budgets that do not depend on the grading limits: no answer here has more dimensions or
# a longer text (a text answer is wrong anyway; it only has to be read to say so).
MAX_DIMENSIONS = 32
MAX_STRING = 64 * 1024
# Room for one answer's error entry (reason and feedback, each at most 500 characters that
# may be escaped) and for the envelope, in characters and in structural tokens.
_ENTRY_CHARS = 8 * 1024
_ENTRY_TOKENS = 2 * 1024


class RequestError(ValueError):
    """An encoding request from an answer spec is malformed."""


class ExtractionError(ValueError):
    """The kernel's extraction result is absent, duplicated, forged or malformed."""


class ValueFormatError(ValueError):
    """An encoded answer value does not follow the protocol (tags, shapes)."""


class TooLargeError(ValueFormatError):
    """An encoded answer value is over one of its budgets."""


@dataclass(frozen=True)
class Budgets:
    """What one answer, and one result message, may hold; fixed before anything is decoded.

    ``elements`` counts every value (each number, each list); ``tokens`` and ``bytes`` are
    shared by all the answers of one message.

    >>> Budgets.from_limits(None).elements
    200000
    """

    elements: int = 200_000
    depth: int = 32
    bytes: int = 4 * 1024 * 1024
    string: int = MAX_STRING
    dimensions: int = MAX_DIMENSIONS
    seconds: float = 10.0

    @classmethod
    def from_limits(cls, limits: Any) -> Budgets:
        """Budgets of a ``sandbox.Limits`` (or any object with its ``answer_*`` attributes)."""
        if limits is None:
            return cls()
        if isinstance(limits, Budgets):
            return limits
        return cls(
            elements=int(limits.answer_elements),
            depth=int(limits.answer_depth),
            bytes=int(limits.answer_bytes),
            string=min(MAX_STRING, int(limits.answer_bytes)),
            seconds=float(limits.answer_seconds),
        )

    @property
    def message_bytes(self) -> int:
        """Characters of all the values of one message together."""
        return 2 * self.bytes + 1024

    @property
    def message_tokens(self) -> int:
        """Structural tokens of all the values of one message together: at most about 80 bytes
        each once parsed, so this bounds the grader's memory for one message. A number in an
        array costs one, a NaN three, a complex entry five."""
        return 2 * self.elements + 1024

    def kernel_limits(self) -> JSONDict:
        """The plain dict the encoder cell receives."""
        return {
            "elements": self.elements,
            "depth": self.depth,
            "bytes": self.bytes,
            "string": self.string,
            "dimensions": self.dimensions,
            "seconds": self.seconds,
            "message_bytes": self.message_bytes,
            "message_tokens": self.message_tokens,
        }


def new_nonce() -> str:
    """A fresh unguessable nonce for one extraction."""
    return secrets.token_hex(16)


def _finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def validate_requests(requests: Any) -> list[JSONDict]:
    """Check encoding requests and return them as plain, literal-safe data.

    >>> validate_requests([{"name": "R", "encoding": {"type": "numeric"}}])
    [{'name': 'R', 'encoding': {'type': 'numeric'}}]
    >>> validate_requests([{"name": "f", "encoding": {"type": "symbolic", "symbols": ["t"],
    ...                     "points": [[0.5]]}}])[0]["encoding"]["points"]
    [[0.5]]
    """
    if not isinstance(requests, (list, tuple)):
        raise RequestError(f"requests must be a list, not {type(requests).__name__}")
    clean: list[JSONDict] = []
    seen: set[str] = set()
    for index, request in enumerate(requests):
        if not isinstance(request, dict) or not isinstance(request.get("name"), str):
            raise RequestError(f"request {index} must be a dict with a string 'name'")
        name = request["name"]
        if not name.isidentifier() or keyword.iskeyword(name):
            raise RequestError(f"answer name {name!r} is not a Python identifier")
        if name in seen:
            raise RequestError(f"answer name {name!r} is requested twice")
        seen.add(name)
        digest = request.get("digest")
        if digest not in (None, "with", "only"):
            raise RequestError(f"answer {name!r}: digest must be 'with' or 'only'")
        encoding = request.get("encoding", {"type": "numeric"})
        kind = encoding.get("type") if isinstance(encoding, dict) else None
        if kind == "numeric":
            clean.append({"name": name, "encoding": {"type": "numeric"}})
        elif kind == "symbolic":
            clean.append({"name": name, "encoding": _symbolic_request(name, encoding)})
        else:
            raise RequestError(f"answer {name!r}: encoding type {kind!r} is not 'numeric' or 'symbolic'")
        if digest is not None:
            clean[-1]["digest"] = digest
    return clean


def _symbolic_request(name: str, encoding: JSONDict) -> JSONDict:
    symbols, points = encoding.get("symbols"), encoding.get("points")
    if not isinstance(symbols, (list, tuple)) or not all(isinstance(s, str) and s.isidentifier() for s in symbols):
        raise RequestError(f"answer {name!r}: symbols must be a list of identifiers")
    if not isinstance(points, (list, tuple)) or not 1 <= len(points) <= 1000:
        raise RequestError(f"answer {name!r}: points must be a list of 1 to 1000 points")
    clean_points = []
    for point in points:
        if (
            not isinstance(point, (list, tuple))
            or len(point) != len(symbols)
            or not all(_finite_number(x) for x in point)
        ):
            raise RequestError(f"answer {name!r}: each point must hold {len(symbols)} finite numbers, one per symbol")
        clean_points.append([float(x) for x in point])
    function = encoding.get("function", False)
    if not isinstance(function, bool):
        raise RequestError(f"answer {name!r}: 'function' must be true or false")
    clean: JSONDict = {"type": "symbolic", "symbols": list(symbols), "points": clean_points}
    if function:
        clean["function"] = True
    return clean


@lru_cache(maxsize=1)
def encoder_source() -> str:
    """The kernel-side encoder (``encoder.py``) as text, as it is sent to the kernel."""
    return resources.files(__package__).joinpath("encoder.py").read_text(encoding="utf-8")


# What a preloaded extraction cell raises when the kernel's code removed the encoder's module.
ENCODER_MISSING = "the answer encoder is missing from this kernel"


@lru_cache(maxsize=1)
def wire_module_name() -> str:
    """The name the encoder's module has in a kernel's ``sys.modules``: keyed by the hash of
    its source, so a kernel never uses an encoder of another version. The zygote, which
    compiles the encoder once for every kernel it forks, is given this name with the source."""
    return "robocourse_wire_" + hashlib.sha256(encoder_source().encode("utf-8")).hexdigest()[:16]


def extraction_code(requests: Any, nonce: str, limits: Any, *, preloaded: bool = False) -> str:
    """Source of the cell that encodes these (validated) requests under this nonce.

    The cell holds the requests, the budgets and the nonce; never reference answers or
    secrets. It runs the encoder in a private namespace, reading the user's globals. The
    encoder is compiled once per kernel, as a module named `wire_module_name()`: a kernel
    forked by the zygote has it from the start (``preloaded``: the cell then carries none of
    its source, and a kernel whose code removed it gets no answers read), any other kernel
    gets the source with its first extraction or capture.
    """
    requests = validate_requests(requests)
    if not (isinstance(nonce, str) and nonce.isalnum() and len(nonce) >= 16):
        raise RequestError("the nonce must be at least 16 alphanumeric characters")
    settings = Budgets.from_limits(limits).kernel_limits()
    # Only reprs of plain str/float/int/list/dict go into the cell: literals, not a parser.
    key = wire_module_name()
    if preloaded:
        load = f"if _wire is None:\n    raise RuntimeError({ENCODER_MISSING + ' (its sys.modules was changed)'!r})\n"
    else:
        load = (
            "if _wire is None:\n"
            "    import types as _types\n"
            f"    _wire = _types.ModuleType({key!r})\n"
            f"    exec(compile({encoder_source()!r}, '<robocourse-wire>', 'exec'), _wire.__dict__)\n"
            f"    _sys.modules[{key!r}] = _wire\n"
        )
    bootstrap = (
        "import sys as _sys\n"
        f"_wire = _sys.modules.get({key!r})\n"
        + load
        + f"_wire.main(_NAMESPACE, {requests!r}, {settings!r}, {nonce!r})\n"
    )
    return (
        "exec(compile(" + repr(bootstrap) + ", '<robocourse-extraction>', 'exec'), {'_NAMESPACE': globals(), "
        "'__builtins__': __builtins__, '__name__': 'robocourse_wire'})\n"
    )


def max_result_chars(requests: Any, limits: Any) -> int:
    """The most stdout the extraction cell may print before the grader stops listening."""
    return Budgets.from_limits(limits).message_bytes + (len(requests) + 1) * _ENTRY_CHARS


def _max_result_tokens(requests: Any, limits: Any) -> int:
    return Budgets.from_limits(limits).message_tokens + (len(requests) + 1) * _ENTRY_TOKENS


def parse_extraction_output(text: str, nonce: str, requests: Any, limits: Any) -> JSONDict:
    """The per-answer results from the extraction cell's stdout.

    Returns ``{name: {"value": encoded} | {"error": code, "reason": text[, "feedback": text]}}``
    for every requested name. Raises ExtractionError when there is not exactly one result
    line with this nonce, or it is malformed or larger than the message budgets.
    """
    marker = RESULT_MARKER + nonce + ":"
    count = text.count(marker)
    if count == 0:
        raise ExtractionError("the extraction cell printed no result (did the notebook replace sys.stdout or print?)")
    if count > 1:
        raise ExtractionError(
            f"the extraction result appeared {count} times; a notebook that repeats or forges it gets no answers"
        )
    start = text.index(marker) + len(marker)
    colon = text.find(":", start, start + 13)
    length_text = text[start:colon] if colon >= 0 else ""
    if not length_text.isdigit():
        raise ExtractionError("the extraction result has no valid length field")
    length = int(length_text)
    begin = colon + 1
    if length > max_result_chars(requests, limits) or len(text) - begin < length:
        raise ExtractionError(f"the extraction result is truncated or too large ({length} characters announced)")
    if text[begin + length : begin + length + 1] not in ("\n", ""):
        raise ExtractionError("the extraction result is followed by unexpected text")
    payload = text[begin : begin + length]
    if tokens(payload) > _max_result_tokens(requests, limits):
        raise ExtractionError("the extraction result holds more values than the answers may together; it was not read")
    try:
        document = json.loads(payload)
    except (ValueError, RecursionError) as error:
        raise ExtractionError(f"the extraction result is not valid JSON: {error}"[:300]) from None
    del payload
    if not isinstance(document, dict) or not isinstance(document.get("answers"), dict):
        raise ExtractionError("the extraction result has no 'answers' object")
    raw = document["answers"]
    budgets = Budgets.from_limits(limits)
    results = {}
    for request in requests:
        name = request["name"]
        results[name] = check_entry(name, raw.get(name), request, budgets)
    return results


def check_entry(name: str, entry: Any, request: JSONDict, limits: Any) -> JSONDict:
    """One answer's entry, checked: ``{"value": ...}`` within budgets, or an error entry."""
    budgets = Budgets.from_limits(limits)
    if entry is None:
        return {"error": "missing", "reason": f"the extraction result has no entry for {name}"}
    if not isinstance(entry, dict):
        return {"error": "unencodable", "reason": f"the entry for {name} is malformed"}
    digest = entry.get("digest")
    digest = digest if isinstance(digest, str) and len(digest) == 64 and digest.isalnum() else None
    if "value" not in entry and "error" not in entry:
        if digest is None or request.get("digest") != "only":
            return {"error": "unencodable", "reason": f"the entry for {name} is malformed"}
        return {"digest": digest}
    checked = _checked_entry(name, entry, request, budgets)
    if digest is not None and request.get("digest") == "with":
        checked["digest"] = digest
    return checked


def _checked_entry(name: str, entry: JSONDict, request: JSONDict, budgets: Budgets) -> JSONDict:
    if "value" in entry:
        try:
            check_value(entry["value"], budgets)
            if request["encoding"]["type"] == "symbolic":
                points = request["encoding"]["points"]
                if not isinstance(entry["value"], list) or len(entry["value"]) != len(points):
                    raise ValueFormatError(f"expected one value per point ({len(points)})")
        except TooLargeError as error:
            return {
                "error": "too-large",
                "reason": f"{name} is too large: {error}",
                "feedback": f"your answer is too large to read ({error})",
            }
        except ValueFormatError as error:
            return {"error": "unencodable", "reason": f"{name}: {error}"}
        return {"value": entry["value"]}
    code, reason = entry.get("error"), entry.get("reason")
    if code not in ERROR_CODES or not isinstance(reason, str):
        return {"error": "unencodable", "reason": f"the entry for {name} is malformed"}
    checked = {"error": code, "reason": reason[:1000]}
    feedback = entry.get("feedback")
    if isinstance(feedback, str) and feedback:
        checked["feedback"] = feedback[:1000]
    return checked


def check_value(value: Any, limits: Any) -> None:
    """Raise ValueFormatError unless an encoded value is well-formed and within its budgets
    (TooLargeError, a ValueFormatError, when it is over one)."""
    _walk(value, Budgets.from_limits(limits), build=False)


def decode_value(value: Any, limits: Any = None) -> Any:
    """An encoded value as Python / numpy data, checked under budgets while it is built.

    Tagged objects become float('nan'), complex, numpy arrays and dicts; ``$object`` stays
    the dict that describes it (it is not data). Values that are already Python or numpy
    data (a tuple, an ndarray, a numpy scalar) pass through, counted against the budgets.

    >>> decode_value([1, {"$float": "inf"}, None])
    [1, inf, None]
    >>> decode_value({"$dict": [["a", 1]]})
    {'a': 1}
    >>> decode_value({"$array": {"dtype": "float", "shape": [10**18, 0], "data": []}})
    Traceback (most recent call last):
    ...
    robocourse.wire.decode.TooLargeError: an array of shape 1000000000000000000x0
    """
    return _walk(value, Budgets.from_limits(limits), build=True)


class _Walk:
    def __init__(self, budgets: Budgets, build: bool) -> None:
        self.budgets = budgets
        self.build = build
        self.left = budgets.elements

    def spend(self, n: int = 1) -> None:
        self.left -= n
        if self.left < 0:
            raise TooLargeError(f"more than {self.budgets.elements} elements")

    def value(self, item: Any, depth: int) -> Any:
        if depth > self.budgets.depth + 1:
            raise TooLargeError(f"nested deeper than {self.budgets.depth} levels")
        self.spend()
        if item is None or isinstance(item, (bool, int, complex)):
            return item
        if isinstance(item, float):
            if not self.build and not math.isfinite(item):
                raise ValueFormatError("a bare non-finite float")
            return item
        if isinstance(item, str):
            if len(item) > self.budgets.string:
                raise TooLargeError(f"a text of {len(item)} characters")
            return item
        if isinstance(item, (list, tuple)):
            return [self.value(child, depth + 1) for child in item]
        if isinstance(item, dict):
            return self.tagged(item, depth)
        return self.foreign(item, depth)

    def foreign(self, item: Any, depth: int) -> Any:
        """Python data that did not come through JSON (a caller's ndarray, a numpy scalar)."""
        import numpy as np

        if isinstance(item, np.ndarray):
            self.shape(list(item.shape))
            self.spend(int(item.size))
            if item.dtype.kind == "O":
                return [self.value(child, depth + 1) for child in item.ravel().tolist()] if self.build else None
            return item
        if isinstance(item, np.generic):
            return item.item()
        if self.build:
            return item  # the caller's own object: the comparison layer says it is not numbers
        raise ValueFormatError("a value that is not JSON data")

    def shape(self, shape: Any) -> None:
        if not isinstance(shape, list) or not all(
            isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape
        ):
            raise ValueFormatError("a malformed $array")
        if len(shape) > self.budgets.dimensions:
            raise TooLargeError(f"an array with {len(shape)} dimensions")
        bound = 1
        for n in shape:
            bound *= max(n, 1)
            if bound > self.budgets.elements:
                raise TooLargeError("an array of shape " + "x".join(str(m) for m in shape)[:100])

    def tagged(self, item: JSONDict, depth: int) -> Any:
        if len(item) != 1:
            raise ValueFormatError("an object that is not a one-key tag")
        ((tag, body),) = item.items()
        if tag == "$float":
            if body not in ("nan", "inf", "-inf"):
                raise ValueFormatError(f"bad $float {str(body)[:40]}")
            return float(body)
        if tag == "$complex":
            if not isinstance(body, list) or len(body) != 2:
                raise ValueFormatError("a $complex that is not [re, im]")
            parts = []
            for part in body:
                if _finite_number(part):
                    parts.append(float(part))
                elif isinstance(part, dict) and len(part) == 1 and part.get("$float") in ("nan", "inf", "-inf"):
                    parts.append(float(part["$float"]))
                else:
                    raise ValueFormatError("a $complex part that is not a float")
            return complex(parts[0], parts[1])
        if tag == "$array":
            return self.array(body, depth)
        if tag == "$dict":
            if not isinstance(body, list) or not all(isinstance(p, list) and len(p) == 2 for p in body):
                raise ValueFormatError("a malformed $dict")
            self.spend(len(body))
            pairs = [(self.value(key, depth + 2), self.value(child, depth + 2)) for key, child in body]
            if not self.build:
                return None
            result: dict[Any, Any] = {}
            for key, child in pairs:
                try:
                    result[key] = child
                except TypeError:  # an unhashable key (a list): keep it as text
                    result[json.dumps(key, default=str)[:200]] = child
            return result
        if tag == "$object":
            if (
                not isinstance(body, dict)
                or not isinstance(body.get("type"), str)
                or not isinstance(body.get("repr"), str)
            ):
                raise ValueFormatError("a malformed $object")
            return item
        raise ValueFormatError(f"an unknown tag {str(tag)[:40]!r}")

    def array(self, body: Any, depth: int) -> Any:
        if (
            not isinstance(body, dict)
            or set(body) != {"dtype", "shape", "data"}
            or body["dtype"] not in ("bool", "int", "float", "complex", "object")
            or not isinstance(body["data"], list)
        ):
            raise ValueFormatError("a malformed $array")
        shape = body["shape"]
        self.shape(shape)  # every budget on the shape before the data is looked at
        size = math.prod(shape)
        if size != len(body["data"]):
            raise ValueFormatError(f"an $array of shape {shape} with {len(body['data'])} elements")
        data = [self.value(child, depth + 1) for child in body["data"]]
        if not self.build:
            return None
        import numpy as np

        if body["dtype"] == "object":
            array = np.empty(len(data), dtype=object)
            array[:] = data
        else:
            dtype = {"bool": bool, "int": None, "float": float, "complex": complex}[body["dtype"]]
            try:
                array = np.array(data, dtype=dtype)
            except (TypeError, ValueError, OverflowError):
                array = np.empty(len(data), dtype=object)
                array[:] = data
            if array.ndim != 1 or array.size != len(data):
                raise ValueFormatError(f"an $array of {body['dtype']} with other values in it")
        return array.reshape(shape)


def _walk(value: Any, budgets: Budgets, *, build: bool) -> Any:
    try:
        return _Walk(budgets, build).value(value, 0)
    except RecursionError:
        raise TooLargeError("nested too deeply") from None
