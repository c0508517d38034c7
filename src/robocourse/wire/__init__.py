"""The answer wire: how a student's answers travel from the kernel to the grader, both directions in one room.

- ``encoder.py`` runs in the student's kernel. It is a real module (linted, type-checked,
  covered by tests that run it in-process), but the grader never imports it there: it is
  read as text and sent as the source of a cell (``decode.extraction_code``), or compiled
  once by the kernel zygote for every kernel it forks (``decode.wire_module_name``).
- ``decode.py`` runs in the grader: it builds that cell (requests, budgets, a fresh nonce)
  and reads the one result line back under budgets fixed before decoding.

Both the grader (``robocourse.grader.extract``) and the comparison layer
(``robocourse.exercises.kinds``) decode through ``decode.decode_value``; there is no other
decoder. The room is under ``exercises/`` because the comparison layer needs it and
``exercises`` never imports ``grader``.

Encoded values (JSON)
---------------------
``null``, booleans, integers, finite floats and strings stand for themselves; lists and
tuples are JSON arrays; everything else is a one-key object tagged with ``$``:
``{"$float": "nan" | "inf" | "-inf"}``, ``{"$complex": [re, im]}``,
``{"$array": {"dtype": "bool" | "int" | "float" | "complex" | "object", "shape": [...],
"data": [...flat, row-major...]}}`` and ``{"$dict": [[key, value], ...]}``. (Older results
may hold ``{"$object": {"type": ..., "repr": ...}}``; it is read as "not data".) A symbolic
request (``{"type": "symbolic", "symbols": [...], "points": [[...], ...]}``, with
``"function": true`` where the question asks for a Python function) gives a JSON array with
the student's expression or matrix evaluated at each point, each element encoded as
above; the evaluation happens inside the kernel.

An answer's entry is ``{"value": encoded}`` or ``{"error": code, "reason": text,
"feedback": text}``: ``reason`` is for the instructor (it may name types), ``feedback`` is
what the student reads (it says what to write instead).

>>> decode_value({"$complex": [1.0, {"$float": "-inf"}]})
(1-infj)
>>> decode_value({"$array": {"dtype": "float", "shape": [2], "data": [0.5, {"$float": "nan"}]}})
array([0.5, nan])
"""

from .decode import (
    ENCODER_MISSING,
    ERROR_CODES,
    RESULT_MARKER,
    Budgets,
    ExtractionError,
    RequestError,
    TooLargeError,
    ValueFormatError,
    check_entry,
    check_value,
    decode_value,
    encoder_source,
    extraction_code,
    max_result_chars,
    new_nonce,
    parse_extraction_output,
    validate_requests,
    wire_module_name,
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
    "check_entry",
    "check_value",
    "decode_value",
    "encoder_source",
    "extraction_code",
    "max_result_chars",
    "new_nonce",
    "parse_extraction_output",
    "validate_requests",
    "wire_module_name",
]
