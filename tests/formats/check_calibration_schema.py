#!/usr/bin/env python3
"""Checks calibration files against the grammar: the JSON Schema
(common/formats/calibration.schema.json) plus the rules JSON Schema cannot express
(shorter than 256 KiB; no byte-order mark, NUL, invalid UTF-8, lone surrogate escape,
duplicate key, escaped key, number longer than 63 characters or beyond a double,
nesting over 16 levels, more than 1024 values and keys), with the limits read from
common/include/mpcal/calib_grammar.h, the header both readers use.

usage: check_calibration_schema.py SCHEMA [--valid FILE|DIR]... [--invalid FILE|DIR]...
Every --valid file must conform and every --invalid file must not; exit 1 otherwise."""
import json
import math
import os
import re
import sys

import jsonschema

HEADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "common",
                      "include", "mpcal", "calib_grammar.h")


def grammar_limit(name):
    m = re.search(r"#define MPCAL_CALIB_" + name + r"\s+\(?([0-9 *]+)\)?", open(HEADER).read())
    return eval(m.group(1))  # a whole number or a product of them


MAX_BYTES, MAX_DEPTH = grammar_limit("MAX_FILE_BYTES"), grammar_limit("MAX_DEPTH")
MAX_VALUES, MAX_NUMBER_CHARS = grammar_limit("MAX_NODES"), grammar_limit("MAX_NUMBER_CHARS")


def grammar_error(raw):
    if len(raw) >= MAX_BYTES:
        return f"{len(raw)} bytes, not shorter than {MAX_BYTES}"
    if raw.startswith(b"\xef\xbb\xbf"):
        return "UTF-8 byte-order mark"
    if b"\0" in raw:
        return "NUL byte"
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        return f"invalid UTF-8 at byte {e.start}"
    if re.search(r'"(?:[^"\\]|\\.)*\\(?:[^"\\]|\\.)*"\s*:', text):
        return "escape sequence in a key"

    def pairs(items):
        keys = [k for k, _ in items]
        dup = {k for k in keys if keys.count(k) > 1}
        if dup:
            raise ValueError(f"duplicate key {sorted(dup)[0]!r}")
        return dict(items)

    def number(s):
        if len(s) > MAX_NUMBER_CHARS:
            raise ValueError(f"number longer than {MAX_NUMBER_CHARS} characters")
        v = float(s)
        if not math.isfinite(v):
            raise ValueError(f"number {s} does not fit a double")
        return v

    def constant(s):
        raise ValueError(f"{s} is not JSON")

    try:
        doc = json.loads(text, object_pairs_hook=pairs, parse_float=number,
                         parse_int=lambda s: int(number(s)) if len(s) <= 20 else number(s),
                         parse_constant=constant)
    except ValueError as e:
        return str(e)
    count = 0

    # as adisd's parser counts: every value and every key is one node; an object or
    # an array is one level, the outermost the first
    def walk(v, depth):
        nonlocal count
        count += 1 + (len(v) if isinstance(v, dict) else 0)
        # a \\u escape of a lone surrogate decodes to a string UTF-8 cannot hold
        for s in ([v] if isinstance(v, str) else v.keys() if isinstance(v, dict) else ()):
            try:
                s.encode("utf-8")
            except UnicodeEncodeError:
                raise ValueError("a \\u escape of a lone UTF-16 surrogate")
        if isinstance(v, (dict, list)) and depth > MAX_DEPTH:
            raise ValueError(f"nested deeper than {MAX_DEPTH} levels")
        for c in (v.values() if isinstance(v, dict) else v if isinstance(v, list) else ()):
            walk(c, depth + 1)

    try:
        walk(doc, 1)
    except ValueError as e:
        return str(e)
    if count > MAX_VALUES:
        return f"{count} values and keys, more than {MAX_VALUES}"
    return doc


def files(arg):
    if os.path.isdir(arg):
        return sorted(os.path.join(arg, f) for f in os.listdir(arg) if f.endswith(".json"))
    return [arg]


def main(argv):
    validator = jsonschema.Draft202012Validator(json.load(open(argv[1])))
    jsonschema.Draft202012Validator.check_schema(validator.schema)
    wrong, n = 0, 0
    args = argv[2:]
    for flag, arg in zip(args[::2], args[1::2]):
        for path in files(arg):
            n += 1
            doc = grammar_error(open(path, "rb").read())
            why = doc if isinstance(doc, str) else None
            if why is None:
                err = jsonschema.exceptions.best_match(validator.iter_errors(doc))
                why = None if err is None else f"{'/'.join(map(str, err.absolute_path))}: {err.message}"
            if (flag == "--valid") != (why is None):
                wrong += 1
                print(f"{path}: expected {flag[2:]}, " + (f"refused: {why}" if why else "accepted"))
    print(f"{n} files checked, {wrong} misclassified")
    return 1 if wrong or n == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
