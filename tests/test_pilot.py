"""The pilot: measured speeds of every DEM rule kind, the preset's predicted cost from them, and
`packings estimate` using them on the machine they were measured on."""

import json
import math

import pytest

from packings.workflow import cost, pilot
from packings.workflow.preset import load_preset


@pytest.fixture(scope="module")
def small():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    config = load_preset(root / "workflow/presets/smoke.yaml", base=root / "config.yaml")
    config["particles"]["count"] = 80
    measured = pilot.measure(config, budget_s=0.3)
    return config, measured


def test_the_pilot_measures_every_kind_and_predicts_every_dem_rule(small):
    config, measured = small
    m = measured["measurements"]
    assert {"initial", "load_gas/frictionless", "load_jammed/frictionless",
            "load_gas/frictional", "load_jammed/frictional"} <= set(m)
    assert {k for k in m if k.startswith("zoom/frictional/")} == {
        "zoom/frictional/1e-05", "zoom/frictional/0.0001"}  # every rate of mu = 0.1
    for key, value in m.items():
        assert value["seconds"] > 0 and value["mem_mb"] > 0, key
        if key != "initial":
            assert value["steps"] > 0, key
    table = pilot.predictions(config, measured)
    assert list(table.columns) == list(pilot.COLUMNS)
    dem = {c for c in (cost._dem_rule_name(r) for r in cost.rule_costs(config, use_pilot=False))
           if c}
    rules = table["rule"].tolist()
    assert set(rules[:-2]) == dem and rules[-2:] == ["total (sum of rules)", "longest chain"]
    body = table.iloc[:-2]
    assert (body["predicted_hours"] > 0).all() and (body["particles"] == 80).all()
    assert table["predicted_hours"].iloc[-2] == pytest.approx(body["predicted_hours"].sum())
    chains = {}
    for _, row in body.iloc[1:].iterrows():
        mu = row["rule"].split("_")[1][2:]
        chains[mu] = chains.get(mu, 0.0) + row["predicted_hours"]
    assert table["predicted_hours"].iloc[-1] == pytest.approx(
        body["predicted_hours"].iloc[0] + max(chains.values()))


def test_a_loading_branch_is_its_gas_and_jammed_parts_at_their_speeds(small):
    config, measured = small
    m = measured["measurements"]
    n, dt = 80, cost.time_step(config)
    rate, phi0 = config["loading"]["strain_rate"], config["preparation"]["phi0"]
    phi_j, phi_max = pilot._phi_j(1.0), config["loading"]["phi_max"]
    per = {k: m[k]["seconds"] / (m[k]["steps"] * n) for k in m if k != "initial"}
    frames = next(c.frames for c in cost.rule_costs(config, use_pilot=False)
                  if c.rule == "load" and c.wildcards == "mu=1")
    expect = n * (math.log(phi_j / phi0) / 3 / (rate * dt) * per["load_gas/frictional"]
                  + math.log(phi_max / phi_j) / 3 / (rate * dt) * per["load_jammed/frictional"])
    expect += frames * n * cost.SECONDS_PER_PARTICLE_FRAME
    table = pilot.predictions(config, measured).set_index("rule")
    assert table.loc["load_mu1", "predicted_hours"] * 3600 == pytest.approx(expect, rel=1e-9)
    assert 0.57 < phi_j < 0.59  # Table 1: 0.582 at mu = 1


def test_estimate_uses_a_pilot_of_this_machine_only(small, tmp_path, monkeypatch):
    config, measured = small
    monkeypatch.chdir(tmp_path)
    assert "reference constants" in cost.cost_source(config)
    pilot.write(config, measured, tmp_path / "results" / config["preset"] / "pilot")
    assert (tmp_path / "results/smoke/pilot/pilot.csv").is_file()
    assert "the pilot of" in cost.cost_source(config)
    predicted = pilot.predictions(config, measured).set_index("rule")["predicted_hours"]
    load = next(c for c in cost.rule_costs(config) if c.rule == "load" and c.wildcards == "mu=0.1")
    assert load.seconds == pytest.approx(3600 * predicted["load_mu0.1"])
    assert "DEM costs from the pilot of" in cost.format_estimate(config)
    assert cost.runtime_minutes(config, "load") == math.ceil(
        1.5 * max(c.minutes for c in cost.rule_costs(config) if c.rule == "load") + 5)
    # another CPU (a login node, another cluster) or another N: the reference constants
    other = json.loads((tmp_path / "results/smoke/pilot/pilot.json").read_text())
    other["machine"]["cpu"] = "another processor"
    (tmp_path / "results/smoke/pilot/pilot.json").write_text(json.dumps(other))
    assert pilot.load_for_this_machine(config) is None
    assert "reference constants" in cost.cost_source(config)
