"""Preset validation: defaults are filled, a bad key or value is one line naming it."""

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from packings.config import ConfigError, validate
from packings.workflow.preset import load_preset, preset_schema

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"
PRESETS = [
    ROOT / "config.yaml",
    ROOT / "workflow/presets/smoke.yaml",
    ROOT / "workflow/presets/paper.yaml",
    ROOT / "workflow/presets/ensemble.yaml",
]


@pytest.mark.parametrize("preset", PRESETS, ids=lambda p: p.name)
def test_presets_are_valid_and_distinct(preset):
    cfg = load_preset(preset, base=ROOT / "config.yaml")
    assert cfg["preset"] == {"config.yaml": "default"}.get(preset.name, preset.stem)


def test_the_packaged_schema_is_the_workflow_schema():
    """The package carries the schema (an installed package has no checkout); the workflow's
    path is a link to it, not a second copy that could drift."""
    assert preset_schema() == yaml.safe_load(SCHEMA.read_text())


def test_a_configfile_is_merged_over_the_base_and_validated(tmp_path):
    base = tmp_path / "config.yaml"
    base.write_text("preset: mine\nparticles: {count: 300, seed_unused: 1}\n")
    with pytest.raises(ConfigError, match="seed_unused"):
        load_preset(None, base=base)
    base.write_text("preset: mine\nparticles: {count: 300}\nmu: [0.0, 0.1]\n")
    over = tmp_path / "over.yaml"
    over.write_text("particles: {count: 500}\n")
    cfg = load_preset(over, base=base)
    assert cfg["particles"]["count"] == 500 and cfg["mu"] == [0.0, 0.1]
    assert cfg["contact"]["gamma_n"] == 0.025  # the schema's defaults filled in
    assert load_preset(None, base=tmp_path / "absent.yaml")["preset"] == "default"


def test_defaults_filled():
    cfg = validate({}, SCHEMA)
    assert cfg["contact"]["gamma_n"] == 0.025
    assert cfg["loading"]["p_z"] == 0.022
    assert cfg["mu"][0] == 0.0


@pytest.mark.parametrize(
    "config, fragments",
    [
        ({"laoding": {}}, ["unknown key 'laoding'", "allowed:", "loading"]),
        ({"loading": {"strain_rate": -1}}, ["'loading.strain_rate'", "-1", "> 0"]),
        ({"loading": {"strain_rat": 1e-5}}, ["'strain_rat'", "under 'loading'"]),
        ({"mu": [0.1, -0.5]}, ["'mu.1'", "-0.5", ">= 0"]),
        ({"mu": ["big"]}, ["'mu.0'", "'big'", "number"]),
        ({"topology": {"complex": "cubical"}}, ["'topology.complex'", "flag", "graph"]),
    ],
)
def test_bad_config_is_one_line_naming_the_key(config, fragments):
    with pytest.raises(ConfigError) as info:
        validate(config, SCHEMA)
    msg = str(info.value)
    assert "\n" not in msg
    for frag in fragments:
        assert frag in msg, msg


@pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not on PATH")
def test_snakemake_refuses_bad_preset(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("preset: bad\nzoom: {series_per_frame: 0}\n")
    proc = subprocess.run(
        ["snakemake", "-n", "--configfile", str(bad)], cwd=ROOT, capture_output=True, text=True
    )
    assert proc.returncode != 0
    output = proc.stdout + proc.stderr
    lines = [ln for ln in output.splitlines() if "zoom.series_per_frame" in ln]
    assert lines and ">= 1" in lines[0], output


def test_rule_params_exclude_unrelated_keys():
    from packings.workflow import rule_config

    cfg = validate({}, SCHEMA)
    load = rule_config(cfg, "load")
    assert "topology" not in load and "accuracy" not in load and "zoom" not in load
    assert "loading" in load and "contact" in load
    assert set(rule_config(cfg, "figure")) == {"preset", "mu", "loading", "zoom"}
