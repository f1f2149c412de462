"""The zoom window's run-in: the window opens at p_z after `zoom.run_in_strain` of strain at the
zoom rate, from the loading branch, so that the hand-over from the loading rate is not in it."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import packings.workflow as wf
from packings.analysis.events import EventParams, events_of_series, settling
from packings.analysis.runs import series_table
from packings.config import validate
from packings.dem.run import simulate
from packings.io import frame_index

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"


@pytest.fixture(scope="module")
def loading(tmp_path_factory):
    """A small loading branch (N = 120, mu = 0.1) through p_z with frames every 1e-3 strain."""
    d = tmp_path_factory.mktemp("runin")
    cfg = validate({"seed": 5, "particles": {"count": 120}, "mu": [0.1],
                    "preparation": {"strain_rate": 1e-2},
                    "loading": {"strain_rate": 1e-3, "phi_max": 0.70, "p_z": 0.022,
                                "series_every_strain": 1e-4, "frames_every_strain": 1e-3},
                    "zoom": {"strain_rate": 1e-4, "dp": 0.002,
                             "frames_every_strain": 2e-4, "series_per_frame": 2}}, SCHEMA)
    (d / "initial.yaml").write_text(yaml.safe_dump(wf.initial_scene(cfg)))
    simulate(d / "initial.yaml", d / "initial.h5", progress=False)
    (d / "load.yaml").write_text(yaml.safe_dump(wf.loading_scene(cfg, 0.1, d / "initial.h5")))
    simulate(d / "load.yaml", d / "load.h5", progress=False)
    return cfg, d


def _with_run_in(cfg, run_in):
    return {**cfg, "zoom": {**cfg["zoom"], "run_in_strain": run_in}}


def test_without_a_run_in_the_window_starts_at_the_loadings_p_z_frame(loading):
    cfg, d = loading
    scene = wf.zoom_scene(_with_run_in(cfg, 0.0), 0.1, 1e-4, d / "load.h5")
    assert scene["initial"]["frame"] == wf.pz_frame(d / "load.h5")
    assert len(scene["protocol"]) == 1 and scene["protocol"][0]["end_on_frame"]


def test_the_run_in_starts_below_p_z_and_runs_its_strain_at_the_zoom_rate(loading):
    cfg, d = loading
    run_in = 2.5e-3
    scene = wf.zoom_scene(_with_run_in(cfg, run_in), 0.1, 1e-4, d / "load.h5")
    frames = frame_index(d / "load.h5")
    k_pz = wf.pz_frame(d / "load.h5")
    k = scene["initial"]["frame"]
    eps_pz, eps_k = float(frames["strain"][k_pz]), float(frames["strain"][k])
    assert k < k_pz and eps_k <= eps_pz - run_in < eps_k + 1e-3 + 1e-12
    catch_up, to_pz, window = scene["protocol"]
    assert catch_up == {"strain_rate": 1e-3, "until": {"strain": pytest.approx(
        eps_pz - run_in - eps_k)}, "record": False}
    assert to_pz == {"strain_rate": 1e-4, "until": {"pressure": 0.022}, "record": False}
    assert window["strain_rate"] == 1e-4 and window["until"] == {"pressure": 0.024}

    (d / "zoom.yaml").write_text(yaml.safe_dump(scene))
    simulate(d / "zoom.yaml", d / "zoom.h5", progress=False)
    zf = frame_index(d / "zoom.h5")
    series = series_table(d / "zoom.h5")
    # nothing of the run-in is recorded but its end: the window's first frame and row, at p_z
    assert set(zf["stage"]) == {2} and set(series["stage"]) == {2}
    assert zf["reason"].iloc[0] == "start"
    assert series["p"].iloc[0] >= 0.022 and series["p"].min() > 0.02
    # the strain at the zoom rate is the run-in's (a slower compression reaches p_z a little
    # later than the loading did)
    at_zoom_rate = float(zf["strain"].iloc[0]) - (eps_pz - run_in)
    assert run_in <= at_zoom_rate < 1.5 * run_in
    assert np.allclose(np.diff(zf["strain"]), 2e-4, rtol=1e-2)  # one grid from p_z on


def test_a_run_in_longer_than_the_branch_is_refused_by_name(loading):
    cfg, d = loading
    with pytest.raises(ValueError, match="zoom.run_in_strain = 1 .*allowed 0 <= run_in_strain"):
        wf.zoom_scene(_with_run_in(cfg, 1.0), 0.1, 1e-4, d / "load.h5")


def test_settling_finds_where_a_decay_reaches_its_base_line():
    """A window that starts 100x above its base-line and decays by e every 30 rows is within 2x
    of it where 100 exp(-k/30) = 1, at k = 30 ln 100 ~ 138 of 1000 rows; at 10 % of the
    window (row 100) it is 1 + 100 exp(-10/3) ~ 4.6x the base-line."""
    import pandas as pd

    k = np.arange(1000)
    rng = np.random.default_rng(1)
    ratio = 1e-9 * (1 + 100 * np.exp(-k / 30)) * np.exp(0.05 * rng.standard_normal(k.size))
    series = pd.DataFrame({"p": 0.022 + 4e-6 * k, "strain": 1e-6 * k, "ek_ep": ratio,
                           "ek": ratio, "ea": ratio})
    events = events_of_series(series, EventParams())
    s = settling(series, events)
    assert math.isclose(s["settled_fraction"], 30 * math.log(100) / 999, rel_tol=0.1)
    assert 3.5 < s["ratio_at"] < 6.0
    assert -0.5 < s["drift"] < 0.0  # the decay's tail in the first half
    steady = series.assign(ek_ep=1e-9 * np.exp(0.05 * rng.standard_normal(k.size)))
    s = settling(steady, events_of_series(steady, EventParams()))
    assert s["settled_fraction"] == 0.0 and 0.8 < s["ratio_at"] < 1.25
    assert abs(s["drift"]) < 0.02


def test_the_cost_model_counts_the_run_in():
    """A zoom rule's predicted steps include the run-in's strain at the zoom rate."""
    from packings.workflow import cost

    cfg = validate({}, SCHEMA)
    without = {c.wildcards: c for c in cost.rule_costs(_with_run_in(cfg, 0.0), use_pilot=False)
               if c.rule == "zoom"}
    with_run_in = {c.wildcards: c for c in cost.rule_costs(_with_run_in(cfg, 1e-3),
                                                           use_pilot=False) if c.rule == "zoom"}
    dt = cost.time_step(cfg)
    for key, c in without.items():
        rate = float(key.split("rate=")[1])
        assert with_run_in[key].steps - c.steps == pytest.approx(1e-3 / (rate * dt), abs=2)
        assert with_run_in[key].frames == c.frames
