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


def normalise_command_line(config: dict) -> None:
    """Snakemake reads `--config 'seeds=[1,2,3]'` as a list of strings: integer text back to
    integers (anything else is left for the schema to name)."""
    seeds = config.get("seeds")
    if isinstance(seeds, list):
        config["seeds"] = [int(s) if isinstance(s, str) and s.strip().isdigit() else s
                           for s in seeds]
