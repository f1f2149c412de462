"""Workflow presets: the schema (package data) and a preset as `snakemake --configfile` sees it."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import yaml

from packings.config import load_yaml, validate


def preset_schema() -> dict:
    """The preset schema shipped with the package (the checkout's workflow/schemas links to it)."""
    return yaml.safe_load(
        resources.files("packings").joinpath("schemas/config.schema.yaml").read_text())


def merge_configfile(config: dict, overrides: dict) -> dict:
    """`overrides` over `config` one level deep, as Snakemake merges a --configfile."""
    merged = {k: (dict(v) if isinstance(v, dict) else v) for k, v in config.items()}
    for key, value in (overrides or {}).items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key].update(value)
        else:
            merged[key] = value
    return merged


def load_preset(configfile: str | Path | None = None, base: str | Path | None = None) -> dict:
    """The validated preset (defaults filled in): `base` (default: config.yaml in the working
    directory, where there is one; else the schema's defaults, which are that preset) with
    `configfile` merged over it."""
    base = Path.cwd() / "config.yaml" if base is None else Path(base)
    config = (load_yaml(base, "preset") or {}) if base.exists() else {}
    if configfile:
        config = merge_configfile(config, load_yaml(configfile, "--configfile") or {})
    return validate(config, preset_schema(), what=str(configfile or base))


def _yaml_number(text: str):
    """What a preset file would have made of `text`: a number or true/false, else the text."""
    stripped = text.strip()
    if stripped.lower() in ("true", "false"):
        return stripped.lower() == "true"
    try:
        value = yaml.safe_load(stripped)
    except yaml.YAMLError:
        return text
    return value if isinstance(value, (int, float)) and not isinstance(value, bool) else text


def _numbers_back(value):
    if isinstance(value, dict):
        return {k: _numbers_back(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_numbers_back(v) for v in value]
    return _yaml_number(value) if isinstance(value, str) else value


def normalise_command_line(config: dict) -> None:
    """Snakemake reads the values inside a `--config` list or mapping as text
    (`'seeds=[1,2,3]'`: three strings; `'zoom={run_in_strain: 0.0}'`: the string '0.0'). Text
    that a preset file would read as a number (or true/false) becomes that number again;
    anything else (e.g. 1e-5, which YAML 1.1 reads as text) is left for the schema to name."""
    for key, value in config.items():
        if isinstance(value, (dict, list)):
            config[key] = _numbers_back(value)
