"""Independent realisations (seeds) as a dimension of the workflow: which seeds run, where their
files go, what each rule depends on, and the tables over realisations."""

import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import packings.workflow as wf
from packings.analysis.ensemble import event_counts, table1_ensemble, window_ensemble
from packings.config import ConfigError, validate
from packings.workflow import cost
from packings.workflow.preset import load_preset, normalise_command_line

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"
SMOKE = ROOT / "workflow/presets/smoke.yaml"
needs_snakemake = pytest.mark.skipif(shutil.which("snakemake") is None,
                                     reason="snakemake not on PATH")


def test_seeds_replace_the_one_seed_and_default_to_it():
    cfg = validate({"seed": 7}, SCHEMA)
    assert wf.seeds(cfg) == [7]
    assert wf.seeds({**cfg, "seeds": [1, 2, 3]}) == [1, 2, 3]
    one = wf.realisation({**cfg, "seeds": [1, 2, 3]}, 2)
    assert one["seed"] == 2 and "seeds" not in one
    assert wf.realisation_dir("results/x", 2) == "results/x/seed2"


@pytest.mark.parametrize("seeds, fragment", [([], "at least 1"), ([1, 1], "unique"),
                                             ([-1], ">= 0"), (["a"], "integer")])
def test_bad_seeds_are_named(seeds, fragment):
    with pytest.raises(ConfigError, match="seeds") as err:
        validate({"seeds": seeds}, SCHEMA)
    assert fragment in str(err.value) or "seeds" in str(err.value)


def test_the_command_line_gives_seeds_as_text():
    config = {"seeds": ["1", "2", " 3"]}
    normalise_command_line(config)
    assert config["seeds"] == [1, 2, 3]


def test_numbers_inside_a_command_line_mapping_are_numbers_again():
    """`--config 'zoom={run_in_strain: 0.0}'` reaches the Snakefile as {'run_in_strain': '0.0'}:
    it must validate as the preset file's 0.0 would; 1e-5 (text in YAML 1.1) stays text, so the
    schema's message names it, and true/false become booleans, not 'yes'-style words."""
    config = {"zoom": {"run_in_strain": "0.0", "extra_rates": ["1.0e-4", "2"], "name": "yes"},
              "loading": {"strain_rate": "1e-5"}, "preset": "x", "seed": 7,
              "flags": {"on": "true", "off": "False"}}
    normalise_command_line(config)
    assert config["zoom"] == {"run_in_strain": 0.0, "extra_rates": [1.0e-4, 2], "name": "yes"}
    assert isinstance(config["zoom"]["run_in_strain"], float)
    assert config["loading"]["strain_rate"] == "1e-5"
    assert config["flags"] == {"on": True, "off": False}
    normalised = {"zoom": {"run_in_strain": "0.0"}}
    normalise_command_line(normalised)
    assert validate(normalised, SCHEMA)["zoom"]["run_in_strain"] == 0.0
    with pytest.raises(ConfigError, match=r"loading\.strain_rate.*1\.0e-5"):
        validate({"loading": {"strain_rate": "1e-5"}}, SCHEMA)


def test_a_realisations_rules_depend_on_its_seed_only():
    """Adding a seed reruns nothing of the others: a per-seed rule's params are those of its
    own realisation, whatever the list."""
    cfg = validate({"seed": 7}, SCHEMA)
    few, more = {**cfg, "seeds": [1, 2]}, {**cfg, "seeds": [1, 2, 3, 4]}
    for kind in ("initial", "load", "zoom"):
        assert wf.rule_config(few, kind, 2) == wf.rule_config(more, kind, 2)
        assert wf.rule_config(few, kind, 2)["seed"] == 2
        assert wf.rule_config(few, kind, 1) != wf.rule_config(few, kind, 2)
        assert "seeds" not in wf.rule_config(more, kind, 2)


def test_every_figure_reads_every_realisation():
    cfg = {**load_preset(SMOKE, base=ROOT / "config.yaml"), "seeds": [1, 2, 3]}
    inputs = wf.figure_inputs(cfg, "results/smoke")
    for name, kinds in inputs.items():
        for kind, paths in kinds.items():
            if kind in ("window", "event_particles"):
                continue
            seeds = {int(m.group(1)) for p in paths for m in [re.search(r"/seed(\d+)/", p)]}
            assert seeds == {1, 2, 3}, (name, kind, paths)
    assert inputs["fig10"]["window"] == ["results/smoke/analysis/window_averages.csv"]


