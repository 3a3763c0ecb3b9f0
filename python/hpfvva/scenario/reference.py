"""docs/scenario.md's key tables, written from the JSON Schema of the models (`schema.json_schema`, with the
core's defaults filled in): one row per key with its type, default and meaning, as the models declare them.
`render` replaces every block between a marker and `<!-- /keys -->` in a Markdown text:

- `<!-- keys: CLASS -->`: every key of the table CLASS; `<!-- keys: CLASS own -->`: the keys CLASS adds to the
  class it extends (its tag, `type` or `shape`, left out);
- `<!-- shapes: CLASS CLASS ... -->`: one row per obstacle shape (its keys, and the class's docstring);
- `<!-- checks: CLASS -->`: key and meaning only (the `[expect]` entries).

tools/gen_scenario_doc.py writes docs/scenario.md; tests/python/test_scenario_doc.py fails when it differs."""

from __future__ import annotations

import inspect
import re
from typing import Any

from . import model as M

END = "<!-- /keys -->"
_MARKER = re.compile(r"<!-- (keys|shapes|checks): ([A-Za-z_ ]+?) -->\n.*?" + re.escape(END), re.S)


def _plain(prop: dict[str, Any]) -> dict[str, Any]:
    """The property without its `null` alternative."""
    alts = [a for a in prop.get("anyOf", []) if a.get("type") != "null"]
    return {**prop, **alts[0]} if len(alts) == 1 else prop


def _number(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _literal(v: Any) -> str:
    return f'`"{v}"`' if isinstance(v, str) else f"`{_number(v)}`"


def _bounds(p: dict[str, Any]) -> str:
    lo = ("(", p["exclusiveMinimum"]) if "exclusiveMinimum" in p else ("[", p["minimum"]) if "minimum" in p else None
    hi = (")", p["exclusiveMaximum"]) if "exclusiveMaximum" in p else ("]", p["maximum"]) if "maximum" in p else None
    if lo and hi:
        return f" in {lo[0]}{_number(lo[1])}, {_number(hi[1])}{hi[0]}"
    if lo:
        return f" {'>' if lo[0] == '(' else '>='} {_number(lo[1])}"
    if hi:
        return f" {'<' if hi[0] == ')' else '<='} {_number(hi[1])}"
    return ""


def type_text(prop: dict[str, Any]) -> str:
    """The type column: the key's x-type, else read from its schema."""
    if "x-type" in prop:
        return prop["x-type"]
    p = _plain(prop)
    if "enum" in p or "const" in p:
        lits = [_literal(v) for v in p.get("enum", [p.get("const")])]
        return lits[0] if len(lits) == 1 else ", ".join(lits[:-1]) + " or " + lits[-1]
    kind = p.get("type")
    if kind == "number":
        return "number" + _bounds(p)
    if kind == "integer":
        return "integer" + _bounds(p)
    if kind == "boolean":
        return "bool"
    if kind == "string":
        return "safe file name" if "pattern" in p else "string"
    if kind == "object":
        inner = p.get("additionalProperties", {})
        return "table of name = number" + _bounds(inner) if inner.get("type") == "number" else "table"
    if kind == "array":
        return "array of tables" if "$ref" in p.get("items", {}) or "oneOf" in p.get("items", {}) else "list"
    if "anyOf" in p:  # e.g. a string or a list of strings
        kinds = [a.get("type") for a in p["anyOf"] if a.get("type") != "null"]
        if kinds == ["string", "array"]:
            return "string or list of strings"
    if "$ref" in p or "oneOf" in p:
        return "table"
    return "value"


def default_text(name: str, prop: dict[str, Any], required: set[str]) -> str:
    """The default column: the key's x-default, "required", else the schema's default (the model's or the core's)."""
    if "x-default" in prop:
        return prop["x-default"]
    if name in required:
        return "required"
    if "default" not in prop or prop["default"] is None or prop["default"] in ([], {}):
        return "none"
    v = prop["default"]
    if isinstance(v, bool):
        return f"`{str(v).lower()}`"
    if isinstance(v, str):
        return f'`"{v}"`'
    if isinstance(v, list):
        return "`[" + ", ".join(_number(x) for x in v) + "]`"
    return _number(v)


def _name(name: str, prop: dict[str, Any]) -> str:
    return f"`{name}`" + (" *(hpfvva)*" if prop.get("x-hpfvva") else "")


def _own(cls: type) -> list[str]:
    """The keys a class declares itself (not those of the class it extends), its tag left out."""
    own = [n for n in cls.__dict__.get("__annotations__", {}) if n in cls.model_fields]
    return [n for n in own if n not in ("type", "shape")]


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def key_table(cls: type, schema: dict[str, Any], own: bool = False) -> str:
    d = schema["$defs"][cls.__name__] if cls is not M.Scenario else schema
    props, required = d["properties"], set(d.get("required", []))
    names = _own(cls) if own else sorted(cls.model_fields, key=lambda n: n not in ("type", "shape"))  # tag first
    rows = ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
    for n in names:
        p = props[n]
        rows.append(f"| {_name(n, p)} | {_cell(type_text(p))} | {_cell(default_text(n, p, required))} | "
                    f"{_cell(p.get('description', ''))} |")
    return "\n".join(rows)


def check_table(cls: type, schema: dict[str, Any]) -> str:
    props = schema["$defs"][cls.__name__]["properties"]
    rows = ["| key | holds when |", "| --- | --- |"]
    rows += [f"| {_name(n, props[n])} | {_cell(props[n].get('description', ''))} |" for n in cls.model_fields]
    return "\n".join(rows)


def shape_table(classes: list[type], schema: dict[str, Any]) -> str:
    rows = ["| shape | keys | meaning |", "| --- | --- | --- |"]
    for cls in classes:
        d = schema["$defs"][cls.__name__]
        props, required = d["properties"], set(d.get("required", []))
        keys = []
        for n in cls.model_fields:
            if n == "shape":
                continue
            p = props[n]
            extra = [type_text(p)] if "x-type" in p else []
            if n not in required:
                extra.append(f"default {default_text(n, p, required)}")
            keys.append(f"`{n}`" + (f" ({', '.join(extra)})" if extra else ""))
        tag = cls.model_fields["shape"].annotation.__args__[0]
        doc = " ".join(inspect.getdoc(cls).split())
        rows.append(f"| `{tag}` | {_cell(', '.join(keys))} | {_cell(doc)} |")
    return "\n".join(rows)


def render(text: str, schema: dict[str, Any]) -> str:
    """text with every marked block rewritten from the schema."""

    def block(m: re.Match) -> str:
        kind, args = m.group(1), m.group(2).split()
        classes = [getattr(M, a) for a in args if a != "own"]
        if kind == "keys":
            body = key_table(classes[0], schema, own="own" in args)
        elif kind == "checks":
            body = check_table(classes[0], schema)
        else:
            body = shape_table(classes, schema)
        return f"<!-- {kind}: {m.group(2)} -->\n{body}\n{END}"

    return _MARKER.sub(block, text)
