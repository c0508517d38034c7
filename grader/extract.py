"""The answer-extraction protocol, seen from the grader: what runs in the kernel, and how its result is read.

The wire format itself (the kernel-side encoder, the budgets, the decoder) lives in
``robocourse.wire``, shared with the comparison layer; this module is the
grader's use of it.

Protocol
--------
1. The grader draws a fresh random nonce for each encoding step and builds a cell
   (``extraction_code``) holding the nonce, the encoding requests and the budgets, and the
   encoder's source unless the kernel already has it compiled (a kernel forked by the
   zygote starts with it; any other kernel keeps the module its first cell compiled).
   The cell never holds reference answers or secrets.
2. In the kernel the encoder encodes each requested variable (its own JSON writer, so a
   monkeypatched ``json`` or ``numpy.ndarray.tolist`` in the student's session cannot
   forge the grader's view of anything but that student's own answers) and prints
   exactly one line ``@@robocourse-result:<nonce>:<length>:<json>``.
3. The grader (``parse_extraction_output``) accepts the result only if exactly one line
   carries the nonce and its length matches; it measures the payload before parsing it
   with ``json.loads``, checks the structure of every value under budgets, and never
   unpickles or evaluates anything.
4. Each answer is encoded right after its own answer cell ran (``capture_code``, one
   request, its own nonce), and once more after the last cell. ``merge_captured`` keeps
   the answer cell's value, unless the student left the placeholder there and set the
   name later; when the final value differs, the answer carries a ``note`` saying so.

The wire's names (``decode_value``, ``parse_extraction_output``, ...) are re-exported here, so
the grader's modules import the protocol from one place; their examples are ``robocourse.wire``'s.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping, Sequence
from typing import Any

from robocourse.wire import (
    ENCODER_MISSING,
    ERROR_CODES,
    RESULT_MARKER,
    Budgets,
    ExtractionError,
    RequestError,
    TooLargeError,
    ValueFormatError,
    check_value,
    decode_value,
    extraction_code,
    max_result_chars,
    new_nonce,
    parse_extraction_output,
    validate_requests,
)

__all__ = [
    "ENCODER_MISSING",
    "ERROR_CODES",
    "RESULT_MARKER",
    "Budgets",
    "ExtractionError",
    "RequestError",
    "TooLargeError",
    "ValueFormatError",
    "check_value",
    "decode_value",
    "extraction_code",
    "max_result_chars",
    "new_nonce",
    "parse_extraction_output",
    "validate_requests",
    "capture_code",
    "capture_request",
    "final_requests",
    "merge_captured",
    "assigning_cells",
]

# Captured entries that say the answer cell left no answer: the final value is graded then.
_NOT_GIVEN = ("unanswered", "undefined", "missing")


def capture_request(request: Mapping) -> dict:
    """The request of the capture after an answer cell: the value and the digest of its encoding."""
    return {**request, "digest": "with"}


def capture_code(request: Mapping, nonce: str, limits: Any, *, preloaded: bool = False) -> str:
    """The cell run right after an answer cell: the same encoder, for that one answer."""
    return extraction_code([capture_request(request)], nonce, limits, preloaded=preloaded)


def final_requests(requests: Sequence[Mapping], captured: Mapping) -> list[dict]:
    """The requests of the extraction after the last cell: an answer its answer cell gave is
    asked for its digest only (whether it changed), the others in full."""
    out = []
    for request in requests:
        taken = captured.get(request["name"])
        digest_only = taken is not None and taken["entry"].get("error") not in _NOT_GIVEN and "digest" in taken["entry"]
        out.append({**request, "digest": "only"} if digest_only else dict(request))
    return out


def assigning_cells(sources: Sequence[tuple[int, str]], name: str) -> list[int]:
    """Indices of the cells (``(index, source)`` pairs) whose code binds `name` at top level.

    The source is parsed, never run; IPython magics and unparsable cells are skipped.

    >>> assigning_cells([(3, "q = 1"), (4, "x = q"), (5, "for q in range(2): pass")], "q")
    [3, 5]
    """
    found = []
    for index, source in sources:
        try:
            tree = ast.parse(source)
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            continue
        if any(_binds(node, name) for node in ast.walk(tree)):
            found.append(index)
    return found


def _binds(node: ast.AST, name: str) -> bool:
    if isinstance(node, ast.Name) and isinstance(node.ctx, (ast.Store, ast.Del)):
        return node.id == name
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        return any((alias.asname or alias.name.split(".")[0]) == name for alias in node.names)
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return node.name == name
    return False


def merge_captured(final: Mapping, captured: Mapping, sources: Sequence[tuple[int, str]] = ()) -> dict:
    """The graded entry of every answer: the answer cell's, or the final one where that cell left none.

    `final` is the result of the extraction after the last cell; `captured` maps a name to
    ``{"cell": index, "entry": entry}`` from the capture after its answer cell; `sources`
    are the notebook's code cells ``(index, source)``, to name the cell that reassigned it.
    """
    merged = {}
    for name, entry in final.items():
        taken = captured.get(name)
        if taken is None or taken["entry"].get("error") in _NOT_GIVEN:
            if "digest" in entry:  # a digest without its capture: nothing to grade
                entry = {"error": "missing", "reason": f"the capture of {name} was lost"}
            merged[name] = {key: item for key, item in entry.items() if key != "digest"}
            continue
        chosen = {key: item for key, item in taken["entry"].items() if key != "digest"}
        if "digest" in entry:
            changed = entry["digest"] != taken["entry"].get("digest")
        else:
            changed = _comparable(chosen) != _comparable(entry)
        if changed:
            cell = taken["cell"]
            later = [index for index in assigning_cells([(i, s) for i, s in sources if i > cell], name)]
            # cells are numbered from 1 in what a student reads, as they count them in the notebook
            if later:
                chosen["note"] = (
                    f"`{name}` was reassigned in cell {later[-1] + 1}; the value from its answer "
                    f"cell (cell {cell + 1}) was graded"
                )
            else:
                chosen["note"] = (
                    f"`{name}` changed after its answer cell (cell {cell + 1}); the value from its "
                    "answer cell was graded"
                )
        merged[name] = chosen
    return merged


def _comparable(entry: Mapping) -> Any:
    return entry.get("value") if "value" in entry else (entry.get("error"), entry.get("reason"))