def test_a_figure_rule_takes_exactly_the_inputs_its_figure_reads():
    """From the one registry: the keys its function reads, for the mu and rates it names."""
    from packings.figures import FIGURES, inputs_of

    cfg = load_preset(SMOKE, base=ROOT / "config.yaml")
    inputs = wf.figure_inputs(cfg, "results/smoke")
    assert set(inputs) == set(FIGURES) - {"table1"}
    for name, kinds in inputs.items():
        assert list(kinds) == inputs_of(name), name
    assert "zoom_frames" not in inputs["fig07"]
    fig07_mu = {re.search(r"_mu([^_]+)_", p).group(1) for p in inputs["fig07"]["zoom_series"]}
    assert fig07_mu == {"0.0001", "0.1", "1"}
    fig06_rates = {re.search(r"_rate([^_]+)_", p).group(1) for p in inputs["fig06"]["zoom_series"]}
    assert len(fig06_rates) == 1 + len(cfg["zoom"]["extra_rates"])


def test_estimates_cover_every_realisation():
    cfg = load_preset(SMOKE, base=ROOT / "config.yaml")
    one = cost.rule_costs(cfg, use_pilot=False)
    three = cost.rule_costs({**cfg, "seeds": [1, 2, 3]}, use_pilot=False)
    assert len(three) == 3 * len(one)
    assert {c.seed for c in three} == {1, 2, 3}
    assert math.isclose(sum(c.seconds for c in three), 3 * sum(c.seconds for c in one))
    # two cores: three realisations' chains take longer than one's, less than three times
    span1, span3 = cost._makespan(one, 2), cost._makespan(three, 2)
    assert span1 < span3 < 3 * span1 + 1e-9
    # on a cluster the realisations run side by side: no longer than one realisation
    assert math.isclose(cost.longest_chain(three), cost.longest_chain(one))
    assert cost.longest_chain(one) < span1
    text = cost.format_estimate({**cfg, "seeds": [1, 2, 3]})
    assert "3 realisation(s)" in text and "seed=3, mu=" in text
    assert f"on a cluster (every realisation's mu chains side by side): ~" \
           f"{cost.human_duration(cost.longest_chain(three))}" in text


def test_extra_seeds_can_feed_only_the_windows():
    """extra_seeds: windows: the first realisation runs everything; the others load to p_z
    only and are zoomed at the zoom rate only, and are predicted cheaper; the first's rules
    are those of a one-seed run (adding such seeds reruns nothing of it)."""
    base = load_preset(SMOKE, base=ROOT / "config.yaml")
    cfg = {**base, "seeds": [1, 2, 3], "extra_seeds": "windows"}
    assert validate(cfg, SCHEMA)["extra_seeds"] == "windows"
    with pytest.raises(ConfigError, match="extra_seeds"):
        validate({**cfg, "extra_seeds": "some"}, SCHEMA)
    runs = wf.seed_zoom_runs(cfg)
    rate = wf.label(cfg["zoom"]["strain_rate"])
    assert runs[1] == wf.zoom_runs(base) and len(runs[1]) > len(runs[2])
    assert runs[2] == runs[3] == [(m, rate) for m in wf.mu_labels(cfg)]
    first = wf.loading_scene(wf.rule_config(cfg, "load", 1), 0.1, "i.h5")
    extra = wf.loading_scene(wf.rule_config(cfg, "load", 2), 0.1, "i.h5")
    assert len(first["protocol"]) == 2 and len(extra["protocol"]) == 1
    assert extra["protocol"][0]["until"] == {"pressure": cfg["loading"]["p_z"]}
    one_seed = {**base, "seed": 1}
    for kind in ("initial", "load", "zoom"):
        assert wf.rule_config(cfg, kind, 1) == wf.rule_config(one_seed, kind)
    inputs = wf.figure_inputs(cfg, "results/smoke")
    assert all("/seed1/" in p or f"rate{rate}_" in p for p in inputs["fig06"]["zoom_series"])
    assert any("/seed3/" in p for p in inputs["fig04"]["zoom_series"])
    costs = cost.rule_costs(cfg, use_pilot=False)
    load = {c.seed: c.seconds for c in costs if c.rule == "load" and c.wildcards == "mu=0.1"}
    assert load[2] == load[3] < load[1]
    assert sum(c.rule == "zoom" and c.seed == 2 for c in costs) == len(wf.mu_labels(cfg))


