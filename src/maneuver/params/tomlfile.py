"""Load a TOML parameter file into a pydantic model, with errors at path:line:col.

tomllib gives no positions for values, so a validation error's key path is located in the text
by a small scan for the table header and the key (good enough for the flat files we ship).
"""

from __future__ import annotations

import difflib
import re
import tomllib
from pathlib import Path
from typing import TypeVar

from pydantic import BaseModel, ValidationError

from maneuver.errors import ConfigFileError, SourceErrors, Span, read_user_file
from maneuver.limits import MAX_ARRAY_ITEMS, MAX_ERRORS_SHOWN, MAX_FILE_BYTES, MAX_NESTING, oversize
from maneuver.params.tomlscan import too_deep

M = TypeVar("M", bound=BaseModel)

_TOML_POS = re.compile(r"\(at line (\d+), column (\d+)\)")


def locate(text: str, loc: tuple) -> Span:
    """Best position of a key path like ('road_load', 'f0_N') in TOML text: the value of the key
    (also when written as a dotted key or inside an inline table), else the table that holds it."""
    lines = text.split("\n")  # as tomllib counts lines
    keys = [k for k in loc if isinstance(k, str)]
    table: list[str] = []
    best, best_len = Span(1, 1, 1), 0
    for i, raw in enumerate(lines, 1):
        line = raw.strip()
        header = _header(line)
        if header:
            table = [p.strip().strip('"') for p in header[0].split(".")]
            if table == keys[: len(table)] and len(table) > best_len:
                best, best_len = Span(i, raw.index("[") + 1, len(header[1])), len(table)
            continue
        m = re.match(r"^([A-Za-z0-9_\-\".]+?)\s*=", line)
        if not m:
            continue
        path = table + [p.strip().strip('"') for p in m.group(1).split(".")]
        if not keys or path != keys[: len(path)]:
            continue
        inline = len(path) < len(keys)  # an inline table holding the key: mass = { test_mass_kg = -5 }
        j = _value_start(raw, inline, keys[-1])
        if j is None:  # the inline table does not hold it: the key of the table is the best so far
            if len(path) > best_len:
                best, best_len = Span(i, raw.index(m.group(1)) + 1, len(m.group(1))), len(path)
            continue
        value_text = re.split(r"[#,}]" if inline else "#", raw[j:])[0].rstrip()
        return Span(i, j + 1, max(1, len(value_text)))
    # a missing key: point at its table's header
    return best


def _header(line: str) -> tuple[str, str] | None:
    """A table header '[name]' or '[[name]]' at the start of a stripped line: (name, the header as
    written), or None. By hand: the regular expression for it backtracked quadratically on '[[[['."""
    if not line.startswith("["):
        return None
    i = len(line) - len(line.lstrip("["))
    j = line.find("]", i)
    if j < 0 or not line[i:j].strip():
        return None
    k = j
    while k < len(line) and line[k] == "]":
        k += 1
    return line[i:j].strip(), line[:k]


def _value_start(raw: str, inline: bool, key: str) -> int | None:
    """Where the value after a line's '=' starts; in an inline table, the value of `key` in it
    (None when the table does not hold it)."""
    j = raw.index("=") + 1
    if inline:
        inner = re.search(r"[{,]\s*\"?" + re.escape(key) + r"\"?\s*=\s*", raw[j:])
        return j + inner.end() if inner is not None else None
    while j < len(raw) and raw[j] == " ":
        j += 1
    return j


def load(path: str | Path, model: type[M], what: str) -> M:
    return loads(read_user_file(path, what), str(path), model, what)


def loads(text: str, path: str, model: type[M], what: str) -> M:
    return validate(parse(text, path), text, path, model, what)


