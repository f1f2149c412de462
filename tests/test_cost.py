"""Cost model and the `packings estimate` command."""

from pathlib import Path

import pytest
import yaml

from packings.cli import main
from packings.config import validate
from packings.workflow import cost

ROOT = Path(__file__).resolve().parents[1]


def _preset(name):
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    if name != "default":
        for k, v in yaml.safe_load((ROOT / f"workflow/presets/{name}.yaml").read_text()).items():
            if isinstance(v, dict):
                config.setdefault(k, {}).update(v)
            else:
                config[k] = v
    return validate(config, ROOT / "workflow/schemas/config.schema.yaml")


def test_costs_scale_with_rate_and_size():
    small, paper = _preset("smoke"), _preset("paper")
    c_small = {(c.rule, c.wildcards): c for c in cost.rule_costs(small)}
    c_paper = {(c.rule, c.wildcards): c for c in cost.rule_costs(paper)}
    load_s = c_small[("load", "mu=0.1")]
    load_p = c_paper[("load", "mu=0.1")]
    # 1000x slower loading and 16x more particles: > 1e4 x the particle-steps
    assert load_p.particle_steps / load_s.particle_steps > 1e4
    assert load_p.seconds > load_s.seconds > 0
    zoom = [c for c in cost.rule_costs(paper) if c.rule == "zoom"]
    slowest = max(zoom, key=lambda c: c.steps)
    assert slowest.wildcards == "mu=0.1, rate=1e-09"


def test_runtime_resource_per_job():
    paper = _preset("paper")

    class WC(dict):
        def keys(self):
            return super().keys()

    fast = cost.runtime_minutes(paper, "zoom", WC(mu="0.1", rate="1e-06"))
    slow = cost.runtime_minutes(paper, "zoom", WC(mu="0.1", rate="1e-09"))
    assert slow > 100 * fast > 0


@pytest.mark.parametrize("preset", ["smoke", "paper"])
def test_estimate_command(preset, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(["estimate", "--configfile", f"workflow/presets/{preset}.yaml"]) == 0
    out = capsys.readouterr().out
    assert f"preset {preset}" in out and "sum over rules" in out and "zoom" in out


def test_a_site_limit_caps_every_request_and_plans_jobs_in_turn():
    paper = _preset("paper")
    assert cost.job_stop_after_s(paper) is None and cost.job_retries(paper, "load") is None
    wc = {"mu": "0.1", "rate": "1e-09"}
    assert cost.job_minutes(paper, "zoom", wc) == cost.runtime_minutes(paper, "zoom", wc) > 1440
    limited = {**paper, "max_job_minutes": 1440}  # a 24 h site
    assert cost.job_minutes(limited, "zoom", wc) == 1440
    assert cost.job_minutes(limited, "initial") == cost.runtime_minutes(paper, "initial")
    assert cost.job_stop_after_s(limited) == 1440 * 60 - 300  # 5 min to save and exit
    longest = max(c.seconds for c in cost.rule_costs(paper) if c.rule == "zoom")
    retries = cost.job_retries(limited, "zoom")
    assert retries * (cost.job_stop_after_s(limited) - cost.JOB_START_S) > 3 * longest
    short = {**paper, "max_job_minutes": 1}
    assert cost.job_stop_after_s(short) == 40.0 and cost.job_minutes(short, "load", wc) == 1
    assert cost.job_stop_after_s({**paper, "max_job_minutes": 0.1}) == 3.0  # tests: half


def test_max_job_minutes_is_validated():
    from packings.config import ConfigError

    with pytest.raises(ConfigError, match="max_job_minutes"):
        validate({**_preset("smoke"), "max_job_minutes": 0},
                 ROOT / "workflow/schemas/config.schema.yaml")