def test_table1_over_realisations_is_mean_and_seed_sd():
    per = {s: pd.DataFrame({"mu": [0.0, 0.1], "phi_j": [0.64 + d, 0.61 + d],
                            "ref_phi_j": [0.652, 0.614]})
           for s, d in ((1, 0.0), (2, 0.01), (3, 0.02))}
    t = table1_ensemble(per)
    assert t["n_realisations"].tolist() == [3, 3]
    assert np.allclose(t["phi_j"], [0.65, 0.62])
    assert np.allclose(t["phi_j_sd"], [0.01, 0.01])
    assert "ref_phi_j_sd" not in t and np.allclose(t["ref_phi_j"], [0.652, 0.614])
    single = table1_ensemble({1: per[1]})
    assert single["n_realisations"].tolist() == [1, 1] and single["phi_j_sd"].isna().all()


def test_table1_artefact_has_an_sd_beside_every_ours_column():
    from packings.figures.table import markdown, side_by_side

    per = {s: pd.DataFrame({"mu": [0.1], "phi_j": [0.61 + d], "ref_phi_j": [0.614],
                            "phi_pz": [0.67 + d], "ref_phi_pz": [0.672]})
           for s, d in ((1, 0.0), (2, 0.004))}
    tab = side_by_side(table1_ensemble(per))
    ours = [c for c in tab.columns if c.endswith(" ours")]
    assert ours and all(f"{c[:-5]} sd" in tab for c in ours)
    assert tab["n_realisations"].tolist() == [2]
    assert math.isclose(float(tab["phi_j sd"].iloc[0]), 0.004 / math.sqrt(2))
    assert "± 0.003" in markdown(tab) and "2 realisations" in markdown(tab)


def test_window_over_realisations_keeps_the_frame_sigma_and_adds_the_seed_spread():
    def rows(m, s):
        return pd.DataFrame({"mu": [0.1], "quantity": ["F_n"], "mean": [m], "std": [s],
                             "n": [100], "scaled_mean": [2 * m], "scaled_std": [2 * s]})
    w = window_ensemble({1: rows(1.0, 0.1), 2: rows(3.0, 0.3)})
    r = w.iloc[0]
    assert r["mean"] == 2.0 and math.isclose(r["std"], 0.2) and r["n"] == 200
    assert math.isclose(r["sd_seeds"], math.sqrt(2.0)) and r["n_realisations"] == 2
    assert math.isclose(r["scaled_sd_seeds"], 2 * math.sqrt(2.0))


def test_event_counts_per_realisation_and_summed():
    def summary(n, u, tr=10):
        return pd.DataFrame([{"n_events": n, "n_undershoots": u, "transient_rows": tr,
                              "transient_end_strain": 1e-4, "quiet_fraction": 0.8,
                              "baseline_ek_ep": 1e-9, "baseline_ek_ea": 0.03}])
    summaries = {(1, 0.1, 1e-6): summary(2, 1), (2, 0.1, 1e-6): summary(0, 0),
                 (3, 0.1, 1e-6): summary(4, 2), (1, 1.0, 1e-6): summary(1, 0)}
    rows = {k: 200 for k in summaries}
    t = event_counts(summaries, rows)
    per = t[t["seed"] != "all"]
    assert len(per) == 4 and set(per["n_realisations"]) == {1}
    total = t[(t["seed"] == "all") & (t["mu"] == 0.1)].iloc[0]
    assert total["n_events"] == 6 and total["n_undershoots"] == 3
    assert total["n_realisations"] == 3 and total["events_mean"] == 2.0
    assert math.isclose(total["events_sd"], 2.0)
    assert math.isclose(per["transient_fraction"].iloc[0], 10 / 200)
    mu1 = t[(t["seed"] == "all") & (t["mu"] == 1.0)].iloc[0]
    assert mu1["n_realisations"] == 1 and np.isnan(mu1["events_sd"])


@needs_snakemake
def test_the_command_line_seeds_win_and_fan_out_every_dem_rule(tmp_path):
    """`--config 'seeds=[..]'` on a preset that sets `seed:` runs exactly the listed seeds:
    one initial packing, loading and zoom per seed, each in its own folder; the tables over
    realisations read all of them."""
    proc = subprocess.run(
        ["snakemake", "-n", "--quiet", "rules", "--configfile", str(SMOKE), "--config",
         "seeds=[1,2,3]", "--printshellcmds", "--dryrun", "--forceall", "--summary"],
        cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    listed = proc.stdout
    for s in (1, 2, 3):
        assert f"results/smoke/seed{s}/sim/initial.h5" in listed
        assert f"results/smoke/seed{s}/sim/zoom_mu0.1_rate1e-05.h5" in listed
    assert "results/smoke/seed7/" not in listed  # the preset's own seed is replaced
    assert "results/smoke/analysis/event_counts.csv" in listed
    assert "results/smoke/tables/table1.csv" in listed