def parse(text: str, path: str) -> dict:
    """TOML text within the limits (size, line length, nesting, array length) as data, or a located
    ConfigFileError."""
    too_big = oversize(text, MAX_FILE_BYTES)
    if too_big is not None:  # refused before anything reads it (and the line is not echoed)
        line, col, length, message = too_big
        raise ConfigFileError(path, Span(line, col, length), message, source="")
    deep = too_deep(text, MAX_NESTING)
    if deep is not None:
        raise ConfigFileError(path, Span(*deep, 1), f"arrays or tables nested more than {MAX_NESTING} deep "
                              "(limit MAX_NESTING)", source=text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise _decode_error(text, path, e) from None
    except RecursionError:  # nesting the scan did not see (it is deliberately simple): still located
        raise ConfigFileError(path, Span(1, 1, 1), "nested too deep to read (limit MAX_NESTING)",
                              source=text) from None
    shape = _shape_problem(data)
    if shape is not None:
        loc, message = shape
        raise ConfigFileError(path, locate(text, loc), f"{'.'.join(map(str, loc))}: {message}", source=text)
    return data


def _shape_problem(data: dict) -> tuple[tuple, str] | None:
    """The key path of the first array longer than MAX_ARRAY_ITEMS, or of tables (dotted keys)
    nested deeper than MAX_NESTING, with what is wrong; without recursion, whatever the depth."""
    todo: list[tuple[tuple, object]] = [((), data)]
    while todo:
        loc, value = todo.pop()
        if len(loc) > MAX_NESTING:
            return loc[:MAX_NESTING + 1], f"tables nested more than {MAX_NESTING} deep (limit MAX_NESTING)"
        if isinstance(value, list):
            if len(value) > MAX_ARRAY_ITEMS:
                return loc, f"an array of {len(value)} values: at most {MAX_ARRAY_ITEMS} (limit MAX_ARRAY_ITEMS)"
            todo.extend((loc + (i,), v) for i, v in reversed(list(enumerate(value))))
        elif isinstance(value, dict):
            todo.extend((loc + (k,), v) for k, v in reversed(list(value.items())))
    return None


def validate(data: dict, text: str, path: str, model: type[M], what: str) -> M:
    try:
        return model.model_validate(data)
    except ValidationError as e:
        errors, more = _validation_errors(text, path, model, what, e)
        if len(errors) == 1 and not more:
            raise errors[0] from None
        raise SourceErrors(errors, not_shown=more) from None


def _decode_error(text: str, path: str, e: tomllib.TOMLDecodeError) -> ConfigFileError:
    """TOML that does not parse, at tomllib's position, in the words of the file's format."""
    msg = str(e)
    pos = _TOML_POS.search(msg)
    line, col = (int(pos.group(1)), int(pos.group(2))) if pos else (1, 1)
    msg = _TOML_POS.sub("", msg).strip()
    hint = None
    if msg.startswith("Expected newline or end of document"):
        hint = "one 'key = value' a line; a value has no unit (the unit is in the key's name: test_mass_kg = 1600.0)"
    elif msg.startswith("Cannot overwrite a value"):
        hint = "this key is given twice"
    elif msg.startswith("Cannot declare ("):  # "Cannot declare ('mass',) twice": say it in TOML's words
        table = ".".join(re.findall(r"'([^']*)'", msg))
        msg = f"the table [{table}] is declared twice"
    if msg.startswith(("Cannot overwrite", "the table [")):
        lines = text.split("\n")
        if 1 <= line <= len(lines):  # tomllib points past the key or header; the culprit is its start
            col = len(lines[line - 1]) - len(lines[line - 1].lstrip()) + 1
    if not _reads_as_toml(text, path, line):  # described, never printed: it may be any file at all
        return ConfigFileError(path, Span(line, col, 1), f"not valid TOML: {msg}",
                               "this file does not read as TOML: its lines are not shown", source="")
    return ConfigFileError(path, Span(line, col, 1), f"not valid TOML: {msg}", hint, source=text)


def _reads_as_toml(text: str, path: str, line: int) -> bool:
    """Whether a file whose TOML breaks at `line` is a TOML file with a mistake, whose line may be
    quoted: its name ends in .toml and the lines before hold TOML (a key or a table at least). A
    file that is not (a password file named as a vehicle) is only described (docs/security.md)."""
    if not path.endswith(".toml"):
        return False
    try:
        return bool(tomllib.loads("\n".join(text.split("\n")[: line - 1])))
    except tomllib.TOMLDecodeError:
        return False


_MISSPELT_LOOKED_AT = 10 * MAX_ERRORS_SHOWN  # the errors whose keys are matched against the known ones


def _validation_errors(text: str, path: str, model: type[BaseModel], what: str,
                       e: ValidationError) -> tuple[list[ConfigFileError], int]:
    """Each of pydantic's errors at the key it is about (the first MAX_ERRORS_SHOWN of them, and the
    number of the others: locating each scans the file); a misspelt key also makes the right one
    missing: only the misspelling is reported."""
    misspelt = set()
    for err in e.errors()[:_MISSPELT_LOOKED_AT]:
        loc = tuple(err.get("loc", ()))
        if err.get("type") == "extra_forbidden" and loc:
            parent = _submodel(model, loc[:-1])
            for close in difflib.get_close_matches(str(loc[-1]), list(parent.model_fields) if parent else [],
                                                   n=1, cutoff=0.6):
                misspelt.add(loc[:-1] + (close,))
    errors, more = [], 0
    for err in e.errors():
        loc = tuple(err.get("loc", ()))
        if err.get("type", "") == "missing" and loc in misspelt:
            continue
        if len(errors) >= MAX_ERRORS_SHOWN:
            more += 1
            continue
        msg, hint = _explain(err, loc, model, what)
        errors.append(ConfigFileError(path, locate(text, loc), msg, hint, source=text))
    return errors, more


def _explain(err: dict, loc: tuple, model: type[BaseModel], what: str) -> tuple[str, str | None]:
    """One validation error as a message and a hint."""
    keypath = ".".join(str(k) for k in loc) or "(file)"
    kind = err.get("type", "")
    msg = err.get("msg", "invalid value")
    if kind == "extra_forbidden":
        parent = _submodel(model, loc[:-1])
        known = list(parent.model_fields) if parent else []
        close = difflib.get_close_matches(str(loc[-1]), known, n=1, cutoff=0.6)
        return (f"unknown {what} parameter '{keypath}'",
                f"did you mean '{close[0]}'?" if close else ("known here: " + ", ".join(known) if known else None))
    if kind == "missing":
        return f"missing {what} parameter '{keypath}'", None
    if kind in _BOUNDS and isinstance(err.get("input"), (int, float)):
        word, limit = next((w, err["ctx"][k]) for k, w in _BOUNDS[kind].items())
        return f"{keypath} = {err['input']!r} is out of range: it must be {word} {limit:g}", None
    if kind in _WANTED and "input" in err:  # a value of another type, never converted (params/strict.py)
        got = err["input"]
        hint = "write it without quotes" if isinstance(got, str) and kind != "string_type" else None
        return f"{keypath}: {_WANTED[kind]} is wanted here, not {_type_word(got)}", hint
    if kind == "value_error" and "ctx" in err:
        msg = str(err["ctx"].get("error", msg))
        return (msg if not loc else f"{keypath}: {msg}"), None
    return f"{keypath}: {msg}", None


_WANTED = {"float_type": "a number", "int_type": "a whole number", "bool_type": "true or false",
           "string_type": "text", "list_type": "a list", "model_type": "a table", "dict_type": "a table"}


def _type_word(value) -> str:
    """What a TOML value is, in the words of the messages above."""
    if isinstance(value, bool):
        return "true or false"
    if isinstance(value, str):
        return "text"
    if isinstance(value, int):
        return "a whole number"
    if isinstance(value, float):
        return "a number with a decimal point" if value.is_integer() else "a decimal number"
    if isinstance(value, (list, tuple)):
        return "a list"
    return "a table" if isinstance(value, dict) else type(value).__name__


_BOUNDS = {
    "greater_than": {"gt": "greater than"},
    "greater_than_equal": {"ge": "at least"},
    "less_than": {"lt": "less than"},
    "less_than_equal": {"le": "at most"},
}


def _submodel(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    cur: type[BaseModel] | None = model
    for key in loc:
        if isinstance(key, int) and cur is not None:
            continue  # an index into an array of tables: the table's model stays the same
        if cur is None or not isinstance(key, str) or key not in cur.model_fields:
            return None
        ann = cur.model_fields[key].annotation
        args = getattr(ann, "__args__", None)
        cands = [ann] + list(args or [])
        cur = next((c for c in cands if isinstance(c, type) and issubclass(c, BaseModel)), None)
    return cur
