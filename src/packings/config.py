"""Validation of YAML configurations (workflow presets and DEM scenes) against JSON schemas.

Every failure becomes one line that names the key, the offending value and what is allowed,
so that a typo in a preset or scene is caught before any compute is spent.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jsonschema
import yaml


class ConfigError(ValueError):
    """An invalid configuration; the message is a single line naming key, value and rule."""


def load_schema(path: str | Path) -> dict:
    with open(path) as fh:
        return yaml.safe_load(fh)


def _key_path(error: jsonschema.ValidationError) -> str:
    parts = [str(p) for p in error.absolute_path]
    return ".".join(parts) if parts else "<top level>"


def _subschema_keys(error: jsonschema.ValidationError) -> list[str]:
    if not isinstance(error.schema, Mapping):
        return []
    return sorted(error.schema.get("properties", {}).keys())


def describe(error: jsonschema.ValidationError, schema: Mapping, what: str) -> str:
    """Turn a jsonschema error into one line: which key, which value, what is allowed."""
    key = _key_path(error)
    rule = error.validator
    value = error.instance
    if rule == "additionalProperties":
        allowed = _subschema_keys(error)
        known = set(allowed)
        unknown = sorted(k for k in value if k not in known) if isinstance(value, Mapping) else []
        where = "" if key == "<top level>" else f" under '{key}'"
        names = ", ".join(f"'{u}'" for u in unknown)
        return f"{what}: unknown key {names}{where} (allowed: {', '.join(allowed)})"
    if rule == "required":
        return f"{what}: {error.message} at '{key}'"
    if rule in ("minProperties", "maxProperties") and isinstance(value, Mapping):
        allowed = _subschema_keys(error)
        got = ", ".join(map(str, value)) or "none"
        lo, hi = error.schema.get("minProperties"), error.schema.get("maxProperties")
        if lo == hi:
            count = "exactly one" if lo == 1 else f"exactly {lo}"
        else:
            count = f"at least {lo}" if rule == "minProperties" else f"at most {hi}"
        return f"{what}: key '{key}' takes {count} of {', '.join(allowed)} (got {got})"
    if rule == "type" and isinstance(value, str) and _reads_as_number(value):
        return (f"{what}: key '{key}' has value {value!r}, which YAML reads as text (YAML 1.1 "
                f"wants a decimal point in the mantissa); write {_as_yaml_float(value)}")
    bound = error.validator_value
    allowed = {
        "minimum": f">= {bound}",
        "maximum": f"<= {bound}",
        "exclusiveMinimum": f"> {bound}",
        "exclusiveMaximum": f"< {bound}",
        "minItems": f"at least {bound} item(s)",
        "maxItems": f"at most {bound} item(s)",
        "enum": "one of " + ", ".join(map(str, bound)) if isinstance(bound, list) else str(bound),
        "type": f"of type {bound}",
        "pattern": f"matching {bound}",
    }.get(rule, error.message)
    return f"{what}: key '{key}' has value {value!r}; allowed: {allowed}"


def _reads_as_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _as_yaml_float(text: str) -> str:
    """'1e-5' -> '1.0e-5', the spelling PyYAML reads as a number."""
    mantissa, _, exponent = text.lower().partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    return f"{mantissa}e{exponent}" if exponent else mantissa


def load_yaml(path: str | Path, what: str) -> Any:
    """A YAML file's content; a syntax error is one line with the file, line and column."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"{what}: file not found: {path}") from None
    try:
        return yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        problem = exc.problem or exc.context or "syntax error"
        if exc.problem and exc.context and exc.context_mark is not None:
            # where the unclosed bracket or block began, often lines before the problem mark
            c = exc.context_mark
            problem += f" ({exc.context} at line {c.line + 1}, column {c.column + 1})"
        raise ConfigError(f"{where}: not valid YAML: {problem}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None


def _fill_defaults(instance: Any, schema: Mapping) -> None:
    """Insert schema `default:` values for absent keys, recursively (objects only)."""
    if not isinstance(instance, dict) or schema.get("type") != "object":
        return
    for name, sub in schema.get("properties", {}).items():
        if name not in instance and "default" in sub:
            instance[name] = copy.deepcopy(sub["default"])
        if name in instance:
            _fill_defaults(instance[name], sub)


def validate(data: Mapping, schema: Mapping | str | Path, what: str = "config") -> dict:
    """Validate `data` against `schema` and return a copy with defaults filled in.

    Raises ConfigError with a one-line message on the first (most relevant) violation.
    """
    if not isinstance(schema, Mapping):
        schema = load_schema(schema)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{what}: expected a mapping of keys, got {type(data).__name__}")
    filled = copy.deepcopy(dict(data))
    _fill_defaults(filled, schema)
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(filled), key=lambda e: (len(e.absolute_path), str(e)))
    if errors:
        best = jsonschema.exceptions.best_match(errors)
        raise ConfigError(describe(best, schema, what))
    return filled
